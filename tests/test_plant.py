"""The actuated arm as one system: explicit and implicit forms agree, the hanging arm rests,
a valve that opens fills its chamber, and the set-point loop is first order."""

import numpy as np
import pytest

from pamarm.arm.description import default_arm
from pamarm.arm.dynamics import ArmModel
from pamarm.errors import InputError
from pamarm.pam.presets import load_preset
from pamarm.plant import ActuatedArm, StateLayout
from pamarm.units import P_ATM


@pytest.fixture(scope="module")
def plant():
    return ActuatedArm(ArmModel(default_arm(1), damping=3.0))


def random_state(plant, rng):
    n = plant.n
    return np.concatenate([1e-3 * rng.standard_normal(n), 1e-2 * rng.standard_normal(n),
                           P_ATM + 3e5 * rng.random(n), rng.uniform(-1, 1, n)])


def test_implicit_residual_vanishes_at_the_explicit_accelerations(plant):
    rng = np.random.default_rng(3)
    for _ in range(5):
        x = random_state(plant, rng)
        u = rng.uniform(-1, 1, plant.n)
        xdot = np.asarray(plant.ode(x, u)).ravel()
        accelerations = xdot[plant.layout.qd]
        rates, residual, _ = plant.implicit(x, accelerations, u)
        assert np.max(np.abs(np.asarray(residual))) < 1e-9
        assert np.allclose(np.asarray(rates).ravel(), xdot, rtol=1e-12, atol=1e-12)
        perturbed = plant.implicit(x, accelerations + 1.0, u)[1]
        assert np.max(np.abs(np.asarray(perturbed))) > 1e-3


def test_hanging_state_is_at_rest_with_closed_valves(plant):
    """The chambers are pre-charged to the top of their PAMs' dead band (pressure_floor, here
    above 0), or at atmospheric pressure for PAMs without one; either way a rest point."""
    x0 = plant.hanging_state()
    assert np.all(plant.pressure_floor > 0.0)
    assert np.max(np.abs(np.asarray(plant.ode(x0, np.zeros(plant.n))))) < 1e-6
    assert np.allclose(x0[plant.layout.p], plant.pressure_floor + P_ATM)
    pam = load_preset("small_contractile_1cm").replace(deadband_pressure=0.0)
    bare = ActuatedArm(ArmModel(default_arm(1), damping=3.0, pams=[pam]))
    x0 = bare.hanging_state()
    assert np.all(bare.pressure_floor == 0.0)
    assert np.max(np.abs(np.asarray(bare.ode(x0, np.zeros(bare.n))))) < 1e-6
    assert np.allclose(x0[bare.layout.p], P_ATM)


def test_open_valve_fills_toward_supply_and_bends_toward_the_pam(plant):
    x0 = plant.hanging_state()
    command = np.zeros(plant.n)
    command[0] = 1.0
    states = plant.simulate(x0, [command] * 20, 0.01, rtol=1e-7, atol=1e-9)
    pressures, lengths = states[:, plant.layout.p], states[:, plant.layout.q]
    pressure = pressures[:, 0]
    assert pressure[5] > pressure[0] + 1e5        # from the pre-charged dead band
    assert pressure[-1] == pytest.approx(plant.supply_pressure, rel=2e-2)
    assert lengths[-1, 0] < lengths[-1, 1]        # the pressurized PAM is the shortest
    closed = plant.chambers[1]                     # its valve stays shut: p V = const (n = 1)
    length = plant.rest_lengths[1] + lengths[:, 1]
    gas = pressures[:, 1] * np.array([float(closed.volume(L)) for L in length])
    assert np.allclose(gas, gas[0], rtol=1e-5)


def test_setpoint_loop_is_first_order(plant):
    layout = plant.setpoint_layout
    x = random_state(plant, np.random.default_rng(5))[:layout.size]
    setpoints = P_ATM + 2e5 * np.ones(plant.n)
    rates = np.asarray(plant.setpoint_implicit(x, np.zeros(plant.n), setpoints)[0]).ravel()
    expected = (setpoints - x[layout.p]) / plant.pressure_time_constant
    assert np.allclose(rates[layout.p], expected, rtol=1e-12)


def test_state_layout_names_the_parts_of_both_plant_states(plant):
    layout, setpoint = plant.layout, plant.setpoint_layout
    assert layout == StateLayout(3) and setpoint == StateLayout(3, spool=False)
    assert (layout.q, layout.qd, layout.p, layout.s) == (slice(0, 3), slice(3, 6), slice(6, 9),
                                                         slice(9, 12))
    assert layout.arm == slice(0, 6) and layout.size == plant.ode.size1_in(0) == 12
    assert setpoint.size == plant.setpoint_ode.size1_in(0) == 9
    assert list(setpoint.parts) == ["q", "qd", "p"] and not hasattr(setpoint, "s")
    assert layout.names()[::3] == ["q[1]", "qd[1]", "p[1]", "s[1]"]
    assert layout.units()[::3] == ["m", "m/s", "Pa", "1"] and setpoint.names() == layout.names()[:9]
    x0 = plant.hanging_state()
    assert np.all(x0[layout.qd] == 0.0) and np.all(x0[layout.s] == 0.0)


def test_bad_plant_parameters_name_the_field():
    model = ArmModel(default_arm(1))
    with pytest.raises(InputError, match="supply_pressure"):
        ActuatedArm(model, supply_pressure=float("nan"))
    with pytest.raises(InputError, match="model"):
        ActuatedArm("arm")
