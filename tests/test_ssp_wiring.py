"""Wireable FMUs in an exported SSP (issue 17 item 2): a scenario that connects the arm's PAM
length rates arm.qd[k] to the chambers' L_dot exports an SSD that declares every connected
connector with its causality (qd[k] is an output of the arm FMU); ecos and libcosim load it,
libcosim taking the step from the SSD, and both equal `pamarm run` with the Jacobi master to
1e-9. Master settings an SSP cannot carry are warned about by name; a wrong connection is a
one-line error, as in `pamarm run`."""

import json
import subprocess
import sys
import xml.etree.ElementTree as ET
import zipfile

import numpy as np
import pytest
from fmpy import read_model_description

from pamarm.fmu.importers import IMPORTERS, run_ssp
from pamarm.scenarios.runner import fmu_paths, run_scenario
from pamarm.scenarios.spec import load_scenario
from pamarm.scenarios.ssp import NAMESPACES, OSP_ANNOTATION, SSP_PARAMETER_SET, export_ssp

STEP, STOP = 1e-3, 0.3

SCENARIO = """
[scenario]
name = "one_section_wired"
description = "Supply, 3 valves at constant commands, 3 PAM chambers and a one-section arm"

[master]
algorithm = "{algorithm}"
step = "1ms"
stop_time = "0.3s"
{master_extra}

[components.supply]
component = "regulated_supply"
build = {{ pressure = "653.325kPa" }}

[components.valve1]
component = "proportional_valve"
[components.valve2]
component = "proportional_valve"
[components.valve3]
component = "proportional_valve"

[components.chamber1]
component = "pam_chamber"
build = {{ preset = "small_contractile_1cm" }}
[components.chamber2]
component = "pam_chamber"
build = {{ preset = "small_contractile_1cm" }}
[components.chamber3]
component = "pam_chamber"
build = {{ preset = "small_contractile_1cm" }}

[components.arm]
component = "arm"
build = {{ n_sections = 1, damping = 20.0 }}
{arm_extra}

[blocks.commands]   # valve commands held for the run: three different fills
type = "constant"
values = {{ y1 = 0.6, y2 = 0.3, y3 = 0.1 }}
unit = "1"

[[connections]]
from = "commands.y{{i}}"
to = "valve{{i}}.u"
each = 3

[[connections]]
from = "supply.p"
to = "valve{{i}}.p_supply"
each = 3

[[connections]]
from = "chamber{{i}}.p"
to = "valve{{i}}.p_chamber"
each = 3

[[connections]]
from = "valve{{i}}.m_flow_chamber"
to = "chamber{{i}}.m_flow"
each = 3

[[connections]]
from = "chamber{{i}}.p"
to = "arm.p[{{i}}]"
each = 3

[[connections]]
from = "{length}"
to = "chamber{{i}}.L"
each = 3

[[connections]]
from = "{rate}"   # L = L0 + q: the PAM length rate is the state rate qd
to = "chamber{{i}}.L_dot"
each = 3

[payload]
mass = "50g"
target = "arm.payload_mass"
"""

SIGNALS = ["arm.q[1]", "arm.q[2]", "arm.q[3]", "arm.qd[1]", "arm.qd[2]", "arm.qd[3]",
           "arm.tip_position[1]", "arm.tip_position[3]", "chamber1.p", "chamber2.p",
           "chamber3.p", "valve1.spool_position"]


def _write(folder, algorithm="jacobi", master_extra="", length="arm.L[{i}]", rate="arm.qd[{i}]",
           arm_extra=""):
    """The scenario file with the given changes (a master setting, a connection's source)."""
    path = folder / "one_section_wired.toml"
    path.write_text(SCENARIO.format(algorithm=algorithm, master_extra=master_extra, length=length,
                                    rate=rate, arm_extra=arm_extra))
    return path


@pytest.fixture(scope="module")
def exported(tmp_path_factory):
    """The scenario, its SSP archive and its `pamarm run` (Jacobi) result frame."""
    folder = tmp_path_factory.mktemp("wired")
    scenario = load_scenario(_write(folder))
    warnings = []
    archive = export_ssp(scenario, fmu_paths(scenario), folder / "wired.ssp", warn=warnings.append)
    frame = run_scenario(scenario, folder / "run", plots=False, echo=lambda line: None)[0][1].frame
    return {"scenario": scenario, "ssp": archive, "frame": frame, "warnings": warnings}


def _ssd(archive):
    with zipfile.ZipFile(archive) as handle:
        return ET.fromstring(handle.read("SystemStructure.ssd"))


def test_the_ssd_declares_every_connected_connector_with_its_causality(exported):
    ssd = _ssd(exported["ssp"])
    ns = {"ssd": NAMESPACES["ssd"]}
    kinds = {(component.get("name"), connector.get("name")): connector.get("kind")
             for component in ssd.iterfind(".//ssd:Component", ns)
             for connector in component.iterfind("ssd:Connectors/ssd:Connector", ns)}
    connections = list(ssd.iterfind(".//ssd:Connection", ns))
    assert len(connections) == 18   # 3 constants are parameter bindings, not connections
    for connection in connections:
        assert kinds[connection.get("startElement"), connection.get("startConnector")] == "output"
        assert kinds[connection.get("endElement"), connection.get("endConnector")] == "input"
    assert all(kinds["arm", f"qd[{k}]"] == "output" for k in (1, 2, 3))
    arm = read_model_description(str(fmu_paths(exported["scenario"])["arm"]))
    assert {v.name: v.causality for v in arm.modelVariables}["qd[1]"] == "output"


def test_the_ssd_carries_the_master_step_and_stop_time(exported):
    ssd = _ssd(exported["ssp"])
    ns = {prefix: NAMESPACES[prefix] for prefix in ("ssd", "ssc", "osp")}
    experiment = ssd.find("ssd:DefaultExperiment", ns)
    assert float(experiment.get("startTime")) == 0.0 and float(experiment.get("stopTime")) == STOP
    annotation = experiment.find("ssd:Annotations/ssc:Annotation", ns)
    assert annotation.get("type") == OSP_ANNOTATION
    step = annotation.find("osp:Algorithm/osp:FixedStepAlgorithm", ns).get("baseStepSize")
    assert float(step) == STEP
    assert exported["warnings"] == []   # a Jacobi master loses nothing


@pytest.mark.parametrize("importer", IMPORTERS)
def test_importers_run_the_ssp_as_pamarm_runs_jacobi(exported, importer):
    """ecos and libcosim step every FMU in parallel, as the Jacobi master does: the same
    numbers to 1e-9 of each signal's largest magnitude over the run (libcosim takes the step
    and the parameter set from the SSD)."""
    result = run_ssp(importer, exported["ssp"], STOP, STEP, SIGNALS, SSP_PARAMETER_SET)
    ours = exported["frame"]
    assert np.allclose(result["time"], ours["time"].to_numpy()[1:], atol=1e-9)
    assert ours["chamber1.p"].iloc[-1] > 5e5 and abs(ours["arm.qd[1]"]).max() > 1e-3  # it moves
    for name in SIGNALS:
        reference = ours[name].to_numpy()[1:]
        error = np.max(np.abs(result[name] - reference))
        assert error <= 1e-9 * np.max(np.abs(reference)), (name, error)


def test_settings_an_ssp_cannot_carry_are_warned_about_by_name(tmp_path):
    scenario = load_scenario(_write(tmp_path, algorithm="gauss-seidel", master_extra=
                                    'order = ["arm", "chamber*", "valve*", "supply"]\n'
                                    'input_derivatives = true'))
    warnings = []
    export_ssp(scenario, fmu_paths(scenario), tmp_path / "gs.ssp", warn=warnings.append)
    assert len(warnings) == 2
    assert warnings[0].startswith("master.algorithm = 'gauss-seidel' with order ")
    assert warnings[1].startswith("master.input_derivatives = True")


def _pamarm_ssp(scenario_path, out, *options):
    return subprocess.run([sys.executable, "-m", "pamarm.cli", "ssp", str(scenario_path), "--out",
                           str(out), *options], capture_output=True, text=True, timeout=300)


def test_pamarm_ssp_prints_the_warnings(tmp_path):
    result = _pamarm_ssp(_write(tmp_path, algorithm="gauss-seidel"), tmp_path / "gs.ssp")
    assert result.returncode == 0, result.stderr
    lines = result.stderr.splitlines()
    assert len(lines) == 1 and lines[0].startswith("pamarm: warning: master.algorithm = 'gauss-seidel'")
    assert (tmp_path / "gs.ssp").is_file()


def test_pamarm_ssp_json_carries_the_archive_and_the_warnings(tmp_path):
    result = _pamarm_ssp(_write(tmp_path, algorithm="gauss-seidel"), tmp_path / "gs.ssp", "--json")
    assert result.returncode == 0 and result.stderr == "", result.stderr
    report = json.loads(result.stdout)
    assert report["ssp"] == str(tmp_path / "gs.ssp") and (tmp_path / "gs.ssp").is_file()
    assert "arm" in report["components"]
    assert len(report["warnings"]) == 1 and report["warnings"][0].startswith("master.algorithm = 'gauss-seidel'")


OBSERVED_RATES = 'observe = ["der(q[1])", "der(q[2])", "der(q[3])"]'


@pytest.mark.parametrize("changes, named", [
    ({"length": "arm.Lx[{i}]"}, "'Lx[1]'"),                     # no such output
    ({"length": "arm.F[{i}]"}, "arm.F[1]"),                     # newtons into a length
    ({"rate": "arm.der(q[{i}])", "arm_extra": OBSERVED_RATES},  # `run` reads an observed local,
     "der(q[1]) is local"),                                     # an SSP connects outputs only
], ids=["wrong output name", "mismatched units", "not an output"])
def test_a_bad_connection_is_one_line(tmp_path, changes, named):
    result = _pamarm_ssp(_write(tmp_path, **changes), tmp_path / "bad.ssp")
    lines = result.stderr.splitlines()
    assert result.returncode == 2 and len(lines) == 1, result.stderr
    assert "Traceback" not in result.stderr and named in lines[0], lines[0]
    assert not (tmp_path / "bad.ssp").exists()
