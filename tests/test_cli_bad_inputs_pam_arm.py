"""Bad input to `pamarm pam ...` and `pamarm arm ...`: one line, exit 2, nothing written.

The table holds every pam/arm trial of issue 18 (and the neighbours found with them). Each
case runs the installed console script in a subprocess whose working folder is the test's
tmp_path, as a user would, and asserts: exit status 2, exactly one line on stderr that
names the field and the value as the user wrote them, no traceback, no numpy repr
(np.float64(...)), and no new file in the folder (the input is refused before any work).
The help side of the same feedback follows: every option explains itself and shows its
default, and `pamarm pam presets` lists the names that --preset takes.
"""

import argparse
import subprocess
import sys
from pathlib import Path

import pytest

from pamarm.cli import build_parser, main
from pamarm.pam.force_map import festo_force_map_path

PAMARM = Path(sys.executable).with_name("pamarm")
"""The console script installed beside this interpreter (what a user runs)."""

FESTO = festo_force_map_path()

HEADER = "# rest_length_m=0.296\n# inner_diameter_m=0.020\npressure_Pa,length_m,force_N\n"
"""A Festo-style data sheet header: rest length and inner diameter, then the table columns."""


def _festo_rows() -> list:
    """The shipped map's data rows as (pressure, length, force) text triples."""
    rows = [line.split(",") for line in FESTO.read_text().splitlines()
            if line and not line.startswith("#")][1:]
    return [(p, length, force) for p, length, _, force in rows]


def _inputs(folder: Path) -> None:
    """Write the bad force maps and the things --out must not be into the test's folder."""
    (folder / "onerow.csv").write_text(HEADER + "300000,0.296,500\n")
    rows = _festo_rows()
    (folder / "zeros.csv").write_text(HEADER + "".join(f"{p},{L},0\n" for p, L, _ in rows))
    pushed = [(p, L, "-500" if k == 6 else f) for k, (p, L, f) in enumerate(rows)]
    (folder / "negative.csv").write_text(HEADER + "".join(f"{p},{L},{f}\n" for p, L, f in pushed))
    (folder / "maps").mkdir()
    (folder / "notes.txt").write_text("an existing file\n")


ZEROS = "0,0,0,0,0,0,0,0,0"

CASES = [
    # --- pam: force maps that cannot be fitted, refused with the file and what a fit needs
    ("fit a one-row map", ["pam", "fit", "onerow.csv"], "onerow.csv", "1 non-zero force"),
    ("search a one-row map", ["pam", "search", "onerow.csv"], "onerow.csv", "1 non-zero force"),
    ("report a one-row map", ["pam", "report", "onerow.csv", "--out", "report"],
     "onerow.csv", "1 non-zero force"),
    ("fit an all-zero map", ["pam", "fit", "zeros.csv"], "zeros.csv", "0 non-zero force"),
    ("search an all-zero map", ["pam", "search", "zeros.csv"], "zeros.csv", "0 non-zero force"),
    ("report an all-zero map", ["pam", "report", "zeros.csv", "--out", "report"],
     "zeros.csv", "0 non-zero force"),
    ("a pushing row in a contractile map", ["pam", "fit", "negative.csv"],
     "negative.csv:10:force_N", "-500"),
    ("fit a folder", ["pam", "fit", "maps"], "force map", "'maps'"),
    ("report into an existing file",
     ["pam", "report", "--preset", "small_contractile_1cm", "--out", "notes.txt"],
     "--out", "'notes.txt'"),
    # --- pam: quantities outside what the models hold
    ("force at 1 GPa", ["pam", "force", "--preset", "small_contractile_1cm", "--pressure", "1GPa"],
     "--pressure", "'1GPa'"),
    ("metrics at 1 GPa",
     ["pam", "metrics", "--preset", "small_contractile_1cm", "--pressure", "1GPa"],
     "--pressure", "'1GPa'"),
    ("a negative gauge pressure in a list",
     ["pam", "force", "--preset", "small_contractile_1cm", "--pressure", "300kPa,-5kPa"],
     "--pressure", "'-5kPa'"),
    ("force at 10 m", ["pam", "force", "--preset", "small_contractile_1cm", "--pressure", "300kPa",
                       "--length", "10m"], "--length", "'10m'"),
    ("a contraction of 200 %", ["pam", "force", "--preset", "small_contractile_1cm",
                                "--pressure", "300kPa", "--contraction", "200%"],
     "--contraction", "'200%'"),
    # --- pam: options the command would ignore
    ("fit options without a force map",
     ["pam", "report", "--preset", "small_contractile_1cm", "--out", "report", "--fit",
      "braid_angle"], "--fit", "'braid_angle'"),
    ("a structure search of Mooney-Rivlin",
     ["pam", "report", str(FESTO), "--search", "--model", "mooney_rivlin", "--out", "report"],
     "--search", "'mooney_rivlin'"),
    # --- arm: counts and files
    ("a workspace of 0 steps", ["arm", "workspace", "--steps", "0"], "--steps", "0"),
    ("a workspace shrink above 1", ["arm", "workspace", "--shrink", "2"], "--shrink", "2"),
    ("a workspace picture as text", ["arm", "workspace", "--png", "w.txt"], "--png", "'w.txt'"),
    ("a plot written as text", ["arm", "plot", "arm", "--out", "x.txt"], "--out", "'x.txt'"),
    ("a plot written onto a folder", ["arm", "plot", "arm", "--out", "maps"], "--out", "'maps'"),
    ("an arm of 0 sections", ["arm", "pose", "--sections", "0"], "--sections", "0"),
    ("steps that are not a number", ["arm", "workspace", "--steps", "many"], "--steps", "'many'"),
    # --- arm: poses and pressures outside the model's range
    ("a 1 m length change", ["arm", "pose", "--q", "1m,0,0,0,0,0,0,0,0"], "--q[0]", "'1m'"),
    ("a bending angle of 720 deg", ["arm", "pose", "--theta", "720deg,0,0"],
     "--theta[0]", "'720deg'"),
    ("statics at 1 GPa", ["arm", "statics", "--pressures", "1GPa,0,0,0,0,0,0,0,0"],
     "--pressures[0]", "'1GPa'"),
    ("a plot at 700 kPa", ["arm", "plot", "arm", "--out", "arm.png", "--pressures",
                           "0,0,0,0,0,0,0,0,700kPa"], "--pressures[8]", "'700kPa'"),
    ("a negative payload", ["arm", "statics", "--pressures", ZEROS, "--payload=-1g"],
     "--payload", "'-1g'"),
    ("a negative payload after a space", ["arm", "statics", "--pressures", ZEROS, "--payload", "-1g"],
     "--payload", "'-1g'"),
    # --- arm: one way of giving the input, as the user numbers it
    ("--theta beside --q", ["arm", "pose", "--q", ZEROS, "--theta", "30deg,0,0"],
     "--theta", "'30deg,0,0'"),
    ("--phi without --theta", ["arm", "pose", "--phi", "10deg,0,0"], "--phi", "'10deg,0,0'"),
    ("--tip beside --theta", ["arm", "inverse", "--theta", "30deg,0,0", "--tip", "1cm,0,80cm"],
     "--theta", "'30deg,0,0'"),
    ("PAM 7 of 3", ["arm", "inverse", "--method", "single", "--theta", "30deg,0,0",
                    "--active", "7,1,1"], "--active[0]", "'7'"),
    ("--sections beside --arm", ["arm", "pose", "--arm", "notes.txt", "--sections", "2"],
     "--sections", "2"),
    ("--steps with a pose picture", ["arm", "plot", "arm", "--out", "arm.png", "--steps", "3"],
     "--steps", "3"),
    ("--payload with the seed's curves",
     ["arm", "plot", "pressure-angle", "--out", "curves.png", "--payload", "50g"],
     "--payload", "'50g'"),
    ("a negative proximal slope",
     ["arm", "inverse", "--theta", "30deg,0,0", "--proximal-slope=-1kPa"],
     "--proximal-slope", "'-1kPa'"),
    ("a negative proximal slope after a space",
     ["arm", "inverse", "--theta", "30deg,0,0", "--proximal-slope", "-.5kPa"],
     "--proximal-slope", "'-.5kPa'"),
]


@pytest.mark.parametrize("argv, field, value", [case[1:] for case in CASES],
                         ids=[case[0] for case in CASES])
def test_bad_input_is_one_line_exit_2_and_writes_nothing(tmp_path, argv, field, value):
    _inputs(tmp_path)
    before = set(tmp_path.rglob("*"))
    result = subprocess.run([str(PAMARM), *argv], cwd=tmp_path, capture_output=True, text=True,
                            timeout=300)
    err = result.stderr
    assert result.returncode == 2, err
    assert len(err.strip().splitlines()) == 1, err
    assert "Traceback" not in err and "np.float64" not in err, err
    assert field in err and value in err, err
    assert set(tmp_path.rglob("*")) == before


def test_a_fit_that_does_not_converge_exits_2_saying_so(monkeypatch, capsys):
    """IPOPT's status is the verdict: a fit it did not solve is not reported as a result."""
    from pamarm.pam import identification

    polish = identification._polish

    def stopped_early(*args):
        z, c, _ = polish(*args)
        return z, c, "Maximum_Iterations_Exceeded"

    monkeypatch.setattr(identification, "_polish", stopped_early)
    assert main(["pam", "fit", str(FESTO)]) == 2
    err = capsys.readouterr().err
    assert "did not converge" in err and "Maximum_Iterations_Exceeded" in err
    assert len(err.strip().splitlines()) == 1


def _pam_arm_commands():
    """(name, parser) of every `pamarm pam ...` and `pamarm arm ...` command."""
    def subcommands(parser):
        for action in parser._actions:
            if isinstance(action, argparse._SubParsersAction):
                return action.choices
        return {}

    groups = subcommands(build_parser())
    return [(f"{group} {name}", parser) for group in ("pam", "arm")
            for name, parser in subcommands(groups[group]).items()]


@pytest.mark.parametrize("name, parser", _pam_arm_commands(), ids=lambda v: str(v))
def test_every_option_has_help_that_shows_its_default(name, parser):
    text = " ".join(parser.format_help().split())
    for action in parser._actions:
        assert action.help, f"pamarm {name}: {action.dest} has no help"
        if action.option_strings and action.default not in (None, False, argparse.SUPPRESS):
            assert f"(default: {action.default})" in text, f"pamarm {name} {action.dest}"


def test_presets_lists_every_preset_without_loading_casadi():
    code = ("import sys; from pamarm.cli import main; main(['pam', 'presets']); "
            "print('casadi' in sys.modules, file=sys.stderr)")
    result = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True)
    from pamarm.pam.presets import preset_names

    listed = [line.split()[0] for line in result.stdout.splitlines()]
    assert listed == preset_names()
    assert all("deg" in line and "Table" in line for line in result.stdout.splitlines())
    assert result.stderr.strip() == "False"


def test_the_help_states_the_statics_pressure_limit():
    from pamarm.arm import cli
    from pamarm.arm.statics import P_MAX_GAUGE

    assert cli.SEED_MAX_PRESSURE_KPA * 1e3 == P_MAX_GAUGE


def test_a_negative_value_after_a_space_reaches_the_option():
    """argparse reads "-12mm" as an option; main joins it to the option before it, so
    `--q -12mm,0,0` is `--q=-12mm,0,0`, and a lone "-" or an option stays as it is."""
    from pamarm.cli import join_negative_values

    assert join_negative_values(["arm", "pose", "--q", "-12mm,0,0"]) == ["arm", "pose", "--q=-12mm,0,0"]
    assert join_negative_values(["--tip", "-.1m,0,0.8m"]) == ["--tip=-.1m,0,0.8m"]
    for kept in (["--q=-1mm", "-2"], ["--json", "-h"], ["--out", "-"], ["-x", "-1"]):
        assert join_negative_values(kept) == kept
    assert main(["arm", "pose", "--q", "-12mm,0,0", "--sections", "1", "--json"]) == 0
