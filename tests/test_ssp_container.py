"""The FMU container of an exported SSP (issue 17): fmu-manipulation-toolbox embeds the FMUs
of `pamarm ssp`'s three_section_motions (the arm, nine valves and chambers, the supply, the
command table and the flow sum) in one FMU (pamarm.fmu.container.build_container); fmpy
runs it, and every connected signal equals `pamarm run` with the Jacobi master to 1e-12 of
its largest magnitude over the run (the container steps its FMUs in parallel at one step,
as the Jacobi master and the importers do; the SSD's parameter values, here a 110 g payload,
reach the embedded FMUs as start values). A connection with a unit conversion, which the
container would wire without it, is refused naming the connection."""

import zipfile
from pathlib import Path

import numpy as np
import pytest
from fmpy import read_model_description, simulate_fmu

from pamarm.errors import InputError
from pamarm.fmu.container import build_container, read_system
from pamarm.scenarios.runner import fmu_paths, run_scenario
from pamarm.scenarios.spec import load_scenario
from pamarm.scenarios.ssp import export_ssp

SCENARIOS = Path(__file__).resolve().parents[1] / "scenarios"
STOP = 0.6
"""Seconds of three_section_motions: valve 7 fills the distal PAM from 0.5 s."""

SIGNALS = ["chamber1.p", "chamber7.p", "valve7.m_flow_chamber", "valve7.m_flow_supply", "arm.L[7]",
           "arm.qd[7]", "arm.L[1]", "drawn.y", "supply.p", "commands.y7"]


@pytest.fixture(scope="module")
def motions(tmp_path_factory):
    """three_section_motions (Jacobi, STOP s): its SSP, its container and its `pamarm run` frame."""
    folder = tmp_path_factory.mktemp("container")
    scenario = load_scenario(SCENARIOS / "three_section_motions.toml").override(
        {"master.stop_time": STOP, "master.algorithm": "jacobi", "master.input_derivatives": False,
         "master.output_interval": "1ms", "payload.mass": "110g"})
    archive = export_ssp(scenario, fmu_paths(scenario), folder / "motions.ssp", warn=lambda m: None)
    container = build_container(archive, folder / "motions_container.fmu")
    frame = run_scenario(scenario, folder / "run", plots=False, echo=lambda line: None)[0][1].frame
    return archive, container, frame


def test_the_container_embeds_every_fmu_of_the_system(motions):
    """Each component of the SSD is in the container, its connected signals readable."""
    archive, container, _ = motions
    with zipfile.ZipFile(archive) as ssp:
        exported = {Path(name).stem for name in ssp.namelist() if name.startswith("resources/")}
    description = read_model_description(str(container))
    exposed = {v.name.partition(".")[0] for v in description.modelVariables if "." in v.name}
    assert exposed == exported and len(exported) == 22
    assert description.coSimulation is not None and description.modelExchange is None
    assert float(description.defaultExperiment.stepSize) == pytest.approx(1e-3)


def test_the_container_in_fmpy_equals_pamarm_run_jacobi(motions):
    _, container, ours = motions
    result = simulate_fmu(str(container), stop_time=STOP, step_size=1e-3, output_interval=1e-3,
                          output=SIGNALS)
    assert np.allclose(result["time"], ours["time"], atol=1e-9)
    assert ours["chamber7.p"].iloc[-1] > 2e5 and ours["drawn.y"].max() > 1e-3   # it moves
    for name in SIGNALS:
        reference = ours[name].to_numpy()
        error = np.max(np.abs(result[name] - reference))
        assert error <= 1e-12 * np.max(np.abs(reference)), (name, error)


def test_a_connection_with_a_unit_conversion_is_refused_naming_it(motions, tmp_path):
    archive, _, _ = motions
    with zipfile.ZipFile(archive) as source:
        ssd = source.read("SystemStructure.ssd").decode()
        marker = 'endElement="valve1" endConnector="p_supply">'
        assert marker not in ssd
        opening = 'startElement="supply" startConnector="p" endElement="valve1" endConnector="p_supply" />'
        assert opening in ssd
        ssd = ssd.replace(opening, opening[:-3] + '><ssc:LinearTransformation factor="1.0" offset="1.0" />'
                          '</ssd:Connection>')
        converted = tmp_path / "converted.ssp"
        with zipfile.ZipFile(converted, "w") as target:
            for item in source.namelist():
                target.writestr(item, ssd if item == "SystemStructure.ssd" else source.read(item))
    assert read_system(converted)["conversions"] == ["supply.p -> valve1.p_supply"]
    with pytest.raises(InputError, match=r"^connection='supply\.p -> valve1\.p_supply'"):
        build_container(converted, tmp_path / "refused.fmu")
