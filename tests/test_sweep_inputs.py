"""Bad input to `pamarm sweep`, as a new user gives it: one line naming the field and the
value, exit status 2, no traceback and no result file, before any point runs; and Ctrl-C:
exit 130, no traceback, the finished points kept in a table marked partial.

Each case runs the installed `pamarm` in a subprocess in a folder of its own (tmp_path) with
a copy of the scenario the cosim cases use. The cases include every sweep trial of issue 18.
"""

import shutil
import signal
import socket
import subprocess
import sys
import time
from pathlib import Path

import pandas as pd
import pytest

ROOT = Path(__file__).parent.parent
PAMARM = Path(sys.executable).parent / "pamarm"

PAM = """
[sweep]
name = "study"
task = "pam_metrics"
output = "study.parquet"
{sweep}
[base]
preset = "small_contractile_1cm"
{base}
"""
PRESSURE = 'pressure = "300kPa"'
COSIM = """
[sweep]
name = "batch"
task = "cosim"
output = "batch.parquet"
{sweep}
[base]
scenario = "valve_step.toml"
{base}
"""


def pam(sweep="", base=PRESSURE, tail=""):
    """A pam_metrics sweep file with lines added to [sweep] and [base], and tables after."""
    return PAM.format(sweep=sweep, base=base) + tail


def cosim(sweep="", base="", tail=""):
    return COSIM.format(sweep=sweep, base=base) + tail


def unreachable_address() -> str:
    """A local TCP address nothing listens on (a port the system just handed out, closed)."""
    with socket.socket() as probe:
        probe.bind(("127.0.0.1", 0))
        return f"tcp://127.0.0.1:{probe.getsockname()[1]}"


CASES = {
    # the command line
    "scheduler not a url": (pam(), ["--scheduler", "notaurl"], ["--scheduler", "notaurl"]),
    "scheduler unreachable": (pam(), ["--scheduler", "{unreachable}", "--connect-timeout", "1s"],
                              ["scheduler", "{unreachable}", "1 s"]),
    "workers 0": (pam(), ["--workers", "0"], ["--workers=0"]),
    "workers negative": (pam(), ["--workers", "-3"], ["--workers=-3"]),
    "connect timeout 0": (pam(), ["--scheduler", "tcp://127.0.0.1:8786", "--connect-timeout", "0"],
                          ["--connect-timeout", "'0'"]),
    "workers with serial": (pam(), ["--serial", "--workers", "3"], ["--workers=3", "--serial"]),
    "out not parquet": (pam(), ["--out", "x.csv"], ["--out", "x.csv"]),
    # unknown keys everywhere
    "unknown table": (pam(tail="[bases]\nx = 1\n"), [], ["bases"]),
    "unknown key in sweep": (pam(sweep='colect = ["blocked_force"]'), [], ["sweep.colect"]),
    "unknown key in grid": (pam(base="", tail='[[grid]]\nname = "pressure"\nvalues = ["1kPa"]\n'
                                         'step = 3\n'), [], ["grid.pressure.step", "3"]),
    "unknown key in random": (pam(tail="[random]\nsamples = 2\nsead = 1\n"), [], ["random.sead"]),
    "unknown key in a law": (pam(tail='[random]\nsamples = 2\n[random.vary.braid_angle]\n'
                                      'distribution = "uniform"\nlow = "50deg"\nhigh = "60deg"\n'
                                      'mean = "55deg"\n'), [], ["random.vary.braid_angle.mean", "55deg"]),
    "unknown key in plot": (pam(tail='[[plot]]\nx = "pressure"\ny = ["blocked_force"]\n'
                                     'colour = "red"\n'), [], ["plot[0].colour", "red"]),
    "unknown input": (pam(base=PRESSURE + '\ncolour = "red"'), [], ["base.colour", "colour"]),
    # ranges, units and physical limits
    "negative gauge pressure": (pam(base="", tail='[[grid]]\nname = "pressure"\n'
                                                  'values = ["100kPa", "-50kPa"]\n'),
                                [], ["grid.pressure.values", "-50kPa", "621"]),
    "gauge pressure above 621 kPa": (pam(base='pressure = "1GPa"'), [], ["base.pressure", "1GPa"]),
    "gauge range end above 621 kPa": (pam(base="", tail='[[grid]]\nname = "pressure"\n'
                                                        'start = "0kPa"\nstop = "700kPa"\nnum = 3\n'),
                                      [], ["grid.pressure.stop", "700kPa"]),
    "negative dead band": (pam(base=PRESSURE + '\ndeadband_pressure = "-1kPa"'), [],
                           ["base.deadband_pressure", "-1kPa"]),
    "braid angle 95 deg": (pam(tail='[[grid]]\nname = "braid_angle"\nvalues = ["60deg", "95deg"]\n'),
                           [], ["grid.braid_angle.values", "95deg"]),
    "length with a mass unit": (pam(base=PRESSURE + '\nrest_length = "3kg"'), [],
                                ["base.rest_length", "3kg"]),
    "random low above high": (pam(tail='[random]\nsamples = 3\n[random.vary.braid_angle]\n'
                                       'distribution = "uniform"\nlow = "70deg"\nhigh = "50deg"\n'),
                              [], ["random.vary.braid_angle.low", "70deg"]),
    "random draw below 0 kPa": (pam(base="", tail='[random]\nsamples = 50\n[random.vary.pressure]\n'
                                                  'distribution = "normal"\nmean = "10kPa"\n'
                                                  'std = "20kPa"\n'), [], ["random.vary.pressure", "Pa"]),
    "input varied twice": (pam(base="", tail='[[grid]]\nname = "pressure"\nvalues = ["1kPa"]\n'
                                          '[[grid]]\nname = "pressure"\nvalues = ["2kPa"]\n'),
                           [], ["grid/random", "pressure"]),
    "random samples 0": (pam(tail="[random]\nsamples = 0\n"), [], ["random.samples", "0"]),
    # each point, before any point runs
    "unknown preset": (pam(base=PRESSURE).replace("small_contractile_1cm", "nosuch"), [],
                       ["preset", "nosuch"]),
    "bladder thicker than the radius": (pam(tail='[[grid]]\nname = "bladder_thickness"\n'
                                                 'values = ["1mm", "2cm"]\n'),
                                        [], ["point 2 of 2", "bladder_thickness", "0.02"]),
    "active PAM beyond the arm": ('[sweep]\nname = "s"\ntask = "arm_statics"\noutput = "s.parquet"\n'
                                  '[base]\npressure = "300kPa"\nn_sections = 1\nactive_pam = 3\n',
                                  [], ["active_pam", "3"]),
    # collect and plots, before any point runs
    "collect unknown output": (pam(sweep='collect = ["blocked_forse"]'), [],
                               ["sweep.collect", "blocked_forse"]),
    "plot y unknown output": (pam(tail='[[plot]]\nx = "pressure"\ny = ["nosuch"]\n'), [],
                              ["plot[0].y", "nosuch"]),
    "plot y not collected": (pam(sweep='collect = ["free_stroke"]',
                                 tail='[[plot]]\nx = "pressure"\ny = ["blocked_force"]\n'), [],
                             ["plot[0].y", "blocked_force"]),
    "plot x unknown input": (pam(tail='[[plot]]\nx = "nosuch"\ny = ["blocked_force"]\n'), [],
                             ["plot[0].x", "nosuch"]),
    "plot x unit of another dimension": (pam(tail='[[plot]]\nx = "pressure"\nx_unit = "kg"\n'
                                                  'y = ["blocked_force"]\n'), [],
                                         ["plot[0].x_unit", "kg"]),
    "output not parquet": (pam(sweep='output = "x.csv"').replace('output = "study.parquet"\n', ""),
                           [], ["sweep.output", "x.csv"]),
    # co-simulation batches
    "scenario missing": (cosim().replace("valve_step.toml", "nowhere.toml"), [],
                         ["base.scenario", "nowhere.toml"]),
    "scenario key unknown": (cosim(tail='[[grid]]\nname = "set.components.nosuch.build.pressure"\n'
                                        'values = ["300kPa"]\n'), [],
                             ["components.nosuch.build.pressure", "300kPa"]),
    "setting with an unknown unit": (cosim(tail='[[grid]]\nname = "set.components.supply.build.pressure"\n'
                                                'values = ["300 parsecs"]\n'), [],
                                     ["set.components.supply.build.pressure", "300 parsecs"]),
    "collect unknown signal": (cosim(sweep='collect = ["final.chamber.p_gage"]'), [],
                               ["sweep.collect", "final.chamber.p_gage"]),
    "stop time 0": (cosim(base='stop_time = "0s"'), [], ["base.stop_time", "0s"]),
}


def files_in(folder: Path) -> set:
    return {p.relative_to(folder) for p in folder.rglob("*")}


def run_pamarm(folder: Path, *arguments, timeout=120) -> subprocess.CompletedProcess:
    return subprocess.run([str(PAMARM), *arguments], cwd=folder, capture_output=True, text=True,
                          timeout=timeout)


@pytest.mark.parametrize("case", list(CASES))
def test_bad_sweep_input_is_one_line_exit_2_before_any_work(tmp_path, case):
    text, arguments, fragments = CASES[case]
    if any("{unreachable}" in a for a in arguments):
        address = unreachable_address()
        arguments = [a.replace("{unreachable}", address) for a in arguments]
        fragments = [f.replace("{unreachable}", address) for f in fragments]
    shutil.copy(ROOT / "scenarios" / "valve_step.toml", tmp_path)
    (tmp_path / "bad.toml").write_text(text)
    before = files_in(tmp_path)
    started = time.monotonic()
    result = run_pamarm(tmp_path, "sweep", "bad.toml", *arguments)
    lines = result.stderr.strip().splitlines()
    assert result.returncode == 2, (result.stdout, result.stderr)
    assert len(lines) == 1, result.stderr
    assert "Traceback" not in result.stderr and result.stdout == ""
    for fragment in fragments:
        assert fragment in lines[0], (fragment, lines[0])
    assert files_in(tmp_path) == before
    assert time.monotonic() - started < 60


def test_the_sweeps_gauge_limit_is_the_seeds():
    from pamarm.arm.statics import P_MAX_GAUGE
    from pamarm.sweep.tasks import SEED_MAX_GAUGE

    assert SEED_MAX_GAUGE == P_MAX_GAUGE


@pytest.mark.parametrize("task, inputs", [
    ("pam_metrics", {"preset": "small_contractile_1cm", "pressure": 300e3}),
    ("arm_statics", {"pressure": 300e3, "n_sections": 2}),
    ("arm_workspace", {"n_sections": 1, "n_steps": 2}),
])
def test_planned_outputs_are_the_computed_ones(task, inputs):
    """The planner names the outputs that collect and plots are checked against."""
    from pamarm.sweep.tasks import TASKS

    planned = TASKS[task].plan(inputs).outputs
    assert set(TASKS[task].run(inputs, {})) == set(planned)


SLOW = """
[sweep]
name = "slow"
task = "arm_workspace"
output = "slow.parquet"
[base]
n_steps = 4
[[grid]]
name = "payload"
start = "0g"
stop = "250g"
num = 40
"""


@pytest.mark.parametrize("mode", [["--serial"], ["--workers", "1"]], ids=["serial", "cluster"])
def test_ctrl_c_keeps_the_finished_points_marked_partial_and_exits_130(tmp_path, mode):
    (tmp_path / "slow.toml").write_text(SLOW)
    sweep = subprocess.Popen([str(PAMARM), "sweep", "slow.toml", *mode], cwd=tmp_path,
                             stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    points = tmp_path / "slow.parquet.points"
    deadline = time.monotonic() + 240
    while not (points.is_dir() and any(points.glob("*.json"))):
        assert sweep.poll() is None, sweep.communicate()
        assert time.monotonic() < deadline, "no point finished"
        time.sleep(0.1)
    sweep.send_signal(signal.SIGINT)
    out, err = sweep.communicate(timeout=120)
    assert sweep.returncode == 130, err
    assert "Traceback" not in err
    partial = tmp_path / "slow.partial.parquet"
    assert not (tmp_path / "slow.parquet").exists()
    done = pd.read_parquet(partial)
    assert 1 <= len(done) < 40 and (done["status"] == "ok").all()
    assert f"{len(done)} of 40 points done" in err and str(partial.name) in err
