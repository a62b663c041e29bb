"""`pamarm fmu build` and `pamarm fmu check` on the command line; the build cache."""

import json
import os
import subprocess
import sys

from fmpy.validation import validate_fmu

import pamarm.fmu.build as build
from pamarm.cli import main
from pamarm.fmu import build_fmu
from pamarm.units import to_si


def test_build_then_check_a_folder(tmp_path, capsys):
    assert main(["fmu", "build", "pam_actuator", "--fmi", "3", "--out", str(tmp_path),
                 "--param", "model=gaylord", "--json"]) == 0
    built = json.loads(capsys.readouterr().out)
    assert (tmp_path / "pam_actuator_model_gaylord-fmi3.fmu").exists()
    assert built["pam_actuator"].endswith("pam_actuator_model_gaylord-fmi3.fmu")
    assert main(["fmu", "check", str(tmp_path), "--json"]) == 0
    assert json.loads(capsys.readouterr().out) == {"pam_actuator_model_gaylord-fmi3.fmu": []}


def test_unknown_component_is_a_one_line_error(capsys):
    assert main(["fmu", "build", "no_such_part", "--out", "/tmp"]) == 2
    assert "component='no_such_part'" in capsys.readouterr().err


def test_check_of_an_empty_folder_is_an_error(tmp_path, capsys):
    assert main(["fmu", "check", str(tmp_path)]) == 2


def test_second_build_is_served_from_the_cache():
    first = build_fmu("pam_actuator", 2, model="force_balance")
    stamp = first.stat().st_mtime_ns
    second = build_fmu("pam_actuator", 2, model="force_balance")
    assert second == first and second.stat().st_mtime_ns == stamp


def test_a_cache_hit_creates_no_component(monkeypatch):
    """The cache key comes from the component's description: a hit neither creates the
    component nor generates its code."""
    first = build_fmu("pam_actuator", 2, model="force_balance")

    def refuse(*args, **kwargs):
        raise AssertionError("create_component called on a cache hit")

    monkeypatch.setattr(build, "create_component", refuse)
    assert build_fmu("pam_actuator", 2, model="force_balance") == first


def test_spellings_of_one_value_share_one_fmu():
    """4.1 bar converts to 409999.99999999994 Pa, 0.41 MPa to 410000.0 Pa: one FMU."""
    low, high = to_si("4.1bar", "pressure"), to_si("0.41MPa", "pressure")
    assert low != high
    assert build_fmu("regulated_supply", 2, pressure=low) == build_fmu("regulated_supply", 2,
                                                                        pressure=high)


def test_the_cache_key_covers_the_code_that_shapes_an_fmu():
    """An edit of the builder, a component or a model module they import changes the key
    (so the FMU rebuilds): the generator files hold them and the package data."""
    names = {path.relative_to(build.PACKAGE).as_posix() for path in build.generator_files()}
    assert {"fmu/build.py", "fmu/codegen.py", "fmu/model_description.py", "components/arm.py",
            "components/pam_actuator.py", "components/pneumatics.py", "arm/dynamics.py",
            "pam/models.py", "pneumatics/valve.py", "units.py", "data/pam_presets.toml",
            "data/arm_default.toml"} <= names


def test_concurrent_builds_share_one_result(tmp_path):
    """Two processes building the same FMU into an empty cache wait on the lock."""
    code = ("from pamarm.fmu import build_fmu; "
            "print(build_fmu('pam_actuator', 2, model='mooney_rivlin'))")
    env = dict(os.environ, PAMARM_CACHE=str(tmp_path / "cache"))
    workers = [subprocess.Popen([sys.executable, "-c", code], env=env, stdout=subprocess.PIPE,
                                stderr=subprocess.PIPE, text=True) for _ in range(2)]
    outputs = [w.communicate(timeout=300) for w in workers]
    assert all(w.returncode == 0 for w in workers), [err for _, err in outputs]
    paths = {out.strip() for out, _ in outputs}
    assert len(paths) == 1
    assert validate_fmu(paths.pop()) == []
