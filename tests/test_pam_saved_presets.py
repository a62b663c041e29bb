"""Saved PAM presets: `pamarm pam fit --save-preset NAME` writes a preset into the user's preset
folder ($PAMARM_HOME/presets) that the preset loader, an arm build and an FMU build accept;
the fit's own output form (braid_angle_deg, E1I_Pa, ...) and units are accepted as a preset."""

import json
import math

import numpy as np
import pytest
from fmpy import read_model_description, simulate_fmu

from pamarm.arm.build import ArmBuild
from pamarm.cli import main
from pamarm.components.arm import arm_component
from pamarm.errors import InputError
from pamarm.fmu import build_fmu
from pamarm.pam.force_map import festo_force_map_path
from pamarm.pam.models import force
from pamarm.pam.presets import load_preset, parameters_from_dict, preset_names, save_preset
from pamarm.units import P_ATM

FESTO = str(festo_force_map_path())


@pytest.fixture
def home(tmp_path, monkeypatch):
    """A user preset folder of this test only."""
    monkeypatch.setenv("PAMARM_HOME", str(tmp_path / "home"))
    return tmp_path / "home" / "presets"


@pytest.fixture(scope="module")
def fit(tmp_path_factory):
    """`pamarm pam fit FESTO --save-preset festo_fit --json` once: (its JSON, the folder)."""
    home = tmp_path_factory.mktemp("fit_home")
    with pytest.MonkeyPatch.context() as patch:
        patch.setenv("PAMARM_HOME", str(home))
        import io
        from contextlib import redirect_stdout
        out = io.StringIO()
        with redirect_stdout(out):
            assert main(["pam", "fit", FESTO, "--save-preset", "festo_fit", "--json"]) == 0
    return json.loads(out.getvalue()), home


def _same_as_the_fit(p, report):
    parameters = report["parameters"]
    assert math.degrees(p.braid_angle) == pytest.approx(parameters["braid_angle_deg"], rel=1e-14)
    assert p.outer_radius == pytest.approx(parameters["outer_radius_m"], rel=1e-14)
    assert p.bladder_thickness == pytest.approx(parameters["bladder_thickness_m"], rel=1e-14)
    assert p.deadband_pressure == pytest.approx(parameters["deadband_pressure_Pa"], rel=1e-14)
    assert p.stress_intercepts[2] == pytest.approx(parameters["E3I_Pa"], rel=1e-14)
    assert p.stress_slopes[0] == pytest.approx(parameters["E1S"], rel=1e-14)
    assert p.thickness_term is report["thickness_term"]


def test_fit_saves_a_preset_the_loader_reads(fit, monkeypatch):
    report, home = fit
    monkeypatch.setenv("PAMARM_HOME", str(home))
    saved = report["saved_preset"]
    assert saved["name"] == "festo_fit" and saved["path"] == str(home / "presets" / "festo_fit.toml")
    assert "festo_fit" in preset_names()
    _same_as_the_fit(load_preset("festo_fit"), report)


def test_the_fit_document_and_its_parameters_are_presets(fit):
    report, _ = fit
    for entry in (report, {**report["parameters"], "thickness_term": report["thickness_term"]}):
        _same_as_the_fit(parameters_from_dict("fitted", entry), report)


def test_fmu_build_takes_the_saved_preset(fit, monkeypatch):
    report, home = fit
    monkeypatch.setenv("PAMARM_HOME", str(home))
    pam = load_preset("festo_fit")
    path = build_fmu("pam_actuator", preset="festo_fit", model="force_balance")
    variables = {v.name: v for v in read_model_description(str(path)).modelVariables}
    assert float(variables["braid_angle"].start) == pam.braid_angle
    assert float(variables["stress_intercept[3]"].start) == pam.stress_intercepts[2]
    length, gauge = 0.95 * pam.rest_length, 400e3
    result = simulate_fmu(str(path), fmi_type="CoSimulation", stop_time=0.01, output=["F"],
                          start_values={"L": length, "p": P_ATM + gauge})
    assert result["F"][-1] == pytest.approx(force(pam, length, gauge, "force_balance"), rel=1e-12)
    # a preset saved again under the same name is another FMU
    save_preset("festo_fit", pam.replace(braid_angle=pam.braid_angle + 0.01))
    assert build_fmu("pam_actuator", preset="festo_fit", model="force_balance") != path


def test_an_arm_takes_the_saved_preset(fit, monkeypatch):
    report, home = fit
    monkeypatch.setenv("PAMARM_HOME", str(home))
    pam = load_preset("festo_fit")
    build = ArmBuild(n_sections=1, pam_preset="festo_fit")
    assert build.description().sections[0].pam_preset == "festo_fit"
    component = arm_component(build)
    starts = {v.name: v.start for v in component.parameters}
    assert starts["section[1].pam.braid_angle"] == pam.braid_angle
    assert starts["section[1].pam.E3I"] == pam.stress_intercepts[2]
    x, u, p = component.start_vectors()
    gauge = u[:3] - P_ATM + 400e3         # where the fitted Festo law pulls at the section's length
    forces = np.array(build.model().pam_forces(x[:3], gauge)).ravel()
    expected = [force(pam, build.description().sections[0].rest_length, gauge[k])
                for k in range(3)]
    assert min(expected) > 1.0            # not slack: the law itself (slack = 0 N otherwise)
    np.testing.assert_allclose(forces, expected, rtol=1e-12)


def test_presets_take_units_and_refuse_unknown_keys(home):
    p = parameters_from_dict("mine", {"rest_length": "27cm", "outer_radius": "5mm",
                                      "bladder_thickness": "0.81mm", "braid_angle": "67deg",
                                      "stress_intercepts": ["1305kPa", 0, "602kPa", 0, 0]})
    assert p.rest_length == pytest.approx(0.27) and p.braid_angle == pytest.approx(math.radians(67))
    assert p.stress_intercepts[0] == pytest.approx(1305e3)
    with pytest.raises(InputError, match="mine.braid_angel"):
        parameters_from_dict("mine", {"braid_angel": 1.0})
    with pytest.raises(InputError, match="mine.outer_radius_cm"):
        parameters_from_dict("mine", {"outer_radius_cm": 1.0})
    with pytest.raises(InputError, match="small_contractile_1cm.*not a shipped preset"):
        save_preset("small_contractile_1cm", p)
    with pytest.raises(InputError, match="nope"):
        load_preset("nope")


def test_a_bad_save_name_is_one_line_and_exit_2(home, capsys):
    assert main(["pam", "fit", FESTO, "--save-preset", "no/such"]) == 2
    assert "--save-preset" in capsys.readouterr().err
    assert not home.exists() or not list(home.iterdir())
