"""Controller design on the linearized actuated arm with python-control.

Pressure PID: per PAM, the chamber + valve part of the linearization (states p_k, s_k, the
arm held still) is an integrator behind the spool lag, G_k(s) = k_k / (s (tau s + 1)); a
PI(D) puts the crossover at a chosen frequency with the PI zero a factor below it. LQR:
discrete (zero-order hold at the controller's sample time) on the whole linear model,
augmented with the integral of the tip error so a payload step leaves no tip offset.
Reports: poles, gain/phase margins (control.stability_margins for the pressure loops; exact
loop-at-a-time eigenvalue scans for the LQR, whose broken loops are marginal), step
metrics (control.step_info) as pandas DataFrames.
"""

from dataclasses import dataclass

import control
import numpy as np
import pandas as pd

from ..errors import InputError, require_positive
from ..plant import ActuatedArm, StateLayout
from .discrete import PressurePid, TipLqr
from .linearize import Equilibrium, pam_labels


def _checked_linear(linear) -> control.StateSpace:
    if not isinstance(linear, control.StateSpace) or linear.isdtime(strict=True):
        raise InputError("linear", type(linear).__name__, "a continuous control.StateSpace "
                         "from pamarm.controllers.linearize")
    return linear


def pressure_loop_plant(linear: control.StateSpace, k: int) -> control.StateSpace:
    """Chamber + valve of PAM k: u_k -> p_k with the arm held (states p_k, s_k of the model)."""
    linear = _checked_linear(linear)
    layout = StateLayout(linear.nstates // 4)
    n = layout.n
    if not 0 <= k < n:
        raise InputError("k", k, f"a PAM index in 0..{n - 1}")
    index = [layout.p.start + k, layout.s.start + k]
    A = linear.A[np.ix_(index, index)]
    B = linear.B[index, k:k + 1]
    label = pam_labels(n)[k]
    return control.ss(A, B, [[1.0, 0.0]], [[0.0]], states=[f"p{label}", f"s{label}"],
                      inputs=[f"u{label}"], outputs=[f"p{label}"], name=f"chamber_valve_{label}")


@dataclass
class PidGains:
    """Per-PAM PID gains (command per Pa, per Pa s, per Pa/s) and the design it came from."""

    kp: np.ndarray
    ki: np.ndarray
    kd: np.ndarray
    crossover: float
    zero_ratio: float


def tune_pressure_pid(linear: control.StateSpace, crossover: float = 150.0,
                      zero_ratio: float = 4.0, derivative_ratio: float = 0.0) -> PidGains:
    """PI(D) per PAM with |C G_k| = 1 at `crossover` (rad/s), PI zero at crossover/zero_ratio.

    C(s) = kp (1 + 1 / (Ti s) + Td s), Ti = zero_ratio / crossover, Td = derivative_ratio /
    crossover; kp from the magnitude of C G_k at the crossover (G_k: pressure_loop_plant).
    """
    linear = _checked_linear(linear)
    wc = require_positive("crossover", crossover)
    ratio = require_positive("zero_ratio", zero_ratio)
    if not np.isfinite(derivative_ratio) or derivative_ratio < 0.0:
        raise InputError("derivative_ratio", derivative_ratio, "a number >= 0")
    n = linear.nstates // 4
    ti, td = ratio / wc, derivative_ratio / wc
    shape = abs(1.0 + 1.0 / (1j * wc * ti) + 1j * wc * td)
    kp = np.empty(n)
    for k in range(n):
        gain = abs(complex(pressure_loop_plant(linear, k)(1j * wc)))
        if gain <= 0.0 or not np.isfinite(gain):
            raise InputError(f"pressure loop {pam_labels(n)[k]}", gain,
                             "a valve that moves the chamber pressure (nonzero gain)")
        kp[k] = 1.0 / (gain * shape)
    return PidGains(kp=kp, ki=kp / ti, kd=kp * td, crossover=wc, zero_ratio=ratio)


def pressure_pid(gains: PidGains, dt: float, **options) -> PressurePid:
    """The discrete PressurePid of these gains at sample time dt (s)."""
    return PressurePid(gains.kp, gains.ki, gains.kd, dt, gains.kp.size, **options)


def _discrete_pid(gains: PidGains, k: int, dt: float, filter_time: float) -> control.TransferFunction:
    """The PressurePid law of loop k as a z transfer function (derivative filter included)."""
    z = control.tf("z")
    alpha = dt / (filter_time + dt)
    integral = gains.ki[k] * dt / (z - 1.0)
    derivative = gains.kd[k] * alpha / dt * (z - 1.0) / (z - (1.0 - alpha))
    return control.tf(gains.kp[k], 1, dt) + integral + derivative


def pid_report(linear: control.StateSpace, gains: PidGains, dt: float,
               filter_time: float = 2e-3) -> pd.DataFrame:
    """Per PAM: crossover, gain margin (dB), phase margin (deg), closed-loop pole radius,
    rise time, settling time, overshoot (%) of a pressure step, in discrete time (ZOH at dt)."""
    rows = []
    n = gains.kp.size
    for k, label in enumerate(pam_labels(n)):
        plant = control.c2d(pressure_loop_plant(linear, k), dt, "zoh")
        loop = control.series(_discrete_pid(gains, k, dt, filter_time), control.ss2tf(plant))
        gm, pm, _, wpc, wgc, _ = control.stability_margins(loop)
        closed = control.feedback(loop, 1)
        info = control.step_info(closed)
        rows.append({"pam": label, "kp": gains.kp[k], "ki": gains.ki[k], "kd": gains.kd[k],
                     "crossover": wgc, "gain_margin_db": 20 * np.log10(gm) if np.isfinite(gm)
                     else np.inf, "phase_margin_deg": pm, "phase_crossover": wpc,
                     "max_pole_radius": float(np.max(np.abs(control.poles(closed)))),
                     "rise_time": info["RiseTime"], "settling_time": info["SettlingTime"],
                     "overshoot_pct": info["Overshoot"]})
    return pd.DataFrame(rows).set_index("pam")


@dataclass
class LqrDesign:
    """A discrete tip LQR: gains, the augmented discrete model it was designed on, the point."""

    state_gain: np.ndarray
    integral_gain: np.ndarray
    A: np.ndarray
    B: np.ndarray
    B_payload: np.ndarray
    C_tip: np.ndarray
    dt: float
    point: Equilibrium

    @property
    def gain(self) -> np.ndarray:
        return np.hstack([self.state_gain, self.integral_gain])

    def controller(self, plant: ActuatedArm) -> TipLqr:
        """The discrete TipLqr of this design (nonlinear tip from the plant's ArmModel)."""
        return TipLqr(self.state_gain, self.integral_gain, self.point.x, self.point.u, self.dt,
                      plant.model.tip_position)

    def closed_loop(self) -> control.StateSpace:
        """Discrete closed loop: inputs tip reference (3) and payload; outputs tip, commands."""
        n_x, n_u = self.A.shape[0] - 3, self.B.shape[1]
        A = self.A - self.B @ self.gain
        reference = np.vstack([np.zeros((n_x, 3)), -self.dt * np.eye(3)])
        B = np.hstack([reference, self.B_payload])
        C = np.vstack([np.hstack([self.C_tip, np.zeros((3, 3))]), -self.gain])
        names = [f"u{label}" for label in pam_labels(n_u)]
        return control.ss(A, B, C, np.zeros((3 + n_u, 4)), self.dt,
                          inputs=["r_x", "r_y", "r_z", "payload"],
                          outputs=["tip_x", "tip_y", "tip_z"] + names, name="tip_lqr_loop")


def _bryson_scales(n: int, q, qd, p, s) -> np.ndarray:
    return np.concatenate([np.full(n, q), np.full(n, qd), np.full(n, p), np.full(n, s)])


def design_lqr(linear: control.StateSpace, point: Equilibrium, dt: float, *,
               tip_scale: float = 1e-3, integral_time: float = 0.1, command_scale: float = 0.1,
               q_scale: float = 5e-3, qd_scale: float = 0.05, pressure_scale: float = 50e3,
               spool_scale: float = 0.5) -> LqrDesign:
    """Discrete LQR (control.dlqr) with integral action on the tip, at sample time dt.

    The linear model is held over dt (ZOH, control.c2d) and augmented with
    z_{k+1} = z_k + dt C_tip x_k. Weights by Bryson's rule: tip error tip_scale (m), its
    integral tip_scale * integral_time (m s), states q_scale (m), qd_scale (m/s),
    pressure_scale (Pa), spool_scale, commands command_scale. Designed in scaled
    coordinates (pressures and lengths differ by 1e8) and scaled back.
    """
    linear = _checked_linear(linear)
    dt = require_positive("dt", dt)
    n_x = linear.nstates
    n = n_x // 4
    if list(linear.output_labels[:3]) != ["tip_x", "tip_y", "tip_z"]:
        raise InputError("linear.outputs", linear.output_labels[:3], "tip_x, tip_y, tip_z first")
    with_payload = linear.ninputs == n + 1
    discrete = control.c2d(linear, dt, "zoh")
    Ad, Bd = discrete.A, discrete.B[:, :n]
    Bw = discrete.B[:, n:n + 1] if with_payload else np.zeros((n_x, 1))
    C_tip = linear.C[:3]
    A = np.block([[Ad, np.zeros((n_x, 3))], [dt * C_tip, np.eye(3)]])
    B = np.vstack([Bd, np.zeros((3, n))])
    B_payload = np.vstack([Bw, np.zeros((3, 1))])
    scale = np.concatenate([_bryson_scales(n, q_scale, qd_scale, pressure_scale, spool_scale),
                            np.full(3, tip_scale * require_positive("integral_time",
                                                                    integral_time))])
    S = np.diag(scale)
    tip_rows = np.hstack([C_tip, np.zeros((3, 3))]) @ S / require_positive("tip_scale", tip_scale)
    Q = np.eye(n_x + 3) + tip_rows.T @ tip_rows
    R = np.eye(n) * (1.0 / require_positive("command_scale", command_scale)) ** 2
    K_scaled, _, _ = control.dlqr(np.linalg.solve(S, A @ S), np.linalg.solve(S, B), Q, R)
    gain = K_scaled @ np.linalg.inv(S)
    return LqrDesign(state_gain=gain[:, :n_x], integral_gain=gain[:, n_x:], A=A, B=B,
                     B_payload=B_payload, C_tip=C_tip, dt=dt, point=point)


def _spectral_radius(matrix) -> float:
    return float(np.max(np.abs(np.linalg.eigvals(matrix))))


def _first_unstable(closed, factors) -> float:
    """The first factor (in scan order, refined by bisection) whose closed loop is unstable."""
    previous = None
    for factor in factors:
        if _spectral_radius(closed(factor)) >= 1.0:
            if previous is None:
                return factor
            low, high = previous, factor
            for _ in range(40):
                middle = 0.5 * (low + high)
                low, high = (low, middle) if _spectral_radius(closed(middle)) >= 1.0 \
                    else (middle, high)
            return high
        previous = factor
    return np.inf if factors[-1] > factors[0] else 0.0


def loop_margins(A, B, K, j: int) -> dict:
    """Exact loop-at-a-time margins of input j of x+ = A x + B u, u = -K x (discrete).

    The loop gain of channel j is multiplied by c with the other loops closed: gain margins
    are the c > 1 and c < 1 nearest 1 that put a closed-loop eigenvalue on the unit circle,
    the phase margin the smallest rotation c = exp(-i phi). Eigenvalue scans, valid where the
    broken loop is itself unstable or marginal (the undamped arm), unlike Nyquist crossings.
    """
    others = [i for i in range(B.shape[1]) if i != j]
    rest = A - B[:, others] @ K[others]
    own = B[:, j:j + 1] @ K[j:j + 1]

    def closed(c):
        return rest - c * own

    upper = _first_unstable(closed, np.geomspace(1.0, 1e3, 121))
    lower = _first_unstable(closed, np.geomspace(1.0, 1e-3, 121))
    phase = _first_unstable(lambda phi: closed(np.exp(-1j * np.radians(phi))),
                            np.linspace(0.0, 180.0, 181))
    return {"upper_gain_margin": upper, "lower_gain_margin": lower,
            "phase_margin_deg": phase if np.isfinite(phase) else 180.0}


def lqr_report(design: LqrDesign) -> dict:
    """Poles, loop-at-a-time margins per valve input and step metrics of the tip loop.

    Returns {"poles": array, "max_pole_radius": float, "margins": DataFrame per input
    (loop_margins: upper and lower gain factors, phase margin deg, the other loops closed),
    "reference_step": DataFrame per tip axis (step_info of r -> tip), "payload_step":
    DataFrame per tip axis (peak and final deviation per kg, 2 % settling time)}.
    """
    closed = design.closed_loop()
    poles = control.poles(closed)
    n_u = design.B.shape[1]
    rows = [{"input": f"u{label}", **loop_margins(design.A, design.B, design.gain, j)}
            for j, label in enumerate(pam_labels(n_u))]
    axes = ["tip_x", "tip_y", "tip_z"]
    reference, payload = [], []
    for a, axis in enumerate(axes):
        info = control.step_info(closed[a, a])
        reference.append({"axis": axis, "rise_time": info["RiseTime"],
                          "settling_time": info["SettlingTime"], "overshoot_pct": info["Overshoot"],
                          "steady_state": info["SteadyStateValue"]})
        response = control.step_response(closed[a, 3])
        y = np.ravel(response.outputs)
        peak = float(y[np.argmax(np.abs(y))])
        outside = np.flatnonzero(np.abs(y) > max(0.02 * abs(peak), 1e-9))
        if outside.size == 0:
            settle = 0.0
        elif outside[-1] + 1 < y.size:
            settle = float(response.time[outside[-1] + 1])
        else:
            settle = np.inf
        payload.append({"axis": axis, "peak_per_kg": peak, "final_per_kg": float(y[-1]),
                        "settling_time": settle})
    return {"poles": poles, "max_pole_radius": float(np.max(np.abs(poles))),
            "margins": pd.DataFrame(rows).set_index("input"),
            "reference_step": pd.DataFrame(reference).set_index("axis"),
            "payload_step": pd.DataFrame(payload).set_index("axis")}
