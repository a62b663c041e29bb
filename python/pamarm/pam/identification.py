"""Identify PAM model parameters from a measured force map (seed Ch. 2 Sec. 2.4, Ch. 4).

The force-balance model is linear in its bladder law (E_iI, E_iS of Seed Eq. 2.12) and the
Mooney-Rivlin model in (C10, C01), so the fit is done in two stages:

1. a grid over the geometry that the data sheet does not give (braid angle theta0, bladder
   thickness t0, dead band P_DB), where for each geometry the law is the non-negative linear
   least-squares solution (Seed Eq. 2.13) of the CasADi Jacobian of the force in the law;
2. CasADi + IPOPT over geometry and law together, from the best grid point, minimizing the
   seed's error Delta (Seed Eq. 2.14) under the bounds E >= 0 (Seed Eq. 2.13).

A zero force in the data means a slack muscle: the muscle cannot push, so the model is
compared as max(F_model, 0) (min(F, 0) for extensile PAMs) everywhere, in the fit and in
every reported error. The reported figures are Delta (Eq. 2.14), Delta_FB (Eq. 2.16),
Delta_FC (Eq. 2.17), Delta_IC at 25/50/75 % of free contraction (Eq. 2.20), and the RMS and
maximum error as a percentage of the largest measured force.
"""

import itertools
import math
import time
from dataclasses import dataclass, field

import casadi as ca
import numpy as np
from scipy.optimize import nnls

from ..errors import InputError, NoSolutionError, PamarmError
from .force_map import ForceMap
from .metrics import deadband_pressure, free_stroke
from .models import check_model, force
from .parameters import N_POWERS, NEUTRAL_BRAID_ANGLE, PamParameters

GEOMETRY_FIELDS = ("braid_angle", "bladder_thickness", "deadband_pressure")
"""Geometry the identification can fit when the data sheet does not give it."""

FITTABLE_MODELS = ("force_balance", "mooney_rivlin")
INTERMEDIATE_FRACTIONS = (0.25, 0.50, 0.75)
"""Fractions of the measured free contraction where Delta_IC is evaluated (Seed Eq. 2.20)."""

CONVERGED_STATUSES = ("Solve_Succeeded", "Solved_To_Acceptable_Level")
"""IPOPT statuses of a fit whose parameters can be reported; any other is a failed fit."""

INTERRUPTED_STATUSES = ("NonIpopt_Exception_Thrown", "User_Requested_Stop")
"""IPOPT statuses of a solve stopped from outside: CasADi catches Ctrl-C inside IPOPT (its
KeyboardInterruptException) and returns one of these, so the fit raises KeyboardInterrupt
again instead of going on with a half-solved problem."""

_SQRT_FLOOR = 1e-12
"""Added under the square roots of Delta (relative to max force^2) so IPOPT never sees sqrt(0)."""


@dataclass(frozen=True)
class FitErrors:
    """Errors of a model against a force map (seed Sec. 2.4); percentages, Delta in N.

    delta: Seed Eq. 2.14 in N; delta_percent: the same over the largest measured force;
    blocked_force, free_contraction: Seed Eqs. 2.16, 2.17 in % (None without such data);
    intermediate: {0.25, 0.5, 0.75} -> Seed Eq. 2.20 in %; rms_percent, max_percent: RMS and
    largest |F_model - F| over all samples as % of the largest measured force.
    """

    delta: float
    delta_percent: float
    rms_percent: float
    max_percent: float
    blocked_force: float | None
    free_contraction: float | None
    intermediate: dict
    n_samples: int
    n_pressures: int

    def to_dict(self) -> dict:
        out = {k: getattr(self, k) for k in ("delta", "delta_percent", "rms_percent",
                                             "max_percent", "blocked_force", "free_contraction",
                                             "n_samples", "n_pressures")}
        out["intermediate"] = {f"{int(round(100 * x))}%": v for x, v in self.intermediate.items()}
        return out


@dataclass(frozen=True)
class Identification:
    """The result of one fit: identified parameters, what was fitted, errors, solver outcome."""

    parameters: PamParameters
    model: str
    powers: tuple
    fitted: tuple
    errors: FitErrors
    status: str
    seconds: float
    grid_points: int = 0
    predicted: np.ndarray = field(default=None, repr=False, compare=False)

    @property
    def n_terms(self) -> int:
        """Number of bladder-law terms (powers for force balance, 2 for Mooney-Rivlin)."""
        return 2 if self.model == "mooney_rivlin" else len(self.powers)

    def to_dict(self) -> dict:
        p = self.parameters
        identified = {"braid_angle_deg": math.degrees(p.braid_angle),
                      "outer_radius_m": p.outer_radius, "bladder_thickness_m": p.bladder_thickness,
                      "deadband_pressure_Pa": p.deadband_pressure,
                      "rest_length_m": p.rest_length}
        if self.model == "force_balance":
            for i in self.powers:
                identified[f"E{i}I_Pa"] = p.stress_intercepts[i - 1]
                identified[f"E{i}S"] = p.stress_slopes[i - 1]
        else:
            identified.update(c10_Pa=p.c10, c01_Pa=p.c01)
        return {"model": self.model, "structure": structure_name(self.model, self.powers),
                "fitted": list(self.fitted), "parameters": identified,
                "thickness_term": p.thickness_term, "errors": self.errors.to_dict(),
                "status": self.status, "seconds": self.seconds,
                "grid_points": self.grid_points}


def structure_name(model: str, powers) -> str:
    """'E1 & E3' for a force-balance law with powers (1, 3); 'C10 & C01' for Mooney-Rivlin."""
    if model == "mooney_rivlin":
        return "C10 & C01"
    return " & ".join(f"E{i}" for i in powers)


def parse_powers(text) -> tuple:
    """'1,3' or (1, 3) -> (1, 3): sorted distinct powers in 1..5 including 1 (seed Sec. 2.4)."""
    items = text.split(",") if isinstance(text, str) else list(text)
    try:
        powers = tuple(sorted({int(str(item).strip()) for item in items}))
    except ValueError:
        raise InputError("powers", text, "comma-separated integers in 1..5, e.g. 1,3") from None
    if not powers or powers[0] < 1 or powers[-1] > N_POWERS or 1 not in powers:
        raise InputError("powers", text, "powers in 1..5 that include the linear term 1")
    return powers


# ----------------------------------------------------------------------------- geometry


@dataclass(frozen=True)
class _Layout:
    """Maps (geometry vector z, law vector c) to PamParameters; z holds the fitted geometry.

    With only the inner diameter known (a Festo-style data sheet), R0 = r_in + t0 moves with
    the fitted thickness; with the outer diameter known, R0 is fixed.
    """

    base: PamParameters
    model: str
    fitted: tuple
    inner_radius: float | None

    def linear_fields(self):
        """Names of the law coefficients: E_iI and E_iS for every power, or c10, c01."""
        if self.model == "mooney_rivlin":
            return ["c10", "c01"]
        return [f"E{i}{kind}" for i in range(1, N_POWERS + 1) for kind in "IS"]

    def build(self, z, c) -> PamParameters:
        values = dict(zip(self.fitted, [z[i] for i in range(len(self.fitted))]))
        changes = dict(values)
        thickness = values.get("bladder_thickness", self.base.bladder_thickness)
        if self.inner_radius is not None:
            changes["outer_radius"] = self.inner_radius + thickness
        if self.model == "mooney_rivlin":
            changes.update(c10=c[0], c01=c[1])
        else:
            changes["stress_intercepts"] = tuple(c[2 * i] for i in range(N_POWERS))
            changes["stress_slopes"] = tuple(c[2 * i + 1] for i in range(N_POWERS))
        return self.base.replace(**changes)

    def bounds(self, data: ForceMap):
        """Lower and upper bounds of z (physical: angle on the right side of 35.26 deg, t0 < R0)."""
        r_scale = self.inner_radius if self.inner_radius is not None else self.base.outer_radius
        contractile = self.base.kind == "contractile"
        limits = {
            "braid_angle": ((NEUTRAL_BRAID_ANGLE + math.radians(1.0), math.radians(85.0))
                            if contractile else
                            (math.radians(3.0), NEUTRAL_BRAID_ANGLE - math.radians(1.0))),
            "bladder_thickness": (0.005 * r_scale, (0.8 if self.inner_radius is not None
                                                    else 0.6) * r_scale),
            "deadband_pressure": (0.0, 0.9 * float(np.max(data.pressure))),
        }
        return (np.array([limits[f][0] for f in self.fitted]),
                np.array([limits[f][1] for f in self.fitted]))

    def grid(self, data: ForceMap):
        """Candidate geometries for stage 1 (every combination of per-field grids)."""
        low, high = self.bounds(data)
        axes = []
        for name, lo, hi in zip(self.fitted, low, high):
            if name == "braid_angle":
                axes.append(np.linspace(lo, hi, 25))
            elif name == "bladder_thickness":
                axes.append(np.geomspace(max(lo, 0.02 * hi), hi * 0.7, 5))
            else:
                estimate = deadband_estimate(data)
                axes.append(np.unique(np.clip([0.0, 0.6 * estimate, estimate,
                                               1.2 * estimate], lo, hi)))
        return np.array(list(itertools.product(*axes))) if axes else np.zeros((1, 0))


def deadband_estimate(data: ForceMap) -> float:
    """Dead band from the data: metrics.deadband_pressure on the least-contracted sample of each
    pressure (Seed Eqs. 2.3, 2.8); 0 when the data cannot say (fewer than two such pressures).
    """
    blocked = []
    for pressure in data.pressures:
        at = data.pressure == pressure
        blocked.append(abs(data.force[at][np.argmin(np.abs(data.contraction[at]))]))
    try:
        return deadband_pressure(data.pressures, np.array(blocked))
    except PamarmError:
        return 0.0


def initial_parameters(data: ForceMap, base: PamParameters | None = None, *,
                       thickness_term: bool | None = None, name: str | None = None,
                       extensile: bool | None = None) -> PamParameters:
    """Starting PamParameters for a data set: the data sheet's values over a base preset.

    Without a base the geometry starts from the data sheet (rest length, diameters) with a
    placeholder angle on the side of 35.26 deg given by the sign of the measured forces.
    """
    if extensile is None:
        extensile = float(np.sum(data.force)) < 0.0
    if base is None:
        radius = _data_radius(data)
        if radius is None:
            raise PamarmError(f"{data.source}: no diameter (add '# inner_diameter_m=...' or "
                              "'# outer_diameter_m=...', or pass --inner-diameter/--outer-diameter"
                              " or --preset)")
        thickness = data.bladder_thickness if data.bladder_thickness is not None else 0.1 * radius
        outer = (data.outer_diameter / 2 if data.outer_diameter is not None
                 else data.inner_diameter / 2 + thickness)
        base = PamParameters(name=name or "fitted", rest_length=data.rest_length,
                             outer_radius=outer, bladder_thickness=thickness,
                             braid_angle=math.radians(20.0 if extensile else 60.0),
                             thickness_term=bool(thickness_term),
                             source=f"identified from {data.source}")
    else:
        changes = {"rest_length": data.rest_length, "source": f"identified from {data.source}"}
        if name:
            changes["name"] = name
        if thickness_term is not None:
            changes["thickness_term"] = thickness_term
        if data.bladder_thickness is not None:
            changes["bladder_thickness"] = data.bladder_thickness
        if data.outer_diameter is not None:
            changes["outer_radius"] = data.outer_diameter / 2
        elif data.inner_diameter is not None:
            changes["outer_radius"] = (data.inner_diameter / 2
                                       + changes.get("bladder_thickness", base.bladder_thickness))
        base = base.replace(**changes)
    if data.braid_angle is not None:
        base = base.replace(braid_angle=data.braid_angle)
    if data.deadband_pressure is not None:
        base = base.replace(deadband_pressure=data.deadband_pressure)
    return base


def _data_radius(data: ForceMap):
    """A radius scale from the data sheet (outer or inner diameter), or None."""
    diameter = data.outer_diameter if data.outer_diameter is not None else data.inner_diameter
    return None if diameter is None else diameter / 2


def default_fitted(data: ForceMap, base_given: bool, model: str = "force_balance") -> tuple:
    """Geometry to fit by default: what neither the data sheet nor a chosen preset gives.

    The dead band is a force-balance parameter; the Mooney-Rivlin law carries the resting
    stiffness itself (seed Sec. 4.3.2), so it is not fitted there.
    """
    fitted = []
    if data.braid_angle is None:
        fitted.append("braid_angle")
    if data.bladder_thickness is None and not (data.outer_diameter is not None
                                               and data.inner_diameter is not None) \
            and not base_given:
        fitted.append("bladder_thickness")
    if data.deadband_pressure is None and model == "force_balance":
        fitted.append("deadband_pressure")
    return tuple(fitted)


# ---------------------------------------------------------------------- the fit problem


class _Problem:
    """One data set, one model, one geometry layout: CasADi graphs for both stages."""

    def __init__(self, data: ForceMap, layout: _Layout):
        self.data = data
        self.layout = layout
        self.sign = 1.0 if layout.base.kind == "contractile" else -1.0
        self.scale_force = data.max_force
        pressures = data.pressures
        self.groups = [np.flatnonzero(data.pressure == p) for p in pressures]
        counts = np.zeros(len(data.pressure))
        for group in self.groups:
            counts[group] = len(group)
        self.row_weight = 1.0 / np.sqrt(counts * len(pressures))
        n_z, n_c = len(layout.fitted), len(layout.linear_fields())
        z, c = ca.SX.sym("z", n_z), ca.SX.sym("c", n_c)
        F = force(layout.build(z, c), ca.DM(data.length), ca.DM(data.pressure), layout.model)
        self.z, self.c, self.F = z, c, F
        self.parts = ca.Function("parts", [z], [ca.substitute(F, c, ca.DM.zeros(n_c)),
                                                ca.jacobian(F, c)])
        self.c_scale = self._law_scales()

    def _law_scales(self) -> np.ndarray:
        """Typical magnitudes of the law coefficients (to scale the NLP variables)."""
        p_typ = float(np.max(self.data.pressure))
        if self.layout.model == "mooney_rivlin":
            return np.array([1e5, 1e5])
        return np.array([1e6 if k == "I" else 1e6 / p_typ
                         for _ in range(N_POWERS) for k in "IS"])

    def clip(self, F):
        """The force a slack-capable muscle shows: max(F, 0) (min(F, 0) for extensile)."""
        return self.sign * np.maximum(self.sign * np.asarray(F), 0.0)

    def linear_parts(self, z):
        """(force with a zero law, Jacobian of the force in the law) at geometry z, or None."""
        offset, jac = (np.asarray(v) for v in self.parts(z))
        offset = offset.ravel()
        if not (np.all(np.isfinite(offset)) and np.all(np.isfinite(jac))):
            return None
        return offset, jac

    def stage1(self, parts, allowed):
        """Best non-negative law for one geometry's linear parts (Seed Eq. 2.13): (c, SSE)."""
        offset, jac = parts
        A = jac[:, allowed] * self.c_scale[allowed]
        target = self.data.force - offset
        measured = self.sign * self.data.force > 0.0
        use = measured.copy()
        w = self.row_weight
        for _ in range(4):
            x, _ = nnls(A[use] * w[use, None], target[use] * w[use], maxiter=50 * A.shape[1])
            model = offset + A @ x
            new_use = measured | (self.sign * model > 0.0)
            if np.array_equal(new_use, use):
                break
            use = new_use
        c = np.zeros(len(self.c_scale))
        c[allowed] = x * self.c_scale[allowed]
        residual = (self.clip(offset + A @ x) - self.data.force) * w
        return c, float(residual @ residual)

    def delta_expression(self):
        """Seed Eq. 2.14 over the largest force: mean over pressures of the RMS error."""
        clipped = self.sign * ca.fmax(self.sign * self.F, 0.0)
        residual = (clipped - ca.DM(self.data.force)) / self.scale_force
        terms = [ca.sqrt(ca.sumsqr(residual[list(map(int, g))]) / len(g) + _SQRT_FLOOR)
                 for g in self.groups]
        return ca.sum1(ca.vertcat(*terms)) / len(terms)

    def solver(self):
        """IPOPT on the scaled variables [z / z_scale, c / c_scale] minimizing Delta in percent.

        The barrier starts small (mu_init) and the start is kept off the bounds only slightly:
        the start is the grid optimum and absent terms sit at their bound 0.
        """
        low, high = self.layout.bounds(self.data)
        self.z_scale = np.maximum(np.abs(high), 1e-12)
        x = ca.SX.sym("x", len(low) + len(self.c_scale))
        n_z = len(low)
        objective = ca.substitute(self.delta_expression(), ca.vertcat(self.z, self.c),
                                  ca.vertcat(x[:n_z] * self.z_scale,
                                             x[n_z:] * ca.DM(self.c_scale)))
        options = {"ipopt.print_level": 0, "print_time": False, "ipopt.sb": "yes",
                   "ipopt.max_iter": 300, "ipopt.tol": 1e-8, "ipopt.mu_init": 1e-4,
                   "ipopt.bound_push": 1e-8, "ipopt.bound_frac": 1e-8}
        solver = ca.nlpsol("pam_fit", "ipopt", {"x": x, "f": 100.0 * objective}, options)
        return solver, low, high


def _allowed_columns(model: str, powers) -> np.ndarray:
    """Boolean mask of the law coefficients a structure may use."""
    if model == "mooney_rivlin":
        return np.array([True, True])
    return np.array([i in powers for i in range(1, N_POWERS + 1) for _ in "IS"])


def require_fittable(data: ForceMap, fitted: tuple) -> None:
    """Refuse a force map that cannot determine a fit, before any work is done.

    The law's slopes E_iS scale with pressure, so non-zero forces at one pressure cannot
    tell them from the intercepts E_iI; and the fitted geometry plus the two coefficients of
    the smallest law need as many non-zero forces. A zero force is a slack muscle and says
    nothing about the law (a one-row or all-zero map would "fit" with 0 % error).
    """
    loaded = data.force != 0.0
    n_loaded, n_pressures = int(np.sum(loaded)), len(np.unique(data.pressure[loaded]))
    needed = len(fitted) + 2
    if n_pressures < 2 or n_loaded < needed:
        raise PamarmError(f"{data.source}: {n_loaded} non-zero force(s) at {n_pressures} "
                          f"pressure(s); a fit needs non-zero forces at 2 or more pressures and "
                          f"{needed} or more in all (the fitted {', '.join(fitted) or 'law'} "
                          "and 2 law coefficients)")


def _problem(data, model, base, fitted, thickness_term):
    """Build the layout and problem for one data set (shared by fits and the structure search)."""
    check_model(model)
    if model not in FITTABLE_MODELS:
        raise InputError("model", model, f"one of {', '.join(FITTABLE_MODELS)} (to fit)")
    averaged = data.averaged()
    start = initial_parameters(averaged, base, thickness_term=thickness_term)
    if fitted is None:
        fitted = default_fitted(averaged, base is not None, model)
    unknown = sorted(set(fitted) - set(GEOMETRY_FIELDS))
    if unknown:
        raise InputError("fit", unknown[0], f"one of {', '.join(GEOMETRY_FIELDS)}")
    fitted = tuple(f for f in GEOMETRY_FIELDS if f in fitted)
    require_fittable(averaged, fitted)
    tie = (averaged.inner_diameter / 2 if averaged.inner_diameter is not None
           and averaged.outer_diameter is None else None)
    return _Problem(averaged, _Layout(start, model, fitted, tie))


def _grid_stage(problem: _Problem, structures):
    """Stage 1 for several structures at once: best (SSE, z, c) per structure over the grid."""
    candidates = problem.layout.grid(problem.data)
    best = {s: (math.inf, None, None) for s in structures}
    masks = {s: _allowed_columns(problem.layout.model, s) for s in structures}
    for z in candidates:
        parts = problem.linear_parts(z)
        if parts is None:
            continue
        for s in structures:
            c, sse = problem.stage1(parts, masks[s])
            if sse < best[s][0]:
                best[s] = (sse, z, c)
    return best, len(candidates)


def _polish(problem: _Problem, solver, low, high, z0, c0, powers):
    """Stage 2: IPOPT from the grid optimum with the structure's absent terms held at 0."""
    mask = _allowed_columns(problem.layout.model, powers)
    n_z = len(low)
    lbx = np.concatenate([low / problem.z_scale, np.zeros(len(mask))])
    ubx = np.concatenate([high / problem.z_scale, np.where(mask, np.inf, 0.0)])
    x0 = np.concatenate([np.asarray(z0) / problem.z_scale, np.asarray(c0) / problem.c_scale])
    solution = solver(x0=np.clip(x0, lbx, ubx), lbx=lbx, ubx=ubx)
    status = solver.stats()["return_status"]
    if status in INTERRUPTED_STATUSES:
        raise KeyboardInterrupt
    x = np.asarray(solution["x"]).ravel()
    z, c = x[:n_z] * problem.z_scale, np.maximum(x[n_z:], 0.0) * problem.c_scale
    return z, c, status


def _result(problem, z, c, powers, status, seconds, grid_points) -> Identification:
    """Package identified values into an Identification with its errors."""
    layout = problem.layout
    c = np.where(_allowed_columns(layout.model, powers), c, 0.0)
    parameters = layout.build([float(v) for v in z], [float(v) for v in c])
    errors = fit_errors(parameters, problem.data, layout.model)
    predicted = problem.clip(force(parameters, problem.data.length, problem.data.pressure,
                                   layout.model))
    return Identification(parameters=parameters, model=layout.model, powers=tuple(powers),
                          fitted=layout.fitted, errors=errors, status=status,
                          seconds=seconds, grid_points=grid_points, predicted=predicted)


def identify(data: ForceMap, model: str = "force_balance", powers=(1, 3), *,
             base: PamParameters | None = None, fitted=None,
             thickness_term: bool | None = None) -> Identification:
    """Fit a PAM model to a force map (seed Sec. 2.4 for force balance, Sec. 4.3 Mooney-Rivlin).

    powers: bladder-law powers (force balance; must include 1). base: a preset whose values
    stand for what the data sheet does not give. fitted: geometry fields to fit (default: the
    ones neither data sheet nor preset gives). Law coefficients are always fitted, >= 0.
    """
    started = time.perf_counter()
    powers = parse_powers(powers) if model == "force_balance" else ()
    problem = _problem(data, model, base, fitted, thickness_term)
    key = powers if model == "force_balance" else ("C10", "C01")
    best, n_grid = _grid_stage(problem, [key])
    _, z0, c0 = best[key]
    if z0 is None:
        raise PamarmError(f"{data.source}: the {model} model is undefined at every candidate "
                          "geometry (check rest length and diameters)")
    solver, low, high = problem.solver()
    z, c, status = _polish(problem, solver, low, high, z0, c0, powers)
    if status not in CONVERGED_STATUSES:
        raise NoSolutionError(f"{data.source}: the {structure_name(model, powers)} fit did not "
                              f"converge (IPOPT {status}); its parameters are not reported")
    return _result(problem, z, c, powers, status, time.perf_counter() - started, n_grid)


def all_structures() -> list:
    """Every force-balance law of powers 1..5 that includes the linear term (16, seed Fig. 2.10)."""
    others = range(2, N_POWERS + 1)
    return [(1,) + combo for n in range(len(others) + 1)
            for combo in itertools.combinations(others, n)]


def fit_errors(p: PamParameters, data: ForceMap, model: str = "force_balance") -> FitErrors:
    """Errors of model p against a force map (Seed Eqs. 2.14, 2.16, 2.17, 2.20, RMS and max %).

    The data are averaged over loading and unloading first (F_AVG). Blocked force, free and
    intermediate contraction errors skip pressures where the measurement has no blocked force
    (below the dead band) or never reaches zero force (no measured free contraction).
    """
    data = data.averaged()
    sign = 1.0 if p.kind == "contractile" else -1.0
    predicted = sign * np.maximum(sign * force(p, data.length, data.pressure, model), 0.0)
    residual = predicted - data.force
    scale = data.max_force
    per_pressure, fb, fc, ic = [], [], [], {x: [] for x in INTERMEDIATE_FRACTIONS}
    for pressure in data.pressures:
        at = data.pressure == pressure
        per_pressure.append(math.sqrt(np.mean(residual[at] ** 2)))
        stroke, measured = sign * data.contraction[at], sign * data.force[at]
        order = np.argsort(stroke)
        stroke, measured = stroke[order], measured[order]
        blocked = float(np.max(measured))
        if blocked <= 0.0:
            continue
        fb.append(abs(sign * float(force(p, p.rest_length, pressure, model)) - blocked) / blocked)
        free_measured = _measured_free_stroke(stroke, measured)
        if free_measured is None:
            continue
        try:
            free_model = free_stroke(p, pressure, model=model)
        except PamarmError:
            free_model = math.nan
        fc.append(abs(free_model - free_measured) / free_measured)
        for x in INTERMEDIATE_FRACTIONS:
            at_x = x * free_measured
            measured_x = float(np.interp(at_x, stroke, measured))
            if measured_x > 0.0:
                model_x = max(sign * float(force(p, p.rest_length * (1.0 - sign * at_x),
                                                 pressure, model)), 0.0)
                ic[x].append(abs(model_x - measured_x) / measured_x)

    def mean_percent(values):
        values = [v for v in values if math.isfinite(v)]
        return 100.0 * float(np.mean(values)) if values else None

    delta = float(np.mean(per_pressure))
    return FitErrors(delta=delta, delta_percent=100.0 * delta / scale,
                     rms_percent=100.0 * math.sqrt(np.mean(residual ** 2)) / scale,
                     max_percent=100.0 * float(np.max(np.abs(residual))) / scale,
                     blocked_force=mean_percent(fb), free_contraction=mean_percent(fc),
                     intermediate={x: mean_percent(v) for x, v in ic.items()},
                     n_samples=len(data.force), n_pressures=len(data.pressures))


def _measured_free_stroke(stroke, measured, slack_fraction=0.05):
    """Measured free stroke (seed's max(Delta L_meas)) of one pressure's curve, or None.

    A curve that ends near zero force (below slack_fraction of its blocked force) gives its
    last stroke. A zero after positive samples brackets the crossing; a coarse map's zero
    is a slack reading, so the crossing is taken where the secant through the last two
    positive samples reaches zero, kept inside the bracket. With a single positive sample
    (the blocked force) the map does not resolve the free stroke: None.
    """
    below = np.flatnonzero(measured <= 0.0)
    if len(below) == 0:
        small = measured[-1] < slack_fraction * np.max(measured)
        return float(stroke[-1]) if small and stroke[-1] > 0 else None
    j = below[0]
    if j < 2:
        return None
    s0, s1, f0, f1 = stroke[j - 2], stroke[j - 1], measured[j - 2], measured[j - 1]
    crossing = s0 + (s1 - s0) * f0 / (f0 - f1) if f0 != f1 else stroke[j]
    return float(min(max(crossing, stroke[j - 1]), stroke[j]))
