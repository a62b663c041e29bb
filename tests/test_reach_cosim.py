"""The plan holds in the co-simulation (issue 15, item 1): five reach targets spread over the
workspace, each solved by the scenario's formulation on its own plant and played in its FMU
co-simulation (supply, nine valves, nine chambers, the arm), as `pamarm run` does it for a
variant with that target of
- scenarios/reach_target.toml: the collocation plan's set points held per interval through
  the model-following pressure loops (open loop; PAMs that push, no ossicle contact);
- scenarios/reach_tracked.toml: the plan through equilibria, its tip path tracked by the
  NMPC (the seed's physics).

Asserted per target: the OCP converges and reaches the target to 1e-6 m; the co-simulated
tip, one second after the reach (3 s), is within 1 mm of the plan's final tip and the arm
is at rest; along the way the co-simulated tip stays within 5 mm of the planned tip at
every node of the plan.
"""

from pathlib import Path

import numpy as np
import pandas as pd
import pytest

from pamarm.arm.workspace import spread_targets
from pamarm.scenarios.plant import scenario_plant
from pamarm.scenarios.runner import run_scenario
from pamarm.scenarios.spec import load_scenario

SCENARIOS = Path(__file__).resolve().parents[1] / "scenarios"

CHOSEN = {5: "near", 3: "far side", 11: "mid", 4: "boundary", 1: "a long reach"}
"""Indices into spread_targets(plant.model, 20) (the benchmarks' set, seed 15): a near and
a far-side target (the proximal section bent against the distal ones), a mid reach, a
boundary one (a PAM at 621 kPa in the drawn equilibrium) and a reach of over 650 mm (676 mm
with the dead band: the draws are fractions of the range above it; 700+ mm without). The
whole set is benchmarks/bench_reach_cosim.py's (docs/optimize.md): on the seed's physics
some of its targets do not converge cold, and one plan ends 1.04 mm from its own end on
the CasADi plant itself (the collocation's error), which these five do not."""


@pytest.fixture(scope="module", params=["reach_target", "reach_tracked"])
def targets(request):
    scenario = load_scenario(SCENARIOS / f"{request.param}.toml")
    plant = scenario_plant(scenario)
    hanging = np.asarray(plant.model.tip_position(plant.hanging_state()[:plant.n])).ravel()
    drawn = spread_targets(plant.model, 20, payload=plant.payload)
    assert [drawn[k][0] for k in sorted(CHOSEN)] == ["mid", "far side", "boundary", "near", "mid"]
    assert np.linalg.norm(drawn[1][1] - hanging) > 0.65           # CHOSEN's long reach
    return scenario, drawn


@pytest.mark.parametrize("index", sorted(CHOSEN), ids=[CHOSEN[k] for k in sorted(CHOSEN)])
def test_the_plan_holds_in_the_cosimulation(targets, index, tmp_path):
    base, drawn = targets
    tip = drawn[index][1]
    scenario = base.override({"optimization.targets": [{"time": 2.0, "tip_position": tip.tolist()}]})
    summaries = []
    (_, result, _), = run_scenario(scenario, tmp_path, plots=False, echo=lambda line: None,
                                   report=summaries.append)
    assert result.complete
    plan = pd.read_csv(tmp_path / f"{base.name}_optimal.csv", comment="#")
    planned = plan[[f"tip.{axis}" for axis in "xyz"]].to_numpy(float)
    assert np.linalg.norm(planned[-1] - tip) < 1e-6                 # the OCP reaches the target
    reach = summaries[0]["reach"]
    assert reach["from_prediction_m"] < 1e-3, reach                 # at rest within 1 mm
    assert reach["path_m"] < 5e-3, reach                            # the path within 5 mm
    at_rest = result.frame[[f"arm.qd[{k}]" for k in range(1, 10)]].iloc[-1].to_numpy(float)
    assert np.max(np.abs(at_rest)) < 1e-3


def test_two_tracked_reaches_in_turn_hold(tmp_path):
    """reach_tracked with two targets: the second planned from the first's end, warm-started
    (EquilibriumReach through optimize_scenario), the plans concatenated and tracked in one
    co-simulation; the tip ends within 1 mm of the second target's plan and follows the
    whole planned path within 5 mm."""
    scenario = load_scenario(SCENARIOS / "reach_tracked.toml").override({
        "optimization.targets": [{"time": 2.0, "tip_position": [0.10, 0.03, 0.82]},
                                 {"time": 4.0, "tip_position": [-0.15, 0.10, 0.80]}],
        "master.stop_time": "5s"})
    summaries = []
    (_, result, _), = run_scenario(scenario, tmp_path, plots=False, echo=lambda line: None,
                                   report=summaries.append)
    plan = pd.read_csv(tmp_path / "reach_tracked_optimal.csv", comment="#")
    assert plan["time"].iloc[-1] == pytest.approx(4.0)
    assert np.linalg.norm(plan[[f"tip.{a}" for a in "xyz"]].to_numpy(float)[-1] - [-0.15, 0.10, 0.80]) < 1e-6
    reach = summaries[0]["reach"]
    assert reach["from_prediction_m"] < 1e-3 and reach["path_m"] < 5e-3, reach
