"""The FMU form of a scenario's Python blocks, so that `pamarm ssp` can place them in an SSP.

A block becomes a pamarm Component (its law as CasADi Functions, its ports with the units
the block declares), which pamarm.fmu.build_component_fmu compiles like any component:
- step, ramp, table, csv and playback: functions of time, without inputs. A component's
  Functions see no time variable, so the FMU integrates its own clock, a state `t` with
  t' = 1 started at the scenario's start time; the embedded solver steps this exactly, up
  to the rounding of the sum of the steps. Breakpoints are therefore taken TIME_RESOLUTION
  early: a table that switches at 0.1 s switches at the communication point 0.1 s, as the
  Python block does, although the clock may read 0.1 - 1e-17.
- sum, state_feedback and the compiled FunctionBlock laws (pressure_loop): stateless laws
  of their inputs, y = f(u).
Constants need no FMU: export_ssp binds their values to the inputs they drive.
Blocks stepped by Python code (pid, pressure_pid, tip_cascade, mpc) have no FMU form: export_ssp
refuses them naming the block and why.
"""

import casadi as ca

from ..components.base import Component, Variable
from ..cosim.blocks import FunctionBlock, Ramp, StateFeedback, Step, Sum, Table
from ..errors import InputError
from ..fmu.model_description import BASE_UNITS

TIME_RESOLUTION = 1e-9
"""Seconds by which a time source's breakpoints come early (block_fmus module docstring):
far above the clock's rounding (1e-12 s after 1e7 steps of 1 ms), far below any step."""

NO_FMU_FORM = {
    "pid": "a PID advanced once per master step by Python code (a discrete integrator and "
           "derivative filter), which has no continuous-time FMU form here",
    "pressure_pid": "per-PAM PIDs advanced once per master step by Python code "
                    "(pamarm.controllers.PressurePid), which have no FMU form here",
    "tip_cascade": "a Python controller (pamarm.controllers.TrackingCascade) advanced once "
                   "per master step, which has no FMU form here",
    "mpc": "a nonlinear MPC (pamarm.controllers.RtiMpc) that solves a QP by Python code at "
           "every sample, which has no FMU form here",
}
"""Why the blocks of each scenario type that cannot be exported have no FMU, by type."""


def block_component(block, input_units, output_units, start_time: float) -> Component:
    """The Component of one block (pamarm.cosim.blocks or pamarm.controllers): its law as
    outputs_fn(x, u, p), inputs and outputs named as the block's ports with the given units
    (the block's own, or those of what it is connected to where it declares none).

    Raises InputError naming the block when it has no FMU form (a class other than those of
    the module docstring, such as Pid) or a unit an FMU cannot declare.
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
    if isinstance(block, (Step, Ramp, Table)):
        states = [Variable("t", "1", "simulation time (s), integrated as t' = 1: the law's "
                           "Functions see no time variable", float(start_time))]
        x = ca.MX.sym("x", 1)
        y, derivative = _time_law(block, x[0]), ca.MX(1.0)
    else:
        states, x, derivative = [], ca.MX.sym("x", 0), ca.MX(0, 1)
        y = _input_law(block, u)
    return Component(
        name=f"block_{block.name}", description=f"{kind} block {block.name} of a pamarm scenario",
        parameters=[], inputs=inputs, outputs=outputs, states=states,
        derivatives=ca.Function(f"block_{block.name}_derivatives", [x, u, p], [derivative]),
        outputs_fn=ca.Function(f"block_{block.name}_outputs", [x, u, p], [ca.vec(y)]),
        documentation=(block.__class__.__doc__ or "").strip())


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
                     "state_feedback, pressure_loop)")


def block_fmu(block, input_units, output_units, start_time: float, fmi_version: int = 2):
    """Path of the FMU of one block (block_component), built or taken from the cache."""
    from ..fmu.build import build_component_fmu

    return build_component_fmu(block_component(block, input_units, output_units, start_time),
                               fmi_version)
