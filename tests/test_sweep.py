"""Sweeps: distributed equals serial point by point, worker loss loses no point,
failed points are reported with their inputs, finished points are reused, bad files fail."""

import os
import signal
import threading
import time
from pathlib import Path

import pandas as pd
import pytest

from pamarm.cli import main
from pamarm.errors import InputError
from pamarm.sweep import load_sweep, run_serial, run_sweep
from pamarm.sweep.spec import parse_sweep

SWEEP = """
[sweep]
name = "{name}"
task = "pam_metrics"
output = "{out}"
[base]
preset = "small_contractile_1cm"
[[grid]]
name = "pressure"
values = ["207kPa", "345kPa", "552kPa"]
[[grid]]
name = "braid_angle"
start = "40deg"
stop = "80deg"
num = {num}
"""


def write_sweep(tmp_path, name="study", num=4, extra=""):
    path = tmp_path / f"{name}.toml"
    path.write_text(SWEEP.format(name=name, out=tmp_path / f"{name}.parquet", num=num) + extra)
    return path


def comparable(frame):
    return frame.drop(columns=["error"]).sort_values("point").reset_index(drop=True)


COSIM_SWEEP = """
[sweep]
name = "{name}"
task = "cosim"
output = "{output}"
[base]
scenario = "{scenario}"
stop_time = "{stop_time}"
[[grid]]
name = "set.components.{component}.build.pressure"
values = {values}
"""
VALVE_STEP = Path(__file__).parent.parent / "scenarios" / "valve_step.toml"


def write_cosim_sweep(path, scenario=VALVE_STEP, output=None, stop_time="0.3s",
                      component="supply", values='["308.325kPa", "653.325kPa"]'):
    """A cosim sweep over a component's pressure in `scenario` (valve_step's by default)."""
    output = path.with_suffix(".parquet") if output is None else output
    path.write_text(COSIM_SWEEP.format(name=path.stem, output=output, scenario=scenario,
                                       stop_time=stop_time, component=component,
                                       values=values))
    return path


def test_local_cluster_equals_serial_point_by_point(tmp_path):
    spec = load_sweep(write_sweep(tmp_path, num=4))
    serial = run_serial(spec)
    distributed = run_sweep(spec, n_workers=2, reuse=False, progress=False)
    assert len(serial) == 12 and (serial["status"] == "ok").all()
    pd.testing.assert_frame_equal(comparable(serial), comparable(distributed), check_exact=True)
    assert set(pd.read_parquet(spec.output)["point"]) == set(serial["point"])


def test_killing_a_worker_mid_sweep_loses_no_point(tmp_path):
    from dask.distributed import LocalCluster

    spec = load_sweep(write_sweep(tmp_path, name="killed", num=40))
    cluster = LocalCluster(n_workers=2, threads_per_worker=1, processes=True,
                           dashboard_address=None)
    points = spec.output.with_name(spec.output.name + ".points")
    outcome = {}

    def sweep():
        outcome["frame"] = run_sweep(spec, scheduler=cluster.scheduler_address,
                                     progress=False)

    runner = threading.Thread(target=sweep)
    runner.start()
    try:
        while not (points.is_dir() and len(list(points.glob("*.json"))) >= 10):
            assert runner.is_alive(), "the sweep ended before a worker could be killed"
            time.sleep(0.05)
        victim = next(iter(cluster.workers.values()))
        os.kill(victim.process.pid, signal.SIGKILL)
        runner.join(timeout=300)
    finally:
        cluster.close()
    frame = outcome["frame"]
    assert len(frame) == 120 and (frame["status"] == "ok").all()
    assert frame["point"].is_unique


def test_failed_point_is_reported_with_inputs_and_sweep_goes_on(tmp_path, capsys):
    path = tmp_path / "heavy.toml"
    path.write_text(f"""
[sweep]
name = "heavy"
task = "arm_statics"
output = "{tmp_path / 'heavy.parquet'}"
[base]
pressure = "621kPa"
[[grid]]
name = "payload"
values = ["0g", "50kg", "250g"]
""")
    status = main(["sweep", str(path), "--serial"])
    lines = capsys.readouterr().out.splitlines()
    assert status == 1 and "2/3 points ok" in lines[0]
    failed = [line for line in lines if line.startswith("  failed")]
    assert len(failed) == 1 and "failed (1 point): " in failed[0]
    assert "no equilibrium found" in failed[0] and "first at payload=50 kg" in failed[0]
    frame = pd.read_parquet(tmp_path / "heavy.parquet")
    failed = frame[frame["status"] == "failed"]
    assert len(failed) == 1 and failed["in.payload"].iloc[0] == 50.0


def test_failures_are_grouped_by_error():
    from pamarm.sweep.cli import _failures

    frame = pd.DataFrame({"in.payload": [1.0, 2.0, 3.0, 4.0],
                          "status": ["failed", "ok", "failed", "failed"],
                          "error": ["too heavy", "", "too heavy", "diverged"]})
    assert _failures(frame, ["payload"]) == [
        {"error": "too heavy", "points": 2, "first": {"payload": 1.0}},
        {"error": "diverged", "points": 1, "first": {"payload": 4.0}}]


def test_rerun_reuses_finished_points(tmp_path):
    spec = load_sweep(write_sweep(tmp_path, name="reuse", num=2))
    first = run_serial(spec)
    folder = spec.output.with_name(spec.output.name + ".points")
    stamps = {p.name: p.stat().st_mtime_ns for p in folder.glob("*.json")}
    second = run_sweep(spec, progress=False)
    assert {p.name: p.stat().st_mtime_ns for p in folder.glob("*.json")} == stamps
    pd.testing.assert_frame_equal(comparable(first), comparable(second))


@pytest.mark.parametrize("text, fragment", [
    ("[sweep]\nname='x'\ntask='teleport'\n", "sweep.task='teleport'"),
    ("[sweep]\nname='x'\ntask='pam_metrics'\n[base]\npreset='small_contractile_1cm'\n"
     "[[grid]]\nname='colour'\nvalues=[1]\n", "grid.colour"),
    ("[sweep]\nname='x'\ntask='pam_metrics'\n[base]\npreset='small_contractile_1cm'\n"
     "[[grid]]\nname='pressure'\nvalues=['3 parsecs']\n", "grid.pressure.values='3 parsecs'"),
    ("[sweep]\nname='x'\ntask='pam_metrics'\n[base]\npreset='small_contractile_1cm'\n",
     "pressure"),
    ("[sweep\nname=", "not valid TOML"),
])
def test_bad_sweep_file_gives_clear_error(tmp_path, capsys, text, fragment):
    path = tmp_path / "bad.toml"
    path.write_text(text)
    assert main(["sweep", str(path), "--serial"]) == 2
    message = capsys.readouterr().err.strip()
    assert message.startswith("pamarm: error:") and fragment in message
    assert str(path) in message and "\n" not in message


def test_missing_sweep_file_is_an_error(tmp_path):
    with pytest.raises(InputError, match="sweep file="):
        load_sweep(tmp_path / "nowhere.toml")


def test_random_draws_are_reproducible():
    data = {"sweep": {"name": "mc", "task": "pam_metrics"},
            "base": {"preset": "small_contractile_1cm", "pressure": "414kPa"},
            "random": {"seed": 7, "samples": 5,
                       "vary": {"braid_angle": {"distribution": "normal",
                                                "mean": "67deg", "std": "1deg"}}}}
    first, second = parse_sweep(data), parse_sweep(data)
    assert first.points == second.points and len(first.points) == 5
    assert len({p["braid_angle"] for p in first.points}) == 5


def test_shipped_seed_studies_parse_and_a_plot_is_written(tmp_path, capsys):
    files = sorted(Path(__file__).parent.parent.glob("scenarios/sweeps/*.toml"))
    assert len(files) >= 3
    for path in files:
        assert load_sweep(path).points
    path = write_sweep(tmp_path, name="plotted", num=3, extra="""
[[plot]]
x = "braid_angle"
x_unit = "deg"
y = ["blocked_force", "free_stroke"]
group = "pressure"
group_unit = "kPa"
file = "plotted.png"
""")
    assert main(["sweep", str(path), "--serial"]) == 0
    picture = tmp_path / "plotted.png"
    assert picture.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    assert str(picture) in capsys.readouterr().out


def test_cosim_batch_ships_fmus_and_equals_serial(tmp_path):
    path = write_cosim_sweep(tmp_path / "batch.toml")
    spec = load_sweep(path)
    serial = run_serial(spec)
    distributed = run_sweep(spec, n_workers=2, reuse=False, progress=False)
    assert (distributed["status"] == "ok").all() and (distributed["shipped_fmus"] == 3).all()
    pd.testing.assert_frame_equal(comparable(serial), comparable(distributed))
    reached = distributed.sort_values("in.set.components.supply.build.pressure")
    assert reached["final.chamber.p_gauge"].tolist() == pytest.approx([207e3, 552e3], rel=1e-3)
    for table in (serial, distributed):   # the recorded signals' units, from the FMUs
        assert table.attrs["units"]["final.chamber.p_gauge"] == "Pa"
        assert table.attrs["units"]["final.valve.m_flow_chamber"] == "kg/s"
        assert "units" not in table.columns


def test_cosim_sweep_rejects_an_unknown_scenario_key(tmp_path, capsys):
    path = write_cosim_sweep(tmp_path / "badkey.toml", component="nosuch", values='["300kPa"]')
    assert main(["sweep", str(path), "--serial", "--json"]) == 2
    message = capsys.readouterr().err
    assert "sweep.'components.nosuch.build.pressure'" in message and "\n" not in message.strip()


def test_rerun_after_the_scenario_file_changed_recomputes(tmp_path, capsys):
    scenario = tmp_path / "valve_step.toml"
    scenario.write_text(VALVE_STEP.read_text())
    path = write_cosim_sweep(tmp_path / "stale.toml", scenario=scenario)

    def sweep():
        assert main(["sweep", str(path), "--serial"]) == 0
        out = capsys.readouterr().out
        final = pd.read_parquet(tmp_path / "stale.parquet")["final.chamber.p_gauge"]
        return out, sorted(final)

    out, first = sweep()
    assert "(0 reused, 2 computed)" in out and first == pytest.approx([207e3, 552e3], rel=1e-3)
    out, again = sweep()
    assert "(2 reused, 0 computed)" in out and again == first
    scenario.write_text(scenario.read_text().replace(
        "values = [0.0, 0.0, 1.0, 1.0, -1.0, -1.0]", "values = [0.0, 0.0, 0.0, 0.0, 0.0, 0.0]"))
    out, closed = sweep()
    assert "(0 reused, 2 computed)" in out and closed == pytest.approx([0.0, 0.0], abs=1.0)


def test_rerun_with_another_package_version_recomputes(tmp_path, monkeypatch):
    from pamarm.sweep import runner

    spec = load_sweep(write_sweep(tmp_path, name="version", num=2))
    assert run_serial(spec).attrs["computed"] == 6
    assert run_serial(spec).attrs["reused"] == 6
    monkeypatch.setattr(runner, "package_fingerprint", lambda: "another version")
    frame = run_serial(spec)
    assert frame.attrs["reused"] == 0 and frame.attrs["computed"] == 6


def test_sweep_through_a_scheduler_whose_worker_runs_in_another_folder(tmp_path, monkeypatch):
    """The sweep file names its scenario relative to the client's folder; the worker runs
    in an empty folder and still finds everything (absolute paths, shipped FMUs)."""
    from dask.distributed import Client, LocalCluster

    client_folder, worker_folder = tmp_path / "client", tmp_path / "worker"
    (client_folder / "scenarios").mkdir(parents=True)
    worker_folder.mkdir()
    (client_folder / "scenarios" / "valve_step.toml").write_text(VALVE_STEP.read_text())
    write_cosim_sweep(client_folder / "batch.toml", scenario="scenarios/valve_step.toml",
                      output="results/elsewhere.parquet", stop_time="0.2s")
    monkeypatch.chdir(client_folder)
    spec = load_sweep("batch.toml")
    with LocalCluster(n_workers=1, threads_per_worker=1, processes=True,
                      dashboard_address=None, local_directory=str(worker_folder)) as cluster, \
            Client(cluster) as client:
        client.run(os.chdir, str(worker_folder))
        assert set(client.run(os.getcwd).values()) == {str(worker_folder)}
        frame = run_sweep(spec, scheduler=cluster.scheduler_address, progress=False)
    assert (frame["status"] == "ok").all(), frame["error"].tolist()
    assert (client_folder / "results" / "elsewhere.parquet").is_file()
    assert frame["in.scenario"].iloc[0] == str(client_folder / "scenarios" / "valve_step.toml")


def test_two_outputs_in_one_folder_get_their_own_plots(tmp_path, capsys):
    path = write_sweep(tmp_path, name="twice", num=2, extra="""
[[plot]]
x = "braid_angle"
y = ["blocked_force"]
[[plot]]
x = "pressure"
y = ["free_stroke"]
""")
    for out in ("a", "b"):
        assert main(["sweep", str(path), "--serial", "--out", str(tmp_path / f"{out}.parquet")]) == 0
    assert {p.name for p in tmp_path.glob("*.png")} == {"a.png", "a.plot1.png", "b.png", "b.plot1.png"}
    units = pd.read_parquet(tmp_path / "a.parquet").attrs["units"]
    assert units["in.pressure"] == "Pa" and units["in.braid_angle"] == "rad"
    assert units["blocked_force"] == "N"


def test_the_arm_tasks_take_the_build_s_physics_keys():
    """arm_statics runs on ArmBuild's seed physics by default; slack = false, contact = false
    is the pushing-PAM model (both as forward statics of that build computes them)."""
    from pamarm.arm.build import ArmBuild
    from pamarm.arm.statics import forward_statics
    from pamarm.sweep.computations import arm_statics

    pressures = [300e3, 0.0, 0.0]
    for keys in ({}, {"slack": False, "contact": False}):
        point = arm_statics(300e3, n_sections=1, **keys)
        expected = forward_statics(ArmBuild(1, damping=0.0, **keys).model(), pressures, 0.0)
        assert point["theta_1"] == pytest.approx(expected.theta[0], rel=1e-9)
    seed, pushing = arm_statics(300e3, n_sections=1), arm_statics(300e3, n_sections=1, slack=False,
                                                                  contact=False)
    assert abs(seed["theta_1"] - pushing["theta_1"]) > 1e-3
