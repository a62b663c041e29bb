"""The quasi-static reach (pamarm.optimize.quasistatic): derivatives, the exact pressure loop,
the end in the static balance of the FMU's arm, and the plan against the full dynamic plant."""

import casadi as ca
import numpy as np
import pytest

from pamarm.arm.build import ArmBuild
from pamarm.arm.statics import forward_statics
from pamarm.errors import InputError, NoSolutionError
from pamarm.optimize import (FORMULATIONS, QuasiStaticReach, ReachProblem, ReachTarget,
                             equilibrium_residual, pressure_loop_step)
from pamarm.plant import ActuatedArm
from pamarm.units import P_ATM

from nlp_references import assert_assembled_derivatives_match_ad


@pytest.fixture(scope="module")
def plant():
    return ActuatedArm.from_build(ArmBuild())            # the arm FMU's build, three sections


@pytest.fixture(scope="module")
def problem(plant):
    return QuasiStaticReach(plant, 50)


@pytest.fixture(scope="module")
def slow_reach(problem):
    """The main job's target in 4 s: slow against the arm's 1.3 Hz swinging modes."""
    return problem.solve(ReachTarget((0.10, 0.03, 0.82), duration=4.0))


def _tips(plant, states):
    return np.array([np.asarray(plant.model.tip_position(x[:plant.n])).ravel() for x in states])


def test_assembled_derivatives_equal_casadi_ad_of_the_nlp():
    """jac_g and hess_lag assembled from the point blocks equal CasADi's AD of the NLP."""
    problem = QuasiStaticReach(ActuatedArm.from_build(ArmBuild(n_sections=1)), 3,
                               compiled=False)
    assert_assembled_derivatives_match_ad(problem, duration_index=3, seed=7)


def test_equilibrium_residual_is_the_dynamic_residual_at_rest(plant):
    """r(q, p) = the Euler-Lagrange residual (Seed Eq. 6.24) with zero rates and accelerations."""
    rng = np.random.default_rng(2)
    q = rng.uniform(-0.01, 0.004, plant.n)
    p = P_ATM + rng.uniform(0.0, 4e5, plant.n)
    dynamic = plant.model.residual(np.concatenate([q, np.zeros(plant.n)]),
                                   np.concatenate([p - P_ATM, [plant.payload]]), np.zeros(plant.n))
    assert np.allclose(np.asarray(equilibrium_residual(plant)(q, p)).ravel(),
                       np.asarray(dynamic).ravel(), rtol=1e-12, atol=1e-9)


def test_pressure_loop_step_is_the_loop_integrated(plant):
    """The exact step equals CVODES on dp/dt = (u - p) / tau (the pressure part of
    setpoint_ode), and composes: two half steps are one step."""
    step = pressure_loop_step(plant)
    p0, u = P_ATM + np.linspace(0.0, 3e5, plant.n), P_ATM + np.linspace(5e5, 1e5, plant.n)
    p, uu = ca.SX.sym("p", plant.n), ca.SX.sym("u", plant.n)
    integrator = ca.integrator("loop", "cvodes",
                               {"x": p, "p": uu, "ode": (uu - p) / plant.pressure_time_constant},
                               0.0, 0.04, {"abstol": 1e-8, "reltol": 1e-12})
    integrated = np.asarray(integrator(x0=p0, p=u)["xf"]).ravel()
    exact = np.asarray(step(p0, u, 0.04)).ravel()
    assert np.allclose(exact, integrated, rtol=1e-9, atol=1e-6)
    half = step(step(p0, u, 0.02), u, 0.02)
    assert np.allclose(np.asarray(half).ravel(), exact, rtol=1e-13)


def test_reach_converges_to_the_target_and_ends_in_the_fmu_arms_statics(plant, slow_reach):
    """Tip within 1e-6 m; the end is the equilibrium that forward statics (an independent
    Newton continuation from the hanging pose) finds at the final set points, held."""
    assert slow_reach.success and slow_reach.tip_error < 1e-6
    final = slow_reach.states[-1]
    layout = plant.setpoint_layout
    assert np.allclose(slow_reach.commands[-1], final[layout.p], rtol=0, atol=1e-3)  # held
    assert np.max(np.abs(final[layout.qd])) < 1e-8                                    # at rest
    statics = forward_statics(plant.model, slow_reach.commands[-1] - P_ATM, plant.payload)
    assert np.linalg.norm(statics.tip - slow_reach.tip[-1]) < 1e-6
    gauge = slow_reach.commands - P_ATM
    assert gauge.min() > -1e-3 and gauge.max() < 621e3 + 1e-3


def test_plan_pressures_are_the_loop_driven_by_the_held_set_points(plant, slow_reach):
    """Each node's pressures are the exact loop from the previous node under its set point."""
    step = pressure_loop_step(plant)
    h = slow_reach.time[1] - slow_reach.time[0]
    layout = plant.setpoint_layout
    for k, command in enumerate(slow_reach.commands):
        expected = np.asarray(step(slow_reach.states[k][layout.p], command, h)).ravel()
        assert np.allclose(slow_reach.states[k + 1][layout.p], expected, rtol=0, atol=1e-3)


def test_slow_plan_holds_on_the_full_dynamic_plant(plant, slow_reach):
    """The set points played on the full plant (inertia, damping, pressure loop; CVODES,
    held per interval as in the co-simulation) follow the planned path within 5 mm and
    settle within 1 mm of the plan's end after 4 s held (the swinging modes, 1.3 Hz at a
    damping ratio near 0.07, decay by e in about 1.8 s; with the dead band the plan ends
    2.8 mm off, 1.03 mm after 2 s, 0.33 mm after 4 s)."""
    h = slow_reach.time[1] - slow_reach.time[0]
    states = plant.simulate(slow_reach.states[0], slow_reach.commands, h, controls="setpoint")
    path = np.linalg.norm(_tips(plant, states) - slow_reach.tip, axis=1)
    assert path.max() < 5e-3
    held = plant.simulate(states[-1], np.tile(slow_reach.commands[-1], (80, 1)), 0.05,
                          controls="setpoint")
    assert np.linalg.norm(_tips(plant, held[-1:])[0] - slow_reach.tip[-1]) < 1e-3


def test_warm_start_of_a_nearby_target_takes_fewer_iterations(problem, slow_reach):
    moved = problem.solve(ReachTarget((0.105, 0.03, 0.82), duration=4.0), warm=slow_reach)
    assert moved.success and moved.tip_error < 1e-6
    assert moved.iterations < slow_reach.iterations


def test_undamped_plan_is_a_sequence_of_equilibria(plant):
    """damped=False: every node is a static equilibrium of its pressures."""
    problem = QuasiStaticReach(plant, 10, damped=False)
    reach = problem.solve(ReachTarget((0.05, 0.0, 0.85), duration=2.0))
    residual = equilibrium_residual(plant)
    layout = plant.setpoint_layout
    for state in reach.states:
        assert np.max(np.abs(np.asarray(residual(state[layout.q], state[layout.p])))) < 1e-6


def test_bad_input_names_the_field(plant, problem):
    with pytest.raises(InputError, match="target.tip_axis"):
        problem.solve(ReachTarget((0.10, 0.03, 0.82), tip_axis=(0.0, 0.0, 1.0)))
    with pytest.raises(InputError, match="x0"):
        problem.solve(ReachTarget((0.10, 0.03, 0.82)), x0=np.zeros(4))
    with pytest.raises(InputError, match="smoothing"):
        QuasiStaticReach(plant, 10, smoothing=-1.0)
    with pytest.raises(NoSolutionError, match="nearest reachable pose"):
        problem.solve(ReachTarget((2.0, 0.0, 0.0)))


def test_formulations_by_name_match_the_scenario_format():
    from pamarm.scenarios.spec import FORMULATIONS as NAMES
    assert set(NAMES) == set(FORMULATIONS)
    assert FORMULATIONS["collocation"] is ReachProblem
    assert FORMULATIONS["quasi-static"] is QuasiStaticReach
