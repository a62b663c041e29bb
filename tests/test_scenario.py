"""Scenario files: validation errors name the file and key; variants; the run path of the CLI."""

import textwrap
from pathlib import Path

import pytest

from pamarm.cli import main
from pamarm.cosim.recorder import read_results
from pamarm.errors import InputError
from pamarm.scenarios.spec import ScenarioError, load_scenario

SCENARIOS = Path(__file__).resolve().parents[1] / "scenarios"

BLOCKS_ONLY = """
[scenario]
name = "blocks"

[master]
algorithm = "jacobi"
step = "10ms"
stop_time = "1s"

[blocks.cmd]
type = "step"
time = "0.2s"
initial = 0
final = "60psi"
unit = "kPa"

[blocks.gain]
type = "sum"
inputs = 1
weights = [2.0]
unit = "Pa"

[blocks.ramp]
type = "ramp"
start_time = 0
duration = "500ms"
final = "2cm"
unit = "m"

[[connections]]
from = "cmd.y"
to = "gain.in1"

[[plots]]
kind = "timeseries"
signals = ["*"]

[[plots]]
kind = "xy"
x = "ramp.y"
y = "gain.y"

[variants]
"blocks.cmd.time" = ["0.2s", "0.5s"]
"""


def write(tmp_path, text, name="s.toml"):
    path = tmp_path / name
    path.write_text(textwrap.dedent(text))
    return path


def test_blocks_only_scenario_runs_through_the_cli_with_units_variants_and_plots(tmp_path, capsys):
    path = write(tmp_path, BLOCKS_ONLY)
    assert main(["run", str(path), "--out", str(tmp_path / "out")]) == 0
    printed = capsys.readouterr().out
    assert "x real time" in printed and "gain.y" in printed
    first = read_results(tmp_path / "out" / "v00_0.2s.csv")
    second = read_results(tmp_path / "out" / "v01_0.5s.parquet")
    # 60 psi in kPa, into a Pa input: 413.685 kPa * 1000 * 2
    assert first.set_index("time").loc[0.3, "gain.y"] == pytest.approx(2 * 413685.4375901016)
    assert second.set_index("time").loc[0.3, "gain.y"] == 0.0
    assert first.attrs["complete"] is True and first.attrs["units"]["gain.y"] == "Pa"
    assert (tmp_path / "out" / "v00_0.2s_timeseries0.png").stat().st_size > 1000
    assert (tmp_path / "out" / "v01_0.5s_xy1.png").is_file()


@pytest.mark.parametrize("edit, message", [
    (("algorithm = \"jacobi\"", "algorithm = \"runge\""), r"s.toml: master.algorithm='runge': expected one of"),
    (("step = \"10ms\"", "step = \"10kg\""), r"s.toml: master.step='10kg': expected a quantity convertible to s"),
    (("stop_time = \"1s\"", "stop_time = -1"), r"master.stop_time=-1: expected a positive time"),
    (("type = \"ramp\"", "type = \"sawtooth\""), r"blocks.ramp.type='sawtooth': expected one of"),
    (("final = \"2cm\"", "finale = \"2cm\""), r"blocks.ramp.finale='2cm': expected one of the keys"),
    (("to = \"gain.in1\"", "to = \"nothing.in1\""), r"connections\[0\].to='nothing.in1': expected a variable of one of the units"),
    (("[[plots]]\nkind = \"xy\"", "[[plots]]\nkind = \"pie\""), r"plots\[1\].kind='pie'"),
    (("[variants]", "[variantz]"), r"s.toml: variantz="),
    (("[master]", "[master\n"), r"s.toml: \(syntax\)="),
])
def test_malformed_scenarios_name_the_file_the_key_and_the_expectation(tmp_path, edit, message):
    path = write(tmp_path, BLOCKS_ONLY.replace(*edit))
    with pytest.raises(InputError, match=message):
        load_scenario(path)


def test_cli_turns_scenario_errors_into_exit_status_2(tmp_path, capsys):
    path = write(tmp_path, BLOCKS_ONLY.replace('final = "60psi"', 'final = "60 furlongs"'))
    assert main(["run", str(path), "--out", str(tmp_path)]) == 2
    assert "blocks.cmd.final" in capsys.readouterr().err


def test_unit_mismatch_in_a_scenario_is_refused_before_running(tmp_path, capsys):
    path = write(tmp_path, BLOCKS_ONLY.replace('unit = "Pa"', 'unit = "m"'))
    assert main(["run", str(path), "--out", str(tmp_path / "o"), "--no-plots"]) == 2
    assert "cmd.y -> gain.in1: unit kPa has a different dimension from m" in capsys.readouterr().err
    assert not (tmp_path / "o").exists()


def test_connections_each_expand_and_components_need_one_source(tmp_path):
    text = BLOCKS_ONLY.replace("inputs = 1\nweights = [2.0]", "inputs = 3")
    text = text.replace('[[connections]]\nfrom = "cmd.y"\nto = "gain.in1"',
                        '[[connections]]\nfrom = "cmd.y"\nto = "gain.in{i}"\neach = 3')
    scenario = load_scenario(write(tmp_path, text))
    assert [c.target for c in scenario.connections] == ["gain.in1", "gain.in2", "gain.in3"]
    bad = write(tmp_path, BLOCKS_ONLY + '\n[components.arm]\nbuild = {}\n', "bad.toml")
    with pytest.raises(ScenarioError, match=r"bad.toml: components.arm=\['build'\]: expected exactly one of"):
        load_scenario(bad)
    missing = write(tmp_path, BLOCKS_ONLY + '\n[components.arm]\nfmu = "nowhere.fmu"\n', "missing.toml")
    with pytest.raises(ScenarioError, match=r"components.arm.fmu='nowhere.fmu': expected an existing .fmu file"):
        load_scenario(missing)


def test_optimization_targets_and_payload_are_validated(tmp_path):
    bad = write(tmp_path, BLOCKS_ONLY + '\n[optimization]\ntargets = [{time = 1.0}]\n')
    with pytest.raises(ScenarioError, match=r"optimization.targets\[0\]"):
        load_scenario(bad)
    good = write(tmp_path, BLOCKS_ONLY + '\n[optimization]\ntargets = [{time = 1.0, tip_position = [0.0, 0.05, 0.6]}]\n', "g.toml")
    assert load_scenario(good).optimization["targets"][0]["tip_position"][2] == 0.6
    assert load_scenario(good).optimization["formulation"] == "collocation"
    formulation = write(tmp_path, BLOCKS_ONLY + '\n[optimization]\nformulation = "shooting"\ntargets = [{time = 1.0, tip_position = [0.0, 0.05, 0.6]}]\n', "f.toml")
    with pytest.raises(ScenarioError, match=r"optimization.formulation='shooting': expected one of"):
        load_scenario(formulation)
    payload = write(tmp_path, BLOCKS_ONLY + '\n[payload]\nmass = "-5g"\ntarget = "gain.in1"\n', "p.toml")
    with pytest.raises(ScenarioError, match=r"payload.mass='-5g': expected a mass >= 0"):
        load_scenario(payload)


@pytest.mark.parametrize("path", sorted(SCENARIOS.glob("*.toml")), ids=lambda p: p.name)
def test_shipped_scenarios_are_valid(path):
    scenario = load_scenario(path)
    assert scenario.components or scenario.blocks
    assert len(scenario.variants()) >= 1


@pytest.mark.parametrize("plot, message", [
    ('kind = "animation"\nunit = "arm"\nfps = 0', r"plots\[0\].fps=0: expected frames per second in \(0, 50\]"),
    ('kind = "animation"\nunit = "arm"\nfps = "fast"', r"plots\[0\].fps='fast'"),
    ('kind = "animation"', r"plots\[0\].unit=None: expected the name of the arm unit"),
])
def test_malformed_animation_plots_are_refused(tmp_path, plot, message):
    head = BLOCKS_ONLY[:BLOCKS_ONLY.index("[[plots]]")]
    with pytest.raises(ScenarioError, match=message):
        load_scenario(write(tmp_path, head + "[[plots]]\n" + plot + "\n"))


def test_an_animation_plot_writes_a_gif_frame_per_fps_of_simulated_time(tmp_path):
    """A recorded bend (q[1] shortening over 1 s) at 5 frames per second: 6 frames, t = 0 ..
    1 s, each 200 ms long; the arm moves between the first and the last."""
    import numpy as np
    import pandas as pd
    from PIL import Image

    from pamarm.scenarios.plots import make_plots

    head = BLOCKS_ONLY[:BLOCKS_ONLY.index("[[plots]]")]
    scenario = load_scenario(write(tmp_path, head + '[[plots]]\nkind = "animation"\nunit = "arm"\nfps = 5\n'))
    time = np.linspace(0.0, 1.0, 101)
    frame = pd.DataFrame({"time": time, **{f"arm.q[{k}]": (-0.01 * time if k == 1 else 0.0 * time)
                                           for k in range(1, 10)}})
    written = make_plots(scenario, frame, tmp_path / "result")
    assert written == [tmp_path / "result_animation0.gif"]
    with Image.open(written[0]) as gif:
        assert gif.n_frames == 6 and gif.info["duration"] == 200
        first = np.asarray(gif.convert("RGB"))
        gif.seek(5)
        last = np.asarray(gif.convert("RGB"))
    assert np.mean(np.any(first != last, axis=2)) > 0.005   # the bend shows (the clock alone: 0.0014)


def test_an_animation_of_sparse_rows_still_plays_at_real_time(tmp_path):
    """Rows every 0.5 s asked for at 10 frames per second: 3 frames over 1 s, 500 ms each."""
    import numpy as np
    import pandas as pd
    from PIL import Image

    from pamarm.scenarios.plots import make_plots

    head = BLOCKS_ONLY[:BLOCKS_ONLY.index("[[plots]]")]
    scenario = load_scenario(write(tmp_path, head + '[[plots]]\nkind = "animation"\nunit = "arm"\n'))
    time = np.array([0.0, 0.5, 1.0])
    frame = pd.DataFrame({"time": time, **{f"arm.q[{k}]": -0.01 * time for k in range(1, 10)}})
    with Image.open(make_plots(scenario, frame, tmp_path / "r")[0]) as gif:
        assert gif.n_frames == 3 and gif.info["duration"] == 500
