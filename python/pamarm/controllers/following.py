"""Model-following pressure loop: the chambers of the co-simulation follow the optimizer's
set-point model p' = (u - p) / tau (pamarm.plant.ActuatedArm.setpoint_ode) itself, not a
first-order loop closed on the measured pressure.

Why: the first-order loop by flow inversion (PressureInversion with v_ff = 0, the law the
pressure_loop block had) closes p' = (u - p) / tau on the measured pressure, so every
delay in the valve chain shows up as a lag of the pressure behind the set-point model.
In the reach scenarios' graphs (Gauss-Seidel, 1 ms) the chain is: the command computed from the
pressures at t, the valve spool's first-order lag (1.5 ms) over the step to t, the valve
flow at t held by the chamber over [t, t + h]. At each held set point's jump the model's
rate jumps (by up to 700 kPa/s in long reaches) and the chamber starts late: the lag
(up to 1.2 kPa, docs/cosim.md) then decays only with tau (50 ms), and the next jumps
pile on it.

This loop integrates the reference model itself, exactly over each step with the set
point held: p_ref(t + h) = u + (p_ref(t) - u) exp(-h / tau). Its command at t is the
valve-flow inversion (PressureInversion.law) of the wanted rate
    v = (p_ref(t + h) - p_ref(t)) / h + (p_ref(t) - p(t)) / T_fb,
the reference model's own rate over the step the flow acts on, plus feedback with the
short time constant T_fb (feedback_time) on what is left; the inverted spool position s_w
is then put through the inverse of the spool lag, c = (s_w - a s) / (1 - a) with
a = exp(-h / tau_spool) and s the measured spool, so that the spool stands at s_w when the
flow is taken (deadbeat over one step, clipped to +-1). The state is [p_ref; u_held;
started]: the reference pressures, the set points held over the step, and whether the
first sample (p_ref from the measured pressures) has been taken.
"""

from functools import cached_property

import casadi as ca
import numpy as np

from ..errors import InputError, require_bool, require_positive
from ..plant import ActuatedArm
from .discrete import COMMAND_LIMIT, _vector
from .inversion import PressureInversion

DEFAULT_FEEDBACK_TIME = 5e-3
"""s: time constant of the feedback on the pressure error left after the feedforward
(5 master steps at 1 ms; docs/cosim.md compares 2-20 ms)."""

JACOBI_FEEDBACK_TIME = 10e-3
"""s: the feedback time constant under a Jacobi master (and in the FMU importers), where
the command acts two steps later than under Gauss-Seidel and the spool is not measured at
the start of the step it moves over (no spool inverse there; docs/cosim.md compares
10-50 ms)."""


class ModelFollowingLoop:
    """Per-PAM pressure loops that make each chamber follow p_ref' = (u - p_ref) / tau.

    measurement: the plant state x = [q; qd; p; s] (p absolute; s the valve spools);
    reference: the set points u (n; absolute, or gauge with gauge=True), held over each
    sample dt. command() is pure; advance() moves the reference model one sample on, with
    the set points of the sample before (those held over it) and remembers the new ones.
    """

    def __init__(self, plant: ActuatedArm, dt: float, time_constant: float,
                 feedback_time: float = DEFAULT_FEEDBACK_TIME, spool_inverse: bool = True,
                 limit: float = COMMAND_LIMIT, gauge: bool = False):
        if not isinstance(plant, ActuatedArm):
            raise InputError("plant", type(plant).__name__, "an ActuatedArm")
        self.plant, self.n, self.layout = plant, plant.n, plant.layout
        self.dt = require_positive("dt", dt)
        self.time_constant = require_positive("time_constant", time_constant)
        self.feedback_time = require_positive("feedback_time", feedback_time)
        self.spool_inverse = require_bool("spool_inverse", spool_inverse)
        self.limit = require_positive("limit", limit)
        self.inversion = PressureInversion(plant, dt, feedback_time, limit, gauge)
        self.reference_offset = self.inversion.reference_offset
        self.reset()

    @cached_property
    def functions(self) -> tuple:
        """(update, output) CasADi Functions of (z, x, u): z = [p_ref; u_held; started] the
        state, x the plant state, u the set points on the controller's basis; update gives
        z after one sample, output the clipped valve commands."""
        n, size = self.n, self.layout.size
        z, x, u_in = ca.SX.sym("z", 2 * n + 1), ca.SX.sym("x", size), ca.SX.sym("u", n)
        u = u_in + self.reference_offset
        decay = np.exp(-self.dt / self.time_constant)
        started = z[2 * n] != 0
        p_now = ca.if_else(started, z[:n], x[self.layout.p])     # the model at z's sample
        held = ca.if_else(started, z[n:2 * n], u)                 # the set points held there
        p_advanced = held + (p_now - held) * decay               # update: one sample on, held
        p_next = u + (p_now - u) * decay                          # output: the step u acts on
        wanted = self.inversion.law(x, p_now, (p_next - p_now) / self.dt)
        spool = np.exp(-self.dt / self.plant.valve.time_constant) if self.spool_inverse else 0.0
        command = (wanted - spool * x[self.layout.s]) / (1.0 - spool)
        clipped = ca.fmin(ca.fmax(command, -self.limit), self.limit)
        state = ca.vertcat(p_advanced, u, 1.0)
        return (ca.Function("model_following_update", [z, x, u_in], [state],
                            ["z", "x", "u"], ["z_next"]),
                ca.Function("model_following_output", [z, x, u_in], [clipped],
                            ["z", "x", "u"], ["command"]))

    @cached_property
    def _compiled(self) -> tuple:
        """functions as compiled C called on numpy buffers (pamarm.native): the Python
        block calls them three times per master step."""
        from ..native import NativeFunction

        return tuple(NativeFunction(f, "controllers") for f in self.functions)

    def reset(self):
        """Not started: the first sample takes the reference from the measured pressures."""
        self.state = np.zeros(2 * self.n + 1)

    def _arguments(self, measurement, reference):
        x = _vector("measurement", measurement, self.layout.size)
        return self.state, x, _vector("reference", reference, self.n)

    def command(self, measurement, reference) -> np.ndarray:
        """Valve commands for the state `measurement` and set points `reference`, the
        reference model advanced to this sample (clipped to +-limit)."""
        return self._compiled[1](*self._arguments(measurement, reference))[0].ravel()

    def advance(self, measurement, reference):
        """Move the reference model to this sample and hold the new set points."""
        self.state = self._compiled[0](*self._arguments(measurement, reference))[0].ravel()

    def step(self, measurement, reference) -> np.ndarray:
        command = self.command(measurement, reference)
        self.advance(measurement, reference)
        return command

    @property
    def reference(self) -> np.ndarray:
        """The reference model's pressures (absolute Pa) at the last sample advanced to."""
        return self.state[:self.n].copy()

    def save_state(self):
        return self.state.copy()

    def restore_state(self, token):
        self.state = np.array(token, dtype=float)


def reference_pressures(times, set_times, set_points, p0, time_constant: float) -> np.ndarray:
    """The set-point model p' = (u - p) / tau solved exactly at `times` (s) with the set
    points `set_points` (rows, Pa) held from each of `set_times` on (the first row before
    them), from p0 at set_times[0]: what ModelFollowingLoop makes the chambers follow and
    what the optimizer plans (ActuatedArm.setpoint_ode)."""
    set_times, set_points = np.asarray(set_times, float), np.atleast_2d(np.asarray(set_points, float))
    if set_points.shape[0] != set_times.size:
        raise InputError("set_points", set_points.shape, f"{set_times.size} rows (one per set time)")
    starts = [np.asarray(p0, dtype=float)]
    for k in range(set_times.size - 1):
        decay = np.exp(-(set_times[k + 1] - set_times[k]) / time_constant)
        starts.append(set_points[k] + (starts[-1] - set_points[k]) * decay)
    times = np.asarray(times, dtype=float)
    index = np.clip(np.searchsorted(set_times, times, side="right") - 1, 0, set_times.size - 1)
    elapsed = np.maximum(times - set_times[index], 0.0)[:, None]
    held = set_points[index]
    return held + (np.array(starts)[index] - held) * np.exp(-elapsed / time_constant)
