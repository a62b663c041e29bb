"""PAM actuator FMUs: validation, ME/CS simulation against the CasADi model, bad inputs."""

import numpy as np
import pytest
from fmpy import simulate_fmu
from fmpy.fmi1 import FMICallException
from fmpy.validation import validate_fmu

from pamarm.components import create_component
from pamarm.fmu import build_fmu
from pamarm.fmu.check import OpenFmu
from pamarm.pam import actuator
from pamarm.pam.actuator import actuator_volume
from pamarm.pam.models import force
from pamarm.pam.geometry import internal_volume
from pamarm.pam.metrics import free_length
from pamarm.pam.presets import load_preset
from pamarm.units import P_ATM

MODELS = ["gaylord", "force_balance", "mooney_rivlin"]


@pytest.fixture(scope="module", params=[2, 3])
def gaylord_fmu(request):
    return request.param, build_fmu("pam_actuator", request.param, model="gaylord")


def test_gaylord_fmu_is_valid_and_matches_the_force_law(gaylord_fmu):
    version, path = gaylord_fmu
    assert validate_fmu(str(path)) == []
    preset = load_preset("small_contractile_1cm")
    L, p = 0.25, P_ATM + 250e3
    for fmi_type in ("ModelExchange", "CoSimulation"):
        result = simulate_fmu(str(path), fmi_type=fmi_type, stop_time=0.05,
                              start_values={"L": L, "p": p})
        assert result["F"][-1] == pytest.approx(force(preset, L, 250e3, "gaylord"), rel=1e-12)
        assert result["V"][-1] == pytest.approx(internal_volume(preset, L), rel=1e-12)


@pytest.mark.parametrize("model", ["force_balance", "mooney_rivlin"])
def test_other_force_laws_match_the_component(model):
    path = build_fmu("pam_actuator", 2, model=model)
    assert validate_fmu(str(path)) == []
    component = create_component("pam_actuator", model=model)
    _, u0, p0 = component.start_vectors()
    u = np.array([0.24, P_ATM + 400e3])
    result = simulate_fmu(str(path), fmi_type="CoSimulation", stop_time=0.02,
                          start_values={"L": u[0], "p": u[1]})
    expected = np.array(component.outputs_fn([], u, p0)).ravel()
    assert result["F"][-1] == pytest.approx(expected[0], rel=1e-12)
    assert result["F"][-1] == pytest.approx(force(load_preset("small_contractile_1cm"), 0.24,
                                                  400e3, model), rel=1e-9)


@pytest.mark.parametrize("bad", ["nan", "negative_pressure", "zero_length", "past_stop",
                                 "out_of_order"])
def test_bad_inputs_give_an_error_status_and_a_message(gaylord_fmu, bad):
    version, path = gaylord_fmu
    instance = OpenFmu(path, instance_name=f"bad_{bad}")
    try:
        if bad == "out_of_order":
            with pytest.raises(FMICallException):
                instance.fmu.doStep(0.0, 0.01)
            expected = "must not be called"
        else:
            instance.initialize(stop_time=0.1)
            if bad == "nan":
                with pytest.raises(FMICallException):
                    instance.set("L", float("nan"))
                expected = "not a finite number"
            elif bad == "negative_pressure":
                with pytest.raises(FMICallException):
                    instance.set("p", -1.0)
                expected = "below its minimum"
            elif bad == "zero_length":
                instance.set("L", 0.0)   # within the variable's range [0, inf], not a length
                with pytest.raises(FMICallException):
                    instance.fmu.doStep(0.0, 0.01)
                expected = "PAM length must be > 0"
            else:
                instance.fmu.doStep(0.0, 0.05)
                with pytest.raises(FMICallException):
                    instance.fmu.doStep(0.05, 0.1)
                expected = "past the stop time"
        assert any(status == 3 and expected in message for status, message in instance.messages)
    finally:
        instance.free()


def test_past_the_braid_length_the_pam_fmu_gives_finite_outputs(gaylord_fmu):
    """Past the braid length B = L0/sin(theta0) = 0.293 m (where Seed Eq. 3.10's radius is
    imaginary) the FMU steps: the stop's tension, a positive gas volume below the one at the
    law's range end (pamarm.pam.actuator.actuator_volume), as the component computes them."""
    version, path = gaylord_fmu
    component = create_component("pam_actuator", model="gaylord")
    _, _, p0 = component.start_vectors()
    preset = load_preset("small_contractile_1cm")
    for L in (0.3, 0.4):
        result = simulate_fmu(str(path), fmi_type="CoSimulation", stop_time=0.02,
                              start_values={"L": L, "p": P_ATM + 300e3})
        expected = np.array(component.outputs_fn([], [L, P_ATM + 300e3], p0)).ravel()
        assert result["F"][-1] == pytest.approx(expected[0], rel=1e-12) and expected[0] > 0.0
        assert result["V"][-1] == pytest.approx(expected[1], rel=1e-12)
        assert 0.0 < result["V"][-1] < actuator_volume(preset, actuator.law_range(preset)[2])
        assert np.isfinite(result["theta"][-1])


@pytest.mark.parametrize("model", MODELS)
def test_fmu_pam_is_slack_past_free_contraction(model):
    """A braided contractile PAM cannot push: 2 mm past the law's free contraction the law
    pushes (F < 0) and the FMU gives exactly 0; 2 mm before it the FMU gives the law's force."""
    path = build_fmu("pam_actuator", 2, model=model)
    preset = load_preset("small_contractile_1cm")
    P = 300e3
    L_free = free_length(preset, P, model)
    for L, expected in ((L_free - 2e-3, 0.0), (L_free + 2e-3, force(preset, L_free + 2e-3, P, model))):
        result = simulate_fmu(str(path), fmi_type="CoSimulation", stop_time=0.02,
                              start_values={"L": L, "p": P_ATM + P})
        assert result["F"][-1] == pytest.approx(expected, rel=1e-9, abs=1e-12)
    assert force(preset, L_free - 2e-3, P, model) < -0.5


def test_two_pam_laws_disagree_on_a_thick_bladder():
    """The force balance subtracts the bladder's elastic force, so it is below Gaylord."""
    gay = create_component("pam_actuator", model="gaylord")
    fb = create_component("pam_actuator", model="force_balance")
    u = np.array([0.25, P_ATM + 300e3])
    f_gay = float(gay.outputs_fn([], u, gay.start_vectors()[2])[0])
    f_fb = float(fb.outputs_fn([], u, fb.start_vectors()[2])[0])
    assert 0.0 < f_fb < f_gay


@pytest.mark.parametrize("version", [2, 3])
def test_sources_and_build_description_rebuild_the_fmu(tmp_path, version):
    """The FMU is also a source FMU: compiling sources/ as buildDescription.xml lists gives
    a binary that simulates like the shipped one."""
    import subprocess
    import xml.etree.ElementTree as ET
    import zipfile
    path = build_fmu("pam_actuator", version, model="force_balance")
    with zipfile.ZipFile(path) as archive:
        names = archive.namelist()
        archive.extractall(tmp_path / "unpacked")
    build = ET.parse(tmp_path / "unpacked" / "sources" / "buildDescription.xml").getroot()
    configuration = build.find("BuildConfiguration")
    identifier = configuration.get("modelIdentifier")
    files = [str(tmp_path / "unpacked" / "sources" / f.get("name"))
             for f in configuration.iter("SourceFile")]
    platform = "linux64" if version == 2 else "x86_64-linux"
    library = tmp_path / "unpacked" / "binaries" / platform / f"{identifier}.so"
    library.unlink()
    subprocess.run(["gcc", "-shared", "-fPIC", "-O2", *files, "-o", str(library), "-lm"],
                   check=True)
    rebuilt = tmp_path / "rebuilt.fmu"
    with zipfile.ZipFile(rebuilt, "w") as archive:
        for name in names:
            archive.write(tmp_path / "unpacked" / name, name)
    start = {"L": 0.24, "p": P_ATM + 350e3}
    original = simulate_fmu(str(path), stop_time=0.02, start_values=start)
    again = simulate_fmu(str(rebuilt), stop_time=0.02, start_values=start)
    assert again["F"][-1] == pytest.approx(original["F"][-1], rel=1e-14)


@pytest.mark.parametrize("call", ["set_output", "unknown_vr", "derivative_of_parameter",
                                  "parameter_after_init", "wrong_time"])
def test_misuse_is_refused_with_a_message(gaylord_fmu, call):
    version, path = gaylord_fmu
    instance = OpenFmu(path, instance_name=call)
    try:
        instance.initialize(stop_time=1.0)
        fmu, vr = instance.fmu, instance.vr
        with pytest.raises(FMICallException):
            if call == "set_output":
                instance.set("F", 1.0)
            elif call == "unknown_vr":
                fmu.getReal([10_000]) if version == 2 else fmu.getFloat64([10_000])
            elif call == "derivative_of_parameter":
                arguments = ([vr["F"]], [vr["rest_length"]], [1.0])
                fmu.getDirectionalDerivative(*arguments) if version == 2 else \
                    fmu.getDirectionalDerivative(*arguments, 1)
            elif call == "parameter_after_init":
                instance.set("rest_length", 0.3)
            else:
                fmu.doStep(0.5, 0.01)
        assert any(status == 3 for status, _ in instance.messages), instance.messages
    finally:
        instance.free()


def test_any_preset_gives_its_parameters_and_force():
    preset = load_preset("large_contractile_2p5cm")
    path = build_fmu("pam_actuator", 2, preset="large_contractile_2p5cm", model="force_balance")
    result = simulate_fmu(str(path), fmi_type="CoSimulation", stop_time=0.02,
                          start_values={"L": 0.95 * preset.rest_length, "p": P_ATM + 300e3},
                          output=["F", "rest_length", "braid_angle"])
    assert result["rest_length"][-1] == preset.rest_length
    assert result["braid_angle"][-1] == preset.braid_angle
    assert result["F"][-1] == pytest.approx(
        force(preset, 0.95 * preset.rest_length, 300e3, "force_balance"), rel=1e-12)
