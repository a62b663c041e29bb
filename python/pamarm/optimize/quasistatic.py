"""Optimal reaches planned on the arm's slow mechanics: the quasi-static formulation.

The full plant (pamarm.plant.ActuatedArm) has two time scales that a reach of a second or
two does not need together: the inertia-damping modes (M over D: a gram-scale effective
mass per PAM coordinate over 50 N s/m, about 37 us) and the relaxation of the arm into its
static balance through the damping (D over the stiffness of the potential, 10-30 ms), plus
the 50 ms pressure loop. Singular perturbation in the small M/D removes the first: the
Euler-Lagrange residual (Seed Eq. 6.24) loses its inertial term M(q) q'' + C q' and leaves

    D q' + G(q) + F(L0 + q, p - P_ATM) = 0,

the static balance of pamarm.arm.statics (Seed Eqs. 5.21-5.22, 6.31; G includes the
payload and the ossicles) relaxed through the PAM damping. With `damped=False` the damping
term is dropped as well (every point a static equilibrium: the plain quasi-static plan).
The chamber pressures follow the set-point loop dp/dt = (u - p) / tau of the optimizer's
plant; with the set point u held over an interval of length h the loop is solved exactly:

    p(t_k + s) = u_k + (p_k - u_k) exp(-s / tau).

q is collocated with Radau IIA (degree 2 by default) on each interval, the pressures at the
collocation points taken from the exact solution. The reach ends at rest in the static
balance of the same ArmModel the arm FMU carries, its set points equal to the held
pressures, so that the co-simulated arm settles where the plan ends.

The NLP is small (q and p at every collocation point, the set points: 2250 variables at 50
intervals); its one nonlinear part, the static balance at each point, has its exact
Jacobian and Hessian as small SX Functions compiled to C (pamarm.optimize.derivatives,
mapped over the points and scattered into IPOPT's jac_g and hess_lag, as the collocation
NLP does): no rootfinder, integrator or inertial term is differentiated.
"""

import casadi as ca
import numpy as np

from ..arm.description import PAMS_PER_SECTION
from ..arm.kinematics import bending_vector
from ..arm.statics import P_MAX_GAUGE, inverse_statics, static_balance
from ..errors import (InputError, require_bool, require_integer,
                      require_nonnegative)
from ..pam.metrics import free_length
from ..plant import ActuatedArm
from ..units import P_ATM
from .collocation import radau_scheme
from .derivatives import assembled_hessian, assembled_jacobian, equilibrium_derivatives

SCALE_Q, SCALE_P = 1e-2, 1e5
"""Variable scales: q in cm, pressures in bar."""

_IPOPT = {"ipopt.print_level": 0, "print_time": False, "ipopt.sb": "yes", "ipopt.tol": 1e-6,
          "ipopt.constr_viol_tol": 1e-9, "ipopt.max_iter": 500}
"""The NLP error to 1e-6 and the constraints to 1e-9 (the tip in cm: to 1e-11 m)."""

SMOOTHING = 100.0
"""Weight of the set points' squared second differences (bar^2) against the effort: smooth
pressure ramps over the whole reach instead of a late jump (docs/optimize.md)."""

_WARM = {"ipopt.warm_start_init_point": "yes", "ipopt.mu_init": 1e-6,
         "ipopt.warm_start_bound_push": 1e-9, "ipopt.warm_start_mult_bound_push": 1e-9,
         "ipopt.warm_start_slack_bound_push": 1e-9}


def equilibrium_residual(plant: ActuatedArm) -> ca.Function:
    """r(q, p) = G(q) + F(L0 + q, p - P_ATM) in N: the static balance (Seed Eqs. 5.21-5.22,
    6.24 at rest) of the plant's ArmModel at absolute chamber pressures p, the plant's
    payload included. Zero at an equilibrium; D q' = -r on the slow mechanics."""
    model = plant.model
    q, p = ca.SX.sym("q", plant.n), ca.SX.sym("p", plant.n)
    value = model.gravity(q, plant.payload) + model.pam_forces(q, p - P_ATM)
    return ca.Function("equilibrium_residual", [q, p], [value], ["q", "p"], ["r"],
                       {"cse": True})


def pressure_loop_step(plant: ActuatedArm) -> ca.Function:
    """p(s) = u + (p0 - u) exp(-s / tau): the set-point loop dp/dt = (u - p) / tau of the
    plant solved exactly over a time s with the set point u held (absolute Pa)."""
    p0, u, s = ca.SX.sym("p0", plant.n), ca.SX.sym("u", plant.n), ca.SX.sym("s")
    value = u + (p0 - u) * ca.exp(-s / plant.pressure_time_constant)
    return ca.Function("pressure_loop_step", [p0, u, s], [value], ["p0", "u", "s"], ["p"])


def q_limits(model):
    """Lower and upper PAM length changes (m) of a plan: inside the braid range and not
    shorter than the free length at 621 kPa."""
    lower_q, upper_q = (np.array(b, dtype=float) for b in static_balance(model).q_bounds)
    free = np.array([free_length(pam, P_MAX_GAUGE) - s.rest_length
                     for s, pam in zip(model.description.sections, model.pams)
                     for _ in range(PAMS_PER_SECTION)])
    return np.maximum(lower_q, free), upper_q


class QuasiStaticReach:
    """The quasi-static reach NLP of one actuated arm, built once and solved for many targets.

    intervals: set-point intervals (each set point held over one); degree: Radau points per
    interval for q; damped: keep the damping term D q' (the singular-perturbation model;
    False: every point a static equilibrium); smoothing: weight of the squared second
    differences of the set points (bar^2) beside the effort (mean squared gauge set point,
    bar^2); compiled: the point derivatives as C (gcc, cached) instead of CasADi's VM;
    progress: optional callable(iterations), as ReachProblem's.
    """

    controls = "setpoint"
    objective = "effort"

    def __init__(self, plant: ActuatedArm, intervals: int = 50, degree: int = 2, *,
                 damped: bool = True, smoothing: float = SMOOTHING, compiled: bool = True,
                 progress=None):
        if not isinstance(plant, ActuatedArm):
            raise InputError("plant", type(plant).__name__, "an ActuatedArm")
        require_integer("intervals", intervals, 3)
        require_integer("degree", degree, 1)
        self.plant, self.n = plant, plant.n
        self.intervals, self.degree = intervals, degree
        self.damped = require_bool("damped", damped)
        self.smoothing = require_nonnegative("smoothing", smoothing)
        self.compiled = require_bool("compiled", compiled)
        self.progress = progress
        self.layout = plant.setpoint_layout
        self.residual = equilibrium_residual(plant)
        self.derivatives = equilibrium_derivatives(plant, SCALE_Q, SCALE_P, self.compiled)
        self._build()

    # --- formulation ---------------------------------------------------------------------

    def _pose_function(self) -> ca.Function:
        """Tip position and squared bending angle of every ossicle section of a scaled q."""
        model = self.plant.model
        q = ca.SX.sym("q", self.n)
        squares = []
        for i, section in enumerate(model.description.sections):
            if section.ossicles:
                pams = [SCALE_Q * q[PAMS_PER_SECTION * i + j] for j in range(PAMS_PER_SECTION)]
                _, bx, by = bending_vector(pams, section.radius, section.pam_angles)
                squares.append(bx * bx + by * by)
        return ca.Function("quasi_static_pose", [q],
                           [model.tip_position(SCALE_Q * q), ca.vertcat(*squares)],
                           ["q"], ["tip", "bending_squared"])

    def _build(self):
        n, d, N = self.n, self.degree, self.intervals
        K = N * d
        tau, derivative, _ = radau_scheme(d)
        Q = ca.MX.sym("Q", n, K)          # q at the Radau points; an interval's last: its end node
        PP = ca.MX.sym("PP", n, K)        # chamber pressures at the same points
        U = ca.MX.sym("U", n, N)          # set points, held per interval
        target, duration = ca.MX.sym("target", 3), ca.MX.sym("duration")
        q_start, p_start = ca.MX.sym("q_start", n), ca.MX.sym("p_start", n)
        h = duration / N
        nodes_q = ca.horzcat(q_start, Q[:, d - 1::d])           # q at nodes 0..N
        nodes_p = ca.horzcat(p_start, PP[:, d - 1::d])
        damping = ca.DM(self.plant.model.damping) if self.damped else ca.DM.zeros(n)
        step = pressure_loop_step(self.plant)
        slopes, loop = [], []
        for j in range(d):
            slope = derivative[j, 0] * nodes_q[:, :N]
            for r in range(d):
                slope = slope + derivative[j, r + 1] * Q[:, r::d]
            slopes.append(slope)
            loop.append(PP[:, j::d] - step.map(N)(SCALE_P * nodes_p[:, :N], SCALE_P * U,
                                                  tau[j + 1] * h) / SCALE_P)
        # the point columns in order k = interval * d + j, as Q and PP hold them
        slope_points = ca.reshape(ca.vertcat(*slopes), n, K)
        loop_points = ca.reshape(ca.vertcat(*loop), n, K)
        damping_force = ca.repmat(damping, 1, K) * (SCALE_Q / h) * slope_points
        pose = self._pose_function()
        tip, _ = pose(Q[:, K - 1])
        _, bending = pose.map(N)(nodes_q[:, 1:])
        end_rows = [U[:, N - 1] - PP[:, K - 1],                 # set points = held pressures
                    100.0 * (tip - target)]                      # tip in cm
        if self.damped:
            end_rows.insert(0, slopes[d - 1][:, N - 1])          # at rest: q' = 0, r = 0
        equalities = [ca.vec(damping_force), ca.vec(loop_points), *end_rows]
        self._n_equalities = sum(e.numel() for e in equalities)
        limits = [np.full(N, section.ossicle_limit_angle ** 2)
                  for section in self.plant.model.description.sections if section.ossicles]
        self._upper = np.concatenate(limits) if limits else np.zeros(0)
        inequalities = [ca.vec(bending.T)] if limits else []
        gauge = U - P_ATM / SCALE_P
        effort = ca.sumsqr(gauge) / N
        smooth = ca.sumsqr(U[:, 2:] - 2.0 * U[:, 1:-1] + U[:, :-2])
        objective = effort + self.smoothing * smooth
        self._shapes = [Q.shape, PP.shape, U.shape]
        x = ca.vertcat(ca.vec(Q), ca.vec(PP), ca.vec(U))
        p = ca.vertcat(target, duration, q_start, p_start)
        g_other = ca.vertcat(*equalities, *inequalities)
        W = ca.vertcat(Q, PP)                                    # w = [q; p] per point
        residual = self.derivatives.residual.map(K)(W)
        g = g_other + ca.vertcat(ca.vec(residual), ca.MX(g_other.numel() - n * K, 1))
        self._nlp = {"x": x, "p": p, "f": objective, "g": g}
        arguments = (self.derivatives, n, K, x, p)
        self._options = dict(
            _IPOPT,
            jac_g=assembled_jacobian("quasi_static", *arguments, g, g_other, W, 0,
                                     self._point_column),
            hess_lag=assembled_hessian("quasi_static", *arguments, objective, g_other, W, 0,
                                       self._point_column))
        from .ocp import iteration_counter

        self._counter = iteration_counter(self.progress, self._nlp, self._options)
        self.solver = ca.nlpsol("quasi_static_reach", "ipopt", self._nlp, self._options)
        self._warm_solver = None

    def _point_column(self, k, local):
        """NLP index of entry `local` of point k's w = [q; p]."""
        n, K = self.n, self.intervals * self.degree
        local = np.asarray(local)
        return np.where(local < n, k * n + local, n * K + k * n + (local - n))

    # --- bounds, guesses, results ---------------------------------------------------------

    def _pack(self, Q, PP, U):
        return np.concatenate([np.ravel(part, order="F") for part in (Q, PP, U)])

    def _unpack(self, x):
        parts, offset = [], 0
        for rows, cols in self._shapes:
            parts.append(np.asarray(x[offset:offset + rows * cols]).reshape((rows, cols),
                                                                            order="F"))
            offset += rows * cols
        return parts

    def _bounds(self):
        n, K, N = self.n, self.intervals * self.degree, self.intervals
        lower, upper = q_limits(self.plant.model)
        p_low, p_high = P_ATM / SCALE_P, (P_ATM + P_MAX_GAUGE) / SCALE_P
        u_low = (P_ATM + self.plant.pressure_floor)[:, None] / SCALE_P   # dead bands
        return (self._pack(np.tile(lower[:, None] / SCALE_Q, (1, K)), np.full((n, K), p_low),
                           np.tile(u_low, (1, N))),
                self._pack(np.tile(upper[:, None] / SCALE_Q, (1, K)), np.full((n, K), p_high),
                           np.full((n, N), p_high)))

    def initial_guess(self, q0, p0, statics, duration):
        """Pressures blended from p0 to the inverse statics' by a smooth step (zero rate and
        acceleration at both ends), q the equilibrium along that blend
        (pamarm.optimize.ocp.quasi_static_path), set points that make the loop follow
        exactly from node to node."""
        from .ocp import quasi_static_path, smooth_step

        d, N = self.degree, self.intervals
        tau = radau_scheme(d)[0]
        path = quasi_static_path(self.plant, q0, p0 - P_ATM, statics)
        p_end = statics.pressures + P_ATM
        fractions = [(k + tau[j]) / N for k in range(N) for j in range(1, d + 1)]
        blends = [smooth_step(f)[0] for f in fractions]
        Q = np.column_stack([path(b) for b in blends]) / SCALE_Q
        PP = np.column_stack([p0 + b * (p_end - p0) for b in blends])
        nodes = np.column_stack([p0, PP[:, d - 1::d]])
        decay = np.exp(-duration / N / self.plant.pressure_time_constant)
        U = (nodes[:, 1:] - decay * nodes[:, :-1]) / (1.0 - decay)
        U[:, -1] = nodes[:, -1]
        U = np.clip(U, P_ATM + self.plant.pressure_floor[:, None], P_ATM + P_MAX_GAUGE)
        return Q, PP / SCALE_P, U / SCALE_P

    def solve(self, target, x0=None, warm=None):
        """Solve for a ReachTarget (tip and duration; no orientation, angles or waypoints)
        from x0 (default: hanging at rest, ActuatedArm.hanging_state; only its q and p are used:
        on the slow mechanics the rates follow from them). warm: a previous
        OptimalTrajectory of this problem (primal and dual start, small barrier parameter).
        Raises NoSolutionError, with the nearest reachable pose, for an unreachable target."""
        from .ocp import OptimalTrajectory, not_converged, solve_nlp, tip_reach_start

        x0 = tip_reach_start(target, x0, self.plant, "quasi-static")
        plant, layout = self.plant, self.layout
        q0, p0 = x0[layout.q], x0[layout.p]
        lbx, ubx = self._bounds()
        parameters = np.concatenate([target.tip, [target.duration], q0 / SCALE_Q, p0 / SCALE_P])
        statics = None if warm is not None and warm.solution is not None else \
            inverse_statics(plant.model, tip=target.tip, payload=plant.payload,
                            pressure_min=plant.pressure_floor)
        result, stats, seconds = solve_nlp(
            self, "quasi_static", lbx, ubx, parameters, warm,
            lambda: self._pack(*self.initial_guess(q0, p0, statics, target.duration)), _WARM)
        x = np.asarray(result["x"]).ravel()
        states = self._states(x, x0)
        trajectory = OptimalTrajectory(
            time=np.linspace(0.0, target.duration, self.intervals + 1), states=states,
            commands=self._unpack(x)[2].T * SCALE_P,
            tip=np.array([np.asarray(plant.model.tip_position(s[layout.q])).ravel()
                          for s in states]),
            target=target, controls=self.controls, objective=self.objective,
            success=bool(stats["success"]), iterations=int(stats["iter_count"]),
            solve_seconds=seconds, air_mass=float("nan"), statics=statics,
            solution={k: np.asarray(result[k]).ravel() for k in ("x", "lam_x", "lam_g")})
        if not trajectory.success:
            if statics is None:
                statics = inverse_statics(plant.model, tip=target.tip, payload=plant.payload,
                                          pressure_min=plant.pressure_floor)
            raise not_converged(trajectory, stats, statics)
        return trajectory

    def point_values(self, trajectory):
        """(times s, q m, p absolute Pa) of a solved plan at its start and at every Radau
        point in time order (an interval's last point is its end node): what the plan
        computes, before any reduction to the nodes (the collocation NLP's initial guess)."""
        Q, PP, _ = self._unpack(trajectory.solution["x"])
        tau = radau_scheme(self.degree)[0]
        h = trajectory.time[-1] / self.intervals
        times = np.concatenate([[0.0], [(k + tau[j]) * h for k in range(self.intervals)
                                        for j in range(1, self.degree + 1)]])
        start = trajectory.states[0]
        q = np.vstack([start[self.layout.q], (Q * SCALE_Q).T])
        p = np.vstack([start[self.layout.p], (PP * SCALE_P).T])
        return times, q, p

    def _states(self, x, x0):
        """[q; qd; p] at the nodes (the start x0's q and p, then each interval's end);
        qd = -r(q, p) / D, the slow mechanics' rate (zero when undamped)."""
        Q, PP, _ = self._unpack(x)
        d, layout = self.degree, self.layout
        q = np.vstack([x0[layout.q], (Q[:, d - 1::d] * SCALE_Q).T])
        p = np.vstack([x0[layout.p], (PP[:, d - 1::d] * SCALE_P).T])
        rates = np.zeros_like(q)
        if self.damped:
            rates[1:] = -np.array([np.asarray(self.residual(qk, pk)).ravel()
                                   for qk, pk in zip(q[1:], p[1:])]) / self.plant.model.damping
        return np.hstack([q, rates, p])
