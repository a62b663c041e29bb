"""Models affine in their states (x' = A(u, p) x + b(u, p): the valve's spool, the chamber's
pressure, the regulated supply) step exactly while their inputs are held: a Co-Simulation step
of any length equals the closed-form solution of the seed's equations, whatever the solver
tolerance; inputs that x' does not depend on (the valve's port pressures) leave the states alone."""

import numpy as np
import pytest

from pamarm.components import create_component
from pamarm.fmu import build_fmu
from pamarm.fmu.check import OpenFmu
from pamarm.fmu.codegen import affine_in_states, drives_states
from pamarm.pam.presets import load_preset
from pamarm.pneumatics.chamber import chamber_volume, chamber_volume_rate
from pamarm.pneumatics.gas import R_AIR, T_ROOM


def test_affine_models_are_recognized_from_their_equations():
    """The chamber's dp/dt = n R T m'/V - n p V'/V and the spool's (u - s)/tau are affine in
    their states; the arm's dynamics and the compressor's delivery curve are not."""
    assert affine_in_states(create_component("pam_chamber"))
    assert affine_in_states(create_component("proportional_valve"))
    assert affine_in_states(create_component("regulated_supply"))
    assert not affine_in_states(create_component("arm"))
    assert not affine_in_states(create_component("compressor_supply"))


def test_the_valve_spool_depends_on_the_command_only():
    valve = create_component("proportional_valve")
    assert dict(zip([v.name for v in valve.inputs], drives_states(valve))) == \
        {"u": True, "p_supply": False, "p_chamber": False}


def _step(component_name, inputs, steps, tolerance=1e-3):
    """States after each of the CS steps (t0, h, changes): inputs held at their values, then
    changed by each step's dict before it."""
    component = create_component(component_name)
    names = [v.name for v in component.states]
    instance = OpenFmu(build_fmu(component_name, 2))
    try:
        instance.initialize(start_values={"solver_tolerance": tolerance})
        for name, value in inputs.items():
            instance.set(name, value)
        rows = []
        for t0, h, changes in steps:
            for name, value in changes.items():
                instance.set(name, value)
            instance.fmu.doStep(t0, h)
            rows.append(instance.get(*names))
    finally:
        instance.free()
    return np.array(rows)


@pytest.mark.parametrize("h", [1e-3, 0.3])   # |h A| below and far above the vector path's 2
def test_a_chamber_step_equals_the_closed_form_pressure(h):
    """Held m', L, L': p(t) = a / b + (p0 - a / b) exp(-b t) with a = n R T m' / V, b = n V' / V,
    the gained mass m' t; at a loose solver tolerance, to rounding."""
    pam = load_preset("small_contractile_1cm")
    m_flow, length, length_rate = 2e-5, 0.98 * pam.rest_length, -0.05
    volume = float(chamber_volume(pam, length))
    rate = float(chamber_volume_rate(pam, length, length_rate))
    a, b = R_AIR * T_ROOM * m_flow / volume, rate / volume   # n = 1 (the factory's default)
    p0 = 101325.0
    x = _step("pam_chamber", {"m_flow": m_flow, "L": length, "L_dot": length_rate},
              [(0.0, h, {}), (h, h, {})])
    for k, t in enumerate([h, 2 * h]):
        pressure = a / b + (p0 - a / b) * np.exp(-b * t)
        assert x[k, 0] == pytest.approx(pressure, rel=1e-13)
        assert x[k, 1] == pytest.approx(m_flow * t, rel=1e-13)
    assert abs(x[1, 0] - p0) > 100.0   # the pressure did move


@pytest.mark.parametrize("h", [1e-3, 0.2])
def test_a_valve_step_equals_the_first_order_lag(h):
    """spool(t) = u + (s0 - u) exp(-t / tau), however the port pressures change between steps."""
    valve = create_component("proportional_valve")
    tau = next(v.start for v in valve.parameters if v.name == "tau")
    assert 1e-3 / tau < 2.0 < 0.2 / tau   # the two steps take both paths (vector, squaring)
    pressures = [{"p_chamber": p, "p_supply": 2.0 * p} for p in (2e5, 3.5e5, 1.2e5)]
    x = _step("proportional_valve", {"u": 0.7}, [(k * h, h, pressures[k]) for k in range(3)])
    t = h * np.arange(1, 4)
    np.testing.assert_allclose(x[:, 0], 0.7 * (1.0 - np.exp(-t / tau)), rtol=1e-13)
