"""Arm dynamics: M, C, G, energy conservation, hanging equilibrium, ossicles (seed Ch. 6)."""

import math

import casadi as ca
import numpy as np
import pytest

from pamarm.arm import default_arm
from pamarm.arm.dynamics import ArmModel, kinetic_lumping_ratio
from pamarm.arm.kinematics import bending_vector
from pamarm.arm.ossicles import ossicle_moment, ossicle_potential
from pamarm.errors import InputError
from pamarm.pam.presets import load_preset

RNG = np.random.default_rng(11)
DEADBAND = load_preset("small_contractile_1cm").deadband_pressure
"""The arm PAM's dead band (gauge Pa, Seed Eq. 2.3): below it a PAM gives no pressure force,
so the working pressures here are the dead band plus an effective pressure."""


@pytest.fixture(scope="module")
def arm():
    return default_arm(3).replace(payload_mass=0.05)


@pytest.fixture(scope="module")
def model(arm):
    return ArmModel(arm)


def random_states(n_q, count=5):
    return [(RNG.uniform(-0.02, 0.01, n_q), RNG.normal(0.0, 0.05, n_q)) for _ in range(count)]


def test_mass_matrix_symmetric_positive_definite_and_gives_kinetic_energy(model):
    for q, qd in random_states(model.n_q) + [(np.zeros(9), np.ones(9) * 0.01)]:
        mass = np.array(model.mass_matrix(q))
        np.testing.assert_allclose(mass, mass.T, rtol=1e-13, atol=1e-15)
        assert np.linalg.eigvalsh(mass).min() > 0.0
        assert float(model.kinetic_energy(q, qd)) == pytest.approx(0.5 * qd @ mass @ qd,
                                                                    rel=1e-12)


def test_mass_matrix_rate_minus_twice_coriolis_is_skew(model):
    step = 1e-6
    for q, qd in random_states(model.n_q):
        mass_rate = (np.array(model.mass_matrix(q + step * qd))
                     - np.array(model.mass_matrix(q - step * qd))) / (2 * step)
        skew = mass_rate - 2 * np.array(model.coriolis(q, qd))
        scale = np.abs(mass_rate).max()
        assert np.abs(skew + skew.T).max() < 1e-7 * scale
        assert np.abs(skew).max() > 1e-3 * scale  # C is not just dM/dt / 2


def test_gravity_is_gradient_of_potential(model):
    step = 1e-7
    for q, _ in random_states(model.n_q):
        gravity = np.array(model.gravity(q, 0.1)).ravel()
        for k in range(model.n_q):
            dq = np.zeros(model.n_q)
            dq[k] = step
            fd = (float(model.potential(q + dq, 0.1)) - float(model.potential(q - dq, 0.1))) \
                / (2 * step)
            assert gravity[k] == pytest.approx(fd, rel=1e-6, abs=1e-9)


def test_ode_satisfies_euler_lagrange_by_finite_differences(model):
    """d/dt (dT/dqd) - dT/dq + G = -F along the ODE's own motion (independent of C)."""
    n, payload = model.n_q, 0.05
    pressure = DEADBAND + RNG.uniform(0, 2e5, n)
    u = np.concatenate([pressure, [payload]])
    q, qd = RNG.uniform(-0.02, 0.01, n), RNG.normal(0, 0.1, n)
    qdd = np.array(model.ode(np.concatenate([q, qd]), u)).ravel()[n:]

    def momentum_rate(step):
        momentum = [np.array(model.mass_matrix(q + e * step * qd + 0.5 * (e * step) ** 2 * qdd))
                    @ (qd + e * step * qdd) for e in (1, -1)]
        return (momentum[0] - momentum[1]) / (2 * step)

    step = 1e-6
    rate = (4 * momentum_rate(step / 2) - momentum_rate(step)) / 3  # Richardson: O(step^4)
    dT_dq = np.zeros(n)
    for k in range(n):
        dq = np.zeros(n)
        dq[k] = step
        dT_dq[k] = (float(model.kinetic_energy(q + dq, qd))
                    - float(model.kinetic_energy(q - dq, qd))) / (2 * step)
    residual = rate - dT_dq + np.array(model.gravity(q, payload)).ravel() \
        + np.array(model.pam_forces(q, pressure)).ravel()
    scale = np.abs(np.array(model.pam_forces(q, pressure))).max()
    assert np.abs(residual).max() < 1e-6 * scale


def test_ode_equals_mass_matrix_solve_with_christoffel_coriolis(arm):
    model = ArmModel(arm, damping=0.3, divider_rotation=True)
    n = model.n_q
    q, qd = RNG.uniform(-0.02, 0.01, n), RNG.normal(0, 0.1, n)
    pressure = DEADBAND + RNG.uniform(0, 3e5, n)
    xdot = np.array(model.ode(np.concatenate([q, qd]), np.concatenate(
        [pressure, [arm.payload_mass]]))).ravel()
    rhs = -np.array(model.pam_forces(q, pressure)).ravel() - 0.3 * qd \
        - np.array(model.coriolis(q, qd)) @ qd - np.array(model.gravity(q, arm.payload_mass)).ravel()
    np.testing.assert_allclose(xdot[:n], qd, rtol=0, atol=0)
    np.testing.assert_allclose(xdot[n:], np.linalg.solve(np.array(model.mass_matrix(q)), rhs),
                               rtol=1e-9, atol=1e-9 * np.abs(xdot[n:]).max())


def test_conservative_run_conserves_total_energy(arm, model):
    """Constant pressures, no damping, ossicles engaged mid-run: T + V + int F dL constant."""
    n = model.n_q
    pressure = np.zeros(n)
    pressure[[0, 4, 8]] = DEADBAND + np.array([60e3, 40e3, 30e3])
    u = ca.DM(list(pressure) + [arm.payload_mass])
    x = ca.SX.sym("x", 2 * n)
    work = ca.SX.sym("w")
    pam_power = ca.dot(model.pam_forces(x[:n], pressure), x[n:])  # stored in the PAMs
    dae = {"x": ca.vertcat(x, work), "ode": ca.vertcat(model.ode(x, u), pam_power)}
    grid = np.linspace(0.0, 2.0, 101)
    integrator = ca.integrator("run", "cvodes", dae, 0.0, grid, {
        "abstol": 1e-11, "reltol": 1e-10, "max_num_steps": 500000,
        "linear_multistep_method": "adams", "nonlinear_solver_iteration": "functional"})
    q0, qd0 = np.zeros(n), np.zeros(n)
    q0[[0, 4]] = [-0.02, -0.015]
    qd0[2] = 0.05
    states = np.array(integrator(x0=np.concatenate([q0, qd0, [0.0]]))["xf"])
    energy = np.array([float(model.kinetic_energy(s[:n], s[n:2 * n]))
                       + float(model.potential(s[:n], arm.payload_mass)) + s[2 * n]
                       for s in states.T])
    thetas = [np.array(model.section_angles(s[:n])).ravel()[:3].max() for s in states.T]
    assert max(thetas) > arm.sections[0].ossicle_limit_angle  # the ossicles take part
    kinetic_peak = max(float(model.kinetic_energy(s[:n], s[n:2 * n])) for s in states.T)
    assert kinetic_peak > 1e-3
    assert np.abs(energy - energy[0]).max() < 1e-6 * abs(energy[0])


def _equilibrium(model, pressure, payload, start):
    q = ca.SX.sym("q", model.n_q)
    residual = ca.Function("r", [q], [model.gravity(q, payload) + model.pam_forces(q, pressure)])
    jacobian = ca.Function("j", [q], [ca.jacobian(residual(q), q)])
    solution = np.array(start, dtype=float)
    for _ in range(50):
        step = np.linalg.solve(np.array(jacobian(solution)), np.array(residual(solution)).ravel())
        solution -= step
        if np.abs(step).max() < 1e-15:
            break
    return solution, np.array(residual(solution)).ravel(), np.array(jacobian(solution))


def test_hanging_arm_at_zero_pressure_is_a_stable_equilibrium(arm, model):
    n = model.n_q
    q_eq, residual, stiffness = _equilibrium(model, np.zeros(n), arm.payload_mass, np.zeros(n))
    assert np.abs(residual).max() < 1e-10
    # straight: equal stretch of the three PAMs of each section, more near the base
    for i in range(3):
        assert np.ptp(q_eq[3 * i:3 * i + 3]) < 1e-12
    assert q_eq[0] > q_eq[3] > q_eq[6] > 0.0
    # the ODE is at rest there
    xdot = np.array(model.ode(np.concatenate([q_eq, np.zeros(n)]),
                              np.concatenate([np.zeros(n), [arm.payload_mass]]))).ravel()
    assert np.abs(xdot).max() < 1e-8
    # stable: the stiffness d(G + F)/dq (the Hessian of V + PAM energy) is positive definite
    assert np.linalg.eigvalsh(0.5 * (stiffness + stiffness.T)).min() > 0.0


@pytest.mark.parametrize("section, pam", [(0, 1), (1, 1), (2, 0)])
def test_pressurizing_one_pam_bends_its_section_toward_it(arm, model, section, pam):
    n = model.n_q
    pressure = np.zeros(n)
    pressure[3 * section + pam] = DEADBAND + 80e3
    q, residual, _ = _equilibrium(model, pressure, arm.payload_mass, np.zeros(n))
    assert np.abs(residual).max() < 1e-9
    angles = np.array(model.section_angles(q)).ravel()
    theta, phi = angles[section], angles[3 + section]
    assert theta > math.radians(5)
    target = arm.sections[section].pam_angles[pam]
    assert abs(math.remainder(phi - target, 2 * math.pi)) < math.radians(1)


def test_ossicle_potential_zero_below_limit_and_smooth():
    limit, stiffness, width = math.radians(45), 20.0, 0.05
    assert ossicle_potential(0.0, limit, stiffness, width) == 0.0
    assert ossicle_potential((limit - 1e-3) ** 2, limit, stiffness, width) == 0.0
    x = ca.SX.sym("theta")
    energy = ossicle_potential(x * x, limit, stiffness, width)
    derivatives = ca.Function("d", [x], [ca.gradient(energy, x), ca.hessian(energy, x)[0],
                                         ca.jacobian(ca.hessian(energy, x)[0], x)])
    for theta in [limit + 0.01, limit + 0.3]:
        moment, stiff, _ = (float(v) for v in derivatives(theta))
        assert moment == pytest.approx(ossicle_moment(theta, limit, stiffness, width), rel=1e-12)
        assert stiff > 0
    # C3 at the limit: moment, stiffness and its slope (6 K d / w^2) vanish from both sides
    assert all(float(v) == 0.0 for v in derivatives(limit - 1e-9))
    moment, stiff, slope = (float(v) for v in derivatives(limit + 1e-9))
    assert moment < 1e-20 and stiff < 1e-12
    assert slope == pytest.approx(6 * stiffness * 1e-9 / width ** 2, rel=1e-5)
    # past the transition the stiffness tends to K
    assert float(derivatives(limit + 1.0)[1]) == pytest.approx(stiffness, rel=1e-2)


def test_ossicles_limit_bending_under_load(arm):
    n = arm.n_q
    pressure = np.zeros(n)
    pressure[1] = DEADBAND + 250e3
    bent = {}
    for ossicles in (True, False):
        description = arm.replace(sections=tuple(s.replace(ossicles=ossicles)
                                                 for s in arm.sections))
        model = ArmModel(description)
        q, residual, _ = _equilibrium(model, pressure, arm.payload_mass, np.zeros(n))
        assert np.abs(residual).max() < 1e-8
        bent[ossicles] = float(np.array(model.section_angles(q)).ravel()[0])
    assert bent[False] > math.radians(50)
    assert arm.sections[0].ossicle_limit_angle < bent[True] < bent[False] - math.radians(3)


def test_quadrature_kinetic_energy_limits_and_godage_ratio():
    one = default_arm(1).replace(sections=(default_arm(1).sections[0].replace(
        divider_mass=0.0),), payload_mass=0.0)
    # pure extension at the straight pose: int s^2 ds / (1/2)^2 = 4/3
    ratio = kinetic_lumping_ratio(one, np.zeros(3), np.ones(3) * 0.01)
    assert ratio["sections"] == pytest.approx(4 / 3, rel=1e-12)
    # pure bending at the straight pose: int (s^2/2)^2 ds / (1/6)^2 = 1.8 (Godage: 1/0.57)
    ratio = kinetic_lumping_ratio(one, np.zeros(3), np.array([-0.01, 0.005, 0.005]))
    assert ratio["sections"] == pytest.approx(1.8, rel=1e-10)
    # converged in the number of nodes, and never below the lumped value (Jensen)
    q, qd = RNG.uniform(-0.03, 0.0, 3), RNG.normal(0, 0.1, 3)
    coarse = float(ArmModel(one, kinetic="quadrature").kinetic_energy(q, qd))
    fine = float(ArmModel(one, kinetic="quadrature", quadrature_nodes=16).kinetic_energy(q, qd))
    assert coarse == pytest.approx(fine, rel=1e-10)
    assert coarse > float(ArmModel(one).kinetic_energy(q, qd))


def test_divider_rotation_adds_cylinder_inertia():
    section = default_arm(1).sections[0].replace(mass=0.0)
    one = default_arm(1).replace(sections=(section,), payload_mass=0.0)
    qd = np.array([-0.01, 0.004, 0.006])
    extra = float(ArmModel(one, divider_rotation=True).kinetic_energy(np.zeros(3), qd)) \
        - float(ArmModel(one).kinetic_energy(np.zeros(3), qd))
    _, bx_rate, by_rate = bending_vector(qd, section.radius, section.pam_angles)
    m, rho, d = section.divider_mass, section.divider_radius, section.divider_length
    transverse = m * (3 * rho ** 2 + d ** 2) / 12
    assert extra == pytest.approx(0.5 * transverse * (bx_rate ** 2 + by_rate ** 2), rel=1e-12)


def test_any_number_of_sections():
    for n_sections in (1, 4):
        model = ArmModel(default_arm(n_sections))
        assert model.n_q == 3 * n_sections
        xdot = model.ode(np.zeros(6 * n_sections), np.zeros(3 * n_sections + 1))
        assert xdot.shape == (6 * n_sections, 1) and np.all(np.isfinite(np.array(xdot)))
        tip = np.array(model.tip_position(np.zeros(3 * n_sections))).ravel()
        assert tip == pytest.approx([0, 0, 0.29 * n_sections])


def test_bad_input_names_the_field(arm, model):
    with pytest.raises(InputError, match="^kinetic="):
        ArmModel(arm, kinetic="exact")
    with pytest.raises(InputError, match=r"^damping\[0\]="):
        ArmModel(arm, damping=-1.0)
    with pytest.raises(InputError, match=r"^sections\[1\].pam_preset="):
        ArmModel(arm.replace(sections=(arm.sections[0], arm.sections[1].replace(
            pam_preset="no_such_pam"))))
    with pytest.raises(InputError, match="^pam_model="):
        ArmModel(arm.replace(pam_model="hooke"))
    n = model.n_q
    with pytest.raises(InputError, match=r"^u\[3\]=nan"):
        model.check_input(np.zeros(2 * n), [0, 0, 0, float("nan")] + [0] * (n - 3))
    with pytest.raises(InputError, match=r"^u\[9\] \(payload_mass\)="):
        model.check_input(np.zeros(2 * n), [0] * n + [-0.1])
    with pytest.raises(InputError, match=r"^x\[0\]="):
        model.check_input([-0.5] + [0] * (2 * n - 1), [0] * (n + 1))
    margins = [float(check(np.zeros(2 * n), [float("nan")] * n + [0.0]))
               for _, check in model.input_checks]
    assert min(margins) < 0
