"""The FMU form of a scenario's Python blocks, so that `pamarm ssp` can place them in an SSP.

A block becomes a pamarm Component (its law as CasADi Functions, its ports with the units
the block declares), which pamarm.fmu.build_component_fmu compiles like any component:
- step, ramp, table, csv and playback: functions of time, without inputs. A component's
  Functions see no time variable, so the FMU integrates its own clock, a state `t` with
  t' = 1 started at the scenario's start time; the embedded solver steps this exactly, up
  to the rounding of the sum of the steps. Breakpoints are therefore taken TIME_RESOLUTION
  early: a table that switches at 0.1 s switches at the communication point 0.1 s, as the
  Python block does, although the clock may read 0.1 - 1e-17.
- sum, state_feedback and the compiled FunctionBlock laws: stateless laws of their inputs,
  y = f(u).
- pid, pressure_pid (pamarm.controllers.PressurePid in a ControllerBlock), pressure_loop
  (a ModelFollowingLoop: the reference model, the held set points) and tip_cascade
  (a TrackingCascade: the plan at its own clock, the tip LQR with its conditional integral,
  the flow inversion): discrete-time laws advanced once per master step, x_next = f(x, u),
  y = g(x, u), what the Python block computes in step() and update_outputs(): a
  Co-Simulation-only FMU that takes one update per doStep of its sample time, the master
  step (Component.sample; other step sizes are an error status).
Constants need no FMU: export_ssp binds their values to the inputs they drive.
A block whose law is not written here (NO_FMU_FORM: mpc) is refused by export_ssp naming the
block and why.
"""

import math

import casadi as ca
import numpy as np

from ..components.base import Component, Variable
from ..controllers.block import ControllerBlock
from ..controllers.discrete import PressurePid
from ..controllers.feedforward import TrackingCascade
from ..controllers.following import ModelFollowingLoop
from ..cosim.blocks import FunctionBlock, Pid, Ramp, StateFeedback, Step, Sum, Table
from ..errors import InputError
from ..fmu.model_description import BASE_UNITS

TIME_RESOLUTION = 1e-9
"""Seconds by which a time source's breakpoints come early (block_fmus module docstring):
far above the clock's rounding (1e-12 s after 1e7 steps of 1 ms), far below any step."""

NO_FMU_FORM = {
    "mpc": "a nonlinear MPC (pamarm.controllers.RtiMpc) that solves a QP by Python code at "
           "every sample, which has no FMU form here",
}
"""Why the blocks of each scenario type that cannot be exported have no FMU, by type."""


def block_component(block, input_units, output_units, start_time: float,
                    sample: float | None = None) -> Component:
    """The Component of one block (pamarm.cosim.blocks or pamarm.controllers): its law as
    outputs_fn(x, u, p), inputs and outputs named as the block's ports with the given units
    (the block's own, or those of what it is connected to where it declares none). A
    discrete-time block (Pid, a ControllerBlock of PressurePid or TrackingCascade) is sampled
    every `sample` seconds (the master step; a ControllerBlock's own dt when not given).

    Raises InputError naming the block when it has no FMU form (a class other than those of
    the module docstring, such as an MpcBlock) or a unit an FMU cannot declare.
    """
    kind = type(block).__name__
    for port, unit in zip(block.inputs + block.outputs, list(input_units) + list(output_units)):
        if unit not in BASE_UNITS:
            raise InputError(f"blocks.{block.name}.{port} unit", unit,
                             f"a unit an FMU declares: one of {sorted(BASE_UNITS)}")
    inputs = [Variable(name, unit, f"input {name} of block {block.name}", 0.0)
              for name, unit in zip(block.inputs, input_units)]
    outputs = [Variable(name, unit, f"output {name} of block {block.name}", 0.0)
               for name, unit in zip(block.outputs, output_units)]
    u = ca.MX.sym("u", len(inputs))
    p = ca.MX.sym("p", 0)
    period = 0.0
    if isinstance(block, (Step, Ramp, Table)):
        states = [Variable("t", "1", "simulation time (s), integrated as t' = 1: the law's "
                           "Functions see no time variable", float(start_time))]
        x = ca.MX.sym("x", 1)
        y, derivative = _time_law(block, x[0]), ca.MX(1.0)
    elif _discrete(block):
        period = float(sample if sample is not None else block.controller.dt)
        states, update, output = _discrete_law(block, period, input_units)
        x = ca.MX.sym("x", len(states))
        derivative, y = update(x, u), output(x, u)
    else:
        states, x, derivative = [], ca.MX.sym("x", 0), ca.MX(0, 1)
        y = _input_law(block, u)
    return Component(
        name=f"block_{block.name}", description=f"{kind} block {block.name} of a pamarm scenario",
        parameters=[], inputs=inputs, outputs=outputs, states=states,
        derivatives=ca.Function(f"block_{block.name}_derivatives", [x, u, p], [ca.vec(derivative)]),
        outputs_fn=ca.Function(f"block_{block.name}_outputs", [x, u, p], [ca.vec(y)]),
        documentation=(block.__class__.__doc__ or "").strip(), sample=period)


def _discrete(block) -> bool:
    """Whether the block is a discrete-time law this module writes (Pid, PressurePid,
    ModelFollowingLoop, TrackingCascade)."""
    return isinstance(block, Pid) or (isinstance(block, ControllerBlock) and isinstance(
        block.controller, (PressurePid, ModelFollowingLoop, TrackingCascade)))


def _discrete_law(block, h: float, input_units):
    """(states, update(x, u) -> x_next, output(x, u) -> y) of a discrete-time block sampled
    every h seconds, as its Python step() and update_outputs() compute them."""
    if isinstance(block, ControllerBlock) and isinstance(block.controller, TrackingCascade):
        return _tracking_law(block, h)
    if isinstance(block, ControllerBlock) and isinstance(block.controller, ModelFollowingLoop):
        return _following_law(block, h)
    if isinstance(block, Pid):
        states = [Variable("integral", "1", "integral of the error (error unit times s)", 0.0),
                  Variable("filtered_error", input_units[0], "the derivative filter's error", 0.0),
                  Variable("started", "1", "1 once the derivative filter has started", 0.0)]

        def law(x, u):
            error = u[0] - u[1]
            filtered = ca.if_else(x[2] != 0, x[1], error)
            raw = block.bias + block.kp * error + block.ki * x[0] \
                + block.kd * ((error - filtered) / block.filter_time)
            clamped = _clamp(raw, block.output_min, block.output_max)
            integrate = ca.logic_or(raw == clamped, (raw > clamped) != (error > 0))
            alpha = h / (block.filter_time + h)
            x_next = ca.vertcat(ca.if_else(integrate, x[0] + h * error, x[0]),
                                filtered + alpha * (error - filtered), 1.0)
            return x_next, clamped
    else:
        pid, n = block.controller, block.controller.n
        states = ([Variable(f"integral[{k + 1}]", "1", f"integral term of loop {k + 1}", 0.0)
                   for k in range(n)]
                  + [Variable(f"filtered_error[{k + 1}]", "Pa", f"derivative filter of loop {k + 1}", 0.0)
                     for k in range(n)]
                  + [Variable("started", "1", "1 once the derivative filters have started", 0.0)])
        kp, ki, kd, tracking = (ca.DM(v) for v in (pid.kp, pid.ki, pid.kd, pid.tracking_time))

        def law(x, u):
            error = u[n:] - u[:n]            # reference - measurement
            filtered = ca.if_else(x[2 * n] != 0, x[n:2 * n], error)
            alpha = pid.dt / (pid.filter_time + pid.dt)
            raw = kp * error + x[:n] + kd * (alpha * (error - filtered) / pid.dt)
            saturated = _clamp(raw, -pid.limit, pid.limit)
            x_next = ca.vertcat(x[:n] + pid.dt * (ki * error + (saturated - raw) / tracking),
                                filtered + alpha * (error - filtered), 1.0)
            return x_next, saturated
    return states, lambda x, u: law(x, u)[0], lambda x, u: law(x, u)[1]


def _following_law(block, h: float):
    """(states, update, output) of a ControllerBlock of a ModelFollowingLoop: its own
    update and output Functions (the reference model, the held set points, started)."""
    loop = block.controller
    if abs(h - loop.dt) > 1e-9 * loop.dt:
        raise InputError(f"blocks.{block.name} sample", h, f"the controller's sample time {loop.dt} s")
    n, size = loop.n, loop.layout.size
    states = ([Variable(f"p_ref[{k + 1}]", "Pa", f"reference model pressure of PAM {k + 1} "
                        "(absolute)", 0.0) for k in range(n)]
              + [Variable(f"u_held[{k + 1}]", "Pa", f"set point of PAM {k + 1} held over the "
                          "sample (absolute)", 0.0) for k in range(n)]
              + [Variable("started", "1", "1 once the first sample has been taken", 0.0)])
    update, output = loop.functions
    return (states, lambda x, u: update(x, u[:size], u[size:]),
            lambda x, u: output(x, u[:size], u[size:]))


def _tracking_law(block, h: float):
    """(states, update, output) of a ControllerBlock of a TrackingCascade (no reference
    inputs: the plan has the tip), as TrackingCascade.command and .advance compute them: the
    plan at the controller's clock (linear interpolation held past the ends, as np.interp;
    rates held over each interval, zero after the plan), the tip LQR with its conditional
    integral on the set points clipped to the gauge range, the flow inversion clipped to +-1."""
    tracking = block.controller
    cascade, plan, n = tracking.cascade, tracking.plan, tracking.n
    if plan.tip is None:
        raise InputError(f"blocks.{block.name}.plan", "no tip.x/y/z columns",
                         "a plan with the tip (the block has no tip reference input)")
    if abs(h - tracking.dt) > 1e-9 * tracking.dt:
        raise InputError(f"blocks.{block.name} sample", h, f"the controller's sample time {tracking.dt} s")
    layout, design = cascade.layout, cascade.design
    states = ([Variable(f"integral[{k + 1}]", "1", f"integral of tip error {k + 1} (m s)", 0.0)
               for k in range(3)]
              + [Variable("clock", "1", "the controller's clock (s): the plan's time",
                          float(tracking.start_time))])
    K_x, K_z = ca.DM(design.state_gain), ca.DM(design.integral_gain)
    q_plan = plan.q if plan.q is not None else np.tile(cascade.x0[layout.q], (plan.time.size, 1))
    q_rates = plan.q_rates if plan.q_rates is not None else np.zeros_like(q_plan)

    def references(t):
        p_ff, q = _interpolated(t, plan.time, plan.pressures), _interpolated(t, plan.time, q_plan)
        p_rate, q_rate = _held(t, plan.time, plan.pressure_rates), _held(t, plan.time, q_rates)
        spool = (p_rate - ca.mtimes(ca.DM(tracking._pump), ca.vertcat(ca.DM.zeros(n), q_rate))) \
            / ca.DM(tracking._gain)
        return ca.vertcat(q, q_rate, p_ff, spool), p_ff, p_rate, _interpolated(t, plan.time, plan.tip)

    def law(x, u):
        z, t = x[:3], x[3]
        x_ref, p_ff, v_ff, tip = references(t)
        linear = ca.vertcat(u[layout.q], u[layout.qd], u[layout.p],
                            cascade.inner.valve_flow(u) / ca.DM(cascade.mean_flow))
        raw = p_ff - ca.mtimes(K_x, linear - x_ref) - ca.mtimes(K_z, z)
        set_points = ca.fmin(ca.fmax(raw, cascade.lower), cascade.upper)
        commands = _clamp(cascade.inner.law(u, set_points, v_ff), -cascade.inner.limit,
                          cascade.inner.limit)
        error = cascade.tip_position(u[layout.q]) - tip
        pushing = -ca.mtimes(K_z, error)
        winding = ca.logic_or(ca.logic_and(raw > cascade.upper, pushing > 0),
                              ca.logic_and(raw < cascade.lower, pushing < 0))
        x_next = ca.vertcat(ca.if_else(ca.mmax(winding) > 0, z, z + cascade.dt * error),
                            t + tracking.dt)
        return x_next, commands
    return states, lambda x, u: law(x, u)[0], lambda x, u: law(x, u)[1]


def _interpolated(t, times, values):
    """np.interp of each column of values at t (slope (f1 - f0) / (t1 - t0) times t - t0 plus
    f0 inside, the end rows held outside), as one choice per interval on t."""
    value = ca.DM(values[-1])
    for k in reversed(range(len(times) - 1)):
        slope = (values[k + 1] - values[k]) / (times[k + 1] - times[k])
        value = ca.if_else(t >= times[k + 1], value, ca.DM(slope) * (t - times[k]) + ca.DM(values[k]))
    return ca.if_else(t < times[0], ca.DM(values[0]), value)


def _held(t, times, rates):
    """Feedforward._held: the rates of the interval holding t (the first before the plan),
    zero from the plan's last time on."""
    value = ca.DM.zeros(rates.shape[1])
    for k in reversed(range(len(times) - 1)):
        value = ca.if_else(t >= times[k + 1], value, ca.DM(rates[k]))
    return value


def _clamp(value, lower: float, upper: float):
    """value limited to [lower, upper] (an infinite bound is no limit)."""
    if math.isfinite(upper):
        value = ca.fmin(value, upper)
    if math.isfinite(lower):
        value = ca.fmax(value, lower)
    return value


def _time_law(block, t):
    """The outputs of a time source at time t, as the Python block computes them."""
    if isinstance(block, Step):
        return ca.if_else(t >= block.time - TIME_RESOLUTION, block.final, block.initial)
    if isinstance(block, Ramp):
        if block.duration == 0.0:   # the Python ramp jumps just after its start time
            return ca.if_else(t > block.start_time + TIME_RESOLUTION, block.final, block.initial)
        fraction = ca.fmin(ca.fmax((t - block.start_time) / block.duration, 0.0), 1.0)
        return block.initial + fraction * (block.final - block.initial)
    return _table_law(block, t)


def _table_law(table: Table, t):
    """A Table's rows held ('hold') or interpolated ('linear') between its times and held past
    its ends: from the last row back, each segment [times[k], times[k + 1]) as a choice on t."""
    times, rows = table.times, [ca.DM(row) for row in table.values]

    def reached(k):
        return t >= times[k] - TIME_RESOLUTION

    value = rows[-1]
    for k in reversed(range(len(times) - 1)):
        if table.interpolation == "hold" or times[k + 1] == times[k]:
            segment = rows[k]
        else:
            weight = (t - times[k]) / (times[k + 1] - times[k])
            segment = (1.0 - weight) * rows[k] + weight * rows[k + 1]
        value = ca.if_else(reached(k + 1), value, segment)
    return ca.if_else(reached(0), value, rows[0])


def _input_law(block, u):
    """The outputs of a stateless block as a function of its input vector u."""
    if isinstance(block, Sum):
        return ca.mtimes(ca.DM(block.weights).T, u)
    if isinstance(block, StateFeedback):
        return ca.DM(block.u_ref) - ca.mtimes(ca.DM(block.gain), u - ca.DM(block.x_ref))
    if isinstance(block, FunctionBlock):
        return block.function(u)
    raise InputError(f"blocks.{block.name}", type(block).__name__,
                     "a block with an FMU form (step, ramp, table, csv, playback, sum, "
                     "state_feedback, pid, pressure_pid, pressure_loop, tip_cascade)")


def block_fmu(block, input_units, output_units, start_time: float, fmi_version: int = 2,
              sample: float | None = None):
    """Path of the FMU of one block (block_component), built or taken from the cache."""
    from ..fmu.build import build_component_fmu

    return build_component_fmu(block_component(block, input_units, output_units, start_time,
                                               sample), fmi_version)
