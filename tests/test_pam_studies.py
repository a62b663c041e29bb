"""Tests of the parametric studies: the trends and matchings the seed reports (Ch. 2-3)."""

import math

import numpy as np
import pytest

from pamarm.pam import studies
from pamarm.pam.gaylord import gaylord_blocked_force
from pamarm.pam.force_balance import corrected_pressure
from pamarm.pam.presets import load_preset
from pamarm.pam.studies import CH3_STATEMENTS, ch3_deadband, ch3_statements


def test_section_3_4_1_blocked_force_matching():
    # Sec. 3.4.1: 61.15 deg was chosen so the 1 cm contractile PAM matches the blocked
    # force of the 2.5 cm extensile one; the 2.5 cm contractile gives "nearly 1400 N"
    table = studies.pam_set_study(pressures=[552e3]).set_index("preset")
    small_c = table.loc["small_contractile_1cm", "blocked_force"]
    large_e = table.loc["large_extensile_2p5cm", "blocked_force"]
    assert small_c == pytest.approx(-large_e, rel=0.03)
    assert 1200 < table.loc["large_contractile_2p5cm", "blocked_force"] < 1400
    # contractile PAMs of the same braid angle have nearly the same work density, and
    # more than the extensile ones (Figs. 3.11, 3.12)
    wd = table["work_density"]
    assert wd["small_contractile_1cm"] == pytest.approx(wd["large_contractile_2p5cm"], rel=0.05)
    assert min(wd["small_contractile_1cm"], wd["large_contractile_2p5cm"]) > \
        max(wd["small_extensile_0p85cm"], wd["large_extensile_2p5cm"])
    eta = table["cycle_efficiency"]
    assert eta["large_contractile_2p5cm"] > eta["large_extensile_2p5cm"]


def test_braid_angle_study_trends_figs_3_16_3_17():
    table = studies.braid_angle_study(contractile_angles_deg=[40, 50, 60, 70],
                                      extensile_angles_deg=[10, 20, 30])
    assert set(table["pam"]) == set(studies.SET_PAMS)
    assert (table["note"] == "").all()
    for pam, rows in table.groupby("pam"):
        rows = rows.sort_values("braid_angle_deg")
        distance = np.abs(rows["braid_angle_deg"] - 35.26).to_numpy()
        force = np.abs(rows["blocked_force"]).to_numpy()
        # blocked force grows away from the neutral angle, on both sides (Fig. 3.16)
        assert np.all(np.diff(force[np.argsort(distance)]) > 0), pam
        # sign follows the kind; with the Eq. 3.2 form it is Gaylord's Eq. 3.1 at P'
        assert np.all(np.sign(rows["blocked_force"]) == (1 if rows["kind"].iloc[0] == "contractile" else -1))
        first = rows.iloc[0]
        p = [q for q in studies.section_3_4_1_pams() if q.name == pam][0]
        p = p.replace(braid_angle=math.radians(first["braid_angle_deg"]))
        assert first["blocked_force"] == pytest.approx(
            gaylord_blocked_force(p, corrected_pressure(first["pressure"], p.deadband_pressure)), rel=1e-9)
    # extensile free stroke grows as the angle falls (Fig. 3.17)
    ext = table[table["pam"] == "large_extensile_2p5cm"].sort_values("braid_angle_deg")
    assert np.all(np.diff(ext["free_stroke"].to_numpy()) < 0)


def test_bladder_thickness_study_figs_2_14_2_15():
    table = studies.bladder_thickness_study(pressures=[207e3, 414e3, 621e3])
    assert table["volume_ratio"].round(2).tolist()[::3] == [0.75, 0.69, 0.64, 0.58, 0.44]
    for pressure, rows in table.groupby("pressure"):
        rows = rows.sort_values("volume_ratio")
        # thicker bladders: less blocked force and less free contraction (Sec. 2.4.1)
        assert np.all(np.diff(rows["blocked_force"].to_numpy()) < 0), pressure
        assert np.all(np.diff(rows["free_contraction"].to_numpy()) < 0), pressure


def test_known_load_study_figs_3_13_3_15():
    table = studies.known_load_study(pressures=[414e3], loads=[0, 50, 100])
    for pam, rows in table.groupby("pam"):
        strokes = rows.sort_values("load")["stroke"].to_numpy()
        assert np.all(np.diff(strokes) <= 0) and strokes[0] > 0, pam
    assert np.allclose(table["work"], table["load"] * table["stroke"])


def test_the_dead_band_derived_from_ch3_meets_the_other_two_statements_within_15_percent():
    """Seed Sec. 3.2-3.3 on the 1 cm contractile PAM (the arm's): 50 N more blocked force
    than the extensile PAMs at 552 kPa, near zero force at 207 kPa, about 24 % free stroke.
    The dead band solved from the first (186.8 kPa, docs/arm_statics.md) gives the other two
    within 15 % (5.5 % of the 552 kPa blocked force at 207 kPa, 25.3 % free contraction),
    and it is the preset's (to the 0.1 kPa it is written with); P_DB = 0 misses all three
    (+198 N, 37 %, 28.7 %)."""
    preset = load_preset("small_contractile_1cm")
    P_DB = ch3_deadband()
    assert 150e3 < P_DB < 220e3
    assert preset.deadband_pressure == pytest.approx(P_DB, abs=50.0)
    claims = ch3_statements(preset.replace(deadband_pressure=P_DB))
    assert claims["blocked_force_margin_N"] == pytest.approx(
        CH3_STATEMENTS["blocked_force_margin_N"], rel=1e-6)            # solved for
    assert 0.0 < claims["force_fraction_207kPa"] < 0.15
    assert claims["free_contraction"] == pytest.approx(CH3_STATEMENTS["free_contraction"],
                                                       rel=0.15)
    bare = ch3_statements(preset.replace(deadband_pressure=0.0))
    assert bare["blocked_force_margin_N"] > 1.15 * CH3_STATEMENTS["blocked_force_margin_N"]
    assert bare["force_fraction_207kPa"] > 0.15
    assert bare["free_contraction"] > 1.15 * CH3_STATEMENTS["free_contraction"]
