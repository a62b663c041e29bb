"""The main job (issue 7): the optimal reach of the seed's three-section arm, played back in
the FMU co-simulation (supply, nine valves, nine chambers, arm), ends where the OCP said."""

from pathlib import Path

import numpy as np
import pandas as pd

from pamarm.cosim.recorder import read_results
from pamarm.scenarios.runner import run_scenario
from pamarm.scenarios.spec import load_scenario

SCENARIO = Path(__file__).resolve().parents[1] / "scenarios" / "reach_target.toml"


def test_played_back_reach_ends_within_1mm_of_the_ocp_prediction(tmp_path):
    lines = []
    (_, result, _), = run_scenario(load_scenario(SCENARIO), tmp_path, plots=False, echo=lines.append)
    assert result.complete
    optimal = pd.read_csv(tmp_path / "reach_target_optimal.csv", comment="#")
    predicted = optimal[[f"tip.{axis}" for axis in "xyz"]].iloc[-1].to_numpy(float)
    target = np.array([0.10, 0.03, 0.82])
    assert np.linalg.norm(predicted - target) < 1e-4                 # the OCP reaches to 0.1 mm
    frame = read_results(tmp_path / "result.parquet")
    tip = frame[[f"arm.tip_position[{k}]" for k in (1, 2, 3)]].iloc[-1].to_numpy(float)
    assert np.linalg.norm(tip - predicted) < 1e-3                    # played back: within 1 mm
    at_rest = frame[[f"arm.qd[{k}]" for k in range(1, 10)]].iloc[-1].to_numpy(float)
    assert np.max(np.abs(at_rest)) < 1e-3
    assert any(line.startswith("reach: co-simulated tip") for line in lines)
