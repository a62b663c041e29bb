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


def _setpoint_table(path, pressures):
    """The scenario's set-point table for these gauge pressures (Pa, one per PAM): as its
    data/section_setpoints.csv, held at 0 until 0.2 s, ramped to them by 0.7 s, held to 1.5 s."""
    rows = [(0.0, 0.0 * pressures), (0.2, 0.0 * pressures), (0.7, pressures), (1.5, pressures)]
    path.write_text("time,pam[1].p_set,pam[2].p_set,pam[3].p_set\n" + "".join(
        f"{t},{','.join(f'{p:.6f}' for p in row)}\n" for t, row in rows))
    return path


def test_reach_target_playback_through_pressure_pids_reaches_the_inverse_statics_pose(tmp_path):
    """The table is the inverse-statics pressures of the scenario's arm with its PAMs' dead
    band (the set point of PAM 1 above it), computed here, not the shipped CSV's numbers."""
    target = inverse_statics(ArmBuild(n_sections=1, damping=20.0).model(),   # the scenario's arm
                             theta=math.radians(30.0), phi=0.0, payload=0.0)
    table = _setpoint_table(tmp_path / "setpoints.csv", np.asarray(target.pressures, float))
    scenario = load_scenario(SCENARIO).override({"blocks.setpoints.file": str(table)})
    run_scenario(scenario, tmp_path, plots=False, echo=lambda line: None)
    frame = read_results(tmp_path / "result.parquet")
    final = frame.iloc[-1]
    assert frame.attrs["complete"] is True
    assert final["chamber1.p_gauge"] == pytest.approx(target.pressures[0], abs=500.0)
    assert final["arm.theta[1]"] == pytest.approx(math.radians(30.0), abs=math.radians(0.2))
    tip = final[["arm.tip_position[1]", "arm.tip_position[2]", "arm.tip_position[3]"]].to_numpy(float)
    assert np.linalg.norm(tip - np.asarray(target.tip)) < 5e-4
    halfway = frame.iloc[np.argmin(np.abs(frame["time"] - 0.45))]  # tracking the ramp, not jumping
    assert 0.3 * target.pressures[0] < halfway["chamber1.p_gauge"] < 0.7 * target.pressures[0]


def test_start_at_hanging_starts_the_coupled_arm_at_rest_with_its_chambers_at_the_floor(tmp_path):
    """The playback with its arm's start_at = "hanging": the chambers start at the top of
    their PAMs' 186.8 kPa dead band, where the table holds them until 0.2 s, and the arm at
    the hanging pose of those pressures, so nothing moves before the ramp (as shipped, from
    vented chambers and q = 0, the PIDs fill the chambers past the floor and the tip moves
    0.7 mm)."""
    scenario = load_scenario(SCENARIO).override({"components.arm.start_at": "hanging",
                                                 "master.stop_time": "0.2s", "master.output_interval": "1ms"})
    frame = run_scenario(scenario, tmp_path, plots=False, echo=lambda line: None)[0][1].frame
    pressures = frame[[f"chamber{k}.p_gauge" for k in (1, 2, 3)]].to_numpy()
    assert np.allclose(pressures[0], 187.8e3, rtol=0.0, atol=1e-6)
    assert np.max(np.abs(pressures - 187.8e3)) < 1.0                      # Pa
    tip = frame[[f"arm.tip_position[{k}]" for k in (1, 2, 3)]].to_numpy()
    assert np.max(np.linalg.norm(tip - tip[0], axis=1)) < 1e-6             # m
    assert np.max(np.abs(frame[[f"arm.q[{k}]" for k in (1, 2, 3)]].to_numpy()[0])) > 1e-5   # hanging, not q = 0


def test_pressure_pid_block_is_validated():
    data = {"master": {"stop_time": 1.0}, "blocks": {"pid": {"type": "pressure_pid", "kp": 1e-5}}}
    with pytest.raises(InputError, match=r"blocks.pid.n=None: expected a value"):
        parse_scenario(data)
    data["blocks"]["pid"]["gain"] = 1.0
    with pytest.raises(InputError, match=r"blocks.pid.gain"):
        parse_scenario(data)
