"""The seed's arm experiments in simulation (Ch. 5 Sec. 5.4, Ch. 6 Sec. 6.3).

Ch. 5: one section, one PAM pressurized, bending angle against pressure for added loads
0-2268 g with and without ossicles (Figs. 5.7, 5.8). Ch. 6: the three-section arm with one
active PAM per section pressurized distal first (the five distinct motions of Sec. 6.3),
and the workspace area with and without ossicles (Sec. 6.3.2, Fig. 6.11).
"""

import numpy as np
import pandas as pd
from scipy.optimize import brentq

from ..errors import InputError, NoSolutionError
from .description import PAMS_PER_SECTION, default_arm, with_ossicles
from .statics import P_MAX_GAUGE, PressureRamp
from .workspace import (SEED_SHRINK, SEED_WORKSPACE_LOADS, bounded_region, combinations,
                        workspace)

SEED_BENDING_LOADS = (0.0, 0.050, 0.110, 0.170, 0.250, 0.310, 0.390, 0.450, 1.134, 2.268)
"""Added loads (kg) of the single-section experiment, Seed Sec. 5.4 / Fig. 5.8."""


SEED_BARE_CAPACITY = (0.5, np.radians(30.0))
"""One section without ossicles bends 30 deg with 500 g (Seed Ch. 7: "introducing ossicles
increased the load capacity from 500 g to 2258 g while bending 30 deg")."""

SEED_OSSICLE_CAPACITY = (2.258, np.radians(30.0))
"""The same section with ossicles: 2258 g at 30 deg (same sentence)."""

SEED_PAIR = (1.134, np.radians(40.0), np.radians(30.0))
"""Sec. 5.5: with 1134 g over 40 deg with ossicles, under 30 deg without."""

SEED_SHRINK_SWEEP = tuple(np.round(np.linspace(0.0, 1.0, 11), 3))
"""Shrink factors of the seed's sweep (Sec. 6.3.2: "from s = 0 to s = 1"; its step is not
given, 0.1 here); the unloaded area ratio averaged over it was 1.15."""


def _model(description):
    from .dynamics import SEED_PHYSICS, ArmModel
    return ArmModel(description, **SEED_PHYSICS)


def largest_angle(description, payload, pressures=None, active: int = 0) -> float:
    """Largest bending angle (rad) of a one-section arm while PAM `active` is ramped 0-621 kPa
    (28 steps, as bending_experiment) with `payload` at the tip plate."""
    pressures = np.linspace(0.0, P_MAX_GAUGE, 28)[1:] if pressures is None else pressures
    ramp, best = PressureRamp(_model(description), payload), 0.0
    for pressure in pressures:
        vector = np.zeros(PAMS_PER_SECTION)
        vector[active] = pressure
        solution = ramp.advance(vector)
        if solution.converged:
            best = max(best, float(solution.theta[0]))
    return best


def with_confinement(description, confinement: float):
    """The arm with every section's pam_confinement set (pamarm.arm.buckling)."""
    return description.replace(sections=tuple(s.replace(pam_confinement=confinement)
                                              for s in description.sections))


def calibrate_confinement(description=None, capacity=SEED_BARE_CAPACITY) -> float:
    """The pam_confinement at which the bare section's largest angle with the capacity load
    is the seed's (500 g at 30 deg, Ch. 5 only): Brent's method on log(confinement) in
    [1, 1000]. NoSolutionError when no confinement in that range reaches it."""
    load, angle = capacity
    bare = with_ossicles(default_arm(1) if description is None else description, False)

    def excess(log_confinement):
        return largest_angle(with_confinement(bare, float(np.exp(log_confinement))), load) - angle

    low, high = 0.0, np.log(1000.0)
    if excess(low) > 0.0 or excess(high) < 0.0:
        raise NoSolutionError(f"no pam_confinement in [1, 1000] bends the bare section "
                              f"{np.degrees(angle):g} deg with {load * 1e3:g} g")
    return float(np.exp(brentq(excess, low, high, xtol=1e-4)))


def bending_experiment(description=None, loads=SEED_BENDING_LOADS, pressures=None,
                       active: int = 0) -> pd.DataFrame:
    """Bending angle of one section against the pressure of one PAM, per load and ossicle case.

    Seed Sec. 5.4 / Figs. 5.7-5.8: the load hangs at the tip plate; the pressure is raised in
    steps (continuation) and the equilibrium angle recorded. Columns: load_g, ossicles,
    pressure_kPa, theta_deg, stable, converged.
    """
    description = default_arm(1) if description is None else description
    if description.n_sections != 1:
        raise InputError("description", f"{description.n_sections} sections",
                         "a single-section arm (use three_section_tests for more)")
    if active not in (0, 1, 2):
        raise InputError("active", active, "a PAM index 0, 1 or 2")
    pressures = np.linspace(0.0, P_MAX_GAUGE, 28) if pressures is None else np.asarray(pressures)
    rows = []
    for ossicles in (True, False):
        model = _model(with_ossicles(description, ossicles))
        for load in loads:
            ramp = PressureRamp(model, load)
            for pressure in pressures:
                vector = np.zeros(3)
                vector[active] = pressure
                solution = ramp.advance(vector)
                rows.append({"load_g": load * 1e3, "ossicles": ossicles,
                             "pressure_kPa": pressure / 1e3,
                             "theta_deg": float(np.degrees(solution.theta[0])),
                             "stable": solution.stable, "converged": solution.converged})
    return pd.DataFrame(rows)


def pressure_for_angle(curves: pd.DataFrame, theta_deg) -> pd.DataFrame:
    """Pressure (kPa) that reaches each angle on each curve, NaN where it is never reached.

    Interpolates the converged, stable part of a bending_experiment curve (Fig. 5.8's view:
    pressure needed for a given angle and load). Columns: load_g, ossicles, theta_deg,
    pressure_kPa.
    """
    rows = []
    for (load, ossicles), part in curves.groupby(["load_g", "ossicles"]):
        part = part[part["converged"] & part["stable"]].sort_values("pressure_kPa")
        theta = np.maximum.accumulate(part["theta_deg"].to_numpy())
        pressure = part["pressure_kPa"].to_numpy()
        for angle in np.atleast_1d(theta_deg):
            reached = len(theta) > 1 and theta[0] <= angle <= theta[-1]
            value = float(np.interp(angle, theta, pressure)) if reached else float("nan")
            rows.append({"load_g": load, "ossicles": ossicles, "theta_deg": float(angle),
                         "pressure_kPa": value})
    return pd.DataFrame(rows)


def representative_combinations(description) -> list:
    """The distinct one-active-PAM-per-section motions up to symmetry (Seed Sec. 6.3.2).

    Rotating by 120 deg about the base axis and reflecting about the plane of the proximal
    PAM 1 map every combination to an equivalent one; for the seed's three sections the 27
    combinations fall into 5 classes, the five tests of Sec. 6.3. Returns one per class.
    """
    angles = [np.asarray(s.pam_angles) for s in description.sections]
    mirror_axis = angles[0][0]

    def index_of(section, angle):
        gaps = np.abs(np.angle(np.exp(1j * (angles[section] - angle))))
        best = int(np.argmin(gaps))
        return best if gaps[best] < 1e-6 else None

    def image(combination, rotation, reflect):
        result = []
        for i, j in enumerate(combination):
            angle = angles[i][j]
            angle = 2.0 * mirror_axis - angle if reflect else angle
            result.append(index_of(i, angle + rotation))
        return None if None in result else tuple(result)

    seen, representatives = set(), []
    for combination in combinations(description.n_sections):
        if combination in seen:
            continue
        representatives.append(combination)
        for rotation in (0.0, 2.0 * np.pi / 3.0, 4.0 * np.pi / 3.0):
            for reflect in (False, True):
                mapped = image(combination, rotation, reflect)
                if mapped is not None:
                    seen.add(mapped)
    return representatives


def three_section_tests(description=None, loads=SEED_WORKSPACE_LOADS, tests=None,
                        n_steps: int = 8, p_max: float = P_MAX_GAUGE) -> pd.DataFrame:
    """Ch. 6 tests in simulation: each motion pressurized distal, medial, then proximal.

    For every test (default: representative_combinations) and load, the active PAMs are
    ramped 0 -> p_max in the seed's order (Sec. 6.3). Columns: test, combination, load_g,
    step, ramped_section, pressure_kPa, theta_deg_<i>, phi_deg_<i>, tip_x/y/z_m, stable.
    """
    description = default_arm(3) if description is None else description
    tests = representative_combinations(description) if tests is None else tests
    model = _model(description)
    n = description.n_sections
    rows = []
    for number, combination in enumerate(tests, start=1):
        for load in loads:
            ramp = PressureRamp(model, load)
            pressures, step = np.zeros(PAMS_PER_SECTION * n), 0
            for section in reversed(range(n)):
                for level in np.linspace(p_max / n_steps, p_max, n_steps):
                    pressures[PAMS_PER_SECTION * section + combination[section]] = level
                    solution = ramp.advance(pressures)
                    step += 1
                    row = {"test": number, "combination": "-".join(str(c + 1) for c in combination),
                           "load_g": load * 1e3, "step": step, "ramped_section": section + 1,
                           "pressure_kPa": level / 1e3, "stable": solution.stable,
                           "converged": solution.converged}
                    for i in range(n):
                        row[f"theta_deg_{i + 1}"] = float(np.degrees(solution.theta[i]))
                        row[f"phi_deg_{i + 1}"] = float(np.degrees(solution.phi[i]))
                    row.update(tip_x_m=solution.tip[0], tip_y_m=solution.tip[1],
                               tip_z_m=solution.tip[2])
                    rows.append(row)
    return pd.DataFrame(rows)


def ossicle_area_ratio(description=None, loads=SEED_WORKSPACE_LOADS, *, n_steps: int = 8,
                       shrink: float = SEED_SHRINK, p_max: float = P_MAX_GAUGE):
    """Bounded workspace areas with and without ossicles per load and their ratio (Fig. 6.11).

    Returns (DataFrame with load_g, area_ossicles_cm2, area_none_cm2, ratio, unconverged,
    list of the Workspace objects, ossicles and none alternating per load).
    """
    description = default_arm(3) if description is None else description
    models = {flag: _model(with_ossicles(description, flag)) for flag in (True, False)}
    rows, spaces = [], []
    for load in loads:
        pair = {flag: workspace(models[flag], load, p_max=p_max, n_steps=n_steps,
                                shrink=shrink, ossicles=flag) for flag in (True, False)}
        spaces += [pair[True], pair[False]]
        area_with, area_without = pair[True].area, pair[False].area
        rows.append({"load_g": load * 1e3, "area_ossicles_cm2": area_with * 1e4,
                     "area_none_cm2": area_without * 1e4,
                     "ratio": area_with / area_without if area_without > 0 else float("inf"),
                     "unconverged": pair[True].unconverged + pair[False].unconverged})
    return pd.DataFrame(rows), spaces


def ch5_statements(description=None) -> list:
    """The seed's single-section statements (Sec. 5.5, Ch. 7) against the model: rows of
    statement, seed, model, holds. The bare capacity is the calibration target of
    pam_confinement; the others check the model without further fitting."""
    one = default_arm(1) if description is None else description
    bare, braced = with_ossicles(one, False), with_ossicles(one, True)
    load, angle = SEED_BARE_CAPACITY
    rows = []
    reached = largest_angle(bare, load)
    rows.append({"statement": "no ossicles: 500 g reaches 30 deg (calibration)",
                 "seed": "30 deg", "model": f"{np.degrees(reached):.1f} deg",
                 "holds": bool(abs(np.degrees(reached - angle)) <= 3.0)})
    load, angle = SEED_OSSICLE_CAPACITY
    reached = largest_angle(braced, load)
    rows.append({"statement": "ossicles: >= 2258 g at 30 deg", "seed": ">= 30 deg at 2258 g",
                 "model": f"{np.degrees(reached):.1f} deg at 2258 g",
                 "holds": bool(reached >= angle)})
    load, above, below = SEED_PAIR
    with_, without = largest_angle(braced, load), largest_angle(bare, load)
    rows.append({"statement": "1134 g: over 40 deg with ossicles, under 30 without",
                 "seed": "> 40 / < 30 deg",
                 "model": f"{np.degrees(with_):.1f} / {np.degrees(without):.1f} deg",
                 "holds": bool(with_ > above and without < below)})
    return rows


def ch6_validation(description=None, *, n_steps: int = 8) -> dict:
    """The Ch. 6 workspace study, unchanged (Sec. 6.3.2, Fig. 6.11): area ratios at each
    seed load at s = 0.091, the unloaded ratio averaged over the shrink sweep, and the
    ossicle arm's area at 250 g as a fraction of its unloaded area (seed: 95 %).

    Returns {"table": DataFrame of ossicle_area_ratio, "unloaded_sweep": {s: ratio},
    "unloaded_mean": float, "kept_250g": float, "workspaces": list}.
    """
    table, spaces = ossicle_area_ratio(description, SEED_WORKSPACE_LOADS, n_steps=n_steps)
    unloaded = {float(s): _area(spaces[0], s) / _area(spaces[1], s) for s in SEED_SHRINK_SWEEP}
    loads = list(SEED_WORKSPACE_LOADS)
    heavy = loads.index(0.25)
    return {"table": table, "unloaded_sweep": unloaded,
            "unloaded_mean": float(np.mean(list(unloaded.values()))),
            "kept_250g": float(table["area_ossicles_cm2"][heavy] / table["area_ossicles_cm2"][0]),
            "workspaces": spaces}


def _area(space, shrink) -> float:
    return float(bounded_region(space.planar, shrink).area)


def seed_comparison(description=None, *, n_steps: int = 8) -> tuple:
    """The calibration (Ch. 5) and validation (Ch. 6, run unchanged) table of
    docs/arm_statics.md and `pamarm pam report --arm`: (DataFrame with chapter, statement,
    seed, model, verdict; the ch6_validation result). Ch. 6 rows carry the issue's goals
    (ratios within 25 %, 90-100 % of the area kept); the seed's text gives no ratio for the
    loads between 0 and 250 g, so those rows show the model only."""
    one = default_arm(1) if description is None else description.replace(
        sections=description.sections[:1])
    rows = [{"chapter": "5 (calibration)" if k == 0 else "5",
             "statement": r["statement"], "seed": r["seed"], "model": r["model"],
             "verdict": "holds" if r["holds"] else "fails"}
            for k, r in enumerate(ch5_statements(one))]
    validation = ch6_validation(description, n_steps=n_steps)

    def goal(value, target, tolerance=0.25):
        return "within 25 %" if abs(value / target - 1.0) <= tolerance else \
            f"x {value / target:.3g}"

    mean = validation["unloaded_mean"]
    rows.append({"chapter": "6", "statement": "area ratio unloaded, mean over shrink 0..1",
                 "seed": "1.15", "model": f"{mean:.3g}", "verdict": goal(mean, 1.15)})
    for load, ratio in zip(validation["table"]["load_g"], validation["table"]["ratio"]):
        seed = {0.0: "(min of the sweep)", 250.0: "2.6"}.get(float(load), "not given")
        verdict = goal(ratio, 2.6) if float(load) == 250.0 else "-"
        rows.append({"chapter": "6", "statement": f"area ratio at {load:g} g, s = 0.091",
                     "seed": seed, "model": f"{ratio:.3g}", "verdict": verdict})
    kept = validation["kept_250g"]
    rows.append({"chapter": "6", "statement": "ossicle arm's area at 250 g / unloaded",
                 "seed": "95 %", "model": f"{100 * kept:.0f} %",
                 "verdict": "within 90-100 %" if 0.9 <= kept <= 1.0 else "outside 90-100 %"})
    return pd.DataFrame(rows), validation
