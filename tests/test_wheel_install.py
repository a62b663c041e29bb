"""The package as a user installs it: a wheel in a fresh venv outside the checkout builds,
checks and runs FMUs from another folder, with the C layer and the Modelica library it ships.

The wheel is built from a copy of the sources in tmp_path, without build isolation (offline:
setuptools comes from the test extra). The fresh venv gets the dependencies without the
network: a .pth file in its site-packages adds the test venv's site-packages to sys.path.
Python does not run the .pth files of a folder added that way, so the editable pamarm of the
test venv (its finder is started by a .pth file) stays out; the test checks that pamarm
imports from the fresh venv. Every command runs with cwd, HOME and the compile cache in
tmp_path, so nothing is read from or written to the checkout or the user's cache.
"""

import json
import os
import shutil
import subprocess
import sys
import sysconfig
import tomllib
import venv
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
SOURCES = ["pyproject.toml", "README.md", "python", "fmu", "modelica"]
"""What the wheel is built from (fmu/build, an old in-tree cache, is left out)."""


def test_pyproject_lists_every_package():
    """The explicit package list of pyproject.toml (needed for the mapped C layer and Modelica
    library) names every package under python/: a package missing there is missing from the
    wheel."""
    setuptools = tomllib.loads((ROOT / "pyproject.toml").read_text())["tool"]["setuptools"]
    python = ROOT / "python"
    packages = {".".join(init.parent.relative_to(python).parts) for init in python.rglob("__init__.py")}
    assert packages - set(setuptools["packages"]) == set()
    for package, folder in setuptools["package-dir"].items():   # "" is the root of them all
        assert (package == "" or package in setuptools["packages"]) and (ROOT / folder).is_dir()


def _run(command, cwd, env, timeout=900) -> subprocess.CompletedProcess:
    result = subprocess.run([str(c) for c in command], cwd=cwd, env=env, capture_output=True,
                            text=True, timeout=timeout)
    assert result.returncode == 0, f"{command}:\n{result.stdout[-3000:]}\n{result.stderr[-3000:]}"
    return result


@pytest.mark.slow
def test_wheel_installed_outside_the_checkout_builds_checks_and_runs(tmp_path):
    source = tmp_path / "source"
    source.mkdir()
    for name in SOURCES:
        if (ROOT / name).is_dir():
            shutil.copytree(ROOT / name, source / name,
                            ignore=shutil.ignore_patterns("__pycache__", "*.egg-info", "build"))
        else:
            shutil.copy2(ROOT / name, source / name)
    base_env = {k: v for k, v in os.environ.items() if k not in ("PYTHONPATH", "VIRTUAL_ENV")}
    _run([sys.executable, "-m", "pip", "wheel", "--no-deps", "--no-build-isolation", "--no-index",
          "--wheel-dir", tmp_path / "dist", source], tmp_path, base_env)
    wheel, = (tmp_path / "dist").glob("pamarm-*.whl")

    fresh = tmp_path / "venv"
    venv.create(fresh, with_pip=False)
    python = fresh / "bin" / "python"
    site = Path(_run([python, "-c", "import sysconfig; print(sysconfig.get_paths()['purelib'])"],
                     tmp_path, base_env).stdout.strip())
    (site / "test_venv_dependencies.pth").write_text(sysconfig.get_paths()["purelib"] + "\n")
    _run([sys.executable, "-m", "pip", "--python", python, "install", "--no-deps", "--no-index",
          wheel], tmp_path, base_env)

    work, home = tmp_path / "work", tmp_path / "home"
    work.mkdir()
    home.mkdir()
    env = {k: v for k, v in base_env.items() if k != "XDG_CACHE_HOME"}
    env.update(HOME=str(home), PAMARM_CACHE=str(tmp_path / "cache"),
               MPLCONFIGDIR=str(home / "matplotlib"),
               PATH=f"{fresh / 'bin'}{os.pathsep}{os.environ.get('PATH', '')}")
    where = json.loads(_run([python, "-c",
                             "import json, pamarm, pamarm.resources as r; print(json.dumps("
                             "[pamarm.__file__, str(r.c_layer()), str(r.modelica_library())]))"],
                            work, env).stdout)
    assert all(Path(path).is_relative_to(site) for path in where), where
    assert (Path(where[2]) / "PAMArm" / "package.mo").is_file()

    pamarm = fresh / "bin" / "pamarm"
    _run([pamarm, "fmu", "build", "pam_actuator", "--out", "fmus"], work, env)
    assert (work / "fmus" / "pam_actuator.fmu").is_file()
    report = json.loads(_run([pamarm, "fmu", "check", "fmus", "--json"], work, env).stdout)
    assert len(report) == 1 and all(problems == [] for problems in report.values()), report

    shutil.copy2(ROOT / "scenarios" / "valve_step.toml", work / "valve_step.toml")
    _run([pamarm, "run", "valve_step.toml", "--out", "results", "--no-plots"], work, env)
    assert (work / "results" / "result.csv").is_file()
    assert {"fmu", "cosim"} <= {p.name for p in (tmp_path / "cache").iterdir()}
