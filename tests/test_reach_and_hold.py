"""Closed loop in co-simulation (issue 7): the optimal reach as feedforward plus the tip
feedback holds the target within 2 mm after a 20 g payload is hung at the tip."""

from pathlib import Path

import numpy as np

from pamarm.cosim.recorder import read_results
from pamarm.scenarios.runner import run_scenario
from pamarm.scenarios.spec import load_scenario

SCENARIO = Path(__file__).resolve().parents[1] / "scenarios" / "reach_and_hold.toml"
TARGET = np.array([0.10, 0.03, 0.82])


def test_feedback_holds_the_target_within_2mm_after_the_payload_step(tmp_path):
    (_, result, _), = run_scenario(load_scenario(SCENARIO), tmp_path, plots=False,
                                   echo=lambda line: None)
    assert result.complete
    frame = read_results(tmp_path / "result.parquet")
    tip = frame[[f"arm.tip_position[{k}]" for k in (1, 2, 3)]].to_numpy(float)
    error = np.linalg.norm(tip - TARGET, axis=1)
    loaded = frame["time"].to_numpy() >= 2.3
    assert frame.loc[loaded, "load.y"].min() == 0.02
    assert np.max(error[loaded]) < 2e-3
    before = frame.loc[~loaded].iloc[-1]
    after = frame.iloc[-1]
    pressures = [f"chamber{k}.p_gauge" for k in range(1, 10)]
    assert np.max(np.abs(after[pressures].to_numpy(float) - before[pressures].to_numpy(float))) > 1e3
