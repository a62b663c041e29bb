"""`pamarm pam ...`: the required examples, --json output, and one-line errors with exit 2."""

import json
import subprocess
import sys
from pathlib import Path

import pytest

from pamarm.cli import main
from pamarm.pam.force_map import festo_force_map_path
from pamarm.pam.metrics import blocked_force
from pamarm.pam.presets import load_preset

FESTO = str(festo_force_map_path())
ENTRY_POINT = Path(sys.executable).with_name("pamarm")


def run_json(capsys, argv):
    assert main(argv + ["--json"]) == 0
    return json.loads(capsys.readouterr().out)


def test_metrics_example_matches_the_library(capsys):
    out = run_json(capsys, ["pam", "metrics", "--preset", "small_contractile_1cm",
                            "--pressure", "552kPa"])
    p = load_preset("small_contractile_1cm")
    assert out["pressure"] == pytest.approx(552e3)
    assert out["blocked_force"] == pytest.approx(blocked_force(p, 552e3))
    assert 0 < out["free_stroke"] < 0.5 and out["cycle_efficiency"] > 0


def test_json_carries_the_units_of_every_number(capsys):
    metrics = run_json(capsys, ["pam", "metrics", "--preset", "small_contractile_1cm",
                                "--pressure", "552kPa"])
    numbers = {k for k, v in metrics.items() if isinstance(v, float)}
    assert numbers and numbers == set(metrics["units"])
    assert metrics["units"]["blocked_force"] == "N" and metrics["units"]["pressure"] == "Pa"
    force = run_json(capsys, ["pam", "force", "--preset", "small_contractile_1cm",
                              "--pressure", "300kPa", "--length", "25cm"])
    assert set(force["rows"][0]) == set(force["units"]) and force["units"]["force"] == "N"


def test_force_accepts_units_and_lists(capsys):
    out = run_json(capsys, ["pam", "force", "--preset", "small_contractile_1cm",
                            "--pressure", "80psi,551.6kPa", "--length", "27cm,250mm"])
    rows = out["rows"]
    assert len(rows) == 4 and rows[0]["pressure"] == pytest.approx(80 * 6894.757293168361)
    assert rows[0]["force"] == pytest.approx(rows[2]["force"], rel=1e-3)  # 80 psi = 551.6 kPa
    assert rows[1]["length"] == pytest.approx(0.25) and rows[1]["force"] < rows[0]["force"]


def test_fit_example_on_festo_data(capsys):
    out = run_json(capsys, ["pam", "fit", FESTO])
    assert out["structure"] == "E1 & E3"
    assert out["errors"]["rms_percent"] <= 3.0
    assert set(out["fitted"]) == {"braid_angle", "bladder_thickness", "deadband_pressure"}


def test_report_for_a_preset_writes_tables_and_figures(tmp_path, capsys):
    out_dir = tmp_path / "demo"
    assert main(["pam", "report", "--preset", "small_contractile_1cm", "--out",
                 str(out_dir)]) == 0
    stdout = capsys.readouterr().out
    assert "small_contractile_1cm" in stdout and "552 kPa" in stdout
    names = {f.name for f in out_dir.iterdir()}
    assert {"report.md", "metrics.csv", "metrics.md", "force_contraction.png",
            "fig3_16_blocked_force.png", "fig3_21_work_density.png",
            "fig2_14_blocked_force.png", "fig2_15_free_contraction.png"} <= names
    assert (out_dir / "force_contraction.png").read_bytes()[:4] == b"\x89PNG"
    lines = (out_dir / "metrics.csv").read_text().splitlines()
    assert len(lines) == 7 and "blocked_force" in lines[0]


def test_report_fits_a_data_file_first(tmp_path, capsys):
    out = run_json(capsys, ["pam", "report", FESTO, "--out", str(tmp_path / "festo"),
                            "--no-studies", "--pressure", "300kPa,600kPa"])
    assert out["fit"]["rms_percent"] <= 3.0
    assert (tmp_path / "festo" / "fit.json").exists()
    assert len(out["pressures"]) == 2


@pytest.mark.parametrize("argv, fragment", [
    (["pam", "metrics", "--preset", "no_such_pam"], "preset='no_such_pam'"),
    (["pam", "metrics", "--preset", "small_contractile_1cm", "--pressure", "nan"], "nan"),
    (["pam", "force", "--preset", "small_contractile_1cm", "--pressure", "300kPa",
      "--length=-5cm"], "--length"),
    (["pam", "fit", FESTO, "--powers", "2,3"], "powers"),
    (["pam", "fit", FESTO, "--rest-length=-1m"], "--rest-length"),
])
def test_bad_input_gives_one_line_and_exit_2(capsys, argv, fragment):
    assert main(argv) == 2
    err = capsys.readouterr().err.strip()
    assert err.startswith("pamarm: error:") and "\n" not in err and fragment in err


@pytest.mark.parametrize("row, fragment", [
    ("nan,0.2,1", "pressure_kPa='nan'"),
    ("100,-0.2,1", "length_m='-0.2'"),
    ("100,0.2", "3 comma-separated fields"),
])
def test_malformed_csv_exits_2_naming_the_line(tmp_path, capsys, row, fragment):
    path = tmp_path / "bad.csv"
    path.write_text(f"# rest_length_m=0.2\n# inner_diameter_m=0.01\npressure_kPa,length_m,force_N\n"
                    f"100,0.2,5\n{row}\n")
    assert main(["pam", "fit", str(path)]) == 2
    err = capsys.readouterr().err.strip()
    assert f"{path}:5" in err and fragment in err and "\n" not in err


def test_installed_entry_point_reports_errors_and_json(tmp_path):
    bad = subprocess.run([str(ENTRY_POINT), "pam", "metrics", "--preset", "nope"],
                         capture_output=True, text=True, timeout=120)
    assert bad.returncode == 2 and "preset='nope'" in bad.stderr
    assert len(bad.stderr.strip().splitlines()) == 1
    good = subprocess.run([str(ENTRY_POINT), "pam", "metrics", "--preset",
                           "small_contractile_1cm", "--pressure", "552kPa", "--json"],
                          capture_output=True, text=True, timeout=120)
    assert good.returncode == 0 and json.loads(good.stdout)["blocked_force"] > 0
