"""Discrete-time controllers as plain Python objects: `step(measurement, reference) -> command`.

Each controller splits a step into `command` (pure: the output for this sample, callable
any number of times, as a co-simulation master iterating a step does) and `advance` (moves
the internal state one sample on); `step` does both. `save_state` / `restore_state` give
the internal state for iterated coupling. Commands are valve commands, saturated to
[-1, 1] (pamarm.pneumatics.valve.spool_rate clips there too).
"""

import casadi as ca
import numpy as np

from ..errors import InputError, require_positive
from ..plant import StateLayout

COMMAND_LIMIT = 1.0
"""Valve commands saturate at +-1 (full supply / full exhaust opening)."""


def _vector(name: str, values, size: int) -> np.ndarray:
    """values as a finite float vector of the given size, or InputError naming it."""
    array = np.ravel(np.asarray(values, dtype=float))
    if array.size != size:
        raise InputError(name, np.ravel(values).tolist(), f"{size} numbers")
    if not np.all(np.isfinite(array)):
        raise InputError(name, array.tolist(), "finite numbers")
    return array


class PressurePid:
    """Per-PAM pressure PID from valve command to chamber pressure, with anti-windup.

    u = kp e + I + kd D, e = p_ref - p (Pa), D the derivative of e through a first-order
    filter of time constant filter_time; I advances by dt (ki e + (u_sat - u) / tracking_time)
    (back-calculation: while the command saturates the integral is pulled back so it does not
    wind up). Gains are vectors of n (one loop per PAM) or scalars.
    """

    def __init__(self, kp, ki, kd, dt: float, n: int, filter_time: float = 2e-3,
                 tracking_time=None, limit: float = COMMAND_LIMIT):
        self.dt = require_positive("dt", dt)
        self.n = int(n)
        self.kp, self.ki, self.kd = (np.broadcast_to(np.asarray(g, dtype=float), (self.n,)).copy()
                                     for g in (kp, ki, kd))
        for name, gain in (("kp", self.kp), ("ki", self.ki), ("kd", self.kd)):
            if not np.all(np.isfinite(gain)) or np.any(gain < 0.0):
                raise InputError(name, gain.tolist(), "finite gains >= 0")
        self.filter_time = require_positive("filter_time", filter_time)
        if tracking_time is None:
            tracking_time = np.where(self.ki > 0.0, self.kp / np.where(self.ki > 0, self.ki, 1.0),
                                     1.0)
        self.tracking_time = np.broadcast_to(np.asarray(tracking_time, float), (self.n,)).copy()
        if np.any(self.tracking_time <= 0.0):
            raise InputError("tracking_time", self.tracking_time.tolist(), "positive times (s)")
        self.limit = require_positive("limit", limit)
        self.reset()

    def reset(self):
        """Zero integral; the derivative filter starts on the first error it sees."""
        self.integral = np.zeros(self.n)
        self.filtered_error = None

    def _raw(self, error):
        filtered = error if self.filtered_error is None else self.filtered_error
        alpha = self.dt / (self.filter_time + self.dt)
        derivative = alpha * (error - filtered) / self.dt
        return self.kp * error + self.integral + self.kd * derivative

    def command(self, measurement, reference) -> np.ndarray:
        """Saturated valve commands for pressures `measurement` and set points `reference`."""
        error = _vector("reference", reference, self.n) - _vector("measurement", measurement, self.n)
        return np.clip(self._raw(error), -self.limit, self.limit)

    def advance(self, measurement, reference):
        """Integrate with back-calculation and update the derivative filter by one sample."""
        error = _vector("reference", reference, self.n) - _vector("measurement", measurement, self.n)
        raw = self._raw(error)
        saturated = np.clip(raw, -self.limit, self.limit)
        self.integral = self.integral + self.dt * (self.ki * error
                                                   + (saturated - raw) / self.tracking_time)
        filtered = error if self.filtered_error is None else self.filtered_error
        self.filtered_error = filtered + self.dt / (self.filter_time + self.dt) * (error - filtered)

    def step(self, measurement, reference) -> np.ndarray:
        """command() then advance(): the controller's output for this sample."""
        u = self.command(measurement, reference)
        self.advance(measurement, reference)
        return u

    def save_state(self):
        return (self.integral.copy(), None if self.filtered_error is None
                else self.filtered_error.copy())

    def restore_state(self, token):
        self.integral = token[0].copy()
        self.filtered_error = None if token[1] is None else token[1].copy()


class TipIntegral:
    """The integral z of the tip error shared by the tip controllers: z_{k+1} = z_k + dt
    (tip(x_k) - r_k) with the nonlinear ArmModel.tip_position, held while a saturated output
    would be pushed further (conditional anti-windup). Subclasses set tip_position, n_q, dt."""

    def reset(self):
        self.integral = np.zeros(3)

    def tip(self, x) -> np.ndarray:
        return np.asarray(self.tip_position(x[StateLayout(self.n_q).q])).ravel()

    def _integrate(self, error, raw, integral_gain, lower, upper):
        """Add dt * error unless an output beyond [lower, upper] would be pushed further."""
        pushing = -integral_gain @ error       # sign of the change the integration makes
        winding = ((raw > upper) & (pushing > 0)) | ((raw < lower) & (pushing < 0))
        if not np.any(winding):
            self.integral = self.integral + self.dt * error

    def step(self, measurement, reference) -> np.ndarray:
        """command() then advance(): the controller's output for this sample."""
        u = self.command(measurement, reference)
        self.advance(measurement, reference)
        return u

    def save_state(self):
        return self.integral.copy()

    def restore_state(self, token):
        self.integral = np.array(token, dtype=float)


class TipLqr(TipIntegral):
    """Discrete LQR state feedback with integral action on the tip position.

    u = u0 - K_x (x - x0) - K_z z, z_{k+1} = z_k + dt (tip(x_k) - r_k), where tip is the
    nonlinear ArmModel.tip_position (so the integral drives the true tip to r). Anti-windup
    by conditional integration: z holds while any command saturates and its error would
    push that command further into saturation. measurement: the plant state x (4 n).
    """

    def __init__(self, state_gain, integral_gain, x0, u0, dt: float, tip_position,
                 limit: float = COMMAND_LIMIT):
        self.K_x = np.atleast_2d(np.asarray(state_gain, dtype=float))
        self.K_z = np.atleast_2d(np.asarray(integral_gain, dtype=float))
        self.n_u, self.n_x = self.K_x.shape
        if self.K_z.shape != (self.n_u, 3):
            raise InputError("integral_gain", list(self.K_z.shape), f"a {self.n_u} x 3 matrix")
        self.x0 = _vector("x0", x0, self.n_x)
        self.u0 = _vector("u0", u0, self.n_u)
        self.dt = require_positive("dt", dt)
        if not isinstance(tip_position, ca.Function):
            raise InputError("tip_position", type(tip_position).__name__, "a CasADi Function q -> tip")
        self.tip_position = tip_position
        self.n_q = tip_position.size1_in(0)
        self.limit = require_positive("limit", limit)
        self.reset()

    def _raw(self, x):
        return self.u0 - self.K_x @ (x - self.x0) - self.K_z @ self.integral

    def command(self, measurement, reference) -> np.ndarray:
        """Saturated valve commands for the state `measurement` and tip target `reference`."""
        x = _vector("measurement", measurement, self.n_x)
        _vector("reference", reference, 3)
        return np.clip(self._raw(x), -self.limit, self.limit)

    def advance(self, measurement, reference):
        """Integrate the tip error unless that winds up a saturated command."""
        x = _vector("measurement", measurement, self.n_x)
        error = self.tip(x) - _vector("reference", reference, 3)
        self._integrate(error, self._raw(x), self.K_z, -self.limit, self.limit)
