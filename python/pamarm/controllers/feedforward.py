"""A planned trajectory (pamarm.optimize OptimalTrajectory.to_frame()) as feedforward of the
cascade: the planned pressures and their rates enter the flow inversion, the planned state
and tip are the references of the outer LQR, which corrects what the plan did not foresee
(a payload, model error).

The frame's columns: time (s), pam[k].p_gauge (planned chamber gauge pressures, Pa) or, when
absent, pam[k].p_set (gauge set points, Pa, taken as the pressure plan); q[k] (m, planned
PAM length changes; optional) and tip.x/y/z (m; optional, else the controller's target).
Valve commands valve[k].u are not replayed one to one: the inversion regenerates them from
the planned pressure rates, on the edge that the current pressure needs.
"""

import numpy as np
import pandas as pd

from ..errors import InputError
from ..units import P_ATM
from .cascade import TipCascade
from .discrete import _vector


class Feedforward:
    """Planned pressures (absolute), their rates, PAM length changes and rates, tip against
    time; `at(t)` interpolates linearly and holds the last row after the end."""

    def __init__(self, time, pressures, q=None, tip=None):
        self.time = np.asarray(time, dtype=float)
        if self.time.ndim != 1 or self.time.size < 2 or np.any(np.diff(self.time) <= 0.0):
            raise InputError("time", np.ravel(time).tolist()[:5], "increasing times (s), 2 or more")
        self.pressures = np.atleast_2d(np.asarray(pressures, dtype=float))
        self.q = None if q is None else np.atleast_2d(np.asarray(q, dtype=float))
        self.tip = None if tip is None else np.atleast_2d(np.asarray(tip, dtype=float))
        for name, values in (("pressures", self.pressures), ("q", self.q), ("tip", self.tip)):
            if values is not None and (values.shape[0] != self.time.size
                                       or not np.all(np.isfinite(values))):
                raise InputError(name, list(values.shape), f"{self.time.size} rows of finite values")
        self.pressure_rates = np.gradient(self.pressures, self.time, axis=0)
        self.q_rates = None if self.q is None else np.gradient(self.q, self.time, axis=0)

    @classmethod
    def from_frame(cls, frame: pd.DataFrame, n: int) -> "Feedforward":
        """Read an OptimalTrajectory.to_frame() table for an arm of n PAMs."""
        if not isinstance(frame, pd.DataFrame) or "time" not in frame.columns:
            raise InputError("trajectory", type(frame).__name__, "a DataFrame with a time column")
        for kind in ("p_gauge", "p_set"):
            columns = [f"pam[{k + 1}].{kind}" for k in range(n)]
            if all(c in frame.columns for c in columns):
                break
        else:
            raise InputError("trajectory.columns", list(frame.columns)[:8],
                             f"pam[1..{n}].p_gauge or pam[1..{n}].p_set (gauge Pa)")
        q_columns = [f"q[{k + 1}]" for k in range(n)]
        tip_columns = ["tip.x", "tip.y", "tip.z"]
        has = lambda cs: all(c in frame.columns for c in cs)
        return cls(frame["time"].to_numpy(float), frame[columns].to_numpy(float) + P_ATM,
                   frame[q_columns].to_numpy(float) if has(q_columns) else None,
                   frame[tip_columns].to_numpy(float) if has(tip_columns) else None)

    def _interpolate(self, values, t):
        return np.array([np.interp(t, self.time, column) for column in values.T])

    def _held(self, rates, t):
        """Rates of the interval holding t; zero after the end (the plan is at rest)."""
        if t >= self.time[-1]:
            return np.zeros(rates.shape[1])
        return rates[max(0, np.searchsorted(self.time, t, side="right") - 1)]

    def at(self, t: float) -> dict:
        """{"p", "p_rate", "q", "q_rate", "tip"} at time t (None where the plan has none)."""
        return {"p": self._interpolate(self.pressures, t),
                "p_rate": self._held(self.pressure_rates, t),
                "q": None if self.q is None else self._interpolate(self.q, t),
                "q_rate": None if self.q is None else self._held(self.q_rates, t),
                "tip": None if self.tip is None else self._interpolate(self.tip, t)}


class TrackingCascade:
    """A TipCascade following a Feedforward plan: p_set = p_plan - K (x - x_plan) - K_z z,
    inner rates v_ff = dp_plan/dt, tip integral on tip - tip_plan (or the fixed target).

    Keeps its own clock (start_time, + dt per advance), so `reference` is the final tip
    target (3) or empty when the plan has a tip; a ControllerBlock with no reference inputs
    wraps it for the co-simulation (communication step = dt, from start_time).
    """

    def __init__(self, cascade: TipCascade, feedforward: Feedforward, start_time: float = 0.0):
        if not isinstance(cascade, TipCascade):
            raise InputError("cascade", type(cascade).__name__, "a TipCascade")
        if not isinstance(feedforward, Feedforward):
            raise InputError("feedforward", type(feedforward).__name__, "a Feedforward")
        if feedforward.pressures.shape[1] != cascade.n:
            raise InputError("feedforward.pressures", feedforward.pressures.shape[1],
                             f"{cascade.n} PAMs")
        self.cascade, self.plan, self.n, self.dt = cascade, feedforward, cascade.n, cascade.dt
        self.start_time = float(start_time)
        linear, layout = cascade.design.linear, cascade.layout
        self._gain = np.diag(linear.A[layout.p, layout.s])      # d(dp/dt)/ds, mean edge gain
        self._pump = linear.A[layout.p, layout.arm]
        self.reset()

    def reset(self):
        self.cascade.reset()
        self.time = self.start_time

    def _references(self, reference):
        plan = self.plan.at(self.time)
        x0 = self.cascade.x0
        n = self.n
        q = x0[self.cascade.layout.q] if plan["q"] is None else plan["q"]
        qd = np.zeros(n) if plan["q_rate"] is None else plan["q_rate"]
        spool = (plan["p_rate"] - self._pump @ np.concatenate([np.zeros(n), qd])) / self._gain
        x_ref = np.concatenate([q, qd, plan["p"], spool])
        if plan["tip"] is not None:
            tip = plan["tip"]
        else:
            tip = _vector("reference", reference, 3)
        return x_ref, plan["p"], plan["p_rate"], tip

    def command(self, measurement, reference=()) -> np.ndarray:
        x_ref, p_ff, v_ff, tip = self._references(reference)
        return self.cascade.command(measurement, tip, x_ref, p_ff, v_ff)

    def advance(self, measurement, reference=()):
        x_ref, p_ff, _, tip = self._references(reference)
        self.cascade.advance(measurement, tip, x_ref, p_ff)
        self.time += self.dt

    def step(self, measurement, reference=()) -> np.ndarray:
        u = self.command(measurement, reference)
        self.advance(measurement, reference)
        return u

    def save_state(self):
        return self.cascade.save_state(), self.time

    def restore_state(self, token):
        self.cascade.restore_state(token[0])
        self.time = token[1]
