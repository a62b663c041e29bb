"""Bad input to `pamarm run` and `pamarm optimize` (issue 18): one line, exit 2, before any work.

Each case writes a variant of a shipped scenario (a key replaced or added) into tmp_path and
runs the installed console script there in a subprocess, as a user would. The answer must be
exit status 2, exactly one stderr line naming the key and the value as written, no
traceback, and no new file in the folder: nothing was built, optimized or simulated into it.
The cases are the run/optimize/scenario trials of the issue's list.
"""

import subprocess
import sys
import time
from pathlib import Path

import pytest

PAMARM = Path(sys.executable).with_name("pamarm")
"""The console script installed beside this interpreter (what a user runs)."""
SCENARIOS = Path(__file__).resolve().parents[1] / "scenarios"

VALVE = "valve_step.toml"
REACH = "reach_target.toml"
REACH_TARGET = "targets = [{ time = 2.0, tip_position = [0.10, 0.03, 0.82] }]"
XY_PLOT = '[[plots]]\nkind = "xy"\nx = "time"\ny = "chamber.p_gauge"\n\n[[plots]]'

CASES = [
    # id, command, scenario, (text replaced, replacement) or None, extra arguments, expected
    ("step-1ns", "run", VALVE, ('step = "1ms"', 'step = "1ns"'), [],
     ["master.step='1ns'", "1e+08 communication steps"]),
    ("stop-time-1e9s", "run", VALVE, None, ["--stop-time", "1e9s"],
     ["--stop-time='1e9s'", "1e+08 communication steps"]),
    ("stop-time-too-many-rows", "run", VALVE, None, ["--stop-time", "2000s"],
     ["--stop-time='2000s'", "1e+06 recorded rows"]),
    ("stop-time-wrong-dimension", "run", VALVE, None, ["--stop-time", "2kg"],
     ["--stop-time='2kg'", "convertible to s"]),
    ("variant-out-of-range", "run", VALVE, None, ["--variants", "0,3"],
     ["--variants='0,3'", "indices in 0..0"]),
    ("output-interval-not-a-multiple", "run", VALVE,
     ('stop_time = "1.5s"', 'stop_time = "1.5s"\noutput_interval = "1.5ms"'), [],
     ["master.output_interval='1.5ms'", "whole multiple of the step"]),
    ("out-names-a-file", "run", VALVE, None, ["--out", "taken.txt"],
     ["--out='taken.txt'", "a file of that name exists"]),
    ("supply-500MPa", "run", VALVE, ('pressure = "653.325kPa"', 'pressure = "500MPa"'), [],
     ["components.supply.build.pressure='500MPa'", "10 bar gauge"]),
    ("arm-supply-above-621kPa-gauge", "run", REACH,
     ('pressure = "701.325kPa"', 'pressure = "801.325kPa"'), [],
     ["components.supply.build.pressure='801.325kPa'", "0-621 kPa gauge"]),
    ("unknown-plot-signal", "run", VALVE, ('signals = ["cmd.y", "chamber.p_gauge", "valve.m_flow',
                                           'signals = ["nosuch.y", "chamber.p_gauge", "valve.m_flow'),
     [], ["plots[0].signals='nosuch.y'"]),
    ("plot-signal-not-recorded", "run", VALVE,
     ('signals = ["cmd.y", "chamber.p_gauge", "valve.*", "supply.p"]', 'signals = ["cmd.y"]'), [],
     ["plots[0].signals='chamber.p_gauge'"]),
    ("unknown-plot-x", "run", VALVE, ("[[plots]]", XY_PLOT.replace('x = "time"', 'x = "nosuch"')), [],
     ["plots[0].x='nosuch'"]),
    ("unknown-plot-y", "run", VALVE, ("[[plots]]", XY_PLOT.replace("chamber.p_gauge", "chamber.nosuch")),
     [], ["plots[0].y='chamber.nosuch'"]),
    ("unknown-output-signal", "run", VALVE,
     ('signals = ["cmd.y", "chamber.p_gauge", "valve.*", "supply.p"]', 'signals = ["cmd.y", "nosuch.p"]'),
     [], ["outputs.signals='nosuch.p'"]),
    ("unknown-build-key", "run", VALVE,
     ('build = { preset = "small_contractile_1cm" }', 'build = { preset = "small_contractile_1cm", nosuch = 3 }'),
     [], ["case.toml: components.chamber.build.nosuch=3", "a build keyword of pam_chamber"]),
    ("unknown-arm-build-key", "run", REACH,
     ("damping = 50.0\n", "damping = 50.0\nnosuch = 1\n"),
     [], ["components.arm.build.nosuch=1", "arm build keys"]),
    ("bad-build-value", "run", VALVE,
     ('build = { preset = "small_contractile_1cm" }', 'build = { preset = "nosuch" }'), [],
     ["components.chamber.build.preset='nosuch'"]),
    ("unknown-key", "run", VALVE, ("[master]", "[master]\nfoo = 1"), [], ["case.toml: master.foo=1"]),
    ("unknown-top-level-key", "run", VALVE, ("[scenario]", "foo = 1\n\n[scenario]"), [],
     ["case.toml: foo=1"]),
    ("empty-file", "run", None, None, [], ["case.toml: (file)=''", "the file is empty"]),
    ("ragged-table", "run", VALVE, ("values = [0.0, 0.0, 1.0, 1.0, -1.0, -1.0]",
                                    "values = [[0.0, 1.0], [0.0], 1.0, 1.0, -1.0, -1.0]"),
     [], ["blocks.cmd.values=", "rows of numbers, all of one length"]),
    ("pid-gain-not-a-number", "run", VALVE, ("[blocks.cmd]", '[blocks.pid]\ntype = "pid"\nkp = "abc"\n\n[blocks.cmd]'),
     [], ["blocks.pid.kp='abc'"]),
    ("unreachable-target-in-run", "run", REACH,
     (REACH_TARGET, REACH_TARGET.replace("0.10, 0.03", "2.0, 0.03")), [],
     ["optimization.targets[0].tip_position=[2.0, 0.03, 0.82]", "not reachable"]),
    ("target-time-2kg", "optimize", REACH, (REACH_TARGET, REACH_TARGET.replace("time = 2.0", 'time = "2kg"')),
     [], ["optimization.targets[0].time='2kg'"]),
    ("intervals-many", "optimize", REACH, ("intervals = 50", 'intervals = "many"'), [],
     ["optimization.intervals='many'"]),
    ("cli-intervals-0", "optimize", REACH, None, ["--intervals", "0"], ["--intervals=0"]),
    ("unknown-target-key", "optimize", REACH,
     (REACH_TARGET, REACH_TARGET.replace("0.82] }", "0.82], weight = 3 }")), [],
     ["optimization.targets[0].weight=3"]),
    ("tip-position-two-numbers", "optimize", REACH,
     (REACH_TARGET, REACH_TARGET.replace("[0.10, 0.03, 0.82]", "[0.10, 0.03]")), [],
     ["optimization.targets[0].tip_position=[0.1, 0.03]"]),
    ("tip-position-wrong-unit", "optimize", REACH,
     (REACH_TARGET, REACH_TARGET.replace("0.10,", '"10kg",')), [],
     ["optimization.targets[0].tip_position[0]='10kg'"]),
    ("unreachable-target", "optimize", REACH,
     (REACH_TARGET, REACH_TARGET.replace("0.10, 0.03", "2.0, 0.03")), [],
     ["optimization.targets[0].tip_position=[2.0, 0.03, 0.82]", "not reachable"]),
    ("optimize-out-names-a-file", "optimize", REACH, None, ["--out", "taken.txt"],
     ["--out='taken.txt'"]),
]


def _write_scenario(folder: Path, scenario, edit) -> Path:
    """The shipped scenario with one text replaced (its relative files are not needed: the
    cases use scenarios without CSV inputs), or an empty file."""
    path = folder / "case.toml"
    if scenario is None:
        path.write_text("")
        return path
    text = (SCENARIOS / scenario).read_text()
    if edit is not None:
        old, new = edit
        assert old in text, f"{old!r} not in {scenario}"
        text = text.replace(old, new, 1)
    path.write_text(text)
    return path


@pytest.mark.parametrize("case, command, scenario, edit, arguments, expected", CASES,
                         ids=[case[0] for case in CASES])
def test_bad_input_is_one_line_before_any_work(tmp_path, case, command, scenario, edit, arguments,
                                               expected):
    path = _write_scenario(tmp_path, scenario, edit)
    (tmp_path / "taken.txt").write_text("a file where a folder is asked for\n")
    before = sorted(tmp_path.rglob("*"))
    started = time.perf_counter()
    result = subprocess.run([str(PAMARM), command, path.name, *arguments], cwd=tmp_path,
                            capture_output=True, text=True, timeout=300)
    seconds = time.perf_counter() - started
    lines = result.stderr.splitlines()
    assert result.returncode == 2, result.stderr
    assert "Traceback" not in result.stderr
    assert len(lines) == 1, result.stderr
    for text in expected:
        assert text in lines[0]
    assert sorted(tmp_path.rglob("*")) == before
    if "unreachable" in case:
        # issue 15: refused by inverse statics before the NLP is built (about 1 s of the
        # command's own time; the bound leaves room for a loaded machine)
        assert seconds < 20, seconds
