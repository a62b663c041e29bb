"""The characterization report carries the seed arm's experiments when asked (issue 3)."""

from pamarm.cli import main


def test_report_with_arm_links_the_arm_figures(tmp_path, capsys):
    out = tmp_path / "report"
    assert main(["pam", "report", "--preset", "small_contractile_1cm", "--out", str(out),
                 "--no-studies", "--arm"]) == 0
    text = (out / "report.md").read_text()
    assert "## The seed's arm (Ch. 5-6)" in text
    assert "| chapter | statement | seed | model | verdict |" in text
    assert "no ossicles: 500 g reaches 30 deg (calibration)" in text
    assert (out / "arm" / "seed_comparison.csv").is_file()
    for name in ("arm_pose", "pressure_angle", "workspace"):
        picture = out / "arm" / f"{name}.png"
        assert f"(arm/{name}.png)" in text
        assert picture.read_bytes()[:4] == b"\x89PNG"
    assert "wrote" in capsys.readouterr().out
