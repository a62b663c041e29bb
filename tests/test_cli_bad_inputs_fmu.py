"""Bad input to `pamarm fmu build` and `pamarm fmu check` (issue 18): each case exits with
status 2 and exactly one stderr line naming the field and the value, with no traceback and
no FMU written. Every case runs the real command in a subprocess, as a user would."""

import subprocess
import sys
import zipfile

import pytest

from pamarm.components.arm import MAX_SECTIONS


def _broken_fmu(folder):
    """A folder holding a .fmu that is not a zip archive."""
    folder.mkdir()
    (folder / "broken.fmu").write_text("not a zip archive")
    return folder


def _fmu_without_description(folder):
    """A folder holding a .fmu that is a zip archive without modelDescription.xml."""
    folder.mkdir()
    with zipfile.ZipFile(folder / "empty.fmu", "w") as archive:
        archive.writestr("readme.txt", "no model here")
    return folder


def _existing_file(folder):
    folder.mkdir()
    (folder / "taken.txt").write_text("a file, not a folder")
    return folder


CASES = [
    # (id, arguments with {out} for the output folder, setup of the folder, field, value)
    ("unknown arm keyword", ["build", "arm", "--param", "nosuch=3", "--out", "{out}"],
     None, "--param nosuch", "3"),
    ("unknown supply keyword", ["build", "regulated_supply", "--param", "nosuch=3", "--out", "{out}"],
     None, "--param nosuch", "3"),
    ("too many sections", ["build", "arm", "--param", "n_sections=100", "--out", "{out}"],
     None, "--param n_sections", "100"),
    ("sections not an integer", ["build", "arm", "--param", "n_sections=2.5", "--out", "{out}"],
     None, "--param n_sections", "2.5"),
    ("supply below the atmosphere", ["build", "regulated_supply", "--param", "pressure=5kPa",
                                     "--out", "{out}"], None, "--param pressure", "5kPa"),
    ("supply above the valve's range", ["build", "regulated_supply", "--param", "pressure=500MPa",
                                        "--out", "{out}"], None, "--param pressure", "500MPa"),
    ("unknown unit", ["build", "regulated_supply", "--param", "pressure=5parsec", "--out", "{out}"],
     None, "--param pressure", "5parsec"),
    ("param without =", ["build", "regulated_supply", "--param", "pressure", "--out", "{out}"],
     None, "--param", "pressure"),
    ("out names a file", ["build", "regulated_supply", "--out", "{out}/taken.txt"],
     _existing_file, "--out", "taken.txt"),
    ("check a broken .fmu in a folder", ["check", "{out}"], _broken_fmu, "fmu", "broken.fmu"),
    ("check a broken .fmu file", ["check", "{out}/broken.fmu"], _broken_fmu, "fmu", "broken.fmu"),
    ("check a zip without modelDescription", ["check", "{out}"], _fmu_without_description,
     "fmu", "empty.fmu"),
]


@pytest.mark.parametrize("arguments, setup, field, value", [case[1:] for case in CASES],
                         ids=[case[0] for case in CASES])
def test_bad_input_is_one_line_and_exit_2(tmp_path, arguments, setup, field, value):
    out = tmp_path / "out"
    if setup is not None:
        setup(out)
    before = sorted(tmp_path.rglob("*"))
    command = [sys.executable, "-m", "pamarm.cli", "fmu"] + [a.format(out=out) for a in arguments]
    result = subprocess.run(command, capture_output=True, text=True, timeout=120)
    lines = result.stderr.splitlines()
    assert result.returncode == 2, result.stderr
    assert len(lines) == 1, result.stderr
    assert "Traceback" not in result.stderr
    assert lines[0].startswith("pamarm: error: ")
    assert field in lines[0] and value in lines[0], lines[0]
    assert sorted(tmp_path.rglob("*")) == before   # no FMU written, no folder made


def test_the_section_limit_is_documented_in_the_message(tmp_path):
    result = subprocess.run([sys.executable, "-m", "pamarm.cli", "fmu", "build", "arm", "--param",
                             f"n_sections={MAX_SECTIONS + 1}", "--out", str(tmp_path)],
                            capture_output=True, text=True, timeout=120)
    assert result.returncode == 2
    assert f"at most {MAX_SECTIONS} sections" in result.stderr
