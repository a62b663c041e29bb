"""The section's structure: buckling tubes of unbraced PAMs, the ossicle stack, the model with
the new terms off, the Ch. 5 calibration statements and the Ch. 6 validation."""

import casadi as ca
import numpy as np
import pytest

from pamarm.arm import default_arm
from pamarm.arm.buckling import buckling_load, column_constants, column_force, column_potential
from pamarm.arm.description import with_ossicles
from pamarm.arm.dynamics import ArmModel
from pamarm.arm.experiments import (calibrate_confinement, ch5_statements, ossicle_area_ratio)
from pamarm.arm.kinematics import chain
from pamarm.arm.ossicles import engagement_force, ossicle_potential, stack_potential
from pamarm.pam.actuator import extended_force
from pamarm.pam.models import force
from pamarm.pam.presets import load_preset

PAM = load_preset("small_contractile_1cm")


def test_tube_constants_from_the_preset():
    E, R0, r0, L0 = 1305e3, 0.005, 0.005 - 0.00081, 0.27
    critical, axial, post = column_constants(PAM)
    assert buckling_load(PAM) == critical == pytest.approx(np.pi ** 3 * E * (R0 ** 4 - r0 ** 4)
                                                           / L0 ** 2)
    assert axial == pytest.approx(E * np.pi * (R0 ** 2 - r0 ** 2) / L0)
    assert post == pytest.approx(critical / (2 * L0))          # elastica, P/Pcr = 1 + D/2L
    assert column_constants(PAM, 13.0)[0] == pytest.approx(13.0 * critical)
    assert column_constants(PAM, 13.0, post_slope=20.0)[2] == 20.0   # the study's override


def test_bare_section_law_through_the_buckling_point():
    """Zero force at zero compression, monotone, force and stiffness continuous (no corner)
    through the buckling point delta = F_cr / k, Euler's load reached, then the slow
    post-buckling rise."""
    critical, axial, post = column_constants(PAM)
    knee = critical / axial
    delta = np.linspace(0.0, 20 * knee, 20001)
    F = column_force(PAM, delta)
    assert F[0] == 0.0
    assert np.all(np.diff(F) > 0.0)
    stiffness = np.diff(F) / np.diff(delta)
    assert np.max(np.abs(np.diff(stiffness))) < 1e-3 * axial      # no jump anywhere
    assert stiffness[0] == pytest.approx(axial + post, rel=1e-3)
    assert F[-1] == pytest.approx(critical + post * delta[-1], rel=1e-6)
    assert column_force(PAM, 0.5 * knee) < 0.5 * critical < column_force(PAM, 2 * knee)


def test_column_energy_is_consistent_with_its_force():
    """-dU/dq from AD equals finite differences of U and, past the onset, the law F(delta)."""
    q = ca.SX.sym("q")
    U = column_potential(PAM, q, 13.0)
    dU = ca.Function("dU", [q], [ca.gradient(U, q), ca.hessian(U, q)[0]])
    energy = ca.Function("U", [q], [U])
    for value in (0.01, 0.0, -5e-5, -1e-3, -0.01, -0.05):
        h = 1e-9 if abs(value) < 1e-4 else 1e-7     # the onset is 0.1 mm wide
        fd = float(energy(value + h) - energy(value - h)) / (2 * h)
        assert float(dU(value)[0]) == pytest.approx(fd, rel=1e-6, abs=1e-9)
    assert float(dU(0.01)[0]) == 0.0 and float(dU(0.01)[1]) == 0.0   # tension: the braid's
    delta = 0.02
    shifted = delta - 0.5e-4                                          # smooth_hinge onset
    assert -float(dU(-delta)[0]) == pytest.approx(column_force(PAM, shifted, 13.0), rel=1e-12)
    assert float(dU(-delta)[1]) > 0.0
    stiffer = ca.Function("dU", [q], [ca.gradient(column_potential(PAM, q, 13.0, 20.0), q)])
    assert -float(stiffer(-delta)[0]) == pytest.approx(column_force(PAM, shifted, 13.0, 20.0),
                                                       rel=1e-12)


def test_stack_engages_smoothly_and_only_when_shortened():
    K, w = 2e4, 1e-3
    h = ca.SX.sym("h")
    V = stack_potential(h, 0.27, K, w)
    f = ca.Function("f", [h], [V, ca.gradient(V, h), ca.hessian(V, h)[0]])
    assert [float(v) for v in f(0.271)] == [0.0, 0.0, 0.0]
    for d in (1e-4, 1e-3, 5e-3):
        assert -float(f(0.27 - d)[1]) == pytest.approx(engagement_force(d, K, w), rel=1e-12)
    assert float(f(0.27 - 0.05)[1]) == pytest.approx(-K * 0.05, rel=1e-3)


def test_new_terms_off_equal_the_constant_curvature_model():
    """slack, contact and buckling off: gravity of the centres of gravity plus the ossicles'
    bending limit (assembled here from kinematics) and the seed's law, to 1e-12."""
    for ossicles in (True, False):
        arm = with_ossicles(default_arm(3), ossicles).replace(payload_mass=0.1)
        model = ArmModel(arm, slack=False, contact=False, buckling=False)
        q_sym = ca.SX.sym("q", 9)
        poses = chain(arm, q_sym)
        rng = np.random.default_rng(3)
        for _ in range(5):
            q = rng.uniform(-0.02, 0.01, 9)
            P = rng.uniform(0.0, 621e3, 9)
            potential = 0.0
            for section, pose in zip(arm.sections, poses):
                potential -= 9.80665 * (section.mass * pose.centroid[2]
                                        + section.divider_mass * pose.divider_centre[2])
                if ossicles:
                    bx, by = pose.bending
                    potential += ossicle_potential(bx * bx + by * by, section.ossicle_limit_angle,
                                                   section.ossicle_stiffness,
                                                   section.ossicle_transition)
            own = float(model.potential(q, 0.0))
            assert own == pytest.approx(float(ca.Function("V", [q_sym], [potential])(q)),
                                        rel=1e-12, abs=1e-12)
            law = [force(PAM, 0.27 + qk, Pk) for qk, Pk in zip(q, P)]
            assert np.asarray(model.pam_forces(q, P)).ravel() == pytest.approx(law, rel=1e-12,
                                                                              abs=1e-12)
            assert [float(extended_force(PAM, 0.27 + qk, Pk)) for qk, Pk in zip(q, P)] == law


def test_ch5_statements_hold():
    """Sec. 5.5 and Ch. 7: bare 500 g at 30 deg (the calibration, within 3 deg), ossicles
    >= 2258 g at 30 deg, 1134 g over 40 deg with and under 30 without."""
    rows = ch5_statements()
    assert all(row["holds"] for row in rows), rows


def test_confinement_default_is_the_ch5_calibration():
    """The documented default of pam_confinement is what calibrate_confinement finds on
    Ch. 5 (bare 500 g at 30 deg); a change of the model that moves it shows here."""
    default = default_arm(1).sections[0].pam_confinement
    assert calibrate_confinement() == pytest.approx(default, rel=0.02)


def test_ch6_ratio_rises_with_load():
    """Sec. 6.3.2 / Fig. 6.11: the ossicle arm's advantage grows over the seed's five loads
    (the study as the report runs it, 8 pressure steps per section)."""
    table, _ = ossicle_area_ratio(n_steps=8)
    assert np.all(np.diff(table["ratio"]) > 0.0), table


@pytest.mark.xfail(strict=True, reason="the bare arm reaches about a third of the ossicle "
                   "arm's area unloaded (ratio 2.6 here, 2.4 over the shrink sweep; seed 1.15): "
                   "its passive sections swing back under the lower arm's weight and its "
                   "pressurized ones shorten as their tubes fold; limiting the bare curl, the "
                   "tubes' bending stiffness or sub-segments do not close it "
                   "(benchmarks/bench_bare_sections.py, docs/arm_statics.md)")
def test_ch6_unloaded_ratio_near_one():
    table, _ = ossicle_area_ratio(loads=(0.0,), n_steps=4)
    assert 0.8 <= table["ratio"][0] <= 1.5
