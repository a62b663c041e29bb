"""A scenario's variants and overrides reach every part: the optimizer solves on the
variant's arm with the variant's intervals, and the FMU it is played on is that arm."""

from pathlib import Path

import numpy as np
import pytest
from fmpy import read_model_description

from pamarm.errors import InputError
from pamarm.scenarios.optimal import optimize_scenario, reach_problem
from pamarm.scenarios.plant import arm_build, scenario_plant, supply_pressure
from pamarm.scenarios.runner import fmu_paths
from pamarm.scenarios.spec import load_scenario
from pamarm.units import P_ATM

SCENARIOS = Path(__file__).resolve().parents[1] / "scenarios"
OVERRIDES = {"components.arm.build.damping": 300.0, "optimization.intervals": 20}
"""A damping far from the scenario's 50 N s/m, so that a plan on the wrong arm shows."""


@pytest.fixture(scope="module")
def variant():
    return load_scenario(SCENARIOS / "reach_target.toml").override(OVERRIDES)


def test_the_scenario_plant_is_the_scenarios_arm_and_supply(variant):
    plant = scenario_plant(variant)
    assert np.all(plant.model.damping == 300.0)
    assert plant.n == 9
    assert supply_pressure(variant) == pytest.approx(P_ATM + 600e3)
    assert arm_build(variant).damping == 300.0
    assert arm_build(load_scenario(SCENARIOS / "reach_target.toml")).damping == 50.0


def test_a_block_naming_a_missing_arm_is_refused(variant):
    with pytest.raises(InputError, match=r"blocks\.loop\.arm='nosuch': expected the name of one arm component"):
        scenario_plant(variant, "nosuch", field="blocks.loop")


def test_the_override_reaches_the_optimizer_and_the_fmu(variant, tmp_path):
    problem = reach_problem(variant)
    assert problem.intervals == 20
    assert np.all(problem.plant.model.damping == 300.0)
    plan = optimize_scenario(variant, tmp_path)
    trajectory = plan.trajectories[0]
    assert trajectory.commands.shape == (20, 9)
    assert trajectory.tip_error < 1e-6
    # the plan's motion is the variant's arm: its set points replayed on the variant's plant
    # follow the planned states, on the scenario's original arm (damping 50) they do not as well
    steps = np.diff(trajectory.time)
    assert np.allclose(steps, steps[0])

    def replay_error(plant):
        states = plant.simulate(trajectory.states[0], trajectory.commands, steps[0], controls="setpoint")
        return np.max(np.abs(states[:, :9] - trajectory.states[:, :9]))

    original = load_scenario(SCENARIOS / "reach_target.toml")
    assert replay_error(problem.plant) < 0.5 * replay_error(scenario_plant(original))
    description = read_model_description(str(fmu_paths(variant)["arm"]))
    assert "damping 300.0 N s/m" in description.description


def test_formulation_and_target_overrides_reach_the_optimizer(tmp_path):
    from pamarm.optimize import QuasiStaticReach, ReachProblem

    target = [0.05, 0.0, 0.85]
    variant = load_scenario(SCENARIOS / "reach_target.toml").override({
        "optimization.formulation": "quasi-static", "optimization.intervals": 10,
        "optimization.targets": [{"time": 3.0, "tip_position": target}]})
    problem = reach_problem(variant)
    assert isinstance(problem, QuasiStaticReach) and problem.intervals == 10
    assert isinstance(reach_problem(variant, formulation="collocation"), ReachProblem)
    trajectory = optimize_scenario(variant, tmp_path).trajectories[0]
    assert np.allclose(trajectory.target.tip, target) and trajectory.time[-1] == 3.0
    assert trajectory.commands.shape == (10, 9) and trajectory.tip_error < 1e-6
    with pytest.raises(InputError, match="formulation='shooting'"):
        reach_problem(variant, formulation="shooting")


def test_the_tracked_reachs_overrides_reach_its_equilibrium_plan(tmp_path):
    """reach_tracked: damping, intervals, supply and targets of a variant reach the
    EquilibriumReach (its plant, node count, pressure limit and end)."""
    from pamarm.optimize import EquilibriumReach
    from pamarm.units import P_ATM

    target = [-0.05, 0.04, 0.84]
    variant = load_scenario(SCENARIOS / "reach_tracked.toml").override({
        "components.arm.build.damping": 300.0, "optimization.intervals": 20,
        "components.supply.build.pressure": "401.325kPa",
        "optimization.targets": [{"time": 1.5, "tip_position": target}]})
    problem = reach_problem(variant)
    assert isinstance(problem, EquilibriumReach) and problem.intervals == 20
    assert np.all(problem.plant.model.damping == 300.0)
    assert problem.plant.pressure_limit == pytest.approx(300e3)
    trajectory = optimize_scenario(variant, tmp_path).trajectories[0]
    assert trajectory.commands.shape == (20, 9) and trajectory.time[-1] == 1.5
    assert np.linalg.norm(trajectory.tip[-1] - target) < 1e-6
    assert np.max(trajectory.commands - P_ATM) <= 300e3


def test_start_at_hanging_starts_the_arm_and_its_chambers_at_the_plants_hanging_state():
    """mpc_track's arm has start_at = "hanging": every chamber that feeds it starts at its
    PAM's floor (the top of the 186.8 kPa dead band, absolute on the port), the arm at the
    hanging pose of those pressures; a start table's value is kept over it."""
    from pamarm.scenarios.plant import start_values

    scenario = load_scenario(SCENARIOS / "mpc_track.toml")
    plant = scenario_plant(scenario)
    hanging = plant.hanging_state()
    starts = start_values(scenario)
    assert np.allclose(plant.pressure_floor, 187.8e3)
    for k in range(1, 10):
        assert starts[f"chamber{k}"] == {"pressure": pytest.approx(P_ATM + 187.8e3, abs=1e-6)}
        assert starts[f"valve{k}"] == {}
    assert np.allclose([starts["arm"][f"q[{k}]"] for k in range(1, 10)], hanging[plant.layout.q],
                       rtol=0.0, atol=1e-12)
    assert np.max(np.abs(hanging[plant.layout.q])) > 5e-5    # not the FMU's own q = 0
    kept = start_values(scenario.override({"components.chamber2.start": {"pressure": "200kPa"}}))
    assert kept["chamber2"] == {"pressure": "200kPa"} and kept["chamber1"] == starts["chamber1"]


def test_start_at_hanging_carries_the_scenarios_payload_and_is_only_an_arms_key(tmp_path):
    from pamarm.scenarios.plant import start_values
    from pamarm.scenarios.spec import ScenarioError

    shipped = load_scenario(SCENARIOS / "section_setpoint_playback.toml")   # [payload] into arm.payload_mass
    assert start_values(shipped)["chamber1"] == {} and start_values(shipped)["arm"] == {}
    scenario = shipped.override({"components.arm.start_at": "hanging"})
    plant = scenario_plant(scenario)
    for mass in (0.0, 0.25):
        starts = start_values(scenario.override({"payload.mass": mass}))
        expected = plant.hanging_state(mass)[plant.layout.q]
        assert np.allclose([starts["arm"][f"q[{k}]"] for k in (1, 2, 3)], expected, rtol=0.0, atol=1e-12)
    assert not np.allclose(plant.hanging_state(0.25)[plant.layout.q], plant.hanging_state(0.0)[plant.layout.q])
    for key, value in (("components.arm.start_at", "standing"), ("components.chamber1.start_at", "hanging"),
                       ("components.supply.start_at", "hanging")):
        with pytest.raises(ScenarioError, match=rf"{key}='{value}'"):
            shipped.override({key: value})


def test_start_at_hanging_carries_a_source_blocks_payload_at_the_start_time():
    """mpc_track's payload is a step block (0 kg until 6 s): the hanging start carries its
    start value, and the value at a start time after the step (converted from grams when the
    block is in g); a payload fed by a block that computes it, or in a unit that is no mass,
    is refused, naming the key."""
    from pamarm.scenarios.plant import start_payload, start_values
    from pamarm.scenarios.spec import ScenarioError

    scenario = load_scenario(SCENARIOS / "mpc_track.toml")
    plant = scenario_plant(scenario)
    assert start_payload(scenario, "arm") == 0.0
    in_grams = scenario.override({"blocks.load.unit": "g", "blocks.load.final": 100.0,
                                  "blocks.load.time": "0s"})
    assert start_payload(in_grams, "arm") == pytest.approx(0.1, rel=1e-12)
    expected = plant.hanging_state(0.1)[plant.layout.q]
    starts = start_values(in_grams)
    assert np.allclose([starts["arm"][f"q[{k}]"] for k in range(1, 10)], expected, rtol=0.0, atol=1e-12)
    assert not np.allclose(expected, plant.hanging_state(0.0)[plant.layout.q], rtol=0.0, atol=1e-6)
    computed = scenario.override({"blocks.load": {"type": "sum", "inputs": 1, "unit": "kg"}})
    with pytest.raises(ScenarioError, match=r"components.arm.start_at='hanging'.*fed by load.y"):
        start_values(computed)
    with pytest.raises(ScenarioError, match=r"blocks.load.unit='m': expected a mass unit"):
        start_values(scenario.override({"blocks.load.unit": "m"}))
