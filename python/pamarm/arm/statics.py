"""Statics of the arm: equilibrium pose from pressures, and pressures for a target pose.

The static balance is the gradient of the arm's potential (gravity, payload and ossicles,
ArmModel.potential) equal to the PAM generalized forces: dV/dq (q) = Q(q, P) with
Q = -F(L0 + q, P) (Seed Eqs. 5.21-5.22, 6.24 at rest; sign convention of
docs/architecture.md). Its Jacobian is the Hessian of the total potential, PAM stored energy
included (d2V/dq2 - dQ/dq); an equilibrium is stable when that Hessian is positive definite.

Forward statics: damped Newton with continuation in pressure from the hanging pose.
Inverse statics: (a) the seed's single-active-PAM procedure (Secs. 5.3-5.4: inactive PAM
lengths unchanged, active length from Eq. 6.4, Eq. 2.4 solved for pressure) and (b) a
minimum-total-pressure problem with gauge bounds 0..621 kPa solved by IPOPT; the
proximal-section correction of Fig. 6.5 as an option on the result.
"""

import weakref
from dataclasses import dataclass, field, replace

import casadi as ca
import numpy as np

from ..errors import InputError, NoSolutionError, require_finite, require_nonnegative
from ..pam.force_balance import DEADBAND_WIDTH
from .description import PAMS_PER_SECTION
from .kinematics import bending_vector, chain, pam_length_changes, payload_position

P_MAX_GAUGE = 621.0e3
"""Highest gauge pressure (Pa) of the seed's tests, 90 psi (Secs. 2.2, 4.3)."""

_TOLERANCE = 1e-11
"""Newton stops when |dV/dq - Q| (N) falls below this times (1 + typical force)."""

_MAX_ITERATIONS = 60

_MAX_HALVINGS = 12
"""Continuation step halvings before a pressure ramp gives up."""


@dataclass
class StaticSolution:
    """An equilibrium of the arm: coordinates, pressures and what they mean.

    q: PAM length changes (m); pressures: gauge (Pa); payload (kg); converged: residual
    below tolerance; residual (N, max-norm); stable: Hessian of the total potential positive
    definite; min_stiffness: its smallest eigenvalue (N/m); theta, phi (rad), h (m) per
    section; tip: tip position (m).
    """

    q: np.ndarray
    pressures: np.ndarray
    payload: float
    converged: bool
    residual: float
    stable: bool
    min_stiffness: float
    iterations: int
    theta: np.ndarray = field(default=None)
    phi: np.ndarray = field(default=None)
    h: np.ndarray = field(default=None)
    tip: np.ndarray = field(default=None)
    multipliers: tuple = field(default=None, repr=False)
    """The inverse statics' IPOPT multipliers (lam_x, lam_g), its warm start."""


class StaticBalance:
    """The CasADi functions of one ArmModel's static balance, built once and cached."""

    def __init__(self, model):
        self.model = model
        self.description = model.description
        n = model.n_q
        q, P, m = ca.SX.sym("q", n), ca.SX.sym("P", n), ca.SX.sym("m")
        potential = model.potential(q, m)
        tension = model.pam_forces(q, P)
        residual = ca.gradient(potential, q) + tension      # dV/dq - Q with Q = -F
        self.residual = ca.Function("static_residual", [q, P, m], [residual])
        self.balance = ca.Function("static_balance", [q, P, m],
                                   [residual, ca.jacobian(residual, q)])
        self.n_q = n
        self.n_sections = n // PAMS_PER_SECTION
        self.q_bounds = self._q_bounds()
        typical = max(1.0, float(np.max(np.abs(self._evaluate_residual(
            np.zeros(n), np.full(n, P_MAX_GAUGE), 0.0)))))
        self.tolerance = _TOLERANCE * typical
        self._native = None

    def _q_bounds(self):
        """Length changes that keep every PAM inside its braid's geometric range.

        From 60 % of the rest length (far beyond any free contraction) to 98 % of the length
        where the bladder bore closes (pamarm.pam.geometry.length_limits).
        """
        from ..pam.geometry import length_limits
        from ..pam.presets import load_preset
        lower, upper = [], []
        for section in self.description.sections:
            L_min, L_max = length_limits(load_preset(section.pam_preset))
            lower += [max(0.6 * section.rest_length, 1.02 * L_min) - section.rest_length] \
                * PAMS_PER_SECTION
            upper += [0.98 * L_max - section.rest_length] * PAMS_PER_SECTION
        return np.array(lower), np.array(upper)

    def _evaluate_residual(self, q, P, m):
        return np.asarray(self.residual(q, P, m)).ravel()

    def compile(self) -> "StaticBalance":
        """Evaluate the residual and its Jacobian from their generated C from now on
        (pamarm.native, compiled once and cached by content): several times faster than
        CasADi's virtual machine called from Python, for the many Newton solves of a
        planned path (pamarm.optimize.equilibrium)."""
        if self._native is None:
            from ..native import NativeFunction

            q, P, m = ca.SX.sym("q", self.n_q), ca.SX.sym("P", self.n_q), ca.SX.sym("m")
            r, K = self.balance(q, P, m)
            self._native = NativeFunction(ca.Function("static_balance_dense", [q, P, m],
                                                      [ca.densify(r), ca.densify(K)]), "statics")
        return self

    def evaluate(self, q, P, m):
        """(residual, Jacobian) as numpy arrays."""
        if self._native is not None:
            r, K = self._native(q, P, m)
            return r.ravel(), K
        r, K = self.balance(q, P, m)
        return np.asarray(r).ravel(), np.asarray(K)

    def solve(self, P, m, q0, max_iterations=_MAX_ITERATIONS):
        """Damped Newton from q0; returns (q, converged, iterations, residual max-norm)."""
        lower, upper = self.q_bounds
        q = np.clip(np.asarray(q0, dtype=float), lower, upper)
        r, K = self.evaluate(q, P, m)
        norm = np.max(np.abs(r))
        for iteration in range(max_iterations):
            if norm <= self.tolerance:
                return q, True, iteration, norm
            try:
                step = np.linalg.solve(K, -r)
            except np.linalg.LinAlgError:
                step = np.linalg.lstsq(K, -r, rcond=None)[0]
            if not np.all(np.isfinite(step)):
                break
            t = _step_to_bounds(q, step, lower, upper)
            while t > 1e-6:
                trial = q + t * step
                r_trial, K_trial = self.evaluate(trial, P, m)
                norm_trial = np.max(np.abs(r_trial))
                if np.isfinite(norm_trial) and norm_trial < (1.0 - 1e-4 * t) * norm:
                    break
                t *= 0.5
            else:
                break
            q, r, K, norm = trial, r_trial, K_trial, norm_trial
        return q, bool(norm <= self.tolerance), max_iterations, norm

    def solution(self, q, P, m, converged, iterations, residual) -> StaticSolution:
        """Package an equilibrium with its stability and pose."""
        _, K = self.evaluate(q, P, m)
        eigenvalues = np.linalg.eigvalsh(0.5 * (K + K.T))
        angles = np.asarray(self.model.section_angles(q)).ravel()
        N = self.n_sections
        h = np.asarray(self.model.section_lengths(q)).ravel()
        return StaticSolution(
            q=np.array(q), pressures=np.array(P, dtype=float), payload=float(m),
            converged=bool(converged), residual=float(residual),
            stable=bool(eigenvalues[0] > 0.0), min_stiffness=float(eigenvalues[0]),
            iterations=int(iterations), theta=angles[:N], phi=angles[N:2 * N], h=h,
            tip=np.asarray(self.model.tip_position(q)).ravel())


def _step_to_bounds(q, step, lower, upper):
    """Largest t <= 1 keeping q + t step strictly inside [lower, upper] (fraction to boundary)."""
    t = 1.0
    for qi, si, lo, hi in zip(q, step, lower, upper):
        if si > 0.0:
            t = min(t, 0.99 * (hi - qi) / si)
        elif si < 0.0:
            t = min(t, 0.99 * (lo - qi) / si)
    return max(t, 0.0)


_BALANCES = weakref.WeakKeyDictionary()


def static_balance(model) -> StaticBalance:
    """The cached StaticBalance of a model (built on first use)."""
    balance = _BALANCES.get(model)
    if balance is None:
        balance = _BALANCES[model] = StaticBalance(model)
    return balance


def check_pressures(pressures, n_q: int) -> np.ndarray:
    """Gauge pressures as a float array of length n_q, each finite and in 0..621 kPa."""
    values = np.atleast_1d(np.asarray(pressures, dtype=object)).ravel()
    if values.size != n_q:
        raise InputError("pressures", list(values), f"{n_q} gauge pressures (3 per section)")
    checked = np.empty(n_q)
    for j, value in enumerate(values):
        checked[j] = require_finite(f"pressures[{j}]", value)
        if not 0.0 <= checked[j] <= P_MAX_GAUGE:
            raise InputError(f"pressures[{j}]", value, f"a gauge pressure in 0..{P_MAX_GAUGE:g} Pa")
    return checked


_HANGING_GUESS = 1.0e-4
"""m: the first guess of every PAM's length change at the hanging pose. The arm hangs, so its
PAMs are stretched a little; at q = 0 and 0 kPa a slack braid (pamarm.pam.actuator) and the
ossicle stack are both at the edge of engagement, where the stiffness along the section's
length vanishes and Newton's first step would be undefined."""


class PressureRamp:
    """Continuation in pressure: follows one equilibrium branch as pressures change.

    Starts at the hanging pose (all gauge pressures 0) and moves to each new pressure vector
    in steps, halving a step whose Newton solve fails (Seed Sec. 6.3 pressurizes gradually).
    """

    def __init__(self, model, payload=0.0, q0=None):
        self.balance = static_balance(model)
        self.payload = require_nonnegative("payload", payload)
        self.pressures = np.zeros(self.balance.n_q)
        start = np.full(self.balance.n_q, _HANGING_GUESS) if q0 is None \
            else np.asarray(q0, dtype=float)
        q, converged, iterations, residual = self.balance.solve(self.pressures, self.payload,
                                                                start)
        if not converged:
            q, converged, iterations, residual = self._ramp_payload(start)
        self.q = q
        self.last = self.balance.solution(q, self.pressures, self.payload, converged,
                                          iterations, residual)

    def _ramp_payload(self, start):
        """Hanging pose of a heavy payload by continuation in payload from zero."""
        q, result = start, None
        for fraction in np.linspace(0.1, 1.0, 10):
            result = self.balance.solve(self.pressures, fraction * self.payload, q)
            q = result[0]
        return result

    def tip(self):
        """Tip position of the current equilibrium."""
        return self.last.tip

    def advance(self, pressures) -> StaticSolution:
        """Move to new gauge pressures, in halved steps where Newton fails."""
        target = np.asarray(pressures, dtype=float)
        start, done, step = self.pressures.copy(), 0.0, 1.0
        iterations, halvings = 0, 0
        q, converged, residual = self.q, self.last.converged, self.last.residual
        while done < 1.0:
            step = min(step, 1.0 - done)
            P = start + (done + step) * (target - start)
            q_new, ok, its, res = self.balance.solve(P, self.payload, q)
            iterations += its
            if ok:
                done += step
                q, converged, residual = q_new, True, res
                step *= 2.0
            else:
                halvings += 1
                step *= 0.5
                if halvings > _MAX_HALVINGS:
                    q, converged, residual = q_new, False, res
                    done = 1.0
        self.q, self.pressures = q, target.copy()
        self.last = self.balance.solution(q, target, self.payload, converged, iterations,
                                          residual)
        return self.last


def forward_statics(model, pressures, payload=0.0, *, q0=None) -> StaticSolution:
    """Equilibrium pose for gauge pressures (Pa, 3 per section) and a payload (kg).

    Seed Eqs. 5.21-5.22 and 6.24 at rest: Newton on dV/dq = Q(q, P), continued in pressure
    from the hanging pose; the result carries the stability verdict from the Hessian.
    Raises NoSolutionError if no equilibrium is found on the pressure path.
    """
    P = check_pressures(pressures, model.n_q)
    ramp = PressureRamp(model, payload, q0)
    solution = ramp.advance(P)
    if not solution.converged:
        raise NoSolutionError(
            f"pressures={np.round(P / 1e3, 1).tolist()} kPa, payload={payload} kg: no "
            f"equilibrium found (residual {solution.residual:.3g} N)")
    return solution


def _section_geometry(description, i):
    section = description.sections[i]
    return section.radius, section.pam_angles


def target_q(description, theta, phi, h_change=None) -> np.ndarray:
    """PAM length changes that give bending angle theta and plane phi per section.

    Seed Eq. 5.23 (sign fixed, DESIGN slip 5); h_change None keeps each section's
    length at rest.
    """
    n = description.n_sections
    h_change = np.zeros(n) if h_change is None else np.asarray(h_change, dtype=float)
    q = []
    for i in range(n):
        r, angles = _section_geometry(description, i)
        q += [float(v) for v in pam_length_changes(h_change[i], theta[i], phi[i], r, angles)]
    return np.array(q)


def check_angles(theta, phi, n_sections: int):
    """Validated per-section bending angles (rad, >= 0) and planes (rad) as arrays."""
    out = []
    for name, values in (("theta", theta), ("phi", phi)):
        values = np.atleast_1d(np.asarray(values, dtype=object)).ravel()
        if values.size != n_sections:
            raise InputError(name, list(values), f"{n_sections} angles (one per section)")
        out.append(np.array([require_finite(f"{name}[{i}]", v) for i, v in enumerate(values)]))
    for i, value in enumerate(out[0]):
        if not 0.0 <= value < np.pi:
            raise InputError(f"theta[{i}]", value, "a bending angle in [0, pi) rad")
    return out


def single_pam_inverse(model, theta, active, payload=0.0) -> StaticSolution:
    """Pressures for bending angles theta with one active PAM per section (Seed Secs. 5.3-5.4).

    The seed's procedure: inactive PAM lengths unchanged, the active PAM's length change
    from Eq. 6.4 (l = -3 r theta / 2 with the other two at 0, bending plane = that PAM's
    angle), the required force from the gravity/ossicle balance G(l) (Eqs. 5.21, 6.31) and
    the force law (Eq. 2.4) solved for the active pressure. Only the active PAMs'
    equations are balanced; the ossicle structure carries the rest (Sec. 5.2).
    """
    balance = static_balance(model)
    description = model.description
    n = description.n_sections
    active = [int(a) for a in np.atleast_1d(active)]
    if len(active) != n or any(a not in range(PAMS_PER_SECTION) for a in active):
        raise InputError("active", active,
                         f"{n} PAM indices in 0..{PAMS_PER_SECTION - 1} (one per section)")
    phi = [description.sections[i].pam_angles[active[i]] for i in range(n)]
    theta, _ = check_angles(theta, phi, n)
    payload = require_nonnegative("payload", payload)
    indices = [PAMS_PER_SECTION * i + active[i] for i in range(n)]
    q = np.zeros(PAMS_PER_SECTION * n)
    for i, index in enumerate(indices):
        q[index] = -1.5 * description.sections[i].radius * theta[i]
    P = np.zeros(PAMS_PER_SECTION * n)
    for index in indices:
        P[index] = _pressure_for_balance(balance, q, P, payload, index)
    r = balance._evaluate_residual(q, P, payload)
    return balance.solution(q, P, payload, True, 0, float(np.max(np.abs(r[indices]))))


def _pressure_for_balance(balance, q, P, payload, index):
    """Gauge pressure of PAM `index` that zeroes its balance equation (Seed Eq. 2.4 for P)."""
    def residual(pressure):
        trial = P.copy()
        trial[index] = pressure
        return balance._evaluate_residual(q, trial, payload)[index]

    low, high = residual(0.0), residual(P_MAX_GAUGE)
    if low >= 0.0:
        return 0.0
    if high < 0.0:
        raise NoSolutionError(
            f"coordinate q[{index}]={q[index]:.4g} m needs more than {P_MAX_GAUGE / 1e3:g} kPa "
            f"gauge (residual {high:.3g} N at the bound)")
    a, b = 0.0, P_MAX_GAUGE
    while b - a > 1e-3:
        middle = 0.5 * (a + b)
        if residual(middle) < 0.0:
            a = middle
        else:
            b = middle
    return 0.5 * (a + b)


class _InverseProblem:
    """IPOPT problem: equilibrium + pose constraints, minimum sum of the pressures (weight 1)
    or the least-squares pose (weight 0)."""

    def __init__(self, model, target_kind):
        balance = static_balance(model)
        n = model.n_q
        N = n // PAMS_PER_SECTION
        q, p = ca.SX.sym("q", n), ca.SX.sym("p", n)        # p = P / P_MAX_GAUGE
        m = ca.SX.sym("m")
        weight = ca.SX.sym("w")                              # 1: pose constraint, 0: least squares
        size = 2 * N if target_kind == "angles" else 3
        target = ca.SX.sym("target", size)
        equilibrium = balance.residual(q, p * P_MAX_GAUGE, m) / (balance.tolerance / _TOLERANCE)
        pose = ca.vertcat(*self._pose(model, q, target_kind))
        pose_scale = 1.0 if target_kind == "angles" else 10.0
        g = ca.vertcat(equilibrium, weight * pose_scale * (pose - target))
        objective = weight * ca.sum1(p) + (1.0 - weight) * 1e4 * ca.sumsqr(
            pose_scale * (pose - target))
        options = {"ipopt.print_level": 0, "print_time": False, "ipopt.sb": "yes",
                   "show_eval_warnings": False,
                   "ipopt.tol": 1e-10, "ipopt.max_iter": 300}
        nlp = {"x": ca.vertcat(q, p), "p": ca.vertcat(m, weight, target), "f": objective, "g": g}
        self.solver = ca.nlpsol("inverse_statics", "ipopt", nlp, options)
        self.warm_solver = ca.nlpsol("inverse_statics_warm", "ipopt", nlp, dict(options, **_WARM_IPOPT))
        self.pose = ca.Function("pose", [q], [pose])
        self.n_q, self.n_g = n, n + size
        self.balance = balance
        self.iterations, self.multipliers = 0, None     # IPOPT iterations of all solves

    @staticmethod
    def _pose(model, q, target_kind):
        """Pose quantities: bending vectors (theta cos phi, theta sin phi) or tip position."""
        if target_kind == "tip":
            return [model.tip_position(q)]
        rows = []
        for i, section in enumerate(model.description.sections):
            pams = [q[PAMS_PER_SECTION * i + j] for j in range(PAMS_PER_SECTION)]
            _, bx, by = bending_vector(pams, section.radius, section.pam_angles)
            rows += [bx, by]
        return rows

    def solve(self, target, payload, q0, p0, weight, multipliers=None, top=1.0, floor=0.0):
        """(q, P gauge, success) from (q0, p0 = P / P_MAX_GAUGE), the pressures between
        floor and top (fractions of P_MAX_GAUGE; floor per PAM or one for all), warm-started
        with `multipliers` (lam_x, lam_g of an earlier minimum-pressure solve) when given;
        the last minimum-pressure solve's multipliers are kept in self.multipliers."""
        lower, upper = self.balance.q_bounds
        floor = np.broadcast_to(floor, (self.n_q,))
        arguments = dict(x0=np.concatenate([q0, np.clip(p0, floor, top)]),
                         p=np.concatenate([[payload, weight], target]),
                         lbx=np.concatenate([lower, floor]),
                         ubx=np.concatenate([upper, np.full(self.n_q, top)]), lbg=0.0, ubg=0.0)
        solver = self.solver
        if multipliers is not None:
            arguments.update(lam_x0=multipliers[0], lam_g0=multipliers[1])
            solver = self.warm_solver
        result = solver(**arguments)
        x = np.asarray(result["x"]).ravel()
        pressures = np.clip(x[self.n_q:], floor, top) * P_MAX_GAUGE   # undo IPOPT's bound relaxation
        stats = solver.stats()
        self.iterations += int(stats["iter_count"])
        if weight == 1.0:
            self.multipliers = (np.asarray(result["lam_x"]).ravel(),
                                np.asarray(result["lam_g"]).ravel())
        return x[:self.n_q], pressures, stats["success"]


_INVERSE = weakref.WeakKeyDictionary()

_WARM_IPOPT = {"ipopt.warm_start_init_point": "yes", "ipopt.mu_init": 1e-6,
               "ipopt.warm_start_bound_push": 1e-9, "ipopt.warm_start_mult_bound_push": 1e-9,
               "ipopt.warm_start_slack_bound_push": 1e-9}
"""IPOPT from a nearby solution and its multipliers: a small barrier parameter and bound
pushes, so that the start is not pushed into the interior."""


def dead_bands(model) -> np.ndarray:
    """Each PAM's dead band P_DB (n_q,) gauge Pa (Seed Eq. 2.3), from its section's preset."""
    return np.repeat([float(p.deadband_pressure) for p in model.pams], PAMS_PER_SECTION)


def dead_band_tops(model) -> np.ndarray:
    """Each PAM's dead band P_DB plus the width of its smooth corner (n_q,) gauge Pa, 0 for a
    PAM without one (Seed Eq. 2.3, pamarm.pam.force_balance.corrected_pressure): the lowest
    pressure at which the PAM's pressure term has its full slope."""
    bands = dead_bands(model)
    return np.where(bands > 0.0, bands + DEADBAND_WIDTH, 0.0)


def _floor_bound(pressure_min, pressure_max, n) -> np.ndarray:
    """The lower pressure bound (n,) gauge Pa from one value for all PAMs or one per PAM,
    each finite and in [0, pressure_max)."""
    values = np.atleast_1d(np.asarray(pressure_min, dtype=object)).ravel()
    if values.size not in (1, n):
        raise InputError("pressure_min", list(values), f"one gauge pressure or {n}, in Pa")
    floor = np.array([require_finite(f"pressure_min[{k}]", v) for k, v in enumerate(values)])
    if np.any(floor < 0.0) or np.any(floor >= pressure_max):
        raise InputError("pressure_min", floor.tolist(),
                         f"gauge pressures in [0, pressure_max = {pressure_max:g}) Pa")
    return np.broadcast_to(floor, (n,)).astype(float)


def _inverse_problem(model, kind) -> _InverseProblem:
    problems = _INVERSE.setdefault(model, {})
    if kind not in problems:
        problems[kind] = _InverseProblem(model, kind)
    return problems[kind]


def inverse_statics(model, *, theta=None, phi=None, tip=None, payload=0.0,
                    start: StaticSolution | None = None,
                    pressure_max: float = P_MAX_GAUGE, pressure_min=0.0) -> StaticSolution:
    """Minimum-pressure gauge pressures (pressure_min..pressure_max; pressure_max at most the
    seed's 621 kPa, e.g. a plant's supply, ActuatedArm.pressure_limit; pressure_min one for
    all PAMs or one per PAM, e.g. their dead bands, ActuatedArm.pressure_floor) that hold a
    target pose in equilibrium.

    Target: bending angle theta and plane phi per section (rad), or a tip position (m).
    Minimizes sum P subject to dV/dq = Q(q, P) (Seed Eq. 6.24 at rest) and the pose, from
    the hanging arm, or warm-started from `start` (an earlier solution of this arm and kind
    of target: its q, pressures and IPOPT multipliers); where that solve stalls but the
    least-squares pose is the target, it restarts there (and returns that equilibrium if
    the restart stalls too). The solution's `iterations` are IPOPT's over all solves.
    Raises NoSolutionError with the nearest reachable pose when the target is out of reach.
    """
    description = model.description
    payload = require_nonnegative("payload", payload)
    if (tip is None) == (theta is None):
        raise InputError("target", {"theta": theta, "tip": tip},
                         "either theta and phi per section or a tip position")
    if tip is not None:
        values = np.atleast_1d(np.asarray(tip, dtype=object)).ravel()
        if values.size != 3:
            raise InputError("tip", list(values), "3 coordinates in m")
        target = np.array([require_finite(f"tip[{k}]", v) for k, v in enumerate(values)])
        kind, q0 = "tip", np.zeros(model.n_q)
    else:
        theta, phi = check_angles(theta, phi, description.n_sections)
        target = np.ravel(np.column_stack([theta * np.cos(phi), theta * np.sin(phi)]))
        kind, q0 = "angles", target_q(description, theta, phi)
    if not 0.0 < require_finite("pressure_max", pressure_max) <= P_MAX_GAUGE:
        raise InputError("pressure_max", pressure_max, f"a gauge pressure in (0, {P_MAX_GAUGE:g}] Pa")
    top = pressure_max / P_MAX_GAUGE
    floor = _floor_bound(pressure_min, pressure_max, model.n_q) / P_MAX_GAUGE
    problem = _inverse_problem(model, kind)
    hanging = PressureRamp(model, payload).q
    if kind == "tip":
        q0 = hanging
    else:
        q0 = q0 + np.repeat([np.mean(section) for section in
                             np.reshape(hanging, (-1, PAMS_PER_SECTION))], PAMS_PER_SECTION)
    p0, multipliers = np.full(model.n_q, 0.1), None
    if start is not None:
        if not isinstance(start, StaticSolution) or np.size(start.q) != model.n_q:
            raise InputError("start", type(start).__name__, f"a StaticSolution of this arm "
                                                            f"({model.n_q} coordinates)")
        q0, p0 = np.asarray(start.q, dtype=float), np.asarray(start.pressures) / P_MAX_GAUGE
        multipliers = start.multipliers
    balance = problem.balance
    problem.iterations = 0

    def residual_of(q, P):
        return float(np.max(np.abs(balance._evaluate_residual(q, P, payload))))

    def holding(q, P, success=True):
        """The solution if (q, P) is an equilibrium at the target pose, else None. q is
        first re-balanced by Newton at P: the pressures are clipped to their bounds (IPOPT
        relaxes them), which at a floor above a dead band, where the force has its full
        slope, moves the balance by some 5e-6 N."""
        q, _, _, residual = balance.solve(P, payload, q)
        pose_error = float(np.max(np.abs(np.asarray(problem.pose(q)).ravel() - target)))
        if success and residual <= 1e3 * balance.tolerance and pose_error < 1e-6:
            return replace(balance.solution(q, P, payload, True, problem.iterations, residual),
                           multipliers=problem.multipliers)
        return None

    def minimum_pressure(q0, p0, multipliers, top, floor):
        """(the minimum-pressure equilibrium between floor and top (fractions of
        P_MAX_GAUGE) or None, the least-squares pose (q, P) where there is none)."""
        q, P, success = problem.solve(target, payload, q0, p0, 1.0, multipliers, top, floor)
        solution = holding(q, P, success)
        if solution is not None:
            return solution, None
        if holding(q, P) is None:
            q, P, _ = problem.solve(target, payload, q, P / P_MAX_GAUGE, 0.0, top=top,
                                    floor=floor)
            if holding(q, P) is None:
                return None, (q, P)
        # An equilibrium at the target (IPOPT stopped short of the minimum there, or the
        # least-squares pose is the target; with slack PAMs the hanging start can stall):
        # the minimum-pressure solve restarted there, or that equilibrium itself when the
        # restart stalls too.
        q_min, P_min, success = problem.solve(target, payload, q, P / P_MAX_GAUGE, 1.0,
                                              top=top, floor=floor)
        return holding(q_min, P_min, success) or holding(q, P), None

    # Solved within 621 kPa first, whatever pressure_max: a tighter bound changes IPOPT's
    # path and can end in another, worse local minimum (spread target #3: sum P 366 kPa
    # against 201 kPa); only a solution above pressure_max is solved again below it. A cold
    # solve with a floor is solved without it first, then from there with it (a fresh
    # barrier, not that solution's multipliers: sum 1838 kPa against 2128 kPa on a spread
    # target; from the hanging arm IPOPT within the floor ends co-contracted, every PAM near
    # 390 kPa, sum 3478 kPa).
    staged = start is None and np.any(floor > 0.0)
    first = np.zeros_like(floor) if staged else floor

    def within_top(p0, multipliers):
        solution, near = minimum_pressure(q0, p0, multipliers, 1.0, first)
        if top < 1.0 and (solution is None or np.max(solution.pressures) > pressure_max):
            start_q, start_p = (q0, p0) if solution is None else \
                (solution.q, solution.pressures / P_MAX_GAUGE)
            solution, near = minimum_pressure(start_q, np.minimum(start_p, top), None, top,
                                              first)
        return solution, near

    solution, near = within_top(p0, multipliers)
    tops = dead_band_tops(model) / P_MAX_GAUGE
    if solution is None and start is None and np.any(tops > p0):
        # From 62 kPa, inside a dead band, the balance has no pressure gradient: a cold
        # solve that fails there starts again at the top of the bands, where pressure acts
        # (from there the idle PAMs can stay inside a band, so it is not the first start).
        solution, near = within_top(np.maximum(p0, tops), None)
    if staged and solution is not None:
        solution, near = minimum_pressure(solution.q, solution.pressures / P_MAX_GAUGE,
                                          None, top, floor)
    if solution is not None:
        return solution
    q_near, P_near = near
    near = balance.solution(q_near, P_near, payload, True, 0, residual_of(q_near, P_near))
    if kind == "tip":
        wanted = f"tip={np.round(target, 4).tolist()} m"
        nearest = f"tip={np.round(near.tip, 4).tolist()} m"
    else:
        wanted = (f"theta={np.round(np.degrees(theta), 2).tolist()} deg, "
                  f"phi={np.round(np.degrees(phi), 2).tolist()} deg")
        nearest = (f"theta={np.round(np.degrees(near.theta), 2).tolist()} deg, "
                   f"phi={np.round(np.degrees(near.phi), 2).tolist()} deg")
    raise NoSolutionError(
        f"target {wanted} with payload {payload} kg is not reachable with gauge pressures "
        f"{np.min(floor) * P_MAX_GAUGE / 1e3:g}..{pressure_max / 1e3:g} kPa; nearest reachable "
        f"pose: {nearest} at pressures "
        f"{np.round(near.pressures / 1e3, 1).tolist()} kPa")


SEED_MOMENT_THRESHOLD = 0.825 * 4.4482216152605 * 0.0254
"""N m: 0.825 in-lb, the load moment above which the seed's proximal section deviates (Sec. 6.3.1)."""


def load_moment(description, q, payload) -> float:
    """Moment (N m) of the payload's weight about the arm base: weight times planar distance.

    Seed Sec. 6.3.1: "determined from the planar distance of the load to the base of the
    section"; the plane is perpendicular to gravity.
    """
    g = np.asarray(description.gravity, dtype=float)
    position = np.asarray(payload_position(description, chain(description, q))).ravel()
    lateral = position - g * (position @ g) / (g @ g)
    return float(payload * np.linalg.norm(g) * np.linalg.norm(lateral))


def proximal_correction(solution: StaticSolution, description, slope: float,
                        threshold: float = SEED_MOMENT_THRESHOLD) -> StaticSolution:
    """Raise the proximal section's active pressure linearly above a load-moment threshold.

    Seed Fig. 6.5: past about 0.825 in-lb the proximal section needs more pressure than the
    model predicts, growing linearly with the moment; slope (Pa per N m) is read from the
    user's data (the seed gives it only as a figure). The PAM with the highest pressure of
    section 1 gets slope * max(M - threshold, 0), capped at 621 kPa.
    """
    slope = require_nonnegative("slope", slope)
    threshold = require_nonnegative("threshold", threshold)
    moment = load_moment(description, solution.q, solution.payload)
    pressures = solution.pressures.copy()
    active = int(np.argmax(pressures[:PAMS_PER_SECTION]))        # a PAM of section 1
    pressures[active] = min(P_MAX_GAUGE, pressures[active] + slope * max(moment - threshold, 0.0))
    return replace(solution, pressures=pressures)
