"""Optimal pressure trajectories that bring the arm to a target pose (issue 7).

Direct collocation (Radau IIA, commands held over each interval) on the implicit form of
the actuated arm (pamarm.plant.ActuatedArm): the accelerations are decision variables and
the Euler-Lagrange residual (Seed Eq. 6.24) a constraint, so IPOPT's exact Hessian never
meets M(q)^-1. Every variable is scaled (cm, dm/s, bar) and the point constraints are one
SX Function mapped over all collocation points.

Controls: "setpoint" (pressure set points through a first-order pressure loop; the
default, smooth and fast) or "valve" (valve commands, with spool and ISO 6358 valve flow).
Constraints: gauge pressure 0..621 kPa, commands within their range, ossicle bending
limits, PAM lengths within their free contraction at the top pressure, optional air-mass
budget. The end is an equilibrium (at rest, pressures held) at the target tip position,
optionally with a tip orientation, section bending angles and waypoints. Objectives:
"effort" (pressures or commands squared), "air" (supply mass) or "time" (free final time).
"""

import time
from dataclasses import dataclass, field, replace

import casadi as ca
import numpy as np
import pandas as pd
from scipy.interpolate import CubicSpline

from ..arm.description import PAMS_PER_SECTION
from ..arm.kinematics import bending_vector
from ..arm.statics import P_MAX_GAUGE, inverse_statics, static_balance
from ..errors import (InputError, NoSolutionError, require_bool, require_finite, require_integer,
                      require_positive)
from ..pam.identification import INTERRUPTED_STATUSES
from ..pam.metrics import free_length
from ..plant import ActuatedArm, StateLayout
from ..units import P_ATM
from .collocation import radau_scheme
from .derivatives import HESSIANS, assembled_hessian, assembled_jacobian, point_derivatives
from .quasistatic import QuasiStaticReach

OBJECTIVES = ("effort", "air", "time")
CONTROLS = ("setpoint", "valve")
GUESSES = ("quasi-static", "blend")
"""Initial guesses of a cold solve: the quasi-static plan (ReachProblem.plan_guess; set
points only) or the quasi-static blend (ReachProblem.blend_guess)."""

SCALE_Q, SCALE_QD, SCALE_P, SCALE_A, SCALE_FORCE = 1e-2, 1e-1, 1e5, 1.0, 1.0
"""Variable scales: q in cm, qd in dm/s, pressures in bar, accelerations in m/s^2, N."""

_IPOPT = {"ipopt.print_level": 0, "print_time": False, "ipopt.sb": "yes", "ipopt.tol": 1e-6,
          "ipopt.constr_viol_tol": 1e-8, "ipopt.acceptable_tol": 1e-5, "ipopt.max_iter": 300,
          "ipopt.mumps_pivtol": 1e-8}
"""tol 1e-6 on the scaled NLP error (the static Hessian converges linearly: 1e-8 cost a
dozen iterations more for nothing visible), constraints to 1e-8 (tip to 0.1 um); MUMPS
pivot tolerance 1e-8 (default 1e-6): fewer iterations at 50 intervals (docs/optimize.md)."""

_GUESS_SAMPLES = 9
"""Equilibria along the pressure blend that the initial guess interpolates."""

_WARM = {"ipopt.warm_start_init_point": "yes", "ipopt.mu_init": 1e-7,
         "ipopt.warm_start_bound_push": 1e-9, "ipopt.warm_start_mult_bound_push": 1e-9,
         "ipopt.warm_start_slack_bound_push": 1e-9}

PROGRESS_ITERATIONS = 10
"""IPOPT iterations between two calls of a ReachProblem's `progress` (a second or two of a
cold reach of the three-section arm)."""


def smooth_step(fraction):
    """(b, db/dt, d2b/dt2) of the quintic smooth step b = 10 t^3 - 15 t^4 + 6 t^5 on
    t in [0, 1]: zero rate and acceleration at both ends (the initial guesses' blend)."""
    rest = 1.0 - fraction
    return (fraction ** 3 * (10.0 - 15.0 * fraction + 6.0 * fraction ** 2),
            30.0 * (fraction * rest) ** 2, 60.0 * fraction * rest * (rest - fraction))


def quasi_static_path(plant, q0, start, statics):
    """q(b) along the pressure blend b in [0, 1] from the gauge pressures `start` (at the
    equilibrium q0) to the statics', as a cubic spline through equilibria (Newton, each
    from the previous one): the initial guesses of both reach formulations."""
    balance = static_balance(plant.model)
    end = statics.pressures
    fractions = np.linspace(0.0, 1.0, _GUESS_SAMPLES)
    poses = [np.asarray(q0, dtype=float)]
    for fraction in fractions[1:-1]:
        q, converged, _, _ = balance.solve(start + fraction * (end - start), plant.payload,
                                           poses[-1])
        poses.append(q if converged else poses[0] + fraction * (statics.q - poses[0]))
    poses.append(statics.q)
    return CubicSpline(fractions, np.array(poses), axis=0)


class _IterationCounter(ca.Callback):
    """IPOPT's iteration callback, called at iteration 0 and every PROGRESS_ITERATIONS
    iterations after: passes the iterations of the current solve to `progress(iterations)`.
    It receives the iterate (x, g, multipliers) but reads none of it."""

    def __init__(self, progress, n_x: int, n_g: int, n_p: int):
        ca.Callback.__init__(self)
        self.progress = progress
        self.restart()
        self._sizes = {"x": n_x, "lam_x": n_x, "g": n_g, "lam_g": n_g, "lam_p": n_p, "f": 1}
        self.construct("reach_progress", {})

    def get_n_in(self):
        return ca.nlpsol_n_out()

    def get_n_out(self):
        return 1

    def get_name_in(self, i):
        return ca.nlpsol_out(i)

    def get_name_out(self, i):
        return "stop"

    def get_sparsity_in(self, i):
        return ca.Sparsity.dense(self._sizes[ca.nlpsol_out(i)], 1)

    def restart(self) -> None:
        """Count a new solve from its iteration 0."""
        self.iterations = -PROGRESS_ITERATIONS

    def eval(self, arguments):
        self.iterations += PROGRESS_ITERATIONS
        self.progress(self.iterations)
        return [0]


def iteration_counter(progress, nlp: dict, options: dict):
    """The _IterationCounter that calls `progress` every PROGRESS_ITERATIONS IPOPT
    iterations of `nlp`, added to its solver `options`; None without progress."""
    if progress is None:
        return None
    counter = _IterationCounter(progress, nlp["x"].numel(), nlp["g"].numel(), nlp["p"].numel())
    options.update(iteration_callback=counter, iteration_callback_step=PROGRESS_ITERATIONS)
    return counter


def not_converged(trajectory, stats: dict, statics) -> NoSolutionError:
    """The error of a reach IPOPT did not solve although its static pose is reachable
    (`statics`, the inverse statics at the target): where it stopped and what to try."""
    target = trajectory.target
    return NoSolutionError(
        f"target tip={np.round(target.tip, 4).tolist()} m in {target.duration} s: "
        f"IPOPT stopped ({stats['return_status']}) after {trajectory.iterations} "
        f"iterations with the tip {1e3 * trajectory.tip_error:.3f} mm from the target; "
        f"the static pose is reachable (pressures "
        f"{np.round(statics.pressures / 1e3, 1).tolist()} kPa): try a longer duration")


def solve_nlp(problem, name: str, lbx, ubx, p, warm, cold_start, warm_options=_WARM):
    """One IPOPT solve of a reach NLP (a ReachProblem or QuasiStaticReach: its _nlp, _options,
    _n_equalities, _upper, solver, _warm_solver and _counter): equalities to zero, the other
    rows below _upper. Warm-started from `warm`'s solution and multipliers (a second solver
    with warm_options, built on first use), else from the guess cold_start().
    Returns (result, stats, seconds); a Ctrl-C inside IPOPT raises KeyboardInterrupt."""
    arguments = dict(lbx=lbx, ubx=ubx, p=p,
                     lbg=np.concatenate([np.zeros(problem._n_equalities),
                                         np.full(problem._upper.size, -np.inf)]),
                     ubg=np.concatenate([np.zeros(problem._n_equalities), problem._upper]))
    if warm is not None and warm.solution is not None:
        arguments.update(x0=warm.solution["x"], lam_x0=warm.solution["lam_x"],
                         lam_g0=warm.solution["lam_g"])
        if problem._warm_solver is None:
            problem._warm_solver = ca.nlpsol(f"{name}_warm", "ipopt", problem._nlp,
                                             dict(problem._options, **warm_options))
        solver = problem._warm_solver
    else:
        arguments["x0"] = cold_start()
        solver = problem.solver
    if problem._counter is not None:
        problem._counter.restart()
    started = time.perf_counter()
    result = solver(**arguments)
    seconds = time.perf_counter() - started
    stats = solver.stats()
    if stats["return_status"] in INTERRUPTED_STATUSES:
        raise KeyboardInterrupt
    return result, stats, seconds


@dataclass(frozen=True)
class ReachTarget:
    """What the arm must reach at the final time.

    tip: tip position (m, base frame); duration (s): the final time, or its first guess
    when the objective is "time"; tip_axis: optional unit vector for the tip's z axis;
    angles: optional (theta, phi) arrays per section (rad); waypoints: optional sequence
    of (time s, tip position m) the tip passes through.
    """

    tip: tuple
    duration: float = 2.0
    tip_axis: tuple | None = None
    angles: tuple | None = None
    waypoints: tuple = ()

    def __post_init__(self):
        if len(self.tip) != 3:
            raise InputError("tip", self.tip, "3 coordinates in m")
        object.__setattr__(self, "tip", tuple(require_finite(f"tip[{k}]", v)
                                              for k, v in enumerate(self.tip)))
        object.__setattr__(self, "duration", require_positive("duration", self.duration))
        if self.tip_axis is not None:
            axis = np.array([require_finite(f"tip_axis[{k}]", v)
                             for k, v in enumerate(self.tip_axis)])
            if axis.size != 3 or np.linalg.norm(axis) == 0.0:
                raise InputError("tip_axis", self.tip_axis, "a non-zero 3-vector")
            object.__setattr__(self, "tip_axis", tuple(axis / np.linalg.norm(axis)))
        for k, (when, where) in enumerate(self.waypoints):
            if not 0.0 < require_finite(f"waypoints[{k}].time", when) < self.duration:
                raise InputError(f"waypoints[{k}].time", when,
                                 f"a time in (0, {self.duration}) s")
            if len(where) != 3:
                raise InputError(f"waypoints[{k}].tip", where, "3 coordinates in m")


def tip_reach_start(target, x0, plant: ActuatedArm, formulation: str) -> np.ndarray:
    """The start state [q; qd; p] of a reach in a formulation that plans tip targets only
    (quasi-static, equilibrium): x0, or the plant hanging at rest at zero gauge pressure,
    checked in size; the target checked to be a ReachTarget without tip axis, section
    angles or waypoints."""
    if not isinstance(target, ReachTarget):
        raise InputError("target", target, "a ReachTarget")
    for name in ("tip_axis", "angles"):
        if getattr(target, name) is not None:
            raise InputError(f"target.{name}", getattr(target, name),
                             f"None: the {formulation} formulation plans tip targets only")
    if target.waypoints:
        raise InputError("target.waypoints", target.waypoints,
                         f"no waypoints: the {formulation} formulation plans tip targets only")
    layout = plant.setpoint_layout
    x0 = plant.hanging_state()[:layout.size] if x0 is None else np.asarray(x0, dtype=float)
    if x0.size != layout.size:
        raise InputError("x0", x0.size, f"{layout.size} states [q; qd; p]")
    return x0


@dataclass
class OptimalTrajectory:
    """A solved reach: node times, states x (plant layout), commands held per interval."""

    time: np.ndarray
    states: np.ndarray
    commands: np.ndarray
    tip: np.ndarray
    target: ReachTarget
    controls: str
    objective: str
    success: bool
    iterations: int
    solve_seconds: float
    air_mass: float
    statics: object = field(repr=False, default=None)
    solution: dict = field(repr=False, default=None)

    @property
    def layout(self) -> StateLayout:
        """The layout of the states: [q; qd; p; s] with valve commands, [q; qd; p] with set points."""
        return StateLayout(self.commands.shape[1], spool=self.controls == "valve")

    @property
    def tip_error(self) -> float:
        """Distance (m) of the final tip from the target."""
        return float(np.linalg.norm(self.tip[-1] - np.asarray(self.target.tip)))

    def command_name(self, k: int) -> str:
        """Column name of command k: a valve command or a gauge pressure set point."""
        return f"valve[{k + 1}].u" if self.controls == "valve" else f"pam[{k + 1}].p_set"

    def to_frame(self) -> pd.DataFrame:
        """Nodes as rows: time, commands (held from the node on; set points as gauge Pa),
        chamber gauge pressures, PAM length changes, tip position; units in attrs."""
        n, layout = self.commands.shape[1], self.layout
        commands = np.vstack([self.commands, self.commands[-1:]])
        if self.controls == "setpoint":
            commands = commands - P_ATM
        columns, units = {"time": self.time}, {"time": "s"}

        def add(name, values, unit):
            columns[name], units[name] = values, unit

        for k in range(n):
            add(self.command_name(k), commands[:, k], "1" if self.controls == "valve" else "Pa")
        gauge, lengths = self.states[:, layout.p] - P_ATM, self.states[:, layout.q]
        for k in range(n):
            add(f"pam[{k + 1}].p_gauge", gauge[:, k], "Pa")
        for k in range(n):
            add(f"q[{k + 1}]", lengths[:, k], "m")
        for axis, values in zip("xyz", self.tip.T):
            add(f"tip.{axis}", values, "m")
        frame = pd.DataFrame(columns)
        frame.attrs["units"] = units
        return frame


class ReachProblem:
    """The collocation NLP of one actuated arm, built once and solved for many targets.

    intervals: control intervals; degree: Radau points per interval; controls: one of
    CONTROLS; objective: one of OBJECTIVES; air_budget: optional supply-air bound (kg);
    with_orientation / with_angles / waypoints: which target parts the NLP carries;
    hessian: "static" (the residual's inertial curvature dropped), "coupled" (only its
    curvature in q alone and across q and qd dropped), "exact" (see
    pamarm.optimize.derivatives) or "limited-memory" (IPOPT's L-BFGS); compiled: the point
    derivatives as C (gcc, cached in the user cache, pamarm.resources) instead of CasADi's VM;
    guess: the cold start, one of GUESSES (default: "quasi-static" with set points, "blend"
    with valve commands); progress: optional callable(iterations), called every PROGRESS_ITERATIONS IPOPT
    iterations of a solve (a command's progress line).
    """

    def __init__(self, plant: ActuatedArm, intervals: int = 50, degree: int = 2, *,
                 controls: str = "setpoint", objective: str = "effort",
                 air_budget: float | None = None, with_orientation: bool = False,
                 with_angles: bool = False, waypoints: int = 0, hessian: str = "static",
                 compiled: bool = True, guess: str | None = None, progress=None):
        if not isinstance(plant, ActuatedArm):
            raise InputError("plant", type(plant).__name__, "an ActuatedArm")
        if controls not in CONTROLS:
            raise InputError("controls", controls, f"one of {CONTROLS}")
        if guess is None:
            guess = "quasi-static" if controls == "setpoint" else "blend"
        if guess not in (GUESSES if controls == "setpoint" else ("blend",)):
            raise InputError("guess", guess, f"one of {GUESSES} with set points, "
                                             f"'blend' with valve commands")
        if objective not in OBJECTIVES:
            raise InputError("objective", objective, f"one of {OBJECTIVES}")
        for name, value, low in (("intervals", intervals, 2), ("degree", degree, 1),
                                 ("waypoints", waypoints, 0)):
            require_integer(name, value, low)
        if hessian not in HESSIANS + ("limited-memory",):
            raise InputError("hessian", hessian, f"one of {HESSIANS + ('limited-memory',)}")
        self.compiled = require_bool("compiled", compiled)
        self.air_budget = None if air_budget is None else require_positive("air_budget",
                                                                           air_budget)
        self.plant, self.n = plant, plant.n
        self.layout = plant.layout if controls == "valve" else plant.setpoint_layout
        self.intervals, self.degree = intervals, degree
        self.controls, self.objective, self.hessian = controls, objective, hessian
        self.guess = guess
        self.with_orientation, self.with_angles, self.n_waypoints = \
            with_orientation, with_angles, waypoints
        self.scales = self._scales()
        self.progress = progress
        self._continued_from = 0
        self._build()

    # --- formulation ---------------------------------------------------------------------

    def _scales(self) -> np.ndarray:
        n = self.n
        parts = [np.full(n, SCALE_Q), np.full(n, SCALE_QD), np.full(n, SCALE_P)]
        if self.controls == "valve":
            parts.append(np.ones(n))
        return np.concatenate(parts)

    def _command_scale(self) -> float:
        return SCALE_P if self.controls == "setpoint" else 1.0

    def _point_function(self) -> ca.Function:
        """Scaled state rates and supply flow at a point (the residual is in `derivatives`)."""
        n = self.n
        z = ca.SX.sym("z", self.scales.size)
        a = ca.SX.sym("a", n)
        v = ca.SX.sym("v", n)
        dynamics = self.plant.implicit if self.controls == "valve" else self.plant.setpoint_implicit
        xdot, _, drawn = dynamics(ca.DM(self.scales) * z, SCALE_A * a,
                                  self._command_scale() * v)
        return ca.Function("point", [z, a, v], [xdot / ca.DM(self.scales), drawn],
                           ["z", "a", "v"], ["zdot", "supply_flow"], {"cse": True})

    def _pose_function(self) -> ca.Function:
        """Tip position, tip z axis and bending vectors (bx, by per section) of a scaled state."""
        model = self.plant.model
        z = ca.SX.sym("z", self.scales.size)
        q = SCALE_Q * z[self.layout.q]
        bending = []
        for i, section in enumerate(model.description.sections):
            pams = [q[PAMS_PER_SECTION * i + j] for j in range(PAMS_PER_SECTION)]
            _, bx, by = bending_vector(pams, section.radius, section.pam_angles)
            bending += [bx, by]
        return ca.Function("pose", [z], [model.tip_position(q), model.tip_rotation(q)[:, 2],
                                         ca.vertcat(*bending)], ["z"], ["tip", "axis", "bending"])

    def _effort(self, U):
        """Sum over the commands of their squares (set points as gauge pressure in bar)."""
        if self.controls == "setpoint":
            return ca.sum1((U - P_ATM / SCALE_P) ** 2)
        return ca.sum1(U ** 2)

    def _held(self, final, command):
        """End conditions that hold the pressures: closed valves, or set point = pressure."""
        if self.controls == "valve":
            return final[self.layout.s]
        return final[self.layout.p] - command

    def _build(self):
        n, d, N = self.n, self.degree, self.intervals
        _, derivative, weights = radau_scheme(d)
        K = N * d
        point = self._point_function().map(K)
        self.derivatives = point_derivatives(
            self.plant.model, self.scales, SCALE_A, SCALE_FORCE,
            "exact" if self.hessian == "limited-memory" else self.hessian, self.compiled)
        pose = self._pose_function()
        n_sections = self.plant.model.description.n_sections
        Z = ca.MX.sym("Z", self.scales.size, N + 1)       # node states
        ZI = ca.MX.sym("ZI", self.scales.size, N * (d - 1))   # interior collocation states
        AC = ca.MX.sym("AC", n, N * d)                    # accelerations
        U = ca.MX.sym("U", n, N)                          # commands
        T = ca.MX.sym("T")
        target, axis_target = ca.MX.sym("target", 3), ca.MX.sym("axis_target", 3)
        angle_target = ca.MX.sym("angle_target", 2 * n_sections)
        waypoint_tips = ca.MX.sym("waypoint_tips", 3, self.n_waypoints)
        waypoint_weights = ca.MX.sym("waypoint_weights", N + 1, self.n_waypoints)
        h = T / N
        ZC = self._collocation_states(Z, ZI)

        zdot, drawn = point(ZC, AC, ca.reshape(ca.repmat(U, d, 1), n, N * d))
        W = ca.vertcat(ZC[:self.plant.setpoint_layout.size, :], AC)   # w = [q; qd; p; a]
        residual = self.derivatives.residual.map(K)(W)
        collocation = []
        for j in range(d):
            slope = derivative[j, 0] * Z[:, :N]
            for r in range(d):
                slope = slope + derivative[j, r + 1] * ZC[:, r::d]
            collocation.append(slope - h * zdot[:, j::d])
        final = Z[:, N]
        tip, axis, bending = pose(final)
        equalities = [ca.vec(ca.vertcat(*collocation)), ca.MX.zeros(n * K),
                      10.0 * (tip - target),                   # in dm
                      final[self.layout.qd], AC[:, -1], self._held(final, U[:, -1])]
        if self.with_orientation:
            equalities.append(axis - axis_target)
        if self.with_angles:
            equalities.append(bending - angle_target)
        if self.n_waypoints:
            node_tips = pose.map(N + 1)(Z)[0]
            equalities.append(ca.vec(10.0 * (ca.mtimes(node_tips, waypoint_weights)
                                             - waypoint_tips)))
        air = h * ca.sum2(ca.mtimes(ca.DM(np.tile(weights, N)).T, drawn.T))
        inequalities, limits = [], []
        node_bending = pose.map(N + 1)(Z)[2]
        for i, section in enumerate(self.plant.model.description.sections):
            if section.ossicles:
                squared = node_bending[2 * i, :] ** 2 + node_bending[2 * i + 1, :] ** 2
                inequalities.append(squared.T)
                limits.append(np.full(N + 1, section.ossicle_limit_angle ** 2))
        if self.air_budget is not None:
            inequalities.append(1e3 * air)
            limits.append([1e3 * self.air_budget])
        self._n_equalities = sum(e.numel() for e in equalities)
        residual_row = equalities[0].numel()
        self._upper = np.concatenate(limits) if limits else np.zeros(0)

        effort = h * ca.sum2(self._effort(U)) / T
        smooth = 1e-3 * ca.sumsqr(U[:, 1:] - U[:, :-1])
        objective = {"effort": effort + smooth, "air": 1e3 * air + 1e-3 * effort + smooth,
                     "time": T + 1e-2 * effort + smooth}[self.objective]
        variables = [ca.vec(Z), ca.vec(ZI), ca.vec(AC), ca.vec(U)]
        parameters = [target, axis_target, angle_target, ca.vec(waypoint_tips),
                      ca.vec(waypoint_weights)]
        (variables if self.objective == "time" else parameters).append(T)
        self._variable_shapes = [Z.shape, ZI.shape, AC.shape, U.shape]
        x, p = ca.vertcat(*variables), ca.vertcat(*parameters)
        g_other = ca.vertcat(*equalities, *inequalities)
        g = g_other + ca.vertcat(ca.MX(residual_row, 1), ca.vec(residual),
                                 ca.MX(g_other.numel() - residual_row - n * K, 1))
        self._nlp = {"x": x, "p": p, "f": objective, "g": g}
        self._options = dict(_IPOPT, jac_g=assembled_jacobian(
            "reach", self.derivatives, self.n, K, x, p, g, g_other, W, residual_row,
            self._point_column))
        self._counter = iteration_counter(
            None if self.progress is None else
            (lambda iterations: self.progress(self._continued_from + iterations)),
            self._nlp, self._options)
        if self.hessian == "limited-memory":
            self._options["ipopt.hessian_approximation"] = "limited-memory"
        else:
            self._options["hess_lag"] = assembled_hessian(
                "reach", self.derivatives, self.n, K, x, p, objective, g_other, W,
                residual_row, self._point_column)
        self.solver = ca.nlpsol("reach", "ipopt", self._nlp, self._options)
        self._warm_solver = None
        self._coupled = None
        self._planner = None if self.guess == "blend" else QuasiStaticReach(
            self.plant, self.intervals, self.degree, compiled=self.compiled)
        self.air = ca.Function("air", [self._nlp["x"], self._nlp["p"]], [air])

    def _collocation_states(self, Z, ZI):
        """All collocation states, interval by interval: the interior ones, then the next
        node (Radau IIA ends on the interval's end, so no continuity constraint is needed)."""
        size, N, d = self.scales.size, self.intervals, self.degree
        if d == 1:
            return Z[:, 1:]
        return ca.reshape(ca.vertcat(ca.reshape(ZI, size * (d - 1), N), Z[:, 1:]), size, N * d)

    def _point_column(self, k, local):
        """NLP index of entry `local` of point k's w = [q; qd; p of its collocation state
        (the set-point layout, also in the valve form); AC column k]; the last point of
        interval i is node i + 1."""
        n, size, N, d = self.n, self.scales.size, self.intervals, self.degree
        states = self.plant.setpoint_layout.size
        interval, j = divmod(k, d)
        zi_offset = size * (N + 1)
        local = np.asarray(local)
        state = (interval + 1) * size if j == d - 1 else \
            zi_offset + (interval * (d - 1) + j) * size
        return np.where(local < states, state + local,
                        zi_offset + size * N * (d - 1) + k * n + (local - states))

    # --- bounds, guesses, results ---------------------------------------------------------

    def _node_bounds(self):
        """Scaled bounds of a state: q within the braid range and above the free length at
        621 kPa; gauge pressure 0..621 kPa; spool within [-1, 1]."""
        model = self.plant.model
        lower_q, upper_q = (np.array(b, dtype=float) for b in static_balance(model).q_bounds)
        free = np.array([free_length(pam, P_MAX_GAUGE) - s.rest_length
                         for s, pam in zip(model.description.sections, model.pams)
                         for _ in range(PAMS_PER_SECTION)])
        n = self.n
        lower = [np.maximum(lower_q, free), np.full(n, -np.inf), np.full(n, P_ATM)]
        upper = [upper_q, np.full(n, np.inf), np.full(n, P_ATM + P_MAX_GAUGE)]
        if self.controls == "valve":
            lower.append(-np.ones(n))
            upper.append(np.ones(n))
        return np.concatenate(lower) / self.scales, np.concatenate(upper) / self.scales

    def _command_bounds(self):
        """Scaled bounds (n, 1) of a command: the spool within [-1, 1], or a set point from
        its PAM's dead band (ActuatedArm.pressure_floor: below it a set point moves the arm
        only through the bladder law) to 621 kPa gauge."""
        n = self.n
        if self.controls == "valve":
            return -np.ones((n, 1)), np.ones((n, 1))
        low = (P_ATM + self.plant.pressure_floor) / SCALE_P
        return low[:, None], np.full((n, 1), (P_ATM + P_MAX_GAUGE) / SCALE_P)

    def _pack(self, Z, ZC, AC, U, T):
        """The NLP vector; of the collocation states ZC only the interior ones are variables."""
        interior = np.delete(ZC, np.s_[self.degree - 1::self.degree], axis=1)
        parts = [np.ravel(part, order="F") for part in (Z, interior, AC, U)]
        if self.objective == "time":
            parts.append([T])
        return np.concatenate(parts)

    def _unpack(self, x):
        parts, offset = [], 0
        for rows, cols in self._variable_shapes:
            parts.append(np.asarray(x[offset:offset + rows * cols]).reshape((rows, cols),
                                                                            order="F"))
            offset += rows * cols
        return (*parts, float(x[offset]) if self.objective == "time" else None)

    def _final_state(self, statics) -> np.ndarray:
        n = self.n
        parts = [statics.q, np.zeros(n), statics.pressures + P_ATM]
        if self.controls == "valve":
            parts.append(np.zeros(n))
        return np.concatenate(parts)

    def blend_guess(self, x0, statics, duration):
        """A quasi-static blend (the valve form's initial guess, and the set-point form's when
        the quasi-static plan fails): pressures blended from x0's to the inverse statics' by a
        smooth step b(t) (zero rate and acceleration at both ends), q(t) the equilibrium at
        those pressures, qd and accelerations its time derivatives; set points that make the
        pressure loop follow (closed valves)."""
        n, d, N, layout = self.n, self.degree, self.intervals, self.layout
        tau = radau_scheme(d)[0]
        x_end = self._final_state(statics)
        path = quasi_static_path(self.plant, x0[layout.q], x0[layout.p] - P_ATM, statics)
        slope, curvature = path.derivative(1), path.derivative(2)

        def at(fraction):
            """(state, accelerations) at time fraction * duration."""
            blend, rate, rate_of_rate = smooth_step(fraction)
            rate, rate_of_rate = rate / duration, rate_of_rate / duration ** 2
            state = x0 + blend * (x_end - x0)
            state[layout.q] = path(blend)
            state[layout.qd] = slope(blend) * rate
            acceleration = curvature(blend) * rate ** 2 + slope(blend) * rate_of_rate
            if self.controls == "valve":
                state[layout.s] = 0.0
            return state / self.scales, acceleration / SCALE_A

        Z = np.column_stack([at(k / N)[0] for k in range(N + 1)])
        points = [at((k + tau[j]) / N) for k in range(N) for j in range(1, d + 1)]
        ZC = np.column_stack([z for z, _ in points])
        AC = np.column_stack([a for _, a in points])
        if self.controls == "setpoint":
            pressures = Z[layout.p]
            middle = 0.5 * (pressures[:, :-1] + pressures[:, 1:])
            rate = (pressures[:, 1:] - pressures[:, :-1]) / (duration / N)
            low, high = self._command_bounds()
            U = np.clip(middle + self.plant.pressure_time_constant * rate, low, high)
        else:
            U = np.zeros((n, N))
        return Z, ZC, AC, U, duration

    def plan_guess(self, planner, plan):
        """The set-point form's initial guess from the quasi-static plan `plan` of
        `planner` (a QuasiStaticReach of the same intervals and degree): its q and p at
        every Radau point, qd and accelerations the derivatives of a cubic spline through
        its q (at rest at both ends), its set points. The plan is effort-optimal on the slow
        mechanics, so only the inertial part of the Euler-Lagrange residual (Seed Eq. 6.24)
        is left to correct: from it IPOPT converges where the blend of blend_guess leaves
        it wandering through restoration phases (docs/design/optimize.md, Sixth pass)."""
        times, q, p = planner.point_values(plan)
        spline = CubicSpline(times, q, axis=0, bc_type="clamped")
        velocity, acceleration = spline(times, 1), spline(times, 2)
        velocity[-1] = acceleration[-1] = 0.0
        states = np.hstack([q, velocity, p]) / self.scales
        d = self.degree
        Z = np.column_stack([states[0], *states[d::d]])
        return (Z, states[1:].T, acceleration[1:].T / SCALE_A, plan.commands.T / SCALE_P,
                plan.time[-1])

    def _quasi_static_plan(self, target, x0):
        """The quasi-static plan of the target's tip and duration from x0; None when it does
        not converge."""
        try:
            return self._planner.solve(ReachTarget(target.tip, target.duration), x0)
        except NoSolutionError:
            return None

    def _cold_start(self, x0, statics, target, guess):
        """(the packed initial guess of a cold solve, the seconds of its quasi-static plan):
        with guess "quasi-static" from the quasi-static plan (plan_guess), with "blend", and
        when that plan does not converge, from the blend (blend_guess)."""
        plan = None if guess == "blend" else self._quasi_static_plan(target, x0)
        if plan is None:
            return self._pack(*self.blend_guess(x0, statics, target.duration)), 0.0
        return self._pack(*self.plan_guess(self._planner, plan)), plan.solve_seconds

    def _parameters(self, target):
        n_sections = self.plant.model.description.n_sections
        axis = np.zeros(3) if target.tip_axis is None else np.asarray(target.tip_axis)
        angles = np.zeros(2 * n_sections)
        if target.angles is not None:
            theta, phi = (np.asarray(a, dtype=float) for a in target.angles)
            angles = np.ravel(np.column_stack([theta * np.cos(phi), theta * np.sin(phi)]))
        weights = np.zeros((self.intervals + 1, self.n_waypoints))
        for w, (when, _) in enumerate(target.waypoints):
            position = when / target.duration * self.intervals
            k = min(int(position), self.intervals - 1)
            weights[k, w], weights[k + 1, w] = k + 1 - position, position - k
        parts = [np.asarray(target.tip), axis, angles,
                 np.ravel([where for _, where in target.waypoints]), np.ravel(weights, order="F")]
        if self.objective != "time":
            parts.append([target.duration])
        return np.concatenate(parts)

    def _continuation(self) -> "ReachProblem":
        """This NLP with the coupled Hessian, built on first use: it finishes a static cold
        solve that crawls (docs/optimize.md: the "up" reach, 300 static iterations, then the
        coupled ones)."""
        if self._coupled is None:
            self._coupled = ReachProblem(
                self.plant, self.intervals, self.degree, controls=self.controls,
                objective=self.objective, air_budget=self.air_budget,
                with_orientation=self.with_orientation, with_angles=self.with_angles,
                waypoints=self.n_waypoints, hessian="coupled", compiled=self.compiled,
                guess="blend",
                progress=None if self.progress is None else
                (lambda iterations: self.progress(self._continued_from + iterations)))
        return self._coupled

    def solve(self, target: ReachTarget, x0=None, warm=None) -> OptimalTrajectory:
        """Solve for a target from x0 (default: hanging at rest, zero gauge pressure).

        warm: a previous OptimalTrajectory of this problem; its primal and dual solution
        start IPOPT with a small barrier parameter, so a nearby target takes few iterations.
        A cold solve starts from the problem's guess (GUESSES); one with the static Hessian
        that reaches IPOPT's iteration limit continues from its last iterate with the
        coupled Hessian, and if that fails too, the quasi-static plan's solve starts again
        from the blend (iterations and seconds are the sums, and `progress` counts on).
        Raises NoSolutionError, with the nearest reachable pose, for an unreachable target
        or a reach no start converges on, and KeyboardInterrupt again when Ctrl-C stopped
        IPOPT (CasADi catches it inside).
        """
        if not isinstance(target, ReachTarget):
            raise InputError("target", target, "a ReachTarget")
        if len(target.waypoints) != self.n_waypoints:
            raise InputError("target.waypoints", len(target.waypoints),
                             f"{self.n_waypoints} waypoints, as the problem was built")
        if x0 is None:
            x0 = self.plant.hanging_state()[:self.layout.size]      # set points: no spools
        x0 = np.asarray(x0, dtype=float)
        if x0.size != self.scales.size:
            raise InputError("x0", x0.size, f"{self.scales.size} states")
        statics = inverse_statics(self.plant.model, tip=target.tip, payload=self.plant.payload,
                                  pressure_min=self.plant.pressure_floor)
        self._continued_from = 0                     # `progress` counts this solve's starts
        if warm is not None and warm.solution is not None:
            trajectory, stats = self._solve_from(target, x0, statics, warm=warm)
            if not trajectory.success:
                raise not_converged(trajectory, stats, statics)
            return trajectory
        guesses = ("quasi-static", "blend") if self.guess == "quasi-static" else ("blend",)
        iterations, seconds = 0, 0.0
        for guess in guesses:
            start, planned = self._cold_start(x0, statics, target, guess)
            trajectory, stats = self._solve_from(target, x0, statics, start=start)
            if (not trajectory.success and self.hessian == "static"
                    and stats["return_status"] == "Maximum_Iterations_Exceeded"):
                self._continued_from = iterations + trajectory.iterations
                continuation = self._continuation()
                continued, stats = continuation._solve_from(target, x0, statics,
                                                            warm=trajectory)
                trajectory = replace(
                    continued, iterations=trajectory.iterations + continued.iterations,
                    solve_seconds=trajectory.solve_seconds + continued.solve_seconds)
            iterations += trajectory.iterations
            seconds += trajectory.solve_seconds + planned
            self._continued_from = iterations
            if trajectory.success:
                break
        trajectory = replace(trajectory, iterations=iterations, solve_seconds=seconds)
        if not trajectory.success:
            raise not_converged(trajectory, stats, statics)
        return trajectory

    def _solve_from(self, target, x0, statics, start=None, warm=None):
        """(OptimalTrajectory, IPOPT's stats) of one IPOPT call from the packed start or
        from `warm`'s solution (ReachProblem.solve has checked the arguments)."""
        plant, n, N, d = self.plant, self.n, self.intervals, self.degree
        lower, upper = self._node_bounds()
        lbZ, ubZ = np.tile(lower[:, None], (1, N + 1)), np.tile(upper[:, None], (1, N + 1))
        lbZ[:, 0] = ubZ[:, 0] = x0 / self.scales
        u_low, u_high = self._command_bounds()
        lbx = self._pack(lbZ, np.tile(lower[:, None], (1, N * d)), np.full((n, N * d), -np.inf),
                         np.broadcast_to(u_low, (n, N)), 0.2 * target.duration)
        ubx = self._pack(ubZ, np.tile(upper[:, None], (1, N * d)), np.full((n, N * d), np.inf),
                         np.broadcast_to(u_high, (n, N)), 5.0 * target.duration)
        p = self._parameters(target)
        result, stats, seconds = solve_nlp(self, "reach", lbx, ubx, p, warm, lambda: start)
        Z, _, _, U, T = self._unpack(np.asarray(result["x"]).ravel())
        states = (Z * self.scales[:, None]).T
        tips = np.array([np.asarray(plant.model.tip_position(x[self.layout.q])).ravel()
                         for x in states])
        trajectory = OptimalTrajectory(
            time=np.linspace(0.0, T if T is not None else target.duration, N + 1),
            states=states, commands=(U * self._command_scale()).T, tip=tips, target=target,
            controls=self.controls, objective=self.objective, success=bool(stats["success"]),
            iterations=int(stats["iter_count"]), solve_seconds=seconds,
            air_mass=float(self.air(result["x"], p)), statics=statics,
            solution={k: np.asarray(result[k]).ravel() for k in ("x", "lam_x", "lam_g")})
        return trajectory, stats
