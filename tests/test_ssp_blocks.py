"""Scenario blocks as FMUs in an exported SSP (issue 17 item 1): `pamarm ssp` exports every
shipped scenario whose blocks have an FMU form (tables, sums, steps, ramps, state feedback,
the compiled pressure loops; constants as parameter bindings) and refuses the others in one
line naming the block and why. Each block FMU computes what its Python block computes,
passes fmpy's validation, and the exported three_section_motions runs in ecos and libcosim
as `pamarm run` runs it with the Jacobi master (all but the flow sum's output, which the
importers evaluate a step late: bounded below)."""

import json
import subprocess
import sys
import zipfile
from pathlib import Path

import casadi as ca
import numpy as np
import pytest
from fmpy import simulate_fmu
from fmpy.validation import validate_fmu

from pamarm.cosim.blocks import FunctionBlock, Pid, Ramp, StateFeedback, Step, Sum, Table
from pamarm.errors import InputError
from pamarm.fmu.importers import IMPORTERS, run_ssp
from pamarm.scenarios.block_fmus import block_component, block_fmu
from pamarm.scenarios.runner import fmu_paths, run_scenario
from pamarm.scenarios.spec import load_scenario
from pamarm.scenarios.ssp import SSP_PARAMETER_SET, export_ssp

SCENARIOS = Path(__file__).resolve().parents[1] / "scenarios"

EXPORTED = ["valve_step", "single_section_loads", "three_section_motions", "pam_characterization"]
"""Shipped scenarios whose blocks all have an FMU form and export at once (reach_target too,
after its OCP solve: the slow tests at the end)."""

REFUSED = {"section_setpoint_playback": "blocks.pid='pressure_pid'",
           "reach_and_hold": "blocks.hold='tip_cascade'"}
"""Shipped scenarios with a block stepped by Python code, and how the refusal names it."""


def _pamarm_ssp(scenario_path, out):
    return subprocess.run([sys.executable, "-m", "pamarm.cli", "ssp", str(scenario_path), "--out",
                           str(out)], capture_output=True, text=True, timeout=300)


def test_every_shipped_scenario_is_listed():
    assert {path.stem for path in SCENARIOS.glob("*.toml")} == set(EXPORTED) | set(REFUSED) | {"reach_target"}


@pytest.fixture(scope="module")
def archives(tmp_path_factory):
    """The SSP archive of every exportable shipped scenario, by name."""
    folder = tmp_path_factory.mktemp("shipped")
    result = {}
    for name in EXPORTED:
        scenario = load_scenario(SCENARIOS / f"{name}.toml")
        result[name] = export_ssp(scenario, fmu_paths(scenario), folder / f"{name}.ssp",
                                  warn=lambda message: None)
    return result


@pytest.mark.parametrize("name", EXPORTED)
def test_shipped_scenario_exports_its_blocks_as_components(archives, name):
    scenario = load_scenario(SCENARIOS / f"{name}.toml")
    with zipfile.ZipFile(archives[name]) as archive:
        names = set(archive.namelist())
    for block in scenario.blocks:
        assert (f"resources/{block.name}.fmu" in names) == (block.type != "constant"), block.name
    assert all(f"resources/{c.name}.fmu" in names for c in scenario.components)


def test_pamarm_ssp_json_lists_the_block_fmus_beside_the_components(tmp_path):
    result = subprocess.run([sys.executable, "-m", "pamarm.cli", "ssp", str(SCENARIOS / "valve_step.toml"),
                             "--out", str(tmp_path / "valve_step.ssp"), "--json"],
                            capture_output=True, text=True, timeout=300)
    assert result.returncode == 0, result.stderr
    scenario = load_scenario(SCENARIOS / "valve_step.toml")
    expected = {c.name for c in scenario.components} | {b.name for b in scenario.blocks if b.type != "constant"}
    assert set(json.loads(result.stdout)["components"]) == expected


@pytest.mark.parametrize("name", sorted(REFUSED))
def test_shipped_scenario_with_a_python_controller_is_refused_naming_it(tmp_path, name):
    result = _pamarm_ssp(SCENARIOS / f"{name}.toml", tmp_path / "refused.ssp")
    lines = result.stderr.splitlines()
    assert result.returncode == 2 and len(lines) == 1, result.stderr
    assert REFUSED[name] in lines[0] and "no FMU form" in lines[0], lines[0]
    assert not (tmp_path / "refused.ssp").exists()


def test_every_block_fmu_validates(archives, tmp_path):
    checked = 0
    for name, path in archives.items():
        scenario = load_scenario(SCENARIOS / f"{name}.toml")
        with zipfile.ZipFile(path) as archive:
            for block in scenario.blocks:
                if block.type != "constant":
                    fmu = tmp_path / f"{name}-{block.name}.fmu"
                    fmu.write_bytes(archive.read(f"resources/{block.name}.fmu"))
                    assert validate_fmu(str(fmu)) == [], (name, block.name)
                    checked += 1
    assert checked == 6


TIME_SOURCES = [
    Table("hold", [0.0, 0.1, 0.25, 0.4], [[0, 1], [1, -2], [3, 0.5], [2, 2]], ["a", "b"], "1", "hold"),
    Table("jumps", [0.0, 0.1, 0.1, 0.3, 0.3, 0.5], [0, 0, 1, 1, -1, -1], ["y"], "1", "linear"),
    Table("linear", [0.05, 0.2, 0.45], [2.0, 5.0, -1.0], ["y"], "m", "linear"),
    Step("step", 0.123, 1.0, 4.0, "Pa"),
    Ramp("ramp", 0.1, 0.25, -1.0, 3.0, "m"),
    Ramp("jump", 0.2, 0.0, 0.0, 2.0, "m"),
]


@pytest.mark.parametrize("block", TIME_SOURCES, ids=[b.name for b in TIME_SOURCES])
def test_a_time_source_fmu_equals_its_python_block_at_every_step(block):
    """At every communication point, breakpoints included (the FMU's clock is the sum of its
    steps, a few ulps from the master's k h; block_fmus.TIME_RESOLUTION absorbs that)."""
    path = block_fmu(block, [], block.output_units, 0.0)
    result = simulate_fmu(str(path), stop_time=0.6, output_interval=1e-3, output=block.outputs)
    for k in range(len(result)):
        block.update_outputs(k * 1e-3)
        assert [result[name][k] for name in block.outputs] == pytest.approx(block.y, abs=1e-12), k


def _stateless_blocks():
    u = ca.SX.sym("u", 3)
    law = ca.Function("law", [u], [ca.vertcat(u[0] * u[1], ca.sin(u[2]) + u[0])])
    return [Sum("sum", ["in1", "in2", "in3"], [1.0, -2.0, 0.5], "kg/s"),
            StateFeedback("feedback", [[1.0, 2.0, 0.0], [0.0, -1.0, 3.0]], ["x1", "x2", "x3"],
                          ["c1", "c2"], x_ref=[0.1, 0.2, 0.3], u_ref=[1.0, -1.0],
                          state_units=["m"] * 3, command_units=["1"] * 2),
            FunctionBlock("law", law, ["a", "b", "c"], ["y1", "y2"], ["1"] * 3, ["1"] * 2)]


@pytest.mark.parametrize("block", _stateless_blocks(), ids=lambda b: b.name)
def test_a_stateless_block_component_computes_its_python_law(block):
    component = block_component(block, block.input_units, block.output_units, 0.0)
    assert component.n_x == 0
    for u in np.random.default_rng(1).normal(size=(5, 3)):
        block.u[:] = u
        block.update_outputs(0.0)
        y = np.array(component.outputs_fn([], u, [])).ravel()
        assert y == pytest.approx(block.y, rel=1e-15, abs=1e-15)



def test_a_block_without_an_fmu_form_is_refused_naming_it():
    with pytest.raises(InputError, match=r"^blocks\.speed='Pid': expected a block with an FMU form"):
        block_component(Pid("speed", kp=1.0), ["1", "1"], ["1"], 0.0)


def test_a_unit_an_fmu_cannot_declare_is_refused_naming_the_port():
    with pytest.raises(InputError, match=r"^blocks\.step\.y unit='kPa'"):
        block_component(Step("step", 0.1, 0.0, 1.0, "kPa"), [], ["kPa"], 0.0)


STOP = 0.8
"""Seconds of three_section_motions run in the importers: the command table's first
breakpoint (0.5 s: valve 7 fills the distal section's PAM) and 0.3 s of motion after it."""

SIGNALS = ["chamber1.p", "chamber4.p", "chamber7.p", "valve7.spool_position", "arm.q[7]",
           "arm.qd[7]", "arm.tip_position[1]", "arm.tip_position[3]", "supply.p"]


@pytest.fixture(scope="module")
def motions(tmp_path_factory):
    """three_section_motions (Jacobi, STOP s): its SSP and its `pamarm run` frame."""
    folder = tmp_path_factory.mktemp("motions")
    scenario = load_scenario(SCENARIOS / "three_section_motions.toml").override(
        {"master.stop_time": STOP, "master.algorithm": "jacobi", "master.input_derivatives": False,
         "master.output_interval": "1ms"})
    archive = export_ssp(scenario, fmu_paths(scenario), folder / "motions.ssp")
    frame = run_scenario(scenario, folder / "run", plots=False, echo=lambda line: None)[0][1].frame
    return archive, frame, scenario.master["step"]


@pytest.mark.parametrize("importer", IMPORTERS)
def test_importers_run_three_section_motions_as_pamarm_runs_jacobi(motions, importer):
    """The block FMUs (the command table, the supply's flow sum) step in parallel with the
    others, as the Jacobi master steps the Python blocks: the same numbers to 1e-9 of each
    signal's largest magnitude over the run, the table's breakpoints included."""
    archive, ours, step = motions
    result = run_ssp(importer, archive, STOP, step, SIGNALS + LAGGING, SSP_PARAMETER_SET)
    assert np.allclose(result["time"], ours["time"].to_numpy()[1:], atol=1e-9)
    assert ours["chamber7.p"].iloc[-1] > 2e5 and abs(ours["arm.qd[7]"]).max() > 1e-3   # it moves
    for name in SIGNALS:
        reference = ours[name].to_numpy()[1:]
        error = np.max(np.abs(result[name] - reference))
        assert error <= 1e-9 * np.max(np.abs(reference)), (name, error)


LAGGING = ["drawn.y", "supply.m_delivered"]
"""The flow sum's output and what the supply integrates of it (see the test below)."""


@pytest.mark.parametrize("importer", IMPORTERS)
def test_a_feedthrough_block_fmu_in_an_importer_lags_by_up_to_a_step(motions, importer):
    """The sum `drawn` is a stateless FMU whose output follows its inputs, the valves' supply
    flows, which follow the valves' own inputs (the chamber pressures) directly. pamarm's
    Jacobi master re-evaluates such a chain at every communication point after all units
    have stepped; the importers do not: libcosim hands drawn the flows of the previous
    communication point, ecos flows computed from inputs of its own point of the step. So
    exact equality is impossible here; the achieved bounds (measured over 0.8 s): drawn.y
    differs from `pamarm run` by at most the largest one-step change of drawn.y (libcosim
    reaches it, 49 % of drawn.y's largest value at the valve's opening; ecos 1.3 %), and
    the supply's delivered mass, drawn.y's integral, by at most the step times drawn.y's
    total variation (both reach half of it). No other signal depends on these (the
    regulated supply's pressure ignores the drawn flow): the physical signals agree to
    1e-9 (test above)."""
    archive, ours, step = motions
    result = run_ssp(importer, archive, STOP, step, LAGGING, SSP_PARAMETER_SET)
    flow = ours["drawn.y"].to_numpy()
    changes = np.abs(np.diff(flow))
    error = np.max(np.abs(result["drawn.y"] - flow[1:]))
    assert 1e-6 * np.max(changes) < error <= np.max(changes) * (1 + 1e-9)   # lags, bounded
    delivered = np.abs(result["supply.m_delivered"] - ours["supply.m_delivered"].to_numpy()[1:])
    assert np.max(delivered) <= step * np.sum(changes) * (1 + 1e-9)


@pytest.fixture(scope="module")
def reach(tmp_path_factory):
    """reach_target exported by `pamarm ssp` (its OCP solved first, the plan written beside
    the archive), and the folder."""
    folder = tmp_path_factory.mktemp("reach")
    result = _pamarm_ssp(SCENARIOS / "reach_target.toml", folder / "reach_target.ssp")
    assert result.returncode == 0, result.stderr
    return folder


@pytest.mark.slow
def test_reach_target_exports_its_playback_and_pressure_loop(reach):
    with zipfile.ZipFile(reach / "reach_target.ssp") as archive:
        for block in ("setpoints", "loop", "drawn"):
            fmu = reach / f"{block}.fmu"
            fmu.write_bytes(archive.read(f"resources/{block}.fmu"))
            assert validate_fmu(str(fmu)) == [], block
    assert (reach / "reach_target_optimal.csv").is_file()


REACH_SIGNALS = ["chamber1.p", "arm.q[1]", "arm.tip_position[1]"]


@pytest.mark.slow
def test_reach_target_in_ecos_differs_from_pamarm_jacobi_by_the_loop_lag(reach):
    """The pressure loop is a stateless law from the FMUs' outputs to the valves' commands:
    in ecos it acts on values of another point of the step than in `pamarm run` Jacobi (see
    the flow-sum test above), so the exported reach_target is not `pamarm run` Jacobi to
    1e-9. Measured over 0.5 s and asserted: the chamber pressure within 1e-3, the PAM length
    and the tip within 5 % of their largest magnitude (0.02 %, 1.7 %, 1.7 %)."""
    scenario = load_scenario(SCENARIOS / "reach_target.toml").override({
        "blocks.setpoints.file": str(reach / "reach_target_optimal.csv"), "master.stop_time": 0.5,
        "master.algorithm": "jacobi", "master.output_interval": "1ms",
        "outputs.signals": ["setpoints.*", "chamber*.p_gauge", "chamber*.p", "arm.*"]})
    archive = export_ssp(scenario, fmu_paths(scenario), reach / "jacobi.ssp", warn=lambda m: None)
    ours = run_scenario(scenario, reach / "run", plots=False, echo=lambda line: None)[0][1].frame
    result = run_ssp("ecospy", archive, 0.5, scenario.master["step"], REACH_SIGNALS, SSP_PARAMETER_SET)
    relative = {}
    for name in REACH_SIGNALS:
        reference = ours[name].to_numpy()[1:]
        relative[name] = np.max(np.abs(result[name] - reference)) / np.max(np.abs(reference))
    assert 1e-9 < relative["chamber1.p"] <= 1e-3, relative
    assert relative["arm.q[1]"] <= 0.05 and relative["arm.tip_position[1]"] <= 0.05, relative
