"""Nonlinear MPC of the tip by real-time iterations (Diehl et al. 2005): one Gauss-Newton
SQP step per sample on the shifted previous solution, the QP condensed and solved dense.

Prediction model, per stage h = dt / substeps over a horizon of N samples (N substeps
stages; the set points are held over each sample):
- pressures: the set-point loop dp/dt = (u - p) / tau (ActuatedArm.setpoint_ode's pressure
  rows, what the co-simulation's `pressure_loop` block makes the chambers do), exactly
  discretized with u held: P_{k+1} = a P_k + (1 - a) u_k, a = exp(-h / tau);
- arm, model="quasi_static": the static balance of the ArmModel at each predicted pressure,
  R = G(q_{k+1}, m) + F(q_{k+1}, P_{k+1}) = 0 (Seed Eqs. 5.21-5.22, 6.24 at rest);
  model="inertial": the Euler-Lagrange residual of Seed Eq. 6.24 by one backward-Euler step
  per stage, v_{k+1} = (q_{k+1} - q_k) / h, R = M a + C v + G + F + D v = 0 with
  a = (v_{k+1} - v_k) / h. Backward Euler is L-stable, so the 37 us inertia-damping modes
  are damped out in one stage while the arm's lightly damped bending modes near 1.5 Hz stay
  in the prediction. Two stages per 20 ms sample: with the seed's physics the sections
  rest on their ossicle stacks, whose axial mode relaxes in about 7 ms (stack stiffness
  over PAM damping); one backward-Euler step of 20 ms mispredicts it (0.2 mm per PAM and
  about 5 mm at the tip in one sample, measured), and the loop then settles into a 3-15 mm
  limit cycle far from rest (tests/test_mpc.py's far start);
- tip: ArmModel.tip_position(q_k), weighed against the target at every stage (the tip
  and pressure weights divided by substeps, so that the cost is per time, not per stage).

Each sample linearizes R at the shifted trajectory (q_k, P_k) and eliminates the stage
variables exactly through the linearized constraint, dq_{k+1} = -R_q+^-1 (R + R_q dq_k +
R_v dv_k + R_P dP_{k+1}) (condensing), leaving a dense QP in the set-point moves (move
blocking) with box bounds: the pressure range and a trust region (one step changes a set
point by at most step_limit). It is solved by a primal active-set method
(pamarm.controllers.box_qp) or, for comparison, by CasADi's qpOASES (HPIPM through
ca.conic needs the stage structure of an uncondensed QP: on this dense one CasADi 3.8.2's
interface crashes). Cost, by Bryson's rule: tip error (tip_scale), pressure magnitude above
each PAM's floor, its dead band (pressure_scale: of the redundant set points, 9 PAMs for 3
tip coordinates, the lowest effort) and set-point changes (rate_scale).

Offset-free: the plant's q, qd and chamber pressures are measured every sample and start the
prediction; the payload is estimated online from the measured state, where the residual of
Seed Eq. 6.24 is affine in the payload mass (its weight and inertia), m = -g_m . r_0 / |g_m|^2
with r_0 the residual at zero payload and g_m its payload derivative, then low-pass filtered.
"""

import functools
import time as clock
from dataclasses import dataclass
from functools import cached_property

import casadi as ca
import numpy as np
from threadpoolctl import ThreadpoolController

from ..arm.statics import P_MAX_GAUGE
from ..errors import InputError, PamarmError, require_integer, require_nonnegative, require_positive
from ..native import NativeFunction
from ..plant import ActuatedArm
from ..units import P_ATM
from .box_qp import solve_box_qp
from .discrete import _vector

MODELS = ("quasi_static", "inertial")
QP_SOLVERS = ("box", "qpoases")
PRESSURE_UNIT = 1e5
"""Pa: the QP's variables are set-point changes in this unit (well-scaled Hessian)."""


@functools.lru_cache(maxsize=1)
def _blas() -> ThreadpoolController:
    """The process's BLAS thread pools. The MPC's matrices (at most a few hundred rows) are
    solved on one thread: measured on the 2-core machine under load, OpenBLAS's threads
    made a 135 x 135 solve 170 times slower (68 ms against 0.4 ms)."""
    return ThreadpoolController()


@dataclass(frozen=True)
class MpcSettings:
    """The MPC's tuning: sample dt (s), horizon (samples), set-point moves over the horizon
    (move blocking, move_blocks: the first moves one sample each, the later ones longer),
    prediction stages per sample (substeps), pressure-loop time constant (s), prediction
    model, Bryson scales (tip m, pressure Pa, set-point change Pa per sample), set-point
    range (gauge Pa; pressure_min None: the top of each PAM's dead band,
    ActuatedArm.pressure_floor, a value: one floor for all; pressure_max capped at the
    plant's supply, RtiMpc.pressure_max), the trust region of one SQP step (largest
    set-point change, Pa), payload-estimate filter time (s), QP solver, SQP iterations at
    the first sample (later samples take one)."""

    dt: float = 0.02
    horizon: int = 10
    moves: int = 5
    time_constant: float = 0.05
    model: str = "inertial"
    tip_scale: float = 1e-3
    pressure_scale: float = 300e3
    rate_scale: float = 20e3
    pressure_min: float | None = None
    pressure_max: float = P_MAX_GAUGE
    step_limit: float = 50e3
    estimate_time: float = 0.1
    qp_solver: str = "box"
    initial_iterations: int = 10
    substeps: int = 2

    def __post_init__(self):
        require_positive("dt", self.dt)
        require_integer("horizon", self.horizon, 1, 200, expected="an integer in 1..200 (samples)")
        require_integer("moves", self.moves, 1, self.horizon,
                        expected=f"an integer in 1..horizon ({self.horizon})")
        require_positive("time_constant", self.time_constant)
        if self.model not in MODELS:
            raise InputError("model", self.model, f"one of {', '.join(MODELS)}")
        for name in ("tip_scale", "pressure_scale", "rate_scale"):
            require_positive(name, getattr(self, name))
        if self.pressure_min is not None:
            require_nonnegative("pressure_min", self.pressure_min)
        low = self.pressure_min or 0.0
        if not low < self.pressure_max <= P_MAX_GAUGE:
            raise InputError("pressure_max", self.pressure_max,
                             f"a gauge pressure above pressure_min ({low:g} Pa) "
                             f"and at most {P_MAX_GAUGE:g} Pa")
        require_positive("step_limit", self.step_limit)
        require_positive("estimate_time", self.estimate_time)
        if self.qp_solver not in QP_SOLVERS:
            raise InputError("qp_solver", self.qp_solver, f"one of {', '.join(QP_SOLVERS)}")
        require_integer("initial_iterations", self.initial_iterations, 1, 100)
        require_integer("substeps", self.substeps, 1, 20)

    @property
    def step(self) -> float:
        """The prediction's stage h = dt / substeps (s)."""
        return self.dt / self.substeps

    @property
    def stages(self) -> int:
        """Stages over the horizon, horizon * substeps."""
        return self.horizon * self.substeps


@dataclass
class Condensed:
    """One SQP step's linearized prediction over the horizon's stages k = 1..N, affine in the
    moves z: pressures P (N, n, gauge Pa) of the guess, stage residuals R (n, N) at the guess,
    q_k = guess + q_offsets[k] + q_gains[k] z, tip_k - target_k = tip_errors[k] +
    tip_gains[k] z (m)."""

    pressures: np.ndarray
    residual: np.ndarray
    q_offsets: np.ndarray
    q_gains: np.ndarray
    tip_errors: np.ndarray
    tip_gains: np.ndarray


def move_blocks(horizon: int, moves: int) -> list:
    """First sample of each of `moves` blocks of set points held together over `horizon`
    samples: block b starts at round(horizon (b / moves)^2), at least one sample after the
    previous one (short blocks first, where the prediction is most accurate)."""
    starts = [0]
    for b in range(1, moves):
        starts.append(max(starts[-1] + 1, int(round(horizon * (b / moves) ** 2))))
    if starts[-1] >= horizon:
        starts = list(range(moves))
    return starts


PREDICTION_ITERATIONS = 20
"""Newton iterations of one stage of RtiMpc.predict at most."""

PREDICTION_TOLERANCE = 1e-12
"""m: the Newton step of RtiMpc.predict below which a stage counts as solved."""


class Prediction:
    """The prediction model's stage Functions, mapped over the horizon, compiled to C and
    called on numpy buffers (pamarm.native.NativeFunction; compiled=False: CasADi's
    interpreter).

    stage(q+, q, v, P+, m) -> R, dR/dq+, dR/dq, dR/dv, dR/dP+ (diagonal, as a vector),
    tip(q+), dtip/dq+; estimate(q, v, a, P) -> (r_0, g_m) of the payload estimate.
    """

    def __init__(self, plant: ActuatedArm, settings: MpcSettings, compiled: bool = True):
        self.plant, self.settings = plant, settings
        self.n = plant.n
        self.compiled = compiled

    @cached_property
    def _stage(self) -> ca.Function:
        """One stage: (q+, q, v, P+, m) -> the outputs listed in the class docstring."""
        model, n, dt = self.plant.model, self.n, self.settings.step
        q_next, q, v, P = (ca.SX.sym(name, n) for name in ("q_next", "q", "v", "P"))
        m = ca.SX.sym("m")
        if self.settings.model == "quasi_static":
            R = model.gravity(q_next, m) + model.pam_forces(q_next, P)
        else:
            v_next = (q_next - q) / dt
            R = model.residual(ca.vertcat(q_next, v_next), ca.vertcat(P, m), (v_next - v) / dt)
        tip = model.tip_position(q_next)
        outputs = [R, ca.jacobian(R, q_next), ca.jacobian(R, q), ca.jacobian(R, v),
                   ca.diag(ca.jacobian(R, P)), tip, ca.jacobian(tip, q_next)]
        return ca.Function(f"mpc_stage_{self.settings.model}", [q_next, q, v, P, m],
                           [ca.densify(o) for o in outputs], {"cse": True})

    def _callable(self, function: ca.Function):
        if self.compiled:
            return NativeFunction(function, "controllers")
        return lambda *args: [np.asarray(out) for out in function(*args)]

    @cached_property
    def functions(self):
        n = self.n
        q, v, P, a = (ca.SX.sym(name, n) for name in ("q", "v", "P", "a"))
        m = ca.SX.sym("m")
        r = self.plant.model.residual(ca.vertcat(q, v), ca.vertcat(P, m), a)
        r0 = ca.substitute(r, m, 0.0)
        estimate = ca.Function("mpc_payload_residual", [q, v, a, P], [ca.densify(r0), ca.densify(
            ca.substitute(ca.jacobian(r, m), m, 0.0))], {"cse": True})
        return [self._callable(self._stage.map(self.settings.stages)), self._callable(estimate)]

    @cached_property
    def single_stage(self):
        """The stage Function for one stage (the one-sample prediction of RtiMpc.predict)."""
        return self._callable(self._stage)

    def stages(self, q_next, q, v, P, m):
        """Stage values over the horizon; arguments (n, N) arrays (P gauge Pa), m in kg.
        Returns R (n, N), R_q+ (n, n N), R_q, R_v, R_P (n, N), tip (3, N), J_tip (3, n N)."""
        return self.functions[0](q_next, q, v, P, m)

    def payload_residual(self, q, v, a, P):
        r0, g_m = self.functions[1](q, v, a, P)
        return r0.ravel(), g_m.ravel()


class RtiMpc:
    """The real-time-iteration MPC: `solve(time, x)` gives the set points (gauge Pa) for the
    measured plant state x = [q; qd; p (absolute Pa); ...] at `time`, tracking `target`
    (anything with positions(times) -> (k, 3) m); `advance()` shifts the solution one sample.
    Solve times (s, wall clock and the thread's CPU time) and the tracking error at each
    sample are kept for report()."""

    def __init__(self, plant: ActuatedArm, target, settings: MpcSettings = MpcSettings(),
                 compiled: bool = True):
        if not isinstance(plant, ActuatedArm):
            raise InputError("plant", type(plant).__name__, "an ActuatedArm")
        if not hasattr(target, "positions"):
            raise InputError("target", type(target).__name__, "a target with positions(times)")
        self.plant, self.target, self.settings = plant, target, settings
        self.n, self.layout = plant.n, plant.layout
        self.pressure_min = plant.pressure_floor if settings.pressure_min is None \
            else np.full(self.n, float(settings.pressure_min))
        self.pressure_max = min(settings.pressure_max, plant.pressure_limit)
        if not np.all(self.pressure_min < self.pressure_max):
            raise InputError("pressure_max", settings.pressure_max, f"a gauge pressure above "
                             f"pressure_min ({np.max(self.pressure_min):g} Pa; default: the "
                             f"PAMs' dead bands)")
        self.prediction = Prediction(plant, settings, compiled)
        self.prediction.functions            # generated and compiled now, not in the first sample
        self.decay = float(np.exp(-settings.step / settings.time_constant))
        self._matrices()
        self.reset()

    def _matrices(self):
        """Fixed parts of the condensed QP: the move blocking u = E z, the pressures' gain
        dP/dz (the exact pressure loop, block lower triangular in u, times E), the set-point
        differences in z and the Hessian of their weights and of the pressure weights. A
        block starts at a sample: the stages of a sample hold its set points."""
        s, n, N = self.settings, self.n, self.settings.stages
        a = self.decay
        G = np.zeros((N * n, N * n))
        for k in range(N):
            for j in range(k + 1):
                G[k * n:(k + 1) * n, j * n:(j + 1) * n] = a ** (k - j) * (1.0 - a) * np.eye(n)
        starts = [s.substeps * b for b in move_blocks(s.horizon, s.moves)]
        self.block_of = np.searchsorted(starts, np.arange(N), side="right") - 1
        E = np.zeros((N * n, s.moves * n))                  # u = E z: the held moves
        for k, b in enumerate(self.block_of):
            E[k * n:(k + 1) * n, b * n:(b + 1) * n] = np.eye(n)
        self.blocking = E
        self.block_starts = np.array(starts)
        self.pressure_gain = G @ E                          # dP_{k+1} / dz_b
        D = (np.eye(N * n) - np.eye(N * n, k=-n)) @ E       # u_k - u_{k-1}
        self.difference = D
        self.fixed_hessian = (PRESSURE_UNIT / s.pressure_scale) ** 2 / s.substeps \
            * self.pressure_gain.T @ self.pressure_gain \
            + (PRESSURE_UNIT / s.rate_scale) ** 2 * D.T @ D

    def reset(self):
        self.u = None          # (N, n) gauge set points of the current solution
        self.q = None          # (N, n) predicted q_1..q_N
        self.applied = None    # set points applied at the previous sample
        self.payload = 0.0
        self.previous_velocity = None
        self.solve_times, self.cpu_times, self.errors, self.times = [], [], [], []
        self.qp_times = []      # CPU time (s) of each QP solve
        self.qp_iterations = []  # active-set iterations of each box-QP solve

    @cached_property
    def _conic(self):
        size = self.blocking.shape[1]
        sparsity = ca.Sparsity.dense(size, size)
        return ca.conic("mpc_qp", self.settings.qp_solver,
                        {"h": sparsity, "a": ca.Sparsity(0, size)}, {"printLevel": "none"})

    def _qp(self, H, g, lower, upper):
        started = clock.thread_time()
        if self.settings.qp_solver == "box":
            solution = solve_box_qp(H, g, lower, upper)
            self.qp_iterations.append(solution.iterations)
            x = solution.x
        else:
            x = np.asarray(self._conic(h=H, g=g, lbx=lower, ubx=upper)["x"]).ravel()
        self.qp_times.append(clock.thread_time() - started)
        return x

    def estimate_payload(self, q, v, P):
        """Update the filtered payload estimate (kg) from one measured state."""
        s = self.settings
        a = np.zeros(self.n) if self.previous_velocity is None else (v - self.previous_velocity) / s.dt
        self.previous_velocity = v.copy()
        r0, g_m = self.prediction.payload_residual(q, v, a, P)
        raw = max(0.0, -float(g_m @ r0) / float(g_m @ g_m))
        blend = 1.0 - np.exp(-s.dt / s.estimate_time)
        self.payload += blend * (raw - self.payload)
        return self.payload

    def solve(self, time: float, x, payload: float | None = None) -> np.ndarray:
        """One sample: estimate the payload from x (or take `payload`, kg, estimated
        elsewhere), take one SQP step (initial_iterations at the first sample), keep the
        solution; returns the set points to apply now (gauge Pa)."""
        started, cpu = clock.perf_counter(), clock.thread_time()
        with _blas().limit(limits=1, user_api="blas"):
            command = self._solve(time, x, payload)
        self.solve_times.append(clock.perf_counter() - started)
        self.cpu_times.append(clock.thread_time() - cpu)
        return command

    def _solve(self, time: float, x, payload) -> np.ndarray:
        s, N = self.settings, self.settings.stages
        x = _vector("measurement", x, self.layout.size)
        q0, v0 = x[self.layout.q], x[self.layout.qd]
        P0 = x[self.layout.p] - P_ATM
        if payload is None:
            payload = self.estimate_payload(q0, v0, P0)
        references = self.target.positions(time + s.step * np.arange(1, N + 1))
        first = self.u is None
        if first:
            self.u = np.tile(np.clip(P0, self.pressure_min, self.pressure_max), (N, 1))
            self.q = np.tile(q0, (N, 1))
            self.applied = self.u[0].copy()
        for _ in range(s.initial_iterations if first else 1):
            self._sqp_step(q0, v0, P0, payload, references)
        tip = np.asarray(self.plant.model.tip_position(q0)).ravel()
        self.times.append(time)
        self.errors.append(float(np.linalg.norm(tip - self.target.position(time))))
        return self.u[0].copy()

    def predict(self, x, set_points, payload: float) -> np.ndarray:
        """The state (as x: q, qd, p absolute, spools kept) one sample after x with the set
        points (gauge Pa) held, by the prediction model itself: the exact pressure loop and
        `substeps` stages, each solved for q+ by Newton on its residual. What MpcBlock's
        delay compensation solves from."""
        s, layout = self.settings, self.layout
        x = _vector("measurement", x, self.layout.size)
        q, v, P = x[layout.q], x[layout.qd], x[layout.p] - P_ATM
        set_points = _vector("set_points", set_points, self.n)
        for _ in range(s.substeps):
            P = self.decay * P + (1.0 - self.decay) * set_points
            q_next = q + s.step * v
            for _ in range(PREDICTION_ITERATIONS):
                R, R_next = self.prediction.single_stage(q_next, q, v, P, payload)[:2]
                step = np.linalg.solve(R_next, R.ravel())
                q_next = q_next - step
                if np.max(np.abs(step)) <= PREDICTION_TOLERANCE:
                    break
            else:
                raise PamarmError(f"mpc: the one-sample prediction did not converge "
                                  f"(last Newton step {np.max(np.abs(step)):.3g} m)")
            q, v = q_next, (q_next - q) / s.step
        ahead = x.copy()
        ahead[layout.q], ahead[layout.qd], ahead[layout.p] = q, v, P + P_ATM
        return ahead

    def _pressures(self, P0, u):
        """P_1..P_N (N, n) from P_0 and the held set points, exactly."""
        a, pressures, P = self.decay, [], P0
        for u_k in u:
            P = a * P + (1.0 - a) * u_k
            pressures.append(P)
        return np.array(pressures)

    def condense(self, q0, v0, P0, payload, references) -> "Condensed":
        """The QP of one SQP step at the current guess (self.u, self.q): the stage
        constraints linearized and eliminated (module docstring), the tip over the horizon
        affine in the moves z (set-point changes in PRESSURE_UNIT)."""
        s, n, N = self.settings, self.n, self.settings.stages
        P = self._pressures(P0, self.u)
        q_prev = np.vstack([q0, self.q[:-1]])
        v_prev = np.vstack([v0, np.diff(np.vstack([q0, self.q]), axis=0)[:-1] / s.step])
        R, R_next, R_q, R_v, R_P, tip, J_tip = self.prediction.stages(
            self.q.T, q_prev.T, v_prev.T, P.T, payload)
        G = (self.pressure_gain * PRESSURE_UNIT).reshape(N, n, -1)     # dP_k / dz
        stacked = [M.reshape(n, N, n).transpose(1, 0, 2) for M in (R_next, R_q, R_v)]
        inverse = np.linalg.inv(stacked[0])                # one batched call for all stages
        forced = inverse @ (R_P.T[:, :, None] * G)           # R_q+^-1 R_P dP/dz per stage
        free = np.einsum("kij,jk->ki", inverse, R)           # R_q+^-1 R per stage
        coupled = self.settings.model != "quasi_static"
        if coupled:
            past_q, past_v = inverse @ stacked[1], inverse @ stacked[2]
        c_q, S_q = np.zeros(n), np.zeros((n, G.shape[2]))
        c_v, S_v = c_q, S_q
        offsets, sensitivities = np.empty((N, n)), np.empty((N, n, G.shape[2]))
        for k in range(N):
            c_next, S_next = -free[k], -forced[k]
            if coupled:
                c_next = c_next - past_q[k] @ c_q - past_v[k] @ c_v
                S_next = S_next - past_q[k] @ S_q - past_v[k] @ S_v
                c_v, S_v = (c_next - c_q) / s.step, (S_next - S_q) / s.step
            c_q, S_q = c_next, S_next
            offsets[k], sensitivities[k] = c_q, S_q
        J = J_tip.reshape(3, N, n).transpose(1, 0, 2)
        tip_offsets = tip.T + np.einsum("kij,kj->ki", J, offsets) - references
        tip_gains = J @ sensitivities
        return Condensed(pressures=P, residual=R, q_offsets=offsets, q_gains=sensitivities,
                         tip_errors=tip_offsets, tip_gains=tip_gains)

    def _sqp_step(self, q0, v0, P0, payload, references):
        s, n, N = self.settings, self.n, self.settings.stages
        condensed = self.condense(q0, v0, P0, payload, references)
        if not (np.all(np.isfinite(condensed.tip_gains)) and np.all(np.isfinite(condensed.tip_errors))):
            raise PamarmError(f"mpc: the {s.model} prediction is singular at the measured state "
                              "(its stage Jacobian cannot be inverted: with model = "
                              "'quasi_static', slack PAMs at rest have no static stiffness); "
                              "use model = 'inertial'")
        per_stage = 1.0 / np.sqrt(s.substeps)               # a weight per time, not per stage
        e = condensed.tip_errors.ravel() * (per_stage / s.tip_scale)
        T = condensed.tip_gains.reshape(3 * N, -1) * (per_stage / s.tip_scale)
        u = self.u.ravel() / PRESSURE_UNIT
        changes = np.diff(np.vstack([self.applied, self.u]), axis=0).ravel() / PRESSURE_UNIT
        w_p = (PRESSURE_UNIT / s.pressure_scale) ** 2 / s.substeps
        w_r = (PRESSURE_UNIT / s.rate_scale) ** 2
        H = T.T @ T + self.fixed_hessian
        effort = (condensed.pressures - self.pressure_min).ravel() / PRESSURE_UNIT
        g = T.T @ e + w_p * self.pressure_gain.T @ effort \
            + w_r * self.difference.T @ changes
        held = self.u[self.block_starts] / PRESSURE_UNIT    # the moves of the (blocked) guess
        limit = s.step_limit / PRESSURE_UNIT                # trust region of the step
        lower = np.maximum(self.pressure_min / PRESSURE_UNIT - held, -limit).ravel()
        upper = np.minimum(self.pressure_max / PRESSURE_UNIT - held, limit).ravel()
        dz = self._qp(0.5 * (H + H.T), g, lower, upper)
        self.u = np.clip((u + self.blocking @ dz).reshape(N, n) * PRESSURE_UNIT,
                         self.pressure_min, self.pressure_max)
        self.q = self.q + condensed.q_offsets + condensed.q_gains @ dz

    def advance(self):
        """Shift the solution one sample, substeps stages (the warm start of the next
        sample's SQP step)."""
        if self.u is None:
            return
        self.applied = self.u[0].copy()
        k = self.settings.substeps
        shifted = np.vstack([self.u[k:], np.repeat(self.u[-1:], k, axis=0)])
        self.u = shifted[self.block_starts][self.block_of]  # held over each block again
        self.q = np.vstack([self.q[k:], np.repeat(self.q[-1:], k, axis=0)])

    def save_state(self):
        return (None if self.u is None else (self.u.copy(), self.q.copy(), self.applied.copy()),
                self.payload, None if self.previous_velocity is None else self.previous_velocity.copy(),
                len(self.times), len(self.qp_times))

    def restore_state(self, token):
        solution, self.payload, self.previous_velocity, samples, solves = token
        for record in (self.times, self.errors, self.solve_times, self.cpu_times):
            del record[samples:]
        del self.qp_times[solves:]
        del self.qp_iterations[solves:]
        if solution is None:
            self.u = self.q = self.applied = None
        else:
            self.u, self.q, self.applied = (array.copy() for array in solution)

    def report(self, tracking_from: float = 0.0) -> dict:
        """Tracking error at the samples from `tracking_from` (s) on: RMS, max and mean (m);
        solve times of every sample (s): wall-clock median, 99th percentile, max, and the
        thread's CPU time (median, 99th percentile: what the solve costs without the other
        processes of a loaded machine), and of the QP solves alone (with the box QP, its
        iterations: median, max); the final payload estimate (kg)."""
        times, errors = np.array(self.times), np.array(self.errors)
        counted = errors[times >= tracking_from - 1e-12]
        solve = np.array(self.solve_times)
        tracking = {"from_s": float(tracking_from), "samples": int(counted.size)}
        if counted.size:
            tracking.update(rms_m=float(np.sqrt(np.mean(counted ** 2))), max_m=float(counted.max()),
                            mean_m=float(counted.mean()))
        cpu = np.array(self.cpu_times)
        timing = {"samples": int(solve.size)}
        if solve.size:
            timing.update(median_s=float(np.median(solve)), p99_s=float(np.percentile(solve, 99)),
                          max_s=float(solve.max()), cpu_median_s=float(np.median(cpu)),
                          cpu_p99_s=float(np.percentile(cpu, 99)),
                          qp_cpu_median_s=float(np.median(self.qp_times)),
                          qp_cpu_p99_s=float(np.percentile(self.qp_times, 99)))
        if self.qp_iterations:
            timing.update(qp_iterations_median=float(np.median(self.qp_iterations)),
                          qp_iterations_max=int(max(self.qp_iterations)))
        return {"tracking": tracking, "solve_time": timing, "payload_estimate_kg": float(self.payload),
                "model": self.settings.model, "horizon": self.settings.horizon,
                "qp_solver": self.settings.qp_solver}
