"""The actuator force (pamarm.pam.actuator): the seed's law over its range, defined and C2
at every length, slack past free contraction."""

import casadi as ca
import numpy as np
import pytest

from pamarm.numeric import smooth_hinge, smooth_ramp
from pamarm.pam import MODELS, force
from pamarm.pam import actuator
from pamarm.pam.geometry import (bore_limits, braid_length, bladder_volume, braid_turns,
                                  internal_volume, length_limits)
from pamarm.pam.metrics import free_length
from pamarm.pam.presets import load_preset, preset_names

PRESSURES = (-50e3, 0.0, 100e3, 207e3, 400e3, 621e3)


def _grid(p, n=4001):
    return np.linspace(-0.5 * p.rest_length, 3.0 * p.rest_length, n)


@pytest.mark.parametrize("name", preset_names())
def test_defined_and_monotone_at_every_length(name):
    """No NaN from a length far below zero to three rest lengths; the force never falls as
    the PAM is stretched (a stiffness >= 0 everywhere, for every law and pressure)."""
    p = load_preset(name)
    L = _grid(p)
    for model in MODELS:
        for P in PRESSURES:
            F = actuator.actuator_force(p, L, P, model)
            assert np.all(np.isfinite(F)), (model, P)
            if P >= 0.0:
                assert np.all(np.diff(F) >= -1e-9 * np.max(np.abs(F))), (model, P)


@pytest.mark.parametrize("name", ["small_contractile_1cm", "large_extensile_2p5cm",
                                  "contractile_15p9mm"])
def test_the_law_unchanged_inside_its_range_where_the_braid_is_taut(name):
    p = load_preset(name)
    a, w_a, b, _ = actuator.law_range(p)
    L = np.linspace(a + w_a, b, 400)
    s = 1.0 if p.kind == "contractile" else -1.0
    for model in MODELS:
        for P in PRESSURES:
            law = force(p, L, P, model)
            taut = s * law >= actuator.SLACK_WIDTH
            assert np.array_equal(actuator.actuator_force(p, L, P, model)[taut], law[taut])
            assert np.all(actuator.actuator_force(p, L, P, model)[s * law <= 0.0] == 0.0)


def test_slack_past_free_contraction_at_the_law_s_own_free_length():
    """The contractile PAM gives exactly 0 past its free contraction (where the law pushes)
    and the law's force a little before; the free length is the law's (metrics)."""
    p = load_preset("small_contractile_1cm")
    for P in (100e3, 300e3, 552e3):
        L_free = free_length(p, P)
        assert force(p, L_free - 2e-3, P) < -1.0          # the law would push
        assert actuator.actuator_force(p, L_free - 2e-3, P) == 0.0
        assert actuator.actuator_force(p, L_free, P) == pytest.approx(0.0, abs=1e-9)
        assert actuator.actuator_force(p, L_free + 2e-3, P) == force(p, L_free + 2e-3, P)


def test_extensile_pam_cannot_pull():
    p = load_preset("large_extensile_2p5cm")
    P = 300e3
    L_free = free_length(p, P)
    assert force(p, L_free + 0.01, P) > 0.0                 # the law would pull
    assert actuator.actuator_force(p, L_free + 0.01, P) == 0.0
    assert actuator.actuator_force(p, L_free - 0.01, P) == force(p, L_free - 0.01, P) < 0.0


def _derivatives(p, model, P):
    L = ca.SX.sym("L")
    F = actuator.actuator_force(p, L, P, model)
    dF = ca.jacobian(F, L)
    return ca.Function("d", [L], [F, dF, ca.jacobian(dF, L)])


@pytest.mark.parametrize("model", MODELS)
def test_c2_through_every_joint(model):
    """Value, slope and curvature continuous at the clamp's ends, the stop and the slack
    blend: one-sided values 1e-9 m apart differ by O(1e-9) times the local scale."""
    p = load_preset("small_contractile_1cm")
    a, w_a, b, w_b = actuator.law_range(p)
    for P in (0.0, 300e3):
        d = _derivatives(p, model, P)
        joints = [a, a + w_a, b, b + w_b]
        L_free = free_length(p, P, model) if P > 0.0 else p.rest_length
        joints += [L_free, L_free + 1e-5]
        for joint in joints:
            left = [float(v) for v in d(joint - 1e-9)]
            right = [float(v) for v in d(joint + 1e-9)]
            for k, (x, y) in enumerate(zip(left, right)):
                scale = max(abs(x), abs(y), 1.0) * (1.0 if k == 0 else 1e3 ** k)
                assert abs(x - y) < 1e-4 * scale, (model, P, joint, k, x, y)


def test_slope_is_the_derivative_of_the_force():
    """AD slope against central differences, inside, in the blends and past the stop."""
    p = load_preset("small_contractile_1cm")
    d = _derivatives(p, "force_balance", 200e3)
    h = 1e-7
    for L in np.linspace(0.0, 0.35, 37):
        fd = (actuator.actuator_force(p, L + h, 200e3) - actuator.actuator_force(p, L - h, 200e3)) / (2 * h)
        assert float(d(L)[1]) == pytest.approx(fd, rel=1e-5, abs=1e-3)


def test_bore_limits_are_the_roots_of_the_volume_cubic():
    for name in preset_names():
        p = load_preset(name)
        B, N, VB = braid_length(p), braid_turns(p), bladder_volume(p)
        for L in length_limits(p):
            assert abs(L ** 3 - B * B * L + 4 * np.pi * N * N * VB) < 1e-12 * B ** 3
        L_min, L_max = length_limits(p)
        assert 0.0 < L_min < p.rest_length < L_max < B


def test_symbolic_parameters_give_the_numeric_force():
    """The PAM FMU's parameters are symbols: the same expression, numbers substituted."""
    p = load_preset("small_contractile_1cm")
    theta = ca.SX.sym("theta")
    t0 = ca.SX.sym("t0")
    symbolic = p.replace(braid_angle=theta, bladder_thickness=t0)
    L = ca.SX.sym("L")
    f = ca.Function("f", [L, theta, t0], [actuator.actuator_force(symbolic, L, 250e3)])
    for length in (0.1, 0.22, 0.27, 0.285, 0.3):
        assert float(f(length, p.braid_angle, p.bladder_thickness)) == pytest.approx(
            actuator.actuator_force(p, length, 250e3), rel=1e-12, abs=1e-12)
    limits = ca.Function("l", [theta, t0], list(bore_limits(symbolic)))
    assert [float(v) for v in limits(p.braid_angle, p.bladder_thickness)] == pytest.approx(
        list(length_limits(p)), rel=1e-14)


def test_ramps():
    x = np.linspace(-1.0, 2.0, 3001)
    for ramp, offset in ((smooth_ramp, 0.0), (smooth_hinge, 0.5)):
        y = ramp(x, 1.0)
        assert np.all(y[x <= 0] == 0.0)
        assert np.allclose(y[x >= 1.0], x[x >= 1.0] - offset, rtol=0, atol=1e-15)
        assert np.all(y[x > 0] > 0.0)
        assert np.all(np.diff(y) >= 0.0)
    slope = np.diff(smooth_hinge(x, 1.0)) / np.diff(x)
    assert np.all(slope <= 1.0 + 1e-12)


def _volume_derivatives(p):
    """CasADi Function L -> (V, dV/dL, d2V/dL2) of actuator_volume (AD)."""
    L = ca.SX.sym("L")
    V = actuator.actuator_volume(p, L)
    dV = ca.jacobian(V, L)
    return ca.Function("dv", [L], [V, dV, ca.jacobian(dV, L)])


@pytest.mark.parametrize("name", preset_names())
def test_gas_volume_is_the_seed_s_inside_and_positive_and_falling_outside(name):
    """actuator_volume equals Seed Eq. 3.10 (geometry.internal_volume) bit for bit on the
    law's range, and from -0.5 L0 to past the braid length B (where Eq. 3.10's radius is
    NaN) it is finite, positive and falls away from the range on both sides."""
    p = load_preset(name)
    a, w_a, b, w_b = actuator.law_range(p)
    B = braid_length(p)
    L = np.linspace(-0.5 * p.rest_length, max(3.0 * p.rest_length, 1.5 * B), 20001)
    with np.errstate(invalid="ignore"):
        assert np.all(np.isnan(internal_volume(p, L[L > B])))
    V = actuator.actuator_volume(p, L)
    assert np.all(np.isfinite(V)) and np.all(V > 0.0)
    inside = (L >= a + w_a) & (L <= b)
    assert np.array_equal(V[inside], internal_volume(p, L[inside]))
    assert np.all(np.diff(V[L <= a + w_a]) > 0.0) and np.all(np.diff(V[L >= b]) < 0.0)


def test_gas_volume_slope_and_curvature_against_finite_differences():
    """The AD slope and curvature of actuator_volume (what the chambers' dV/dt uses)
    against central differences of the value and the slope, at points inside, in both
    blends and far out on both sides; the three are continuous through every joint."""
    p = load_preset("small_contractile_1cm")
    a, w_a, b, w_b = actuator.law_range(p)
    d = _volume_derivatives(p)
    h = 1e-7
    points = np.concatenate([np.linspace(-0.1, 0.6, 71), [a + 0.5 * w_a, b + 0.5 * w_b]])
    for L in points:
        V, dV, d2V = (float(v) for v in d(L))
        fd = (actuator.actuator_volume(p, L + h) - actuator.actuator_volume(p, L - h)) / (2 * h)
        fd2 = (float(d(L + h)[1]) - float(d(L - h)[1])) / (2 * h)
        assert dV == pytest.approx(fd, rel=1e-6, abs=1e-9 * V / p.rest_length), L
        assert d2V == pytest.approx(fd2, rel=1e-5, abs=1e-6 * V / p.rest_length ** 2), L
    for joint in (a, a + w_a, b, b + w_b):
        left, right = ([float(v) for v in d(joint + s)] for s in (-1e-10, 1e-10))
        for k, (x, y) in enumerate(zip(left, right)):
            scale = max(abs(x), abs(y)) + abs(float(d(joint)[0])) / p.rest_length ** k
            assert abs(x - y) < 1e-5 * scale, (joint, k, x, y)
    inside = 0.5 * (a + w_a + b)
    B, N = braid_length(p), braid_turns(p)
    assert float(d(inside)[1]) == pytest.approx((B * B - 3 * inside ** 2) / (4 * np.pi * N * N),
                                                rel=1e-12)
