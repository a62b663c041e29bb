"""Identification: recovery of known parameters from synthetic data, the Festo DMSP-20-300
3 % figure, the structure search, Mooney-Rivlin coefficients and the seed's error measures."""

import math

import numpy as np
import pytest

from pamarm.errors import InputError
from pamarm.pam.force_map import festo_force_map_path, read_force_map
from pamarm.pam.identification import all_structures, fit_errors, identify, parse_powers
from pamarm.pam.models import force
from pamarm.pam.presets import load_preset
from pamarm.pam.structure_search import search_structures

FESTO = festo_force_map_path()
PRESSURES = np.arange(3, 9) * 68.95e3
CONTRACTIONS = np.linspace(0.0, 0.30, 13)


def synthetic_map(tmp_path, p, model="force_balance", noise=0.005, header_extra=""):
    """Force map of the model p (slack shows as 0) with Gaussian noise, fixed seed, as CSV."""
    rng = np.random.default_rng(0)
    rows = []
    scale = float(force(p, p.rest_length, PRESSURES[-1], model))
    for P in PRESSURES:
        L = p.rest_length * (1.0 - CONTRACTIONS)
        F = np.maximum(force(p, L, P, model), 0.0)
        F = np.where(F > 0, np.maximum(F + noise * scale * rng.standard_normal(len(L)), 0.0), 0.0)
        rows += [f"{P / 1e3:.3f},{l * 1e3:.4f},{f:.4f}" for l, f in zip(L, F)]
    path = tmp_path / "synthetic.csv"
    path.write_text(f"# rest_length_m={p.rest_length}\n# outer_diameter_m={2 * p.outer_radius}\n"
                    + header_extra + "pressure_kPa,length_mm,force_N\n" + "\n".join(rows) + "\n")
    return read_force_map(path)


@pytest.fixture(scope="module")
def festo():
    return read_force_map(FESTO)


def test_recovers_braid_angle_deadband_and_law_from_noisy_synthetic_data(tmp_path):
    truth = load_preset("small_contractile_1cm").replace(deadband_pressure=40e3)
    data = synthetic_map(tmp_path, truth,
                         header_extra=f"# bladder_thickness_m={truth.bladder_thickness}\n")
    result = identify(data, powers=(1, 3))
    p = result.parameters
    assert result.fitted == ("braid_angle", "deadband_pressure")
    assert math.degrees(p.braid_angle) == pytest.approx(math.degrees(truth.braid_angle), abs=0.3)
    assert p.deadband_pressure == pytest.approx(40e3, abs=6e3)
    # the bladder law is recovered where it matters: the stress over the working strains
    strains = np.linspace(-0.3, 0.3, 7)
    for P in (207e3, 552e3):
        true_stress = [(truth.stress_intercepts[i] + truth.stress_slopes[i] * P) for i in (0, 2)]
        fit_stress = [(p.stress_intercepts[i] + p.stress_slopes[i] * P) for i in (0, 2)]
        s_true = true_stress[0] * strains + true_stress[1] * strains ** 3
        s_fit = fit_stress[0] * strains + fit_stress[1] * strains ** 3
        assert np.max(np.abs(s_fit - s_true)) < 0.15 * np.max(np.abs(s_true))
    assert min(p.stress_intercepts + p.stress_slopes) >= 0.0  # Seed Eq. 2.13
    # the residual is the noise: RMS close to 0.5 % of the largest force
    assert result.errors.rms_percent < 0.6
    assert fit_errors(truth, data).rms_percent < 0.6


def test_recovers_mooney_rivlin_coefficients(tmp_path):
    truth = load_preset("small_contractile_1cm").replace(c10=150e3, c01=60e3)
    data = synthetic_map(tmp_path, truth, model="mooney_rivlin", noise=0.002,
                         header_extra=f"# bladder_thickness_m={truth.bladder_thickness}\n"
                                      f"# braid_angle_deg={math.degrees(truth.braid_angle)}\n")
    result = identify(data, model="mooney_rivlin")
    assert result.fitted == ()
    assert result.parameters.c10 == pytest.approx(150e3, rel=0.1)
    assert result.parameters.c01 == pytest.approx(60e3, rel=0.25)
    assert result.errors.rms_percent < 0.3


def test_festo_best_structure_reaches_three_percent_rms(festo):
    results = search_structures(festo)
    assert len(results) == 16 == len(all_structures())
    assert all(r.powers[0] == 1 for r in results)
    deltas = [r.errors.delta_percent for r in results]
    assert deltas == sorted(deltas)
    best = results[0]
    assert best.errors.rms_percent <= 3.0
    assert min(r.errors.max_percent for r in results) < 3.0
    # geometry comes out physical: contractile angle, dead band near the blocked-force line's
    assert 55.0 < math.degrees(best.parameters.braid_angle) < 75.0
    assert 30e3 < best.parameters.deadband_pressure < 60e3
    # every structure predicts the blocked force within a few percent (Seed Eq. 2.16)
    assert all(r.errors.blocked_force < 3.0 for r in results)


def test_error_measures_follow_their_definitions(festo):
    p = identify(festo, powers=(1, 3)).parameters
    errors = fit_errors(p, festo)
    model = np.maximum(force(p, festo.length, festo.pressure), 0.0)
    per_pressure = [np.sqrt(np.mean((model - festo.force)[festo.pressure == P] ** 2))
                    for P in festo.pressures]
    assert errors.delta == pytest.approx(np.mean(per_pressure))  # Seed Eq. 2.14
    rms = np.sqrt(np.mean((model - festo.force) ** 2)) / festo.force.max() * 100
    assert errors.rms_percent == pytest.approx(rms)
    assert errors.max_percent >= errors.rms_percent
    assert set(errors.intermediate) == {0.25, 0.5, 0.75}


def test_powers_must_include_the_linear_term():
    assert parse_powers("3,1") == (1, 3)
    for bad in ("2,3", "1,6", "one"):
        with pytest.raises(InputError, match="powers"):
            parse_powers(bad)
