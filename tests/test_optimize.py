"""Trajectory optimization: derivatives, NLP assembly, solution vs re-integration, errors."""

import casadi as ca
import numpy as np
import pytest

from pamarm.arm.description import default_arm
from pamarm.arm.dynamics import ArmModel
from pamarm.cosim.blocks import Table
from pamarm.errors import InputError, NoSolutionError
from pamarm.optimize import (DEFAULT_DAMPING, ReachProblem, ReachTarget, write_commands)
from pamarm.optimize.derivatives import point_derivatives
from pamarm.units import P_ATM

from nlp_references import assert_assembled_derivatives_match_ad

INTERVALS, DEGREE = 16, 2


@pytest.fixture(scope="module")
def plant():
    from pamarm.plant import ActuatedArm
    return ActuatedArm(ArmModel(default_arm(1), damping=DEFAULT_DAMPING))


@pytest.fixture(scope="module")
def problem(plant):
    return ReachProblem(plant, INTERVALS, DEGREE, compiled=False)


@pytest.fixture(scope="module")
def hanging_tip(plant):
    return np.asarray(plant.model.tip_position(plant.hanging_state()[:plant.n])).ravel()


@pytest.fixture(scope="module")
def reach(problem, hanging_tip):
    return problem.solve(ReachTarget(tuple(hanging_tip + [0.03, 0.01, -0.01]), duration=2.0))


def test_inertial_forces_equal_mass_matrix_and_coriolis():
    rng = np.random.default_rng(3)
    for rotation in (False, True):
        model = ArmModel(default_arm(2), divider_rotation=rotation)
        q, qd, a = 1e-3 * rng.standard_normal(6), 1e-2 * rng.standard_normal(6), \
            rng.standard_normal(6)
        expected = model.mass_matrix(q) @ a + model.coriolis(q, qd) @ qd
        assert np.allclose(np.asarray(model.inertial_forces(q, qd, a)).ravel(),
                           np.asarray(expected).ravel(), rtol=1e-10, atol=1e-12)


def test_point_jacobian_matches_finite_differences(problem):
    derivatives = problem.derivatives
    rng = np.random.default_rng(4)
    n = problem.n
    w = np.concatenate([problem.plant.hanging_state()[:problem.layout.size] / problem.scales,
                        np.zeros(n)]) + 0.05 * rng.standard_normal(4 * n)
    jac = np.asarray(derivatives.jacobian(w, np.zeros(n)))
    step = 1e-6
    for k in range(4 * n):
        e = np.zeros(4 * n)
        e[k] = step
        fd = (np.asarray(derivatives.residual(w + e)) - np.asarray(derivatives.residual(w - e)))
        assert np.allclose(jac[:, k], fd.ravel() / (2 * step), rtol=1e-5, atol=1e-6)


def test_custom_derivatives_equal_casadi_ad_of_the_nlp(plant):
    """jac_g and (exact) hess_lag assembled from point blocks equal CasADi's own AD."""
    problem = ReachProblem(plant, 3, 2, hessian="exact", compiled=False)
    assert_assembled_derivatives_match_ad(problem, duration_index=-1, seed=5)


def test_compiled_point_functions_equal_the_virtual_machine(plant, problem):
    compiled = point_derivatives(plant.model, problem.scales, hessian="static", compiled=True)
    plain = point_derivatives(plant.model, problem.scales, hessian="static", compiled=False)
    w = np.linspace(-1.0, 1.0, 4 * plant.n) * 0.1 + 0.2
    lam = np.arange(1.0, plant.n + 1.0)
    for a, b in ((compiled.residual(w), plain.residual(w)),
                 (compiled.jacobian(w, 0), plain.jacobian(w, 0)),
                 (compiled.hessian(w, lam), plain.hessian(w, lam))):
        assert np.allclose(a.full(), b.full(), rtol=1e-12, atol=1e-12)


def test_coupled_hessian_keeps_the_q_a_and_qd_qd_inertial_blocks(plant, problem):
    """"coupled" = "static" plus exactly the exact Hessian's inertial (a, q) and (qd, qd)
    blocks; the inertial curvature it drops (in q, and across q and qd) is not zero."""
    n, states = plant.n, problem.layout                # w = [q; qd; p; a]
    rng = np.random.default_rng(6)
    w = np.concatenate([plant.hanging_state()[:states.size] / problem.scales, np.zeros(n)]) \
        + 0.3 * rng.standard_normal(4 * n)
    lam = rng.standard_normal(n)
    dense = {mode: np.asarray(ca.densify(ca.triu2symm(point_derivatives(
        plant.model, problem.scales, hessian=mode).hessian(w, lam))))
        for mode in ("exact", "coupled", "static")}
    kept = np.zeros((4 * n, 4 * n), dtype=bool)
    a = slice(states.size, None)
    kept[a, states.q] = kept[states.q, a] = kept[states.qd, states.qd] = True
    inertial = dense["exact"] - dense["static"]
    assert np.allclose(dense["coupled"], dense["static"] + np.where(kept, inertial, 0.0),
                       rtol=1e-10, atol=1e-10)
    assert np.abs(inertial[kept]).max() > 1e-3
    assert np.abs(inertial[~kept]).max() > 1e-6


def test_reach_hits_the_target_and_ends_at_rest(reach, plant):
    assert reach.success
    assert reach.tip_error < 1e-4
    layout = reach.layout
    assert np.max(np.abs(reach.states[-1, layout.qd])) < 1e-9
    gauge = reach.states[:, layout.p] - P_ATM
    assert gauge.min() >= -1e-3 and gauge.max() <= 621e3 + 1e-3
    set_points = reach.commands - P_ATM
    assert set_points.min() >= -1e-3 and set_points.max() <= 621e3 + 1e-3


def test_reintegrated_commands_follow_the_optimal_trajectory(reach, plant):
    """The set points, held per interval and integrated with CVODES on the explicit ODE
    (M^-1, not the collocation's implicit form), reproduce the OCP's tip path."""
    dt = reach.time[1] - reach.time[0]
    states = plant.simulate(reach.states[0], reach.commands, dt, controls="setpoint")
    tips = np.array([np.asarray(plant.model.tip_position(x[:plant.n])).ravel()
                     for x in states])
    assert np.max(np.linalg.norm(tips - reach.tip, axis=1)) < 1e-3
    assert np.linalg.norm(tips[-1] - reach.tip[-1]) < 5e-4
    pressures = states[:, 2 * plant.n:] - reach.states[:, 2 * plant.n:3 * plant.n]
    assert np.max(np.abs(pressures)) < 2e3


def test_warm_start_of_a_nearby_target_takes_fewer_iterations(problem, reach):
    nearby = ReachTarget(tuple(np.array(reach.target.tip) + [0.002, 0.0, 0.0]), duration=2.0)
    cold = problem.solve(nearby)
    warm = problem.solve(nearby, warm=reach)
    assert warm.tip_error < 1e-4
    assert warm.iterations < cold.iterations
    # a one-section tip fixes q and so the holding pressures: both ends must agree
    assert np.allclose(warm.states[-1], cold.states[-1], rtol=1e-6, atol=1e-6)


def test_progress_counts_the_iterations_of_a_cold_solve(plant, hanging_tip):
    calls = []
    problem = ReachProblem(plant, INTERVALS, DEGREE, compiled=False, progress=calls.append)
    trajectory = problem.solve(ReachTarget(tuple(hanging_tip + [0.03, 0.01, -0.01]), 2.0))
    assert calls[0] == 0 and calls == sorted(calls)
    assert trajectory.iterations - 10 < calls[-1] <= trajectory.iterations


def test_unreachable_target_names_the_nearest_reachable_pose(problem, hanging_tip):
    with pytest.raises(NoSolutionError, match="nearest"):
        problem.solve(ReachTarget(tuple(hanging_tip + [0.5, 0.0, 0.0])))


def test_commands_csv_plays_back(reach, tmp_path):
    path = write_commands(reach, tmp_path / "reach.csv")
    frame = reach.to_frame()
    columns = [reach.command_name(k) for k in range(reach.commands.shape[1])]
    block = Table.from_csv("commands", path, columns=columns, interpolation="hold")
    for k, t in enumerate(reach.time[:-1]):
        block.update_outputs(t + 1e-6)
        assert np.allclose(block.y, frame[columns].to_numpy()[k], rtol=1e-9)


def test_bad_problem_input_raises_input_error(plant):
    with pytest.raises(InputError, match="intervals"):
        ReachProblem(plant, 1)
    with pytest.raises(InputError, match="hessian"):
        ReachProblem(plant, 4, hessian="newton")
    with pytest.raises(InputError, match="guess"):
        ReachProblem(plant, 4, controls="valve", guess="quasi-static")
    with pytest.raises(InputError, match="tip"):
        ReachTarget((0.0, float("nan"), 0.3))


def test_cli_writes_csv_and_png_for_the_scenario_targets(tmp_path, hanging_tip):
    from pamarm.cli import main
    target = hanging_tip + [0.02, 0.0, -0.005]
    scenario = tmp_path / "reach.toml"
    scenario.write_text(f"""
[scenario]
name = "reach_one"

[master]
step = "1ms"
stop_time = "2s"

[components.arm]
component = "arm"
build = {{ n_sections = 1 }}

[optimization]
intervals = {INTERVALS}
targets = [{{ time = 2.0, tip_position = [{target[0]}, {target[1]}, {target[2]}] }}]
""")
    assert main(["optimize", str(scenario), "--out", str(tmp_path)]) == 0
    frame = Table.from_csv("reach", tmp_path / "reach_one_optimal.csv")
    assert (tmp_path / "reach_one_optimal.png").stat().st_size > 10000
    assert np.allclose(frame.values[-1, -3:], target, atol=1e-4)


def test_cli_without_optimization_table_exits_2(tmp_path, capsys):
    from pamarm.cli import main
    scenario = tmp_path / "plain.toml"
    scenario.write_text('[scenario]\nname = "plain"\n[master]\nstep = "1ms"\nstop_time = "1s"\n'
                        '[components.arm]\ncomponent = "arm"\n')
    assert main(["optimize", str(scenario), "--out", str(tmp_path)]) == 2
    assert "optimization" in capsys.readouterr().err


def test_blend_guess_is_the_quasi_static_blend(problem, plant, hanging_tip):
    """Node poses are equilibria of the node pressures; qd and the accelerations are the
    time derivatives of q (central differences), zero at both ends."""
    from pamarm.arm.statics import inverse_statics, static_balance
    from pamarm.optimize.ocp import SCALE_A
    target = ReachTarget(tuple(hanging_tip + [0.03, 0.01, -0.01]), duration=2.0)
    statics = inverse_statics(plant.model, tip=target.tip)
    layout = problem.layout
    x0 = plant.hanging_state()[:layout.size]
    Z, _, AC, _, _ = problem.blend_guess(x0, statics, target.duration)
    n, h = plant.n, target.duration / problem.intervals
    states = (Z * problem.scales[:, None]).T
    balance = static_balance(plant.model)
    forces = [np.max(np.abs(balance.evaluate(x[layout.q], x[layout.p] - P_ATM, 0.0)[0]))
              for x in states]
    assert max(forces) < 1e-3 * np.max(np.abs(balance.evaluate(x0[layout.q], np.full(n, 3e5),
                                                                0.0)[0]))
    q, qd = states[:, layout.q], states[:, layout.qd]
    assert np.allclose(qd[1:-1], (q[2:] - q[:-2]) / (2 * h), atol=0.02 * np.max(np.abs(qd)))
    assert np.max(np.abs(qd[[0, -1]])) < 1e-12
    assert np.max(np.abs(AC[:, -1])) * SCALE_A < 1e-9


def test_a_crawling_static_cold_solve_continues_with_the_coupled_hessian():
    """The "up" reach of the seed's three-section arm ((0, -3, -4) cm from the hanging tip)
    from the blend guess: the static Hessian alone crawls past IPOPT's 300 iterations
    (docs/design/optimize.md); the solve continues from its last iterate with the coupled
    Hessian and reaches the target. On the arm PAM without its dead band, where the crawl
    was measured (with the dead band this reach converges in 154 iterations)."""
    from pamarm.pam.presets import load_preset
    from pamarm.plant import ActuatedArm
    bare_law = load_preset("small_contractile_1cm").replace(deadband_pressure=0.0)
    plant = ActuatedArm(ArmModel(default_arm(3), damping=DEFAULT_DAMPING, pams=[bare_law] * 3))
    hanging = np.asarray(plant.model.tip_position(plant.hanging_state()[:plant.n])).ravel()
    problem = ReachProblem(plant, 50, 2, guess="blend")
    trajectory = problem.solve(ReachTarget(tuple(hanging + [0.0, -0.03, -0.04]), duration=2.0))
    assert trajectory.success and trajectory.iterations > 300
    assert trajectory.tip_error < 1e-4
