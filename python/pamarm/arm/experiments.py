"""The seed's arm experiments in simulation (Ch. 5 Sec. 5.4, Ch. 6 Sec. 6.3).

Ch. 5: one section, one PAM pressurized, bending angle against pressure for added loads
0-2268 g with and without ossicles (Figs. 5.7, 5.8). Ch. 6: the three-section arm with one
active PAM per section pressurized distal first (the five distinct motions of Sec. 6.3),
and the workspace area with and without ossicles (Sec. 6.3.2, Fig. 6.11).
"""

import numpy as np
import pandas as pd

from ..errors import InputError
from .description import PAMS_PER_SECTION, default_arm, with_ossicles
from .statics import P_MAX_GAUGE, PressureRamp
from .workspace import SEED_SHRINK, SEED_WORKSPACE_LOADS, combinations, workspace

SEED_BENDING_LOADS = (0.0, 0.050, 0.110, 0.170, 0.250, 0.310, 0.390, 0.450, 1.134, 2.268)
"""Added loads (kg) of the single-section experiment, Seed Sec. 5.4 / Fig. 5.8."""


def _model(description):
    from .dynamics import ArmModel
    return ArmModel(description, buckling=True)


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
