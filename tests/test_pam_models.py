"""Physics tests of the PAM models: limits the seed states, independent derivations, AD."""

import math

import casadi as ca
import numpy as np
import pytest
from scipy import integrate

from pamarm.errors import InputError
from pamarm.pam import MODELS, NEUTRAL_BRAID_ANGLE, force, force_function
from pamarm.pam import geometry
from pamarm.pam.force_balance import blocked_force_closed_form, corrected_pressure
from pamarm.pam.gaylord import gaylord_blocked_force, gaylord_force
from pamarm.pam.mooney_rivlin import wall_forces
from pamarm.pam.presets import load_preset, preset_names

ARM = "small_contractile_1cm"
P_TEST = 414e3


def test_arm_preset_matches_table_3_1():
    p = load_preset(ARM)
    assert (p.rest_length, p.outer_radius, p.bladder_thickness) == (0.27, 0.005, 0.00081)
    assert math.degrees(p.braid_angle) == pytest.approx(67.0, abs=1e-6)
    assert p.stress_intercepts[0] == 1305e3 and p.stress_slopes[2] == 1.12
    assert p.thickness_term is False and "3.1" in p.source and p.kind == "contractile"


def test_every_preset_names_its_table_and_evaluates():
    for name in preset_names():
        p = load_preset(name)
        assert "Table" in p.source, name
        L = p.rest_length * (0.97 if p.kind == "contractile" else 1.03)
        for model in MODELS:
            assert np.isfinite(force(p, L, P_TEST, model)), (name, model)


def test_geometry_round_trip_and_rest_state():
    p = load_preset(ARM)
    B, N = geometry.braid_length(p), geometry.braid_turns(p)
    assert geometry.radius(p, p.rest_length) == pytest.approx(p.outer_radius, rel=1e-12)
    assert geometry.bladder_thickness(p, p.rest_length) == pytest.approx(p.bladder_thickness, rel=1e-9)
    L = 0.22
    R, t = geometry.radius(p, L), geometry.bladder_thickness(p, L)
    # inextensible braid: L^2 + (2 pi N R)^2 = B^2 (Seed Eq. 4.25); R = R0 cos/cos0 (Eq. 3.12)
    assert L**2 + (2 * np.pi * N * R) ** 2 == pytest.approx(B**2, rel=1e-12)
    theta = geometry.braid_angle(p, L)
    assert R == pytest.approx(p.outer_radius * np.cos(theta) / np.cos(p.braid_angle), rel=1e-12)
    # incompressible bladder: the shell volume at L equals V_B (Seed Eq. 2.7)
    assert np.pi * L * (R**2 - (R - t) ** 2) == pytest.approx(geometry.bladder_volume(p), rel=1e-10)
    assert geometry.internal_volume(p, L) == pytest.approx(np.pi * L * (R - t) ** 2, rel=1e-10)


def test_length_limits_close_the_bore():
    p = load_preset("large_extensile_2p5cm")
    L_min, L_max = geometry.length_limits(p)
    assert L_min < p.rest_length < L_max
    for L in (L_min, L_max):
        assert geometry.internal_volume(p, L) == pytest.approx(0.0, abs=1e-12)


def test_volume_ratio_reproduces_table_2_2():
    # Table 2.2 columns t/R and V_B/V (three decimals), and the presets' t and R
    table = {"a": (0.500, 0.750), "b": (0.448, 0.695), "c": (0.400, 0.640),
             "d": (0.352, 0.580), "e": (0.250, 0.438)}
    for letter, (t_over_R, expected) in table.items():
        assert geometry.volume_ratio(t_over_R, 1.0) == pytest.approx(expected, abs=1e-3), letter
        p = load_preset(f"thickness_study_{letter}")
        ratio = geometry.volume_ratio(p.bladder_thickness, p.outer_radius)
        assert ratio == pytest.approx(expected, abs=5e-3), letter  # table rounds t/R


def test_gaylord_forms_agree_and_vanish_at_neutral_angle():
    p = load_preset(ARM)
    assert gaylord_force(p, p.rest_length, P_TEST) == pytest.approx(
        gaylord_blocked_force(p, P_TEST), rel=1e-12)  # Eq. 1.1 vs Eq. 3.1
    neutral = p.replace(braid_angle=NEUTRAL_BRAID_ANGLE)
    assert math.degrees(NEUTRAL_BRAID_ANGLE) == pytest.approx(35.26, abs=5e-3)
    scale = abs(force(p, p.rest_length, P_TEST, "gaylord"))
    for model in MODELS:  # Eq. 3.2 form: every model's blocked force is Gaylord's
        assert abs(force(neutral, neutral.rest_length, P_TEST, model)) < 1e-12 * scale, model
    below = p.replace(braid_angle=NEUTRAL_BRAID_ANGLE - 0.01)
    above = p.replace(braid_angle=NEUTRAL_BRAID_ANGLE + 0.01)
    assert force(below, below.rest_length, P_TEST, "gaylord") < 0 < force(above, above.rest_length, P_TEST, "gaylord")


def test_blocked_force_closed_form_eq_2_8_with_thickness_term():
    p = load_preset("thickness_study_a")
    assert p.thickness_term
    for P in (100e3, 400e3, 621e3):
        assert force(p, p.rest_length, P) == pytest.approx(blocked_force_closed_form(p, P), rel=1e-10)
    assert blocked_force_closed_form(p, P_TEST) < gaylord_blocked_force(p, P_TEST)


@pytest.mark.parametrize("name", ["small_contractile_1cm", "small_extensile_0p85cm", "thickness_study_b"])
def test_bladder_removed_gives_gaylord(name):
    # without the bladder no dead band either: P_DB is the bladder's resting stiffness (Eq. 2.3)
    base = load_preset(name).replace(deadband_pressure=0.0)
    L = base.rest_length * np.linspace(0.85, 1.0, 7) if base.kind == "contractile" \
        else base.rest_length * np.linspace(1.0, 1.3, 7)
    reference = force(base, L, P_TEST, "gaylord")
    # the real bladder law, but a vanishing wall: the bladder terms vanish linearly in t0
    for model in ("force_balance", "mooney_rivlin"):
        errors = []
        for t0 in (1e-5, 1e-7):
            thin = base.replace(bladder_thickness=t0, thickness_term=True)
            deviation = np.abs(force(thin, L, P_TEST, model) - reference)
            errors.append(np.max(deviation) / np.max(np.abs(reference)))
        assert errors[1] < 1e-3, (model, errors)
        assert errors[0] / errors[1] == pytest.approx(100.0, rel=0.05), (model, errors)
    # zero stress law: thick Mooney-Rivlin wall only transmits pressure -> Gaylord exactly
    soft = base.replace(c10=0.0, c01=0.0)
    assert np.allclose(force(soft, L, P_TEST, "mooney_rivlin"), reference, rtol=1e-10)
    bare = base.replace(stress_intercepts=(0.0,) * 5, stress_slopes=(0.0,) * 5, thickness_term=False)
    assert np.allclose(force(bare, L, P_TEST, "force_balance"), reference, rtol=1e-12)


def test_force_balance_stress_powers_are_a_subset():
    p = load_preset(ARM).replace(stress_intercepts=(1e6, 0, 0, 0, 5e5), stress_slopes=(0.1, 2.0, 0, 0, 0))
    assert p.stress_powers == (1, 2, 5)
    L = 0.25
    bare = p.replace(stress_intercepts=(0.0,) * 5, stress_slopes=(0.0,) * 5)
    eps_z = L / p.rest_length - 1
    R, t = geometry.radius(p, L), geometry.bladder_thickness(p, L)
    eps_c = (R - t / 2) / (p.outer_radius - p.bladder_thickness / 2) - 1
    def sigma(e):
        return (1e6 + 0.1 * P_TEST) * e + 2.0 * P_TEST * e**2 + 5e5 * e**5
    N = geometry.braid_turns(p)
    expected = (sigma(eps_z) * geometry.bladder_volume(p) / L
                - sigma(eps_c) * t * L**2 / (2 * np.pi * R * N**2))
    assert force(p, L, P_TEST) - force(bare, L, P_TEST) == pytest.approx(expected, rel=1e-10)


def test_deadband_is_smooth_and_exact_away_from_it():
    P_DB, width = 75e3, 1e3
    P = np.linspace(P_DB - 3e3, P_DB + 3e3, 6001)
    Pc = corrected_pressure(P, P_DB, width)
    assert np.all(Pc[P <= P_DB] == 0.0)
    assert np.allclose(Pc[P >= P_DB + width], P[P >= P_DB + width] - P_DB, rtol=0, atol=1e-9)
    assert np.all(np.diff(Pc) >= 0) and np.all(Pc <= np.maximum(P - P_DB, 0) + 1e-12)
    x = ca.SX.sym("x")
    f = ca.Function("f", [x], [corrected_pressure(x, P_DB, width)])
    d1 = ca.Function("d1", [x], [ca.gradient(f(x), x)])
    d2 = ca.Function("d2", [x], [ca.hessian(f(x), x)[0]])
    for corner in (P_DB, P_DB + width):  # value, slope and curvature continuous (C2)
        for h in (-1e-6, 1e-6):
            assert float(d1(corner + h)) == pytest.approx(float(d1(corner - h)), abs=1e-5)
            assert float(d2(corner + h)) * width == pytest.approx(float(d2(corner - h)) * width, abs=1e-4)
    p = load_preset("large_contractile_2p5cm")
    assert abs(force(p, p.rest_length, 0.5 * p.deadband_pressure)) < 1e-9


@pytest.mark.parametrize("model", MODELS)
@pytest.mark.parametrize("name", ["small_contractile_1cm", "large_extensile_2p5cm", "thickness_study_c"])
def test_casadi_gradients_match_finite_differences(model, name):
    p = load_preset(name)
    f = force_function(p, model)
    L, P = ca.SX.sym("L"), ca.SX.sym("P")
    jac = ca.Function("j", [L, P], [ca.jacobian(f(L, P), ca.vertcat(L, P))])
    L0 = p.rest_length * (0.93 if p.kind == "contractile" else 1.1)
    for P0 in (150e3, 500e3):
        dF = np.array(jac(L0, P0)).ravel()
        hL, hP = 1e-6 * L0, 1.0
        fd_L = (force(p, L0 + hL, P0, model) - force(p, L0 - hL, P0, model)) / (2 * hL)
        fd_P = (force(p, L0, P0 + hP, model) - force(p, L0, P0 - hP, model)) / (2 * hP)
        assert dF[0] == pytest.approx(fd_L, rel=1e-6)
        assert dF[1] == pytest.approx(fd_P, rel=1e-6)
        assert float(f(L0, P0)) == pytest.approx(force(p, L0, P0, model), rel=1e-12)


def test_mooney_rivlin_quadrature_matches_nested_integrals_of_eqs_4_16_to_4_22():
    """Integrate sigma_a by nested quadrature as the seed writes it (Eq. 4.16), both signs of C_r."""
    cases = (("contractile_15p9mm", 0.8), ("large_extensile_2p5cm", 1.3),
             ("small_contractile_1cm", 1.05), ("small_extensile_0p85cm", 0.95))
    signs = set()
    for name, stretch in cases:
        p = load_preset(name)
        L = stretch * p.rest_length
        lam = stretch
        R, r = geometry.radius(p, L), geometry.inner_radius(p, L)
        C_r = r**2 - p.inner_radius**2 / lam

        def principal(a):
            A2 = lam * (a * a - C_r)                 # Eq. 4.7
            return A2 / (lam * lam * a * a), a * a / A2   # lambda_a^2, lambda_phi^2

        def sig_phi_minus_a(a):
            la2, lp2 = principal(a)
            return 2 * (p.c10 * lp2 - p.c01 / lp2) - 2 * (p.c10 * la2 - p.c01 / la2)

        def sig_a(a):
            return -P_TEST + integrate.quad(lambda s: sig_phi_minus_a(s) / s, r, a, epsabs=0, epsrel=1e-12)[0]

        def sig_z(a):
            la2, _ = principal(a)
            return sig_a(a) + 2 * (p.c10 * lam**2 - p.c01 / lam**2) - 2 * (p.c10 * la2 - p.c01 / la2)

        F_phi = L * integrate.quad(lambda a: sig_a(a) + sig_phi_minus_a(a), r, R, epsrel=1e-11)[0]
        F_z = integrate.quad(lambda a: 2 * np.pi * a * sig_z(a), r, R, epsrel=1e-11)[0]
        got_phi, got_z, _ = wall_forces(p, L, P_TEST)
        assert got_phi == pytest.approx(F_phi, rel=1e-8), name
        assert got_z == pytest.approx(F_z, rel=1e-8), name
        signs.add(float(np.sign(C_r)))
    # C_r > 0 while the enclosed volume grows (normal stroke), < 0 for a contractile PAM
    # stretched past rest (the passive PAMs of a bent arm) or an extensile one shortened
    assert signs == {-1.0, 1.0}


@pytest.mark.parametrize("name", ["large_extensile_2p5cm", "small_extensile_0p85cm"])
def test_extensile_forces_are_negative(name):
    p = load_preset(name)
    assert p.kind == "extensile"
    L = p.rest_length * np.linspace(1.0, 1.1, 9)
    for model in MODELS:
        assert np.all(force(p, L, P_TEST, model) < 0), model


@pytest.mark.parametrize("name", ["small_contractile_1cm", "contractile_15p9mm",
                                  "large_extensile_2p5cm", "small_extensile_0p85cm"])
def test_force_balance_and_mooney_rivlin_agree_in_sign_and_magnitude(name):
    # Mooney-Rivlin has no dead band (Eq. 2.3): compare both laws on the same pressure term
    p = load_preset(name).replace(deadband_pressure=0.0)
    span = (0.85, 1.0) if p.kind == "contractile" else (1.0, 1.15)
    L = p.rest_length * np.linspace(*span, 8)
    for P in (276e3, 552e3):
        fb, mr = force(p, L, P, "force_balance"), force(p, L, P, "mooney_rivlin")
        big = np.abs(fb) > 0.1 * np.max(np.abs(fb))
        assert np.all(np.sign(fb[big]) == np.sign(mr[big]))
        ratio = mr[big] / fb[big]
        assert np.all((ratio > 0.3) & (ratio < 3.0)), ratio


def test_bad_input_names_field_and_value():
    p = load_preset(ARM)
    with pytest.raises(InputError, match=r"preset='no_such_pam'.*small_contractile_1cm"):
        load_preset("no_such_pam")
    with pytest.raises(InputError, match=r"P_gauge=nan"):
        force(p, 0.25, float("nan"))
    with pytest.raises(InputError, match=r"L=-0.1"):
        force(p, np.array([0.2, -0.1]), 1e5)
    with pytest.raises(InputError, match=r"model='hill'"):
        force(p, 0.25, 1e5, "hill")
    with pytest.raises(InputError, match=r"rest_length=-0.27"):
        p.replace(rest_length=-0.27)
    with pytest.raises(InputError, match=r"bladder_thickness=0.006"):
        p.replace(bladder_thickness=0.006)
    with pytest.raises(InputError, match=r"stress_slopes\[1\]=nan"):
        p.replace(stress_slopes=(0, float("nan"), 0, 0, 0))


def test_symbolic_parameters_pass_through_for_identification():
    E = ca.SX.sym("E", 2)
    p = load_preset(ARM)
    ps = p.replace(stress_intercepts=(E[0], 0, E[1], 0, 0))
    f = ca.Function("f", [E], [force(ps, 0.24, P_TEST)])
    assert float(f(ca.DM([1305e3, 602e3]))) == pytest.approx(force(p, 0.24, P_TEST), rel=1e-12)


@pytest.mark.parametrize("model", MODELS)
def test_parameter_gradients_match_finite_differences(model):
    """Identification differentiates the force in theta0, P_DB, E_iS and C10 as well."""
    base = load_preset("large_contractile_2p5cm")
    x = ca.SX.sym("x", 4)

    def with_values(values):
        theta0, P_DB, E1S, c10 = (values[i] for i in range(4))
        return base.replace(braid_angle=theta0, deadband_pressure=P_DB, c10=c10,
                            stress_slopes=(E1S,) + base.stress_slopes[1:])

    L, P = 0.9 * base.rest_length, 300e3
    F = ca.Function("F", [x], [force(with_values(x), L, P, model)])
    J = ca.Function("J", [x], [ca.jacobian(F(x), x)])
    x0 = np.array([base.braid_angle, base.deadband_pressure, base.stress_slopes[0], base.c10])
    steps = np.array([1e-6, 1.0, 1e-6, 1.0])
    analytic = np.array(J(x0)).ravel()
    for i in range(4):
        up, down = x0.copy(), x0.copy()
        up[i] += steps[i]
        down[i] -= steps[i]
        numeric = (force(with_values(up), L, P, model) - force(with_values(down), L, P, model)) / (2 * steps[i])
        assert analytic[i] == pytest.approx(numeric, rel=1e-5, abs=1e-9 * abs(float(F(x0)))), i
