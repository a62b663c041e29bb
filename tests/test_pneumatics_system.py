"""Pneumatic components and the coupled system: registry, equations, checks, mass balance."""

import casadi as ca
import numpy as np
import pytest

from pamarm.components import component_registry, create_component
from pamarm.errors import InputError
from pamarm.pam.presets import load_preset
from pamarm.pneumatics.chamber import ChamberParameters, tube_volume
from pamarm.pneumatics.gas import R_AIR
from pamarm.pneumatics.supply import RegulatedSupply, micro_compressor
from pamarm.pneumatics.system import pneumatic_system
from pamarm.pneumatics.valve import mpye_class_valve, proportional_valve_flows
from pamarm.units import P_ATM

PAM = load_preset("small_contractile_1cm")
TUBING = tube_volume(2.5e-3, 0.5)
NAMES = ("regulated_supply", "compressor_supply", "proportional_valve", "pam_chamber")


def test_registry_builds_every_pneumatic_component():
    registry = component_registry()
    for name in NAMES:
        assert name in registry
        component = create_component(name)
        x0, u0, p0 = component.start_vectors()
        assert np.all(np.isfinite(np.array(component.derivatives(x0, u0, p0))))
        assert np.all(np.isfinite(np.array(component.outputs_fn(x0, u0, p0))))
        assert component.check_values(x0, u0, p0) == []
        for variable in component.all_variables():
            assert variable.description and variable.unit


def test_valve_and_chamber_components_evaluate_the_plain_laws():
    rng = np.random.default_rng(5)
    valve = create_component("proportional_valve")
    chamber = create_component("pam_chamber", polytropic_exponent=1.3, tubing_volume=TUBING)
    params = mpye_class_valve().flow_arguments()
    _, _, p_valve = valve.start_vectors()
    _, _, p_chamber = chamber.start_vectors()
    cp = ChamberParameters(pam=PAM, polytropic_exponent=1.3, tubing_volume=TUBING)
    for _ in range(20):
        spool, p_s, p_c = rng.uniform(-1, 1), rng.uniform(2e5, 7e5), rng.uniform(1e5, 7e5)
        y = np.array(valve.outputs_fn(spool, [0.0, p_s, p_c], p_valve)).ravel()
        inflow, outflow = proportional_valve_flows(spool, p_s, p_c, P_ATM, **params)
        np.testing.assert_allclose(y[:3], [inflow, inflow - outflow, outflow], rtol=1e-13,
                                   atol=1e-18)
        p, mdot, L, Ldot = rng.uniform(1e5, 7e5), rng.uniform(-1e-3, 1e-3), \
            rng.uniform(0.2, 0.28), rng.uniform(-0.1, 0.1)
        xdot = np.array(chamber.derivatives([p, 0.0], [mdot, L, Ldot], p_chamber)).ravel()
        assert xdot[0] == pytest.approx(cp.pressure_rate(p, mdot, L, Ldot), rel=1e-12)
        assert xdot[1] == mdot


def test_component_checks_refuse_bad_inputs():
    valve = create_component("proportional_valve")
    x0, u0, p0 = valve.start_vectors()
    assert "p_chamber must be > 0" in valve.check_values(x0, [0.0, 6e5, -1.0], p0)
    assert "u must be finite" in valve.check_values(x0, [float("nan"), 6e5, 2e5], p0)
    bad_b = p0.copy()
    bad_b[[v.name for v in valve.parameters].index("b")] = 1.2
    assert "need 0 <= b < r_lam < 1" in valve.check_values(x0, u0, bad_b)
    chamber = create_component("pam_chamber")
    x0, u0, p0 = chamber.start_vectors()
    assert "PAM length L must be > 0" in chamber.check_values(x0, [0.0, 0.0, 0.0], p0)
    assert chamber.check_values(x0, [0.0, 0.35, 0.0], p0) == []   # past the braid length:
    assert 0.0 < float(chamber.outputs_fn(x0, [0.0, 0.35, 0.0], p0)[2]) < 1e-5   # V continued
    assert "m_flow must be finite" in chamber.check_values(x0, [float("inf"), 0.27, 0.0], p0)
    assert "chamber pressure must be > 0" in chamber.check_values([-5.0, 0.0], u0, p0)


def test_system_jacobian_is_finite_at_rest_and_matches_finite_differences():
    chambers = [ChamberParameters(pam=PAM, polytropic_exponent=n, tubing_volume=TUBING)
                for n in (1.0, 1.2, 1.4)]
    system = pneumatic_system(RegulatedSupply(), mpye_class_valve(), chambers)
    t, x, u = ca.SX.sym("t"), ca.SX.sym("x", system.n_x), ca.SX.sym("u", system.n_u)
    jac = ca.Function("system_jacobian", [t, x, u], [ca.jacobian(system.ode(t, x, u), x)])
    # at rest: every chamber at the exhaust pressure, valves slightly open (ratio 1 edges)
    x_rest = system.x0.copy()
    for i in range(3):
        x_rest[system.index(f"valve[{i + 1}].spool")] = -0.2
    J = np.array(jac(0.0, x_rest, system.u0))
    assert np.all(np.isfinite(J))
    k = system.index("chamber[1].pressure")
    assert J[k, k] < 0.0  # the open exhaust edge damps the chamber pressure
    rng = np.random.default_rng(3)
    x_random = system.x0.copy()
    for i in range(3):
        x_random[system.index(f"valve[{i + 1}].spool")] = rng.uniform(-1, 1)
        x_random[system.index(f"chamber[{i + 1}].pressure")] = rng.uniform(1.5e5, 6e5)
    u_random = np.concatenate([rng.uniform(-1, 1, 3), rng.uniform(0.22, 0.27, 3),
                               rng.uniform(-0.05, 0.05, 3)])
    J = np.array(jac(0.0, x_random, u_random))
    f = lambda xx: np.array(system.ode(0.0, xx, u_random)).ravel()
    for j in range(system.n_x):
        h = 1e-6 * max(1.0, abs(x_random[j]))
        step = np.zeros(system.n_x)
        step[j] = h
        fd = (f(x_random + step) - f(x_random - step)) / (2 * h)
        np.testing.assert_allclose(J[:, j], fd, rtol=1e-5, atol=1e-9 * np.abs(J).max())


@pytest.mark.parametrize("n", [1.0, 1.4])
def test_mass_conservation_compressor_valves_chambers(n):
    """Integrate compressor + tank + 3 valves + 3 moving PAM chambers: the air the supply
    delivers equals the air the chambers gained plus the air exhausted; with n = 1 the
    masses are also read from the pressures (p V / R T), independently of the flow states."""
    supply = micro_compressor(0.55e6, 10.7, tank_volume=0.5e-3)
    supply = type(supply)(**{**supply.__dict__, "initial_pressure": supply.cut_in_pressure})
    chambers = [ChamberParameters(pam=PAM, polytropic_exponent=n, tubing_volume=TUBING,
                                  initial_pressure=P_ATM + 1e5 * i) for i in range(3)]
    phases = np.array([0.0, 2.1, 4.2])
    system = pneumatic_system(
        supply, mpye_class_valve(), chambers,
        length_trajectory=lambda t: [0.25 + 0.01 * ca.sin(7 * t + a) for a in phases])
    t = np.linspace(0.0, 0.4, 81)
    commands = np.array([[0.8, -0.3, 0.2] if ti < 0.1 else
                         [-0.5, 0.6, 0.1] if ti < 0.25 else [0.3, -1.0, 1.0] for ti in t[:-1]])
    x, y = system.simulate(t, u=commands)
    index = system.index
    delivered = x[:, index("supply.delivered_mass")]
    gained = sum(x[:, index(f"chamber[{i + 1}].gained_mass")] for i in range(3))
    exhausted = x[:, index("exhaust.mass")]
    np.testing.assert_allclose(delivered, gained + exhausted, rtol=1e-9, atol=1e-14)
    assert delivered[-1] > 1e-4 and exhausted[-1] > 1e-5
    # tank: its pressure tells its mass; compressed - delivered = tank gain
    tank = x[:, index("supply.tank_pressure")] * supply.tank_volume / (R_AIR * supply.temperature)
    compressed = x[:, index("supply.compressed_mass")]
    np.testing.assert_allclose(tank - tank[0], compressed - delivered, rtol=1e-6,
                               atol=1e-7 * tank[0])
    assert compressed[-1] > 1e-6
    if n == 1.0:
        L = np.array([0.25 + 0.01 * np.sin(7 * t + a) for a in phases])
        in_chambers = sum(x[:, index(f"chamber[{i + 1}].pressure")] * c.volume(L[i])
                          / (R_AIR * c.temperature) for i, c in enumerate(chambers))
        # air is conserved: tank + chambers + exhausted - compressed stays constant
        total = tank + in_chambers + exhausted - compressed
        np.testing.assert_allclose(total, total[0], rtol=1e-7)
    # air consumption outputs: mass and normal litres of the compressor intake
    consumed = y[:, system.index("supply.m_consumed", "output")]
    normal = y[:, system.index("supply.air_normal_volume", "output")]
    np.testing.assert_allclose(consumed, compressed, rtol=1e-12)
    np.testing.assert_allclose(normal * 1.2923, consumed, rtol=1e-4)


def test_system_refuses_bad_layouts():
    chamber = ChamberParameters(pam=PAM)
    with pytest.raises(InputError, match="^chambers="):
        pneumatic_system(RegulatedSupply(), mpye_class_valve(), [])
    with pytest.raises(InputError, match="^valves="):
        pneumatic_system(RegulatedSupply(), [mpye_class_valve()] * 2, [chamber])
    with pytest.raises(InputError, match="^supply="):
        pneumatic_system(6e5, mpye_class_valve(), [chamber])
    with pytest.raises(InputError, match="^length_trajectory="):
        pneumatic_system(RegulatedSupply(), mpye_class_valve(), [chamber],
                         length_trajectory=lambda t: [0.25, 0.26])
    system = pneumatic_system(RegulatedSupply(), mpye_class_valve(), [chamber])
    with pytest.raises(InputError, match="^state name="):
        system.index("chamber[9].pressure")
    with pytest.raises(InputError, match="^u="):
        system.simulate([0.0, 0.1], u=np.zeros(2))


def test_factories_validate_their_keywords_and_parameter_checks():
    with pytest.raises(InputError, match="^polytropic_exponent=2"):
        create_component("pam_chamber", polytropic_exponent=2.0)
    with pytest.raises(InputError, match="^critical_ratio=1.2"):
        create_component("proportional_valve", critical_ratio=1.2)
    with pytest.raises(InputError, match="^proportional_valve='diameter'"):
        create_component("proportional_valve", diameter=1e-3)
    with pytest.raises(InputError):
        create_component("pam_chamber", preset="no_such_pam")
    valve = create_component("proportional_valve", sonic_conductance=8e-9)
    names = [v.name for v in valve.parameters]
    x0, u0, p0 = valve.start_vectors()
    assert p0[names.index("C")] == 8e-9
    p0[names.index("C")] = -1e-9
    assert "C must be >= 0" in valve.check_values(x0, u0, p0)
    chamber = create_component("pam_chamber")
    names = [v.name for v in chamber.parameters]
    x0, u0, p0 = chamber.start_vectors()
    p0[names.index("n")] = 1.6
    p0[names.index("V_dead")] = -1e-6
    messages = chamber.check_values(x0, u0, p0)
    assert "need 1 <= n <= 1.4" in messages and "V_tubing and V_dead must be >= 0" in messages
