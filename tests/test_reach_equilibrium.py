"""The reach planned through equilibria (pamarm.optimize.equilibrium, issue 15 item 2): the
plan's parts against independent derivations (the static balance at every node, the exact
pressure loop, the minimum-jerk path as a discretized variational problem), its warm start
against a cold solve, and its refusals."""

import numpy as np
import pytest

from pamarm.arm.build import ArmBuild
from pamarm.arm.statics import P_MAX_GAUGE, forward_statics, inverse_statics, static_balance
from pamarm.arm.workspace import spread_targets
from pamarm.errors import InputError, NoSolutionError
from pamarm.optimize import FORMULATIONS, EquilibriumReach, ReachTarget
from pamarm.optimize.equilibrium import loop_setpoints, minimum_jerk
from pamarm.plant import ActuatedArm
from pamarm.units import P_ATM


@pytest.fixture(scope="module")
def plant():
    return ActuatedArm.from_build(ArmBuild())        # the seed's physics


@pytest.fixture(scope="module")
def problem(plant):
    return EquilibriumReach(plant, 50)


@pytest.fixture(scope="module")
def targets(plant):
    return spread_targets(plant.model, 20, payload=plant.payload)


@pytest.fixture(scope="module")
def far_side(problem, targets):
    kind, tip = targets[3]
    assert kind == "far side"
    return problem.solve(ReachTarget(tuple(tip), 2.0))


def test_it_is_a_registered_formulation():
    assert FORMULATIONS["equilibrium"] is EquilibriumReach


def test_every_node_is_a_static_equilibrium_and_the_end_is_the_target(plant, far_side):
    balance = static_balance(plant.model)
    layout = plant.setpoint_layout
    for state in far_side.states:
        residual = balance._evaluate_residual(state[layout.q], state[layout.p] - P_ATM, plant.payload)
        assert np.max(np.abs(residual)) < 1e3 * balance.tolerance
    assert far_side.success and far_side.tip_error < 1e-6
    tips = np.asarray(plant.model.tip_position.map(51)(far_side.states[:, layout.q].T)).T
    assert np.allclose(tips, far_side.tip, atol=1e-12)


def test_the_secant_start_stays_on_the_branch_that_continuation_follows(plant, far_side):
    """Each node's equilibrium equals Newton's from the previous node (plain continuation in
    pressure): the secant start only saves Newton steps, it does not change the branch."""
    balance = static_balance(plant.model)
    layout = plant.setpoint_layout
    gauge = far_side.states[:, layout.p] - P_ATM
    pose = far_side.states[0, layout.q]
    for k in range(1, len(gauge)):
        pose, converged, _, _ = balance.solve(gauge[k], plant.payload, pose)
        assert converged
        assert np.allclose(pose, far_side.states[k, layout.q], rtol=0.0, atol=1e-9), k


def test_the_set_points_take_the_exact_loop_through_the_node_pressures(plant, far_side):
    """Round trip: the held set points integrated through dp/dt = (u - p) / tau (CVODES,
    independent of the closed-form inversion) reproduce the plan's node pressures."""
    layout = plant.setpoint_layout
    dt = far_side.time[1] - far_side.time[0]
    played = plant.simulate(far_side.states[0], far_side.commands, dt, controls="setpoint")
    assert np.max(np.abs(played[:, layout.p] - far_side.states[:, layout.p])) < 1.0      # Pa
    gauge = far_side.commands - P_ATM
    assert np.all(gauge >= 0.0) and np.all(gauge <= P_MAX_GAUGE)


def test_the_plan_ends_at_rest_on_the_inverse_statics(plant, far_side):
    layout = plant.setpoint_layout
    final = far_side.states[-1]
    assert np.array_equal(final[layout.qd], np.zeros(plant.n))
    assert np.allclose(far_side.commands[-1] - P_ATM, far_side.statics.pressures, atol=1e-6)
    assert np.allclose(final[layout.p] - P_ATM, far_side.statics.pressures, atol=1e-6)
    assert np.allclose(final[layout.q], far_side.statics.q, atol=1e-12)


def test_the_plan_starts_at_its_start_state(plant, far_side):
    """The first state is the hanging arm at rest it starts from (q, qd = 0, p), not a
    one-sided difference of the node poses."""
    start = plant.hanging_state()
    layout = plant.setpoint_layout
    first = far_side.states[0]
    assert np.array_equal(first[layout.qd], np.zeros(plant.n))
    assert np.allclose(first[layout.q], start[:plant.n], rtol=0.0, atol=1e-12)
    assert np.allclose(first[layout.p], start[plant.layout.p], rtol=0.0, atol=1e-6)


def test_the_chamber_ramp_is_the_minimum_jerk_path():
    """The quintic against the discretized variational problem: minimize the sum of squared
    third differences on a fine grid with the ends fixed and at rest (the rate and the
    acceleration zero: the first three and last three points held), solved as a least-squares
    problem; they agree to the grid's first-order error (1.4e-3 at 400 points), while the
    minimum-acceleration path (the cubic smooth step) is 0.054 away."""
    m = 400
    t = np.linspace(0.0, 1.0, m + 1)
    third = np.diff(np.eye(m + 1), n=3, axis=0)
    fixed = np.r_[0:3, m - 2:m + 1]
    values = np.r_[0.0, 0.0, 0.0, 1.0, 1.0, 1.0]
    free = np.setdiff1d(np.arange(m + 1), fixed)
    path = np.zeros(m + 1)
    path[fixed] = values
    path[free] = np.linalg.lstsq(third[:, free], -third[:, fixed] @ values, rcond=None)[0]
    quintic = minimum_jerk(np.zeros(1), np.ones(1), t)[:, 0]
    assert np.max(np.abs(path - quintic)) < 3e-3
    assert np.max(np.abs(path - (3.0 * t ** 2 - 2.0 * t ** 3))) > 0.05
    assert minimum_jerk(np.zeros(1), np.ones(1), [-0.5, 1.5])[:, 0].tolist() == [0.0, 1.0]


def test_set_points_that_would_go_below_atmosphere_are_clipped_and_the_nodes_follow_them():
    """A fast release to zero gauge: the exact inversion asks for set points below
    atmosphere; clipped, the node pressures are what the clipped set points give."""
    nodes = P_ATM + minimum_jerk(np.array([300e3]), np.array([0.0]), np.arange(11) / 9)
    decay = np.exp(-0.04 / 0.05)
    setpoints, reached = loop_setpoints(nodes, decay)
    assert np.all(setpoints >= P_ATM) and np.any(setpoints == P_ATM)
    expected = [nodes[0]]
    for u in setpoints:
        expected.append(u + (expected[-1] - u) * decay)
    assert np.allclose(reached, expected, rtol=0.0, atol=1e-9)
    assert np.all(reached >= P_ATM)


def test_a_warm_start_reaches_the_cold_solution_in_fewer_iterations(plant, problem, targets, far_side):
    moved = ReachTarget(tuple(np.asarray(targets[3][1]) + [0.005, 0.0, 0.0]), 2.0)
    warm = problem.solve(moved, warm=far_side)
    cold = problem.solve(moved)
    assert warm.tip_error < 1e-6 and cold.tip_error < 1e-6
    assert warm.iterations < cold.iterations
    assert np.allclose(warm.statics.pressures, cold.statics.pressures, atol=10.0)     # Pa
    assert np.allclose(warm.states, cold.states, rtol=0.0, atol=1e-4 * P_ATM)


def test_the_compiled_balance_equals_the_virtual_machine(plant):
    from pamarm.arm.statics import StaticBalance

    interpreted = StaticBalance(plant.model)
    compiled = StaticBalance(plant.model).compile()
    q = np.linspace(-0.004, 0.003, plant.n)
    P = np.linspace(0.0, 400e3, plant.n)
    for (a, b) in zip(interpreted.evaluate(q, P, 0.05), compiled.evaluate(q, P, 0.05)):
        assert np.allclose(a, b, rtol=1e-12, atol=1e-9)


def test_the_inverse_statics_warm_start_reaches_the_cold_solution(plant, targets):
    """As the plan solves it: every chamber at least at its dead band (pressure_floor)."""
    tip, floor = np.asarray(targets[11][1]), plant.pressure_floor
    first = inverse_statics(plant.model, tip=tip, payload=plant.payload, pressure_min=floor)
    moved = tip + [0.0, 0.005, 0.0]
    cold = inverse_statics(plant.model, tip=moved, payload=plant.payload, pressure_min=floor)
    warm = inverse_statics(plant.model, tip=moved, payload=plant.payload, start=first,
                           pressure_min=floor)
    assert warm.iterations < cold.iterations
    assert np.allclose(warm.pressures, cold.pressures, atol=10.0)
    assert np.linalg.norm(warm.tip - moved) < 1e-6
    with pytest.raises(InputError, match="start"):
        inverse_statics(plant.model, tip=moved, start=(first.q, first.pressures))


def test_an_unreachable_target_is_refused_with_the_nearest_pose(problem):
    with pytest.raises(NoSolutionError, match="not reachable.*nearest reachable pose"):
        problem.solve(ReachTarget((2.0, 0.0, 0.0), 2.0))


@pytest.mark.parametrize("target, field", [
    (ReachTarget((0.1, 0.03, 0.82), 2.0, tip_axis=(0.0, 0.0, 1.0)), "target.tip_axis"),
    (ReachTarget((0.1, 0.03, 0.82), 2.0, waypoints=((1.0, (0.05, 0.0, 0.85)),)), "target.waypoints"),
])
def test_targets_it_does_not_plan_are_refused_naming_the_field(problem, target, field):
    with pytest.raises(InputError, match=field):
        problem.solve(target)


def test_a_start_state_of_the_wrong_size_is_refused(problem):
    with pytest.raises(InputError, match="x0"):
        problem.solve(ReachTarget((0.1, 0.03, 0.82), 2.0), x0=np.zeros(5))


def test_the_plan_keeps_to_the_pressures_its_supply_gives():
    """A 300 kPa supply: the plant's pressure_limit; the plan's end and every set point stay
    below it, and a tip that needs more is refused naming the range."""
    build = ArmBuild()
    low = ActuatedArm.from_build(build, supply_pressure=P_ATM + 300e3)
    assert low.pressure_limit == 300e3
    assert ActuatedArm.from_build(build).pressure_limit == min(P_MAX_GAUGE, 600e3)
    problem = EquilibriumReach(low, 50)
    drawn = spread_targets(low.model, 20, payload=low.payload)
    plan = problem.solve(ReachTarget(tuple(drawn[11][1]), 2.0))
    assert np.max(plan.commands - P_ATM) <= 300e3 and np.max(plan.statics.pressures) <= 300e3
    curled = forward_statics(low.model, np.array([600e3, 0.0, 0.0] * 3), low.payload).tip
    needs = inverse_statics(low.model, tip=curled, payload=low.payload)
    assert np.max(needs.pressures) > 300e3                     # the curl needs more than 300 kPa
    with pytest.raises(NoSolutionError, match=f"{low.pressure_floor.min() / 1e3:g}..300 kPa; "
                                              f"nearest reachable pose"):
        problem.solve(ReachTarget(tuple(curled), 2.0))
