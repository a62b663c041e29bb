"""Forward and inverse statics of the arm against independent derivations."""

import numpy as np
import pytest
from scipy.optimize import brentq

from pamarm.arm import default_arm
from pamarm.arm.build import ArmBuild
from pamarm.arm.dynamics import ArmModel
from pamarm.arm.experiments import bending_experiment, pressure_for_angle
from pamarm.arm.kinematics import chain, payload_position
from pamarm.arm.workspace import spread_targets
from pamarm.arm.statics import (P_MAX_GAUGE, SEED_MOMENT_THRESHOLD, forward_statics,
                                inverse_statics, load_moment, proximal_correction,
                                single_pam_inverse, static_balance)
from pamarm.errors import InputError, NoSolutionError
from pamarm.pam.models import force
from pamarm.pam.presets import load_preset
from pamarm.units import G_STANDARD

DEADBAND = load_preset("small_contractile_1cm").deadband_pressure
"""The arm PAM's dead band (gauge Pa, Seed Eq. 2.3): below it a PAM gives no pressure force,
so the bending pressures here are the dead band plus an effective pressure."""


@pytest.fixture(scope="module")
def one():
    return ArmModel(default_arm(1))


@pytest.fixture(scope="module")
def three():
    return ArmModel(default_arm(3))


def test_hanging_arm_at_zero_pressure_is_a_stable_straight_equilibrium(three):
    solution = forward_statics(three, np.zeros(9), payload=0.1)
    assert solution.converged and solution.stable and solution.min_stiffness > 0.0
    assert np.all(solution.theta < 1e-9)
    # the arm's own G (not the statics' gradient) balances the PAM tensions
    G = np.asarray(three.gravity(solution.q, 0.1)).ravel()
    F = np.asarray(three.pam_forces(solution.q, np.zeros(9))).ravel()
    assert np.max(np.abs(G + F)) < 1e-8
    # independent: each PAM of section i carries a third of the weight hanging below it
    # (half of its own bending section, its divider, every distal section, the payload)
    description = three.description
    pam = load_preset("small_contractile_1cm")
    for i, section in enumerate(description.sections):
        below = 0.5 * section.mass + section.divider_mass + 0.1 + sum(
            s.mass + s.divider_mass for s in description.sections[i + 1:])
        load = below * G_STANDARD / 3.0
        stretch = brentq(lambda dl: force(pam, section.rest_length + dl, 0.0) - load, 0.0, 0.01)
        assert solution.q[3 * i:3 * i + 3] == pytest.approx([stretch] * 3, rel=1e-7)


def test_jacobian_is_the_hessian_of_the_total_potential(three):
    balance = static_balance(three)
    rng = np.random.default_rng(3)
    q = rng.uniform(-0.01, 0.005, 9)
    P = DEADBAND + rng.uniform(0.0, 3e5, 9)
    r, K = balance.evaluate(q, P, 0.2)
    h = 1e-7
    numeric = np.column_stack([(balance.evaluate(q + h * e, P, 0.2)[0]
                                - balance.evaluate(q - h * e, P, 0.2)[0]) / (2 * h)
                               for e in np.eye(9)])
    assert np.allclose(K, numeric, rtol=1e-5, atol=1e-3)
    assert np.allclose(K, K.T, atol=1e-8)   # a Hessian: the balance is a gradient


@pytest.mark.parametrize("active", [0, 1, 2])
def test_pressurizing_one_pam_bends_the_section_towards_it(one, active):
    P = np.zeros(3)
    P[active] = DEADBAND + 150e3
    solution = forward_statics(one, P, payload=0.05)
    assert solution.converged and solution.stable
    assert np.degrees(solution.theta[0]) > 10.0
    wanted = one.description.sections[0].pam_angles[active]
    assert np.angle(np.exp(1j * (solution.phi[0] - wanted))) == pytest.approx(0.0, abs=1e-8)
    others = [j for j in range(3) if j != active]
    assert solution.q[active] < min(solution.q[others])


def test_more_pressure_bends_further_and_load_bends_less(one):
    angles = [forward_statics(one, [DEADBAND + p, 0, 0], payload=0.1).theta[0]
              for p in (50e3, 100e3, 200e3)]
    assert angles[0] < angles[1] < angles[2]
    loaded = forward_statics(one, [DEADBAND + 100e3, 0, 0], payload=0.45).theta[0]
    assert loaded < angles[1]


@pytest.mark.parametrize("n_sections, pressures", [
    (1, [DEADBAND + 180e3, 0.0, 0.0]),
    (3, [DEADBAND + 120e3, 0, 0, 0, DEADBAND + 90e3, 0, 0, 0, DEADBAND + 60e3]),
])
def test_forward_then_inverse_statics_returns_the_pressures(n_sections, pressures, one, three):
    model = one if n_sections == 1 else three
    forward = forward_statics(model, pressures, payload=0.11)
    inverse = inverse_statics(model, theta=forward.theta, phi=forward.phi, payload=0.11)
    assert inverse.converged
    assert inverse.pressures == pytest.approx(pressures, abs=300.0)   # Pa
    assert inverse.q == pytest.approx(forward.q, abs=1e-6)


def test_inverse_statics_to_a_tip_position(three):
    forward = forward_statics(three, [0, DEADBAND + 100e3, 0, 0, 0, 0, DEADBAND + 80e3, 0, 0],
                              payload=0.05)
    inverse = inverse_statics(three, tip=forward.tip, payload=0.05)
    assert inverse.tip == pytest.approx(forward.tip, abs=1e-7)
    assert np.all(inverse.pressures >= -1e-6) and np.all(inverse.pressures <= P_MAX_GAUGE)
    # The minimum is local: a PAM switched on pays its dead band, so from the hanging arm
    # this tip ends on three PAMs (732 kPa in all) where the forward pressures use two (554
    # kPa). Started at the forward solution it needs no more than that.
    local = inverse_statics(three, tip=forward.tip, payload=0.05, start=forward)
    assert local.tip == pytest.approx(forward.tip, abs=1e-7)
    assert local.pressures.sum() <= forward.pressures.sum() + 1.0


def test_every_equilibrium_of_the_seed_physics_arm_is_reached_by_inverse_statics():
    """Tips of forward statics (random pressures, pamarm.arm.workspace.spread_targets) on the
    default build's seed physics (slack PAMs, ossicle contact) are reachable by definition:
    inverse statics returns an equilibrium at each tip, including those (#2, #16 of the
    spread) where its minimum-pressure solve stalls from the hanging start."""
    model = ArmBuild().model()
    balance = static_balance(model)
    for kind, tip in [spread_targets(model, 17)[k] for k in (2, 16)]:
        solution = inverse_statics(model, tip=tip)
        assert np.max(np.abs(solution.tip - tip)) < 1e-6, kind
        residual = balance._evaluate_residual(solution.q, solution.pressures, 0.0)
        assert np.max(np.abs(residual)) <= 1e3 * balance.tolerance, kind
        assert np.all((solution.pressures >= 0.0) & (solution.pressures <= P_MAX_GAUGE))


@pytest.fixture(scope="module")
def seed_one():
    """The seed's Ch. 5 model: no ossicle stack contact (its procedure keeps the inactive PAM
    lengths, which would shorten the stack)."""
    return ArmModel(default_arm(1), contact=False)


def test_single_pam_procedure_solves_the_force_law_for_pressure(seed_one):
    one = seed_one
    theta = np.radians(30.0)
    solution = single_pam_inverse(one, [theta], [0], payload=0.25)
    r = one.description.sections[0].radius
    assert solution.q == pytest.approx([-1.5 * r * theta, 0.0, 0.0])     # Seed Eq. 6.4
    assert solution.theta[0] == pytest.approx(theta)
    G = np.asarray(one.gravity(solution.q, 0.25)).ravel()
    pam = load_preset("small_contractile_1cm")
    assert force(pam, 0.27 + solution.q[0], solution.pressures[0]) == pytest.approx(-G[0], rel=1e-6)
    assert solution.pressures[1:] == pytest.approx([0.0, 0.0])
    heavier = single_pam_inverse(one, [theta], [0], payload=1.134)
    steeper = single_pam_inverse(one, [np.radians(40.0)], [0], payload=0.25)
    assert heavier.pressures[0] > solution.pressures[0]
    assert steeper.pressures[0] > solution.pressures[0]


def test_unreachable_pose_names_the_nearest_reachable_one(one):
    with pytest.raises(NoSolutionError, match="not reachable.*nearest reachable pose: theta="):
        inverse_statics(one, theta=[np.radians(150.0)], phi=[0.0], payload=2.268)
    with pytest.raises(NoSolutionError, match="not reachable.*nearest reachable pose: tip="):
        inverse_statics(one, tip=[0.0, 0.0, 1.0])
    with pytest.raises(NoSolutionError, match="needs more than 621 kPa"):
        single_pam_inverse(one, [np.radians(80.0)], [0], payload=2.268)


@pytest.mark.parametrize("call, field", [
    (lambda m: forward_statics(m, [0.0, float("nan"), 0.0]), r"pressures\[1\]=nan"),
    (lambda m: forward_statics(m, [700e3, 0.0, 0.0]), r"pressures\[0\]=700000"),
    (lambda m: forward_statics(m, [0.0, 0.0]), "pressures="),
    (lambda m: forward_statics(m, [0.0, 0.0, 0.0], payload=-0.1), "payload=-0.1"),
    (lambda m: inverse_statics(m, theta=[float("nan")], phi=[0.0]), r"theta\[0\]=nan"),
    (lambda m: inverse_statics(m, tip=[0.0, 0.0]), "tip="),
    (lambda m: single_pam_inverse(m, [0.3], [3]), "active="),
])
def test_bad_input_raises_an_error_naming_the_field(one, call, field):
    with pytest.raises(InputError, match=field):
        call(one)


def test_ossicles_need_less_pressure_at_large_load_and_angle():
    """Seed Figs. 5.7-5.8: little effect at low load, less pressure and more reach under load."""
    curves = bending_experiment(loads=(0.0, 0.25, 1.134), pressures=np.linspace(0, 621e3, 25))
    assert curves["converged"].all() and curves["stable"].all()
    needed = pressure_for_angle(curves, [10.0, 30.0]).set_index(
        ["load_g", "ossicles", "theta_deg"])["pressure_kPa"]
    # unloaded: the two arms need about the same pressure ("little effect": within 10 %;
    # the ossicle stack makes the idle PAMs stretch, the bare section's tubes let it shorten)
    assert needed[(0.0, True, 10.0)] == pytest.approx(needed[(0.0, False, 10.0)], rel=0.1)
    # at 30 deg the stack makes the idle PAMs of the ossicle arm stretch: within 20 %
    assert needed[(0.0, True, 30.0)] == pytest.approx(needed[(0.0, False, 30.0)], rel=0.2)
    # loaded: the arm with ossicles needs less pressure for 10 deg ...
    assert needed[(1134.0, True, 10.0)] < needed[(1134.0, False, 10.0)]
    # ... and reaches 30 deg, which the arm without cannot
    assert np.isfinite(needed[(1134.0, True, 30.0)]) and np.isnan(needed[(1134.0, False, 30.0)])
    reach = curves.groupby(["load_g", "ossicles"])["theta_deg"].max()
    assert reach[(1134.0, True)] > 40.0 > 30.0 > reach[(1134.0, False)]   # Sec. 5.5


def test_proximal_correction_grows_linearly_above_the_moment_threshold(three):
    solution = inverse_statics(three, theta=np.radians([20.0, 20.0, 20.0]),
                               phi=np.radians([0.0, 180.0, 0.0]), payload=0.25)
    tip = np.asarray(payload_position(three.description,
                                      chain(three.description, solution.q))).ravel()
    moment = 0.25 * G_STANDARD * np.hypot(tip[0], tip[1])
    assert load_moment(three.description, solution.q, 0.25) == pytest.approx(moment)
    assert SEED_MOMENT_THRESHOLD == pytest.approx(0.0932, abs=1e-4)
    slope = 1e5
    corrected = proximal_correction(solution, three.description, slope)
    assert moment > SEED_MOMENT_THRESHOLD
    raised = corrected.pressures - solution.pressures
    assert raised[0] == pytest.approx(slope * (moment - SEED_MOMENT_THRESHOLD))
    assert np.all(raised[1:] == 0.0)
    untouched = proximal_correction(solution, three.description, slope, threshold=10 * moment)
    assert np.array_equal(untouched.pressures, solution.pressures)
    with pytest.raises(InputError, match="slope=-1"):
        proximal_correction(solution, three.description, -1.0)
