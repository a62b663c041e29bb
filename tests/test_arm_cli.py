"""The `pamarm arm` command: JSON reports, units at the edge, errors with exit status 2."""

import json

import numpy as np
import pytest

from pamarm.cli import main


def run(capsys, *argv):
    code = main(["arm", *argv])
    out, err = capsys.readouterr()
    return code, out, err


def test_pose_reports_h_theta_phi_end_point_and_parameters(capsys):
    code, out, _ = run(capsys, "pose", "--sections", "1", "--q=-12mm,0,0", "--json")
    assert code == 0
    section = json.loads(out)["sections"][0]
    r = 0.016
    assert section["h_m"] == pytest.approx(0.27 - 0.004)                     # Seed Eq. 6.3
    assert section["theta_deg"] == pytest.approx(np.degrees(2 * 0.012 / (3 * r)))  # Eq. 6.4
    assert section["phi_deg"] == pytest.approx(0.0, abs=1e-9)
    assert section["parameters"]["r_m"] == r and section["parameters"]["h0_m"] == 0.27
    theta, h = np.radians(section["theta_deg"]), section["h_m"]
    bend_end = [h * (1 - np.cos(theta)) / theta, 0.0, h * np.sin(theta) / theta]  # Eq. 6.1
    assert section["bend_end_m"] == pytest.approx(bend_end, abs=1e-12)


def test_pose_from_angles_round_trips(capsys):
    code, out, _ = run(capsys, "pose", "--theta", "20deg,10deg,0", "--phi", "30deg,-90deg,0",
                       "--json")
    assert code == 0
    sections = json.loads(out)["sections"]
    assert [s["theta_deg"] for s in sections] == pytest.approx([20.0, 10.0, 0.0])
    assert [s["phi_deg"] for s in sections[:2]] == pytest.approx([30.0, -90.0])


def test_statics_then_inverse_through_the_command(capsys):
    code, out, _ = run(capsys, "statics", "--sections", "1", "--pressures", "30psi,0,0",
                       "--payload", "110g", "--json")
    assert code == 0
    forward = json.loads(out)
    assert forward["stable"] and forward["pressures_kPa"][0] == pytest.approx(206.843, rel=1e-5)
    theta = forward["sections"][0]["theta_deg"]
    code, out, _ = run(capsys, "inverse", "--sections", "1", "--theta", f"{theta}deg",
                       "--phi", "0deg", "--payload", "110g", "--json")
    assert code == 0
    assert json.loads(out)["pressures_kPa"] == pytest.approx([206.843, 0.0, 0.0], abs=0.3)


def test_single_pam_inverse_and_text_output(capsys):
    code, out, _ = run(capsys, "inverse", "--sections", "1", "--method", "single",
                       "--theta", "30deg", "--active", "2", "--payload", "250g")
    assert code == 0
    assert "phi = 120.00 deg" in out and "stable" in out


def test_workspace_command(capsys, tmp_path):
    png = tmp_path / "ws.png"
    code, out, _ = run(capsys, "workspace", "--loads", "0g", "--steps", "3", "--json",
                       "--png", str(png))
    assert code == 0
    report = json.loads(out)
    row = report["rows"][0]
    assert row["area_ossicles_cm2"] > 0 and row["ratio"] >= 1.0
    # the tip points: every motion of both arms, the unpressurized start plus 3 steps per
    # section, and the bounded area is that of their projection on the horizontal plane
    from pamarm.arm.workspace import bounded_region
    assert [(p["load_g"], p["ossicles"]) for p in report["points"]] == [(0.0, True), (0.0, False)]
    for entry, key in zip(report["points"], ("area_ossicles_cm2", "area_none_cm2")):
        assert len(entry["tips_m"]) == 27
        assert all(len(trace) == 1 + 3 * 3 for trace in entry["tips_m"].values())
        tips = np.array([tip for trace in entry["tips_m"].values() for tip in trace])
        assert bounded_region(tips[:, :2], 0.091).area * 1e4 == pytest.approx(row[key], rel=1e-9)
    assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


def test_plot_arm_writes_a_png(capsys, tmp_path):
    png = tmp_path / "arm.png"
    code, out, _ = run(capsys, "plot", "arm", "--pressures", "0,200kPa,0,0,0,0,0,0,100kPa",
                       "--out", str(png))
    assert code == 0 and png.stat().st_size > 10_000


@pytest.mark.parametrize("argv, message", [
    (["statics", "--sections", "1", "--pressures", "200kPa,nan,0"], "pressures[1]"),
    (["statics", "--sections", "1", "--pressures", "200kPa,0,0", "--payload=-5g"], "payload"),
    (["statics", "--sections", "1", "--pressures", "200kPa,0"], "pressures"),
    (["inverse", "--sections", "1", "--theta", "170deg", "--payload", "2268g"], "not reachable"),
    (["pose", "--sections", "2", "--q", "1cm,0,0"], "q="),
    (["pose", "--arm", "/nonexistent/arm.toml"], "arm file"),
])
def test_bad_input_exits_2_with_a_message_naming_the_field(capsys, argv, message):
    code, _, err = run(capsys, *argv)
    assert code == 2
    assert message in err and err.count("\n") == 1
