"""Parametric studies of the seed as tables (pandas DataFrames, SI columns, no plotting):
the braid-angle study of Ch. 3 (Figs. 3.16-3.21), the PAM-set and known-load comparisons
of Sec. 3.4.1 (Figs. 3.9-3.15) and the bladder-thickness study of Ch. 2 (Figs. 2.14, 2.15);
and the seed's Sec. 3.2 statements on the arm's 1 cm contractile PAM (ch3_statements).
"""

import math

import numpy as np
import pandas as pd

from ..errors import InputError, NoSolutionError
from . import metrics
from .geometry import volume_ratio
from .models import check_model
from .parameters import NEUTRAL_BRAID_ANGLE, PamParameters
from .presets import load_preset

STUDY_PRESSURE = 552e3
"""Pa gauge: the top test pressure of Ch. 3 (80 psi), used where the seed names none."""

SET_PAMS = ("small_extensile_0p85cm", "large_extensile_2p5cm",
            "large_contractile_2p5cm", "small_contractile_1cm")
"""The four PAMs of Table 3.1."""

SET_LENGTH = 0.19
SET_DEADBAND = 75.85e3
SET_ANGLES_DEG = {"contractile": 61.15, "extensile": 13.5}


def section_3_4_1_pams() -> list:
    """The Table 3.1 PAMs as set up in Sec. 3.4.1: length 19 cm, P_DB = 75.85 kPa for all,
    contractile braid angles 61.15 deg (matched blocked force), extensile 13.5 deg."""
    pams = []
    for name in SET_PAMS:
        p = load_preset(name)
        angle = math.radians(SET_ANGLES_DEG[p.kind])
        pams.append(p.replace(rest_length=SET_LENGTH, deadband_pressure=SET_DEADBAND, braid_angle=angle))
    return pams


def _metrics_row(p: PamParameters, pressure: float, model: str) -> dict:
    """summary() of one PAM, with NaN metrics and a note where no free stroke exists."""
    try:
        row = metrics.summary(p, pressure, model)
        row["note"] = ""
    except NoSolutionError as error:
        row = {"preset": p.name, "kind": p.kind, "model": model, "pressure": pressure,
               "blocked_force": metrics.blocked_force(p, pressure, model)}
        for key in ("free_length", "free_stroke", "cycle_work", "max_internal_volume",
                    "cycle_efficiency", "work_density"):
            row[key] = float("nan")
        row["note"] = str(error)
    return row


def braid_angle_study(pams=None, contractile_angles_deg=None, extensile_angles_deg=None,
                      pressure: float = STUDY_PRESSURE, model: str = "force_balance") -> pd.DataFrame:
    """Blocked force, free stroke, cycle work, maximum volume, efficiency and work density
    against braid angle (seed Sec. 3.4.3, Figs. 3.16-3.21).

    Each PAM (default: section_3_4_1_pams()) keeps its diameter, length, bladder and
    law, and is swept over the angles of its kind (default 36-85 deg contractile, 5-34 deg
    extensile, 1 deg steps). One row per PAM and angle; blocked_force is signed.
    """
    check_model(model)
    pams = section_3_4_1_pams() if pams is None else list(pams)
    angles = {
        "contractile": np.arange(36.0, 86.0, 1.0) if contractile_angles_deg is None
        else np.asarray(contractile_angles_deg, dtype=float),
        "extensile": np.arange(5.0, 35.0, 1.0) if extensile_angles_deg is None
        else np.asarray(extensile_angles_deg, dtype=float),
    }
    rows = []
    for p in pams:
        for angle in angles[p.kind]:
            theta = math.radians(angle)
            if (theta > NEUTRAL_BRAID_ANGLE) != (p.kind == "contractile"):
                raise InputError(f"{p.kind}_angles_deg", angle, f"angles on the {p.kind} side of 35.26 deg")
            row = _metrics_row(p.replace(braid_angle=theta), pressure, model)
            row.update(pam=p.name, braid_angle_deg=angle)
            rows.append(row)
    columns = ["pam", "kind", "braid_angle_deg", "pressure", "blocked_force", "free_stroke",
               "free_length", "cycle_work", "max_internal_volume", "cycle_efficiency",
               "work_density", "model", "note"]
    return pd.DataFrame(rows)[columns]


def pam_set_study(pams=None, pressures=None, model: str = "force_balance") -> pd.DataFrame:
    """Isobaric cycle metrics of a set of PAMs against pressure (seed Sec. 3.4.1,
    Figs. 3.8-3.12; default: section_3_4_1_pams() at 207-552 kPa in 69 kPa steps)."""
    check_model(model)
    pams = section_3_4_1_pams() if pams is None else list(pams)
    pressures = np.arange(3, 9) * 68.95e3 if pressures is None else np.asarray(pressures, dtype=float)
    rows = []
    for p in pams:
        for pressure in pressures:
            row = _metrics_row(p, float(pressure), model)
            row["corrected_pressure"] = max(float(pressure) - p.deadband_pressure, 0.0)
            rows.append(row)
    return pd.DataFrame(rows)


def known_load_study(pams=None, pressures=None, loads=None, model: str = "force_balance") -> pd.DataFrame:
    """Stroke, work and work density of each PAM lifting a static load, over loads and
    pressures (seed Figs. 3.13-3.15). Default loads: 0-300 N in 10 N steps."""
    check_model(model)
    pams = section_3_4_1_pams() if pams is None else list(pams)
    pressures = np.arange(3, 9) * 68.95e3 if pressures is None else np.asarray(pressures, dtype=float)
    loads = np.arange(0.0, 301.0, 10.0) if loads is None else np.asarray(loads, dtype=float)
    rows = []
    for p in pams:
        for pressure in pressures:
            for load in loads:
                try:
                    stroke = metrics.load_stroke(p, pressure, load, model)
                    density = metrics.load_work_density(p, pressure, load, model) if stroke > 0 else 0.0
                except NoSolutionError:
                    stroke = density = float("nan")
                rows.append({"pam": p.name, "kind": p.kind, "pressure": float(pressure), "load": float(load),
                             "stroke": stroke, "work": load * stroke, "work_density": density})
    return pd.DataFrame(rows)


TABLE_2_2_THICKNESSES = (0.80e-3, 0.71e-3, 0.64e-3, 0.56e-3, 0.40e-3)
"""m: bladder thicknesses of the PAMs a-e of Table 2.2 (outer diameter 3.175 mm)."""


def bladder_thickness_study(base: PamParameters = None, thicknesses=TABLE_2_2_THICKNESSES,
                            pressures=None, braid_angle_deg: float = 72.8, rest_length: float = 0.0452,
                            model: str = "force_balance") -> pd.DataFrame:
    """Blocked force and free contraction against pressure for several bladder thicknesses
    at a common braid angle and length (seed Sec. 2.4.1, Figs. 2.14, 2.15).

    base (default: preset thickness_study_e) supplies outer radius, dead band and bladder
    law; the seed identified one law per PAM (Fig. 2.12, not tabulated), so with the
    default borrowed law the differences come from the wall geometry alone. Default
    pressures: 69-621 kPa in 69 kPa steps (Sec. 2.3).
    """
    check_model(model)
    base = load_preset("thickness_study_e") if base is None else base
    pressures = np.arange(1, 10) * 68.95e3 if pressures is None else np.asarray(pressures, dtype=float)
    rows = []
    for t0 in thicknesses:
        p = base.replace(bladder_thickness=float(t0), braid_angle=math.radians(braid_angle_deg),
                         rest_length=rest_length)
        for pressure in pressures:
            try:
                contraction = metrics.free_contraction(p, float(pressure), model)
            except NoSolutionError:
                contraction = float("nan")
            rows.append({
                "bladder_thickness": float(t0),
                "t_over_R": float(t0) / p.outer_radius,
                "volume_ratio": float(volume_ratio(float(t0), p.outer_radius)),
                "pressure": float(pressure),
                "corrected_pressure": max(float(pressure) - p.deadband_pressure, 0.0),
                "blocked_force": metrics.blocked_force(p, float(pressure), model),
                "free_contraction": contraction,
            })
    return pd.DataFrame(rows)


CH3_STATEMENTS = {"blocked_force_margin_N": 50.0, "free_contraction": 0.24}
"""Seed Sec. 3.2 on the small contractile PAM (the arm's): "up to 50 N blocked force more
than the extensile PAMs after overcoming its higher dead-band pressure" (at the top test
pressure, 552 kPa) and "approximately 24% free stroke"; Sec. 3.3 adds that its 207 kPa case
has "near zero force levels" (no number: ch3_statements gives the fraction of the 552 kPa
blocked force)."""


def ch3_statements(pam: PamParameters = None, model: str = "force_balance") -> dict:
    """What the force law of `pam` (default the preset small_contractile_1cm) gives for the
    three Ch. 3 statements of CH3_STATEMENTS, with the Table 3.1 extensile presets: the
    blocked force at 552 kPa above the larger extensile one (N), the 207 kPa blocked force
    as a fraction of the 552 kPa one, the free contraction at 552 kPa (Seed Eqs. 2.8, 3.2)."""
    pam = load_preset("small_contractile_1cm") if pam is None else pam
    extensile = max(abs(metrics.blocked_force(load_preset(name), STUDY_PRESSURE, model))
                    for name in SET_PAMS if load_preset(name).kind == "extensile")
    blocked = metrics.blocked_force(pam, STUDY_PRESSURE, model)
    return {"blocked_force_margin_N": blocked - extensile,
            "force_fraction_207kPa": metrics.blocked_force(pam, 207e3, model) / blocked,
            "free_contraction": metrics.free_contraction(pam, STUDY_PRESSURE, model)}


def ch3_deadband(pam: PamParameters = None, model: str = "force_balance") -> float:
    """The dead band (gauge Pa) at which `pam` (default small_contractile_1cm) meets the
    50 N statement of CH3_STATEMENTS exactly: at L0 both bladder strains vanish and the
    blocked force is (P - P_DB) pi R0^2 (2 tan^2 theta0 - 1) (Seed Eqs. 2.8, 3.1-3.2), so
    P_DB = 552 kPa - (F_extensile + 50 N) / (pi R0^2 (2 tan^2 theta0 - 1))."""
    pam = load_preset("small_contractile_1cm") if pam is None else pam
    margin = ch3_statements(pam.replace(deadband_pressure=0.0), model)["blocked_force_margin_N"]
    slope = math.pi * pam.outer_radius ** 2 * (2.0 * math.tan(pam.braid_angle) ** 2 - 1.0)
    return STUDY_PRESSURE - (STUDY_PRESSURE * slope - margin
                             + CH3_STATEMENTS["blocked_force_margin_N"]) / slope
