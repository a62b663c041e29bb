"""Component definitions: validation of variables and Functions, reference integration, the
arm's residual."""

import casadi as ca
import numpy as np
import pytest

from pamarm.arm.description import default_arm
from pamarm.arm.dynamics import ArmModel
from pamarm.arm.experiments import with_ossicles
from pamarm.components import Component, Variable, component_registry, create_component
from pamarm.errors import InputError


def _lag(**overrides):
    """A first-order lag x' = (u - x)/tau, y = 2 x, check u >= 0."""
    x, u, p = ca.SX.sym("x", 1), ca.SX.sym("u", 1), ca.SX.sym("p", 1)
    keywords = dict(
        name="lag", description="first-order lag",
        parameters=[Variable("tau", "s", "time constant", 0.5, min=0.0)],
        inputs=[Variable("u", "Pa", "input", 2.0e5, min=0.0, display_unit="kPa")],
        outputs=[Variable("y", "Pa", "twice the state", 0.0)],
        states=[Variable("x", "Pa", "lagged input", 1.0e5)],
        derivatives=ca.Function("f", [x, u, p], [(u - x) / p]),
        outputs_fn=ca.Function("g", [x, u, p], [2 * x]),
        checks=[("u must be >= 0", ca.Function("c", [x, u, p], [u]))],
    )
    keywords.update(overrides)
    return Component(**keywords)


def test_reference_integration_matches_the_exponential():
    component = _lag()
    t = np.linspace(0.0, 2.0, 21)
    x, y = component.simulate(t)
    exact = 2.0e5 + (1.0e5 - 2.0e5) * np.exp(-t / 0.5)
    np.testing.assert_allclose(x[:, 0], exact, rtol=1e-8)
    np.testing.assert_allclose(y[:, 0], 2 * exact, rtol=1e-8)


def test_checks_report_their_message():
    component = _lag()
    assert component.check_values([0.0], [1.0], [0.5]) == []
    assert component.check_values([0.0], [-1.0], [0.5]) == ["u must be >= 0"]
    assert component.check_values([0.0], [np.nan], [0.5]) == ["u must be >= 0"]


def test_wrong_function_sizes_are_refused():
    x, u, p = ca.SX.sym("x", 2), ca.SX.sym("u", 1), ca.SX.sym("p", 1)
    with pytest.raises(InputError, match="derivatives"):
        _lag(derivatives=ca.Function("f", [x, u, p], [x]))


def test_duplicate_names_and_bad_display_units_are_refused():
    with pytest.raises(InputError, match="unique names"):
        _lag(outputs=[Variable("x", "Pa", "clash", 0.0)])
    with pytest.raises(InputError, match="display_unit"):
        Variable("L", "m", "length", 0.1, display_unit="kPa")
    with pytest.raises(InputError, match="start"):
        Variable("L", "m", "length", float("nan"))


def test_unknown_component_lists_the_known_ones():
    with pytest.raises(InputError, match="component"):
        create_component("no_such_component")
    assert isinstance(component_registry(), dict)


def test_a_residual_of_the_wrong_shape_and_a_bad_tolerance_are_refused():
    x, u, p, a = ca.SX.sym("x", 1), ca.SX.sym("u", 1), ca.SX.sym("p", 1), ca.SX.sym("a", 1)
    with pytest.raises(InputError, match="residual"):   # one state: not [q; v]
        _lag(residual=ca.Function("r", [x, u, p, a], [a - u]))
    with pytest.raises(InputError, match="tolerance"):
        _lag(tolerance=0.0)


def test_the_arm_residual_vanishes_at_the_ode_accelerations_and_dr_da_is_the_mass_matrix():
    """The contract the FMU's implicit solver relies on: r(x, u, p, a) = 0 exactly where a
    is the ODE's q'', and dr/da is the mass matrix (at the input payload)."""
    component = create_component("arm")
    model_m = component.n_x // 2
    rng = np.random.default_rng(7)
    _, u0, p0 = component.start_vectors()
    xs, us, acc = ca.SX.sym("x", component.n_x), ca.SX.sym("u", component.n_u), ca.SX.sym("a", model_m)
    dr_da = ca.Function("dr_da", [xs, us, acc], [ca.jacobian(component.residual(xs, us, p0, acc), acc)])
    mass = ArmModel(with_ossicles(default_arm(3), True)).mass_matrix_payload
    for _ in range(3):
        x = np.concatenate([rng.normal(0.0, 3e-3, model_m), rng.normal(0.0, 5e-2, model_m)])
        u = u0 + np.append(rng.uniform(-5e4, 5e4, model_m), 0.05)
        a = np.array(component.derivatives(x, u, p0)).ravel()[model_m:]
        forces = np.abs(np.array(component.residual(x, u, p0, np.zeros(model_m)))).max()
        assert np.abs(np.array(component.residual(x, u, p0, a))).max() < 1e-9 * forces
        assert np.abs(np.array(component.residual(x, u, p0, a + 1.0))).max() > 1e-3 * forces
        np.testing.assert_allclose(np.array(dr_da(x, u, np.zeros(model_m))),
                                   np.array(mass(x[:model_m], u[-1])), rtol=1e-10, atol=1e-14)
