"""Cascade control of the tip: an outer LQR on the arm commands pressure set points, an
inner flow-inversion loop (pamarm.controllers.inversion) makes each chamber follow them.

Outer design model: the arm rows of the linearization (q, qd driven by the pressures p) with
the ideal inner loop p' = (p_set - p) / T (the set-point form of ActuatedArm), held over dt
and augmented with the tip-error integral. All n pressures are states the LQR weighs, so
the co-contraction directions (n PAMs, 3 tip coordinates) stay at the equilibrium pattern
and only the 3 integral directions move it: no drift. The inner loop divides by the edge
flow of its sign, so the filling/venting asymmetry of the valve never reaches the outer loop.
"""

from dataclasses import dataclass

import control
import numpy as np
import pandas as pd

from ..arm.statics import P_MAX_GAUGE
from ..errors import InputError, require_positive
from ..plant import ActuatedArm, StateLayout
from ..units import P_ATM
from .design import _checked_linear, loop_margins
from .discrete import TipIntegral, _vector
from .inversion import PressureInversion
from .linearize import Equilibrium, pam_labels


@dataclass
class CascadeDesign:
    """Outer LQR gains on (q, qd, p, s, z) -> pressure set points, the inner time constant,
    the sample time, the equilibrium and the continuous linearization it was designed on."""

    state_gain: np.ndarray
    integral_gain: np.ndarray
    time_constant: float
    dt: float
    point: Equilibrium
    linear: control.StateSpace

    @property
    def gain(self) -> np.ndarray:
        return np.hstack([self.state_gain, self.integral_gain])

    def controller(self, plant: ActuatedArm) -> "TipCascade":
        """The discrete TipCascade of this design on the plant it was linearized from."""
        return TipCascade(self, plant)


@dataclass
class CascadeLoop:
    """The discrete linear cascade on the full valve model, X = [q; qd; p; s; z] (4 n + 3).

    Open: X+ = A_open X + B_valve u (z+ = z + dt tip). Inner loops closed with the linear
    inversion law u = G_state X + G_set c (c: set-point deviations, Pa):
    X+ = A_inner X + B_set c. B_payload: the payload input (per kg).
    """

    A_open: np.ndarray
    B_valve: np.ndarray
    G_state: np.ndarray
    G_set: np.ndarray
    B_payload: np.ndarray
    C_tip: np.ndarray

    @property
    def A_inner(self) -> np.ndarray:
        return self.A_open + self.B_valve @ self.G_state

    @property
    def B_set(self) -> np.ndarray:
        return self.B_valve @ self.G_set


def cascade_loop(linear: control.StateSpace, time_constant: float, dt: float) -> CascadeLoop:
    """The linearization held over dt (ZOH) with the tip integral and the linear inner law.

    The linear inner law u = ((c - p) / T - A_p,qd qd) / g divides by the linear model's
    valve gain g = d(dp/dt)/ds; the nonlinear law divides by the edge gain of its sign, so
    both composite gains are 1 and this loop is the linearization of the nonlinear one.
    """
    linear = _checked_linear(linear)
    T, dt = require_positive("time_constant", time_constant), require_positive("dt", dt)
    layout = StateLayout(linear.nstates // 4)
    n, size = layout.n, layout.size
    A = linear.A
    discrete = control.c2d(control.ss(A, linear.B, np.eye(size), 0.0), dt, "zoh")
    C_tip = np.hstack([linear.C[:3], np.zeros((3, 3))])
    A_open = np.block([[discrete.A, np.zeros((size, 3))], [dt * linear.C[:3], np.eye(3)]])
    B = np.vstack([discrete.B, np.zeros((3, discrete.B.shape[1]))])
    B_payload = B[:, n:n + 1] if linear.ninputs == n + 1 else np.zeros((size + 3, 1))
    gain = np.diag(A[layout.p, layout.s])                     # d(dp_k/dt)/ds_k
    G_set = np.diag(1.0 / (T * gain))
    G_state = np.zeros((n, size + 3))
    G_state[:, layout.p] = -G_set
    G_state[:, layout.arm] = -A[layout.p, layout.arm] / gain[:, None]
    return CascadeLoop(A_open=A_open, B_valve=B[:, :n], G_state=G_state, G_set=G_set,
                       B_payload=B_payload, C_tip=C_tip)


def design_cascade(linear: control.StateSpace, point: Equilibrium, dt: float, *,
                   time_constant: float = 0.01, tip_scale: float = 1e-3,
                   integral_time: float = 0.1, q_scale: float = 5e-3, qd_scale: float = 0.05,
                   pressure_scale: float = 50e3, spool_scale: float = 0.5,
                   setpoint_scale: float = 10e3) -> CascadeDesign:
    """Outer discrete LQR (control.dlqr) with tip integral on the inner-closed cascade_loop.

    Bryson weights: tip tip_scale (m), its integral tip_scale * integral_time (m s), q_scale
    (m), qd_scale (m/s), pressure_scale (Pa), spool_scale, set-point deviation setpoint_scale
    (Pa). Designed in scaled coordinates (lengths and pressures differ by 1e8), scaled back.
    """
    if not isinstance(point, Equilibrium):
        raise InputError("point", type(point).__name__, "an Equilibrium")
    loop = cascade_loop(linear, time_constant, dt)
    n = loop.B_valve.shape[1]
    size = StateLayout(n).size
    tip_scale = require_positive("tip_scale", tip_scale)
    scale = np.concatenate([np.full(n, require_positive("q_scale", q_scale)),
                            np.full(n, require_positive("qd_scale", qd_scale)),
                            np.full(n, require_positive("pressure_scale", pressure_scale)),
                            np.full(n, require_positive("spool_scale", spool_scale)),
                            np.full(3, tip_scale * require_positive("integral_time",
                                                                    integral_time))])
    S = np.diag(scale)
    tip_rows = loop.C_tip @ S / tip_scale
    Q = np.eye(size + 3) + tip_rows.T @ tip_rows
    u_scale = require_positive("setpoint_scale", setpoint_scale)
    K_scaled, _, _ = control.dlqr(np.linalg.solve(S, loop.A_inner @ S),
                                  np.linalg.solve(S, loop.B_set) * u_scale, Q, np.eye(n))
    gain = u_scale * K_scaled @ np.linalg.inv(S)
    return CascadeDesign(state_gain=gain[:, :size], integral_gain=gain[:, size:],
                         time_constant=time_constant, dt=dt, point=point, linear=linear)


class TipCascade(TipIntegral):
    """Discrete cascade: p_set = p0 - K_x (x - x0) - K_z z on (q, qd, p), clipped to the gauge
    range 0..621 kPa, then the PressureInversion valve commands.

    z_{k+1} = z_k + dt (tip(x_k) - r_k) with the nonlinear tip, held while a clipped set point
    would be pushed further (conditional anti-windup). measurement: plant state x (4 n);
    reference: tip target (3). set_point_offset(dp_ff, v_ff) adds a trajectory feedforward.
    """

    def __init__(self, design: CascadeDesign, plant: ActuatedArm):
        if not isinstance(design, CascadeDesign):
            raise InputError("design", type(design).__name__, "a CascadeDesign")
        self.design = design
        self.inner = PressureInversion(plant, design.dt, design.time_constant)
        self.n = self.n_q = plant.n
        self.layout = plant.layout
        self.dt = design.dt
        self.tip_position = plant.model.tip_position
        self.x0 = design.point.x
        self.p0 = design.point.x[self.layout.p]
        self.lower, self.upper = P_ATM, P_ATM + P_MAX_GAUGE
        self.mean_flow = self.inner.mean_edge_flow(self.p0)
        self.reset()

    def linear_state(self, x) -> np.ndarray:
        """x with each spool replaced by the flow it passes over the linear model's mean
        valve gain: the spool of the linearization (on an edge, the nonlinear spool differs
        from it by the edge-to-mean gain ratio, 0.6 or 1.8 or so)."""
        flow = np.asarray(self.inner.valve_flow(x)).ravel()
        linear = np.array(x, dtype=float)
        linear[self.layout.s] = flow / self.mean_flow
        return linear

    def raw_set_points(self, x, x_ref=None, p_ff=None) -> np.ndarray:
        """Unclipped absolute set points; x_ref / p_ff replace the equilibrium (tracking)."""
        x_ref = self.x0 if x_ref is None else x_ref
        p_ff = self.p0 if p_ff is None else p_ff
        return p_ff - self.design.state_gain @ (self.linear_state(x) - x_ref) \
            - self.design.integral_gain @ self.integral

    def set_points(self, x, x_ref=None, p_ff=None) -> np.ndarray:
        return np.clip(self.raw_set_points(x, x_ref, p_ff), self.lower, self.upper)

    def command(self, measurement, reference, x_ref=None, p_ff=None, v_ff=None) -> np.ndarray:
        """Valve commands for the state `measurement` and the tip target `reference`."""
        x = _vector("measurement", measurement, self.layout.size)
        _vector("reference", reference, 3)
        return self.inner.commands(x, self.set_points(x, x_ref, p_ff), v_ff)

    def advance(self, measurement, reference, x_ref=None, p_ff=None):
        """Integrate the tip error unless a clipped set point would be pushed further."""
        x = _vector("measurement", measurement, self.layout.size)
        error = self.tip(x) - _vector("reference", reference, 3)
        self._integrate(error, self.raw_set_points(x, x_ref, p_ff), self.design.integral_gain,
                        self.lower, self.upper)


def cascade_report(design: CascadeDesign, payload_mass: float = 0.02,
                   horizon: float = 3.0) -> dict:
    """Poles, loop-at-a-time margins (valve inputs and set points) and the linear payload step.

    Returns {"poles", "max_pole_radius", "valve_margins" (DataFrame per valve input: the
    whole cascade broken at one valve), "setpoint_margins" (per set point: the outer loop
    broken at one set point, inner loops closed), "payload_peak" (m, largest tip deviation
    of the linear loop after a step of payload_mass kg), "payload_final" (m, at horizon s)}.
    """
    loop = cascade_loop(design.linear, design.time_constant, design.dt)
    K_set = design.gain
    K_valve = -(loop.G_state - loop.G_set @ K_set)              # u = -K_valve X
    closed = loop.A_open - loop.B_valve @ K_valve
    poles = np.linalg.eigvals(closed)
    labels = pam_labels(loop.B_valve.shape[1])
    valve_rows = [{"input": f"u{label}", **loop_margins(loop.A_open, loop.B_valve, K_valve, j)}
                  for j, label in enumerate(labels)]
    set_rows = [{"input": f"p_set{label}", **loop_margins(loop.A_inner, loop.B_set, K_set, j)}
                for j, label in enumerate(labels)]
    disturbance = loop.B_payload[:, 0] * require_positive("payload_mass", payload_mass)
    X, deviation = np.zeros(closed.shape[0]), []
    for _ in range(int(round(require_positive("horizon", horizon) / design.dt))):
        X = closed @ X + disturbance
        deviation.append(np.linalg.norm(loop.C_tip @ X))
    return {"poles": poles, "max_pole_radius": float(np.max(np.abs(poles))),
            "valve_margins": pd.DataFrame(valve_rows).set_index("input"),
            "setpoint_margins": pd.DataFrame(set_rows).set_index("input"),
            "payload_peak": float(np.max(deviation)), "payload_final": float(deviation[-1])}
