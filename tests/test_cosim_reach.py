"""reach_target: a set-point table played through per-PAM pressure PIDs into the coupled arm
system reaches the pose that inverse statics computed for those pressures."""

import math
from pathlib import Path

import numpy as np
import pytest

from pamarm.arm.build import ArmBuild
from pamarm.arm.statics import inverse_statics
from pamarm.cosim.recorder import read_results
from pamarm.scenarios.runner import run_scenario
from pamarm.errors import InputError
from pamarm.scenarios.spec import load_scenario, parse_scenario

SCENARIO = Path(__file__).resolve().parents[1] / "scenarios" / "section_setpoint_playback.toml"


def test_reach_target_playback_through_pressure_pids_reaches_the_inverse_statics_pose(tmp_path):
    target = inverse_statics(ArmBuild(n_sections=1, damping=20.0).model(),   # the scenario's arm
                             theta=math.radians(30.0), phi=0.0, payload=0.0)
    run_scenario(load_scenario(SCENARIO), tmp_path, plots=False, echo=lambda line: None)
    frame = read_results(tmp_path / "result.parquet")
    final = frame.iloc[-1]
    assert frame.attrs["complete"] is True
    assert final["chamber1.p_gauge"] == pytest.approx(target.pressures[0], abs=500.0)
    assert final["arm.theta[1]"] == pytest.approx(math.radians(30.0), abs=math.radians(0.2))
    tip = final[["arm.tip_position[1]", "arm.tip_position[2]", "arm.tip_position[3]"]].to_numpy(float)
    assert np.linalg.norm(tip - np.asarray(target.tip)) < 5e-4
    halfway = frame.iloc[np.argmin(np.abs(frame["time"] - 0.45))]  # tracking the ramp, not jumping
    assert 0.3 * target.pressures[0] < halfway["chamber1.p_gauge"] < 0.7 * target.pressures[0]


def test_pressure_pid_block_is_validated():
    data = {"master": {"stop_time": 1.0}, "blocks": {"pid": {"type": "pressure_pid", "kp": 1e-5}}}
    with pytest.raises(InputError, match=r"blocks.pid.n=None: expected a value"):
        parse_scenario(data)
    data["blocks"]["pid"]["gain"] = 1.0
    with pytest.raises(InputError, match=r"blocks.pid.gain"):
        parse_scenario(data)
