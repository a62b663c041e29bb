"""FMU edge cases (issue 17 item 5): the solver_tolerance start value is the binary's, doStep
refuses h <= 0 and steps below the documented minimum, a second free of an instance is
detected, messages name the variable with its FMI type, out-of-range inputs are refused with
their valid range, `--param` takes units and its spellings of one value give one FMU, and
FMI 2 and FMI 3 builds share an output folder. Calls that could crash the interpreter (a
double free) run in a subprocess."""

import json
import subprocess
import sys
import textwrap

import pytest
from fmpy import read_model_description
from fmpy.fmi1 import FMICallException
from fmpy.validation import validate_fmu

from pamarm.cli import main
from pamarm.components.arm import MAX_PRESSURE, SOLVER_TOLERANCE
from pamarm.components.pneumatics import MAX_PORT_PRESSURE
from pamarm.fmu import build_fmu
from pamarm.fmu.check import OpenFmu
from pamarm.units import to_si

VERSIONS = (2, 3)
REAL_TYPE = {2: "Real", 3: "Float64"}
"""The name of a double-precision variable's type in each FMI version's standard."""


def _started(path, **start_values) -> OpenFmu:
    """A co-simulation instance of the FMU, initialized (Step Mode)."""
    fmu = OpenFmu(path)
    fmu.initialize(start_values=start_values)
    return fmu


def _refused(fmu: OpenFmu, call) -> str:
    """The FMU's last error message after `call` (a function of the fmpy object), which must
    return Error."""
    with pytest.raises(FMICallException, match="status 3"):
        call(fmu.fmu)
    return fmu.messages[-1][1]


def _start_value(path, name: str) -> float:
    variable = next(v for v in read_model_description(str(path)).modelVariables if v.name == name)
    return float(variable.start)


@pytest.mark.parametrize("version", VERSIONS)
def test_solver_tolerance_start_is_the_binarys(version):
    """modelDescription.xml and the binary take the arm's default tolerance from one place
    (components/arm.py SOLVER_TOLERANCE; model_description.py used to write 1e-6)."""
    path = build_fmu("arm_section", version)
    assert _start_value(path, "solver_tolerance") == SOLVER_TOLERANCE
    assert float(read_model_description(str(path)).defaultExperiment.tolerance) == SOLVER_TOLERANCE
    fmu = _started(path)   # the importer sets no tolerance: the FMU's default holds
    assert fmu.get("solver_tolerance") == [SOLVER_TOLERANCE]
    fmu.free()


@pytest.mark.parametrize("version", VERSIONS)
@pytest.mark.parametrize("step", [0.0, -1e-3, 1e-15])
def test_do_step_refuses_steps_below_the_minimum(version, step):
    """h <= 0 and h below 1e-14 (docs/fmu.md) return Error with a message naming the step."""
    fmu = _started(build_fmu("proportional_valve", version))
    message = _refused(fmu, lambda f: f.doStep(currentCommunicationPoint=0.0,
                                               communicationStepSize=step))
    assert f"communication step size {step:g} s is below the minimum 1e-14 s" in message
    fmu.free()


DOUBLE_FREE = textwrap.dedent("""
    import json, sys
    from fmpy.fmi1 import FMICallException
    from pamarm.fmu.check import OpenFmu

    fmu = OpenFmu(sys.argv[1])
    fmu.initialize()
    free = fmu.fmu.fmi2FreeInstance if fmu.version == 2 else fmu.fmu.fmi3FreeInstance
    instance = fmu.fmu.component
    free(instance)
    free(instance)   # undefined by FMI: the FMU detects it and ignores it
    try:
        fmu.fmu.fmi2Terminate(instance) if fmu.version == 2 else fmu.fmu.fmi3Terminate(instance)
        after = "ok"
    except FMICallException as error:
        after = str(error)
    fmu.fmu.freeLibrary()
    print(json.dumps({"after_free": after}))
""")


@pytest.mark.parametrize("version", VERSIONS)
def test_a_second_free_is_detected(version):
    """Freeing an instance twice neither crashes nor frees the memory twice (glibc would
    abort: "free(): double free detected"), and a call on the freed instance returns Error."""
    path = build_fmu("proportional_valve", version)
    result = subprocess.run([sys.executable, "-c", DOUBLE_FREE, str(path)], capture_output=True,
                            text=True, timeout=120)
    assert result.returncode == 0, result.stderr[-2000:]
    after = json.loads(result.stdout.splitlines()[-1])["after_free"]
    assert "status 3" in after


@pytest.mark.parametrize("version", VERSIONS)
def test_messages_name_the_variable_with_its_fmi_type(version):
    """FMI 2 calls its double variables Real, FMI 3 Float64; the messages do too."""
    path = build_fmu("proportional_valve", version)
    fmu = _started(path)
    real_type = REAL_TYPE[version]
    set_real = (lambda f: f.setReal([99999], [1.0])) if version == 2 \
        else (lambda f: f.setFloat64([99999], [1.0]))
    message = _refused(fmu, set_real)
    assert f"value reference 99999 is not a settable {real_type} variable" in message
    fmu.free()
    fmu = _started(path)
    message = _refused(fmu, lambda f: f.getReal([99999]) if version == 2 else f.getFloat64([99999]))
    assert f"is not a {real_type} variable of this FMU" in message
    fmu.free()
    fmu = _started(path)
    message = _refused(fmu, lambda f: (f.setInteger if version == 2 else f.setInt32)([1], [1]))
    assert f"only {real_type}" in message
    assert all(("Float64" in text) == (version == 3) for _, text in fmu.messages)
    fmu.free()


@pytest.mark.parametrize("version", VERSIONS)
@pytest.mark.parametrize("component, name, maximum, unit", [
    ("proportional_valve", "p_supply", MAX_PORT_PRESSURE, "Pa"),
    ("arm_section", "p[1]", MAX_PRESSURE, "Pa"),
])
def test_an_input_out_of_its_range_is_refused_naming_it(version, component, name, maximum, unit):
    """p = 1e12 Pa: the valve used to return 3490 kg/s, the arm failed a check that does not
    name the input. Both refuse the value with the input's name and valid range."""
    fmu = _started(build_fmu(component, version))
    message = _refused(fmu, lambda f: fmu.set(name, 1e12))
    assert (f"{name}=1e+12 {unit} is above its maximum {maximum:g} {unit} "
            f"({REAL_TYPE[version]} input, valid range [0, {maximum:g}] {unit})") in message
    fmu.free()


def test_param_takes_units_and_one_value_gives_one_fmu(tmp_path, capsys):
    """pressure=653.325kPa, pressure=653325 (an int), the scenario's '653.325kPa' (to_si):
    one cache entry, one GUID."""
    paths = []
    for number, spelling in enumerate(["653.325kPa", "653325", "653325.0", "0.653325MPa"]):
        out = tmp_path / str(number)
        assert main(["fmu", "build", "regulated_supply", "--param", f"pressure={spelling}",
                     "--out", str(out), "--json"]) == 0
        paths.append(json.loads(capsys.readouterr().out)["regulated_supply"])
    cached = build_fmu("regulated_supply", 2, pressure=to_si("653.325kPa", "build.pressure"))
    assert build_fmu("regulated_supply", 2, pressure=653325) == cached   # one cache entry
    assert len({p.rsplit("/", 1)[1] for p in paths}) == 1
    guids = {read_model_description(p).guid for p in paths} | {read_model_description(str(cached)).guid}
    assert len(guids) == 1
    assert _start_value(cached, "p_set") == 653325.0


def test_fmi2_and_fmi3_builds_share_an_output_folder(tmp_path, capsys):
    for version in VERSIONS:
        assert main(["fmu", "build", "regulated_supply", "--fmi", str(version),
                     "--out", str(tmp_path)]) == 0
    files = sorted(tmp_path.glob("*.fmu"))
    assert [f.name for f in files] == ["regulated_supply-fmi3.fmu", "regulated_supply.fmu"]
    assert sorted(read_model_description(str(f)).fmiVersion for f in files) == ["2.0", "3.0"]
    assert all(validate_fmu(str(f)) == [] for f in files)
