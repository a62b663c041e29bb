"""Scenario blocks as FMUs in an exported SSP (issue 17 item 1): `pamarm ssp` exports every
shipped scenario whose blocks have an FMU form (tables, sums, steps, ramps, state feedback,
the compiled pressure loops, the discrete PID and pressure PIDs; constants as parameter
bindings) and refuses the others in one line naming the block and why. Each block FMU
computes what its Python block computes, passes fmpy's validation, and the exported systems
run in ecos and libcosim as `pamarm run` runs them with the Jacobi master (which steps every
unit as an importer does: set inputs, step, get outputs)."""

import json
import math
import subprocess
import sys
import zipfile
from pathlib import Path

import casadi as ca
import numpy as np
import pandas as pd
import pytest
from fmpy import extract, read_model_description, simulate_fmu
from fmpy.fmi2 import FMU2Model, FMU2Slave
from fmpy.fmi1 import FMICallException
from fmpy.validation import validate_fmu

from pamarm.arm.build import ArmBuild
from pamarm.arm.statics import inverse_statics
from pamarm.cosim.blocks import FunctionBlock, Pid, Ramp, StateFeedback, Step, Sum, Table
from pamarm.cosim.element import Element
from pamarm.errors import InputError
from pamarm.fmu.importers import IMPORTERS, run_ssp
from pamarm.pam.presets import load_preset
from pamarm.scenarios.block_fmus import block_component, block_fmu
from pamarm.scenarios.blocks import pressure_pid_block, tip_cascade_block
from pamarm.scenarios.runner import fmu_paths, run_scenario
from pamarm.scenarios.spec import load_scenario
from pamarm.scenarios.ssp import SSP_PARAMETER_SET, export_ssp
from pamarm.units import P_ATM

SCENARIOS = Path(__file__).resolve().parents[1] / "scenarios"

EXPORTED = ["valve_step", "single_section_loads", "three_section_motions", "pam_characterization",
            "section_setpoint_playback"]
"""Shipped scenarios whose blocks all have an FMU form and export at once."""

OPTIMAL = ["reach_target", "reach_and_hold"]
"""Shipped scenarios that export after their OCP solve (a playback or plan of "@optimal"):
the slow tests at the end."""

REFUSED = {"mpc_track": "blocks.mpc='mpc'", "reach_tracked": "blocks.mpc='mpc'"}
"""Shipped scenarios with a block whose law has no FMU form, and how the refusal names it."""


def _pamarm_ssp(scenario_path, out):
    return subprocess.run([sys.executable, "-m", "pamarm.cli", "ssp", str(scenario_path), "--out",
                           str(out)], capture_output=True, text=True, timeout=300)


def test_every_shipped_scenario_is_listed():
    assert {path.stem for path in SCENARIOS.glob("*.toml")} == set(EXPORTED) | set(REFUSED) | set(OPTIMAL)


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
    assert checked == 9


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
    class Observer(Element):
        """A block class of its own: no law written for it."""

    with pytest.raises(InputError, match=r"^blocks\.watch='Observer': expected a block with an FMU form"):
        block_component(Observer("watch", ["a"], ["y"]), ["1"], ["1"], 0.0)


STEP = 1e-3


def _discrete_blocks():
    return [Pid("pid", kp=2.0, ki=8.0, kd=0.05, filter_time=0.01, output_min=-1.0, output_max=1.5,
                bias=0.1),
            pressure_pid_block("ppid", {"n": 2, "kp": [2e-5, 3e-5], "ki": 2e-4, "kd": 1e-8,
                                        "filter_time": 4e-3}, STEP)]


def _slave(path):
    description = read_model_description(str(path))
    slave = FMU2Slave(guid=description.guid, unzipDirectory=extract(str(path)),
                      modelIdentifier=description.coSimulation.modelIdentifier, instanceName="b")
    slave.instantiate()
    slave.setupExperiment(startTime=0.0)
    slave.enterInitializationMode()
    slave.exitInitializationMode()
    return slave, {v.name: v.valueReference for v in description.modelVariables}, description


@pytest.mark.parametrize("block", _discrete_blocks(), ids=lambda b: b.name)
def test_a_discrete_block_fmu_steps_as_its_python_block(block):
    """Random inputs, saturation and the anti-windup included: the FMU's outputs before each
    doStep equal the block's update_outputs, bitwise, over 300 samples (one update per step);
    the FMU is Co-Simulation only, at its fixed sample, and validates."""
    units_in = [unit or "1" for unit in block.input_units]
    path = block_fmu(block, units_in, ["1"] * len(block.outputs), 0.0, sample=STEP)
    assert validate_fmu(str(path)) == []
    slave, references, description = _slave(path)
    assert description.modelExchange is None
    assert description.coSimulation.canHandleVariableCommunicationStepSize is False
    scale = 1.0 if isinstance(block, Pid) else 4e4
    inputs = np.random.default_rng(3).normal(size=(300, len(block.inputs))) * scale
    block.initialize(0.0, 1.0)
    saturated = 0
    for k, u in enumerate(inputs):
        block.u[:] = u
        block.update_outputs(k * STEP)
        slave.setReal([references[n] for n in block.inputs], list(u))
        assert slave.getReal([references[n] for n in block.outputs]) == list(block.y), k
        saturated += int(np.any(np.abs(block.y) == 1.0))
        block.step(k * STEP, STEP)
        slave.doStep(k * STEP, STEP)
    assert saturated > 10   # the clamps and the anti-windup took part
    slave.terminate()
    slave.freeInstance()


def _cascade_plan(path, q_end, tip_end):
    """A plan CSV (the optimizer's columns) ramping to 100 kPa gauge in PAMs 1, 5, 9 and 20 kPa
    in the others over 0.3 s, its PAM lengths and tip ramping to q_end and tip_end."""
    import pandas as pd

    final = np.array([100e3 if k in (0, 4, 8) else 20e3 for k in range(9)])
    rows = []
    for t in np.linspace(0.0, 0.3, 7):
        f = t / 0.3
        rows.append({"time": t, **{f"pam[{k + 1}].p_gauge": final[k] * f for k in range(9)},
                     **{f"q[{k + 1}]": q_end[k] * f for k in range(9)},
                     "tip.x": tip_end[0] * f, "tip.y": tip_end[1], "tip.z": tip_end[2]})
    pd.DataFrame(rows).to_csv(path, index=False)
    return path


def test_a_tip_cascade_fmu_steps_as_its_python_block(tmp_path):
    """The tracking cascade (plan interpolation, tip LQR with its conditional integral, flow
    inversion) designed on reach_and_hold's plant for a plan that ends at its design point:
    measurements around that point for 600 samples (through the plan and past its end); the
    FMU's commands equal the block's to 1e-12 (most saturated, some not), its tip integral
    too, which moves."""
    scenario = load_scenario(SCENARIOS / "reach_and_hold.toml")
    provisional = _cascade_plan(tmp_path / "first.csv", np.zeros(9), [0.0, 0.0, 0.7])
    cascade = tip_cascade_block(scenario, "hold", {"plan": str(provisional)}, STEP).controller.cascade
    x0 = cascade.x0
    tip0 = np.asarray(cascade.tip_position(x0[:9])).ravel()
    block = tip_cascade_block(scenario, "hold", {"plan": str(_cascade_plan(tmp_path / "plan.csv", x0[:9], tip0))},
                              STEP)
    path = block_fmu(block, block.input_units, ["1"] * 9, 0.0, sample=STEP)
    assert validate_fmu(str(path)) == []
    slave, references, _ = _slave(path)
    block.initialize(0.0, 1.0)
    scale = np.concatenate([np.full(9, 3e-4), np.full(9, 2e-3), np.full(9, 3e3), np.full(9, 0.03)])
    noise = np.random.default_rng(1).normal(size=(600, x0.size)) * scale
    saturated = 0
    for k, u in enumerate(x0 + noise):
        block.u[:] = u
        block.update_outputs(k * STEP)
        slave.setReal([references[n] for n in block.inputs], list(u))
        assert np.allclose(slave.getReal([references[n] for n in block.outputs]), block.y,
                           rtol=0.0, atol=1e-12), k
        saturated += int(np.sum(np.abs(block.y) == 1.0))
        block.step(k * STEP, STEP)
        slave.doStep(k * STEP, STEP)
    integral = block.controller.cascade.integral
    assert np.max(np.abs(integral)) > 1e-6 and 0 < saturated < 600 * 9
    assert np.allclose(slave.getReal([references[f"integral[{i}]"] for i in (1, 2, 3)]), integral,
                       rtol=1e-12, atol=1e-18)


def test_a_discrete_block_fmu_refuses_another_step_size_and_model_exchange():
    block = _discrete_blocks()[0]
    path = block_fmu(block, ["1", "1"], ["1"], 0.0, sample=STEP)
    slave, _, description = _slave(path)
    slave.doStep(0.0, STEP)
    with pytest.raises(FMICallException):
        slave.doStep(STEP, 2 * STEP)
    model = FMU2Model(guid=description.guid, unzipDirectory=extract(str(path)),
                      modelIdentifier=description.coSimulation.modelIdentifier, instanceName="me")
    with pytest.raises(Exception, match="[Ii]nstantiate"):   # fmi2Instantiate returns NULL
        model.instantiate()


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


def _relative_errors(result, ours, names):
    """Largest difference over the run of each signal, relative to its largest magnitude."""
    errors = {}
    for name in names:
        reference = ours[name].to_numpy()[1:]
        errors[name] = np.max(np.abs(result[name] - reference)) / np.max(np.abs(reference))
    return errors


FEEDTHROUGH = ["drawn.y", "valve7.m_flow_chamber", "valve7.m_flow_supply"]
"""Outputs of units with direct feedthrough (the flow sum, a valve's flows): computed from
the inputs the unit stepped with, in `pamarm run` Jacobi and in the importers alike."""


@pytest.mark.parametrize("importer", IMPORTERS)
def test_importers_run_three_section_motions_as_pamarm_runs_jacobi(motions, importer):
    """The block FMUs (the command table, the supply's flow sum) step in parallel with the
    others, as the Jacobi master steps the Python blocks: the same numbers to 1e-9 of each
    signal's largest magnitude over the run, the table's breakpoints included, the supply's
    delivered mass (the integral of the flow sum) too. libcosim reports every output as it
    transfers it, so the feedthrough outputs agree as well; ecos reports an FMU's outputs
    after it has handed the FMU the inputs of the next step (test below)."""
    archive, ours, step = motions
    names = SIGNALS + ["supply.m_delivered"] + (FEEDTHROUGH if importer == "libcosimpy" else [])
    result = run_ssp(importer, archive, STOP, step, names, SSP_PARAMETER_SET)
    assert np.allclose(result["time"], ours["time"].to_numpy()[1:], atol=1e-9)
    assert ours["chamber7.p"].iloc[-1] > 2e5 and abs(ours["arm.qd[7]"]).max() > 1e-3   # it moves
    assert ours["drawn.y"].max() > 1e-3
    errors = _relative_errors(result, ours, names)
    assert max(errors.values()) <= 1e-9, errors


def test_ecos_reports_a_feedthrough_output_for_the_inputs_it_has_just_set(motions):
    """ecos reads an FMU's outputs after the step's transfers have set its inputs for the
    next step, so the flow sum it reports at t + h is the sum of the valves' flows of t + h
    (those `pamarm run` publishes at t + h), while the sum that reaches the supply (and the
    sum `pamarm run` records) is that of the flows of t: the supply's delivered mass agrees
    to 1e-9 (test above) although drawn.y as reported does not (it leads by a step)."""
    archive, ours, step = motions
    result = run_ssp("ecospy", archive, STOP, step, ["drawn.y"], SSP_PARAMETER_SET)
    flows = sum(ours[f"valve{k}.m_flow_supply"].to_numpy()[1:] for k in range(1, 10))
    assert np.max(np.abs(result["drawn.y"] - flows)) <= 1e-9 * np.max(np.abs(flows))
    assert np.max(np.abs(result["drawn.y"] - ours["drawn.y"].to_numpy()[1:])) > 1e-3 * np.max(flows)


PLAYBACK_STOP = 0.5
PLAYBACK_SIGNALS = ["chamber1.p", "chamber3.p", "valve1.spool_position", "arm.q[1]",
                    "arm.tip_position[1]", "supply.m_delivered"]

DEADBAND = load_preset("small_contractile_1cm").deadband_pressure
"""Dead band of the arm's PAMs (Pa): below it a PAM's pressure gives no force."""


def _playback_table(folder):
    """Set points for section_setpoint_playback whose PAM 1 bends the section within
    PLAYBACK_STOP: held at the dead band for 0.2 s (its chamber fills to it), then ramped by
    0.7 s to the inverse-statics pressure of the 30 deg bend of data/section_setpoints.csv
    (which ramps from 0 and stays inside the dead band until after PLAYBACK_STOP)."""
    target = inverse_statics(ArmBuild(n_sections=1, damping=20.0).model(),   # the scenario's arm
                             theta=math.radians(30.0), phi=0.0, payload=0.0)
    pressures = np.asarray(target.pressures, dtype=float)
    start = np.minimum(pressures, DEADBAND)
    path = folder / "setpoints.csv"
    path.write_text("time,pam[1].p_set,pam[2].p_set,pam[3].p_set\n" + "".join(
        f"{t},{','.join(f'{p:.6f}' for p in row)}\n"
        for t, row in ((0.0, start), (0.2, start), (0.7, pressures), (1.5, pressures))))
    return path


@pytest.fixture(scope="module")
def playback(tmp_path_factory):
    """section_setpoint_playback (Jacobi, PLAYBACK_STOP s), its set points above the dead
    band: its SSP (the set-point table, the pressure PIDs and the flow sum as block FMUs)
    and its `pamarm run` frame."""
    folder = tmp_path_factory.mktemp("playback")
    table = _playback_table(folder)
    scenario = load_scenario(SCENARIOS / "section_setpoint_playback.toml").override(
        {"master.stop_time": PLAYBACK_STOP, "master.algorithm": "jacobi", "master.output_interval": "1ms",
         "blocks.setpoints.file": str(table)})
    archive = export_ssp(scenario, fmu_paths(scenario), folder / "playback.ssp", warn=lambda m: None)
    frame = run_scenario(scenario, folder / "run", plots=False, echo=lambda line: None)[0][1].frame
    return archive, frame, scenario.master["step"]


@pytest.mark.parametrize("importer", IMPORTERS)
def test_importers_run_the_pressure_pids_as_pamarm_runs_jacobi(playback, importer):
    """The discrete pressure PIDs as a Co-Simulation FMU (one update per doStep) between the
    chambers and the valves: to 1e-9 of each signal's largest magnitude, the PID commands too
    where the importer reports them as transferred (libcosim)."""
    archive, ours, step = playback
    names = PLAYBACK_SIGNALS + (["pid.u[1]", "pid.u[3]"] if importer == "libcosimpy" else [])
    result = run_ssp(importer, archive, PLAYBACK_STOP, step, names, SSP_PARAMETER_SET)
    assert np.ptp(ours["pid.u[1]"]) > 0.01 and np.ptp(ours["chamber1.p"]) > 1e3   # it acts
    errors = _relative_errors(result, ours, names)
    assert max(errors.values()) <= 1e-9, errors


def _bindings(archive) -> dict:
    """{component: {variable: value}} of the real parameter bindings in an SSP's SSD."""
    import xml.etree.ElementTree as ET

    with zipfile.ZipFile(archive) as opened:
        root = ET.fromstring(opened.read("SystemStructure.ssd"))
    bound = {}
    for component in root.iter("{http://ssp-standard.org/SSP1/SystemStructureDescription}Component"):
        for parameter in component.iter("{http://ssp-standard.org/SSP1/SystemStructureParameterValues}Parameter"):
            value = next(iter(parameter)).get("value")
            bound.setdefault(component.get("name"), {})[parameter.get("name")] = float(value)
    return bound


def test_an_arms_hanging_start_is_exported_and_ecos_starts_there(tmp_path):
    """section_setpoint_playback with its arm's start_at = "hanging": the SSP binds every
    chamber's `pressure` to the floor (187.8 kPa gauge) and the arm's q[k] to the hanging
    pose, and ecos runs it as `pamarm run` Jacobi does, still at rest while the table holds
    the floor. (libcosim ignores these bindings: its SSP loader sets parameters and inputs
    only, and these are states; docs/cosim.md.)"""
    from pamarm.scenarios.plant import start_values

    scenario = load_scenario(SCENARIOS / "section_setpoint_playback.toml").override(
        {"components.arm.start_at": "hanging", "master.stop_time": 0.05, "master.algorithm": "jacobi",
         "master.output_interval": "1ms"})
    starts = start_values(scenario)
    archive = export_ssp(scenario, fmu_paths(scenario), tmp_path / "hanging.ssp", warn=lambda m: None)
    bound = _bindings(archive)
    for k in (1, 2, 3):
        assert bound[f"chamber{k}"]["pressure"] == pytest.approx(101325.0 + 187.8e3, abs=1e-6)
        assert bound["arm"][f"q[{k}]"] == pytest.approx(starts["arm"][f"q[{k}]"], rel=1e-12)
    names = ["chamber1.p", "chamber3.p", "arm.q[1]", "arm.tip_position[3]"]
    ours = run_scenario(scenario, tmp_path / "run", plots=False, echo=lambda line: None)[0][1].frame
    result = run_ssp("ecospy", archive, 0.05, scenario.master["step"], names, SSP_PARAMETER_SET)
    assert result["chamber1.p"][0] == pytest.approx(101325.0 + 187.8e3, abs=1.0)
    assert np.ptp(result["arm.tip_position[3]"]) < 1e-6                  # at rest
    errors = _relative_errors(result, ours, names)
    assert max(errors.values()) <= 1e-9, errors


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


@pytest.mark.slow
def test_reach_target_exports_the_plans_start(reach):
    """`pamarm ssp` binds the arm's q[k] and the chambers' pressures where the plan starts
    (the hanging arm), as `pamarm run` starts them (optimal.start_at_plan), not at q = 0."""
    plan = pd.read_csv(reach / "reach_target_optimal.csv", comment="#")
    bound = _bindings(reach / "reach_target.ssp")
    for k in range(1, 10):
        assert bound["arm"][f"q[{k}]"] == pytest.approx(plan[f"q[{k}]"][0], rel=1e-8, abs=1e-15)
        assert bound[f"chamber{k}"]["pressure"] == pytest.approx(
            P_ATM + plan[f"pam[{k}].p_gauge"][0], rel=0, abs=1e-3)
    assert max(abs(bound["arm"][f"q[{k}]"]) for k in range(1, 10)) > 1e-5      # not q = 0


REACH_SIGNALS = ["chamber1.p", "valve1.spool_position", "arm.q[1]", "arm.tip_position[1]"]


@pytest.mark.slow
@pytest.mark.parametrize("importer", IMPORTERS)
def test_reach_target_in_the_importers_equals_pamarm_jacobi(reach, importer):
    """The pressure loop is a discrete-time law (its reference model advanced once per step)
    from the FMUs' outputs to the valves' commands, a feedthrough FMU between them: the
    importers and `pamarm run` Jacobi compute its command at t + h from the measurements of t
    alike, so the exported reach_target is `pamarm run` Jacobi to 1e-9 over 0.5 s (the loop's
    commands too, as libcosim reports them)."""
    scenario = load_scenario(SCENARIOS / "reach_target.toml").override({
        "blocks.setpoints.file": str(reach / "reach_target_optimal.csv"), "master.stop_time": 0.5,
        "master.algorithm": "jacobi", "master.input_derivatives": False, "master.output_interval": "1ms",
        "outputs.signals": ["*"]})
    archive = export_ssp(scenario, fmu_paths(scenario), reach / f"jacobi-{importer}.ssp",
                         warn=lambda m: None)
    ours = run_scenario(scenario, reach / f"run-{importer}", plots=False, echo=lambda line: None)[0][1].frame
    names = REACH_SIGNALS + (["loop.u[1]"] if importer == "libcosimpy" else [])
    result = run_ssp(importer, archive, 0.5, scenario.master["step"], names, SSP_PARAMETER_SET)
    assert np.abs(ours["valve1.spool_position"]).max() > 0.05   # the loop drives the valves
    errors = _relative_errors(result, ours, names)
    assert max(errors.values()) <= 1e-9, errors


HOLD_SIGNALS = ["chamber1.p", "chamber5.p", "valve5.spool_position", "arm.q[5]", "arm.tip_position[1]",
                "arm.tip_position[3]"]


@pytest.fixture(scope="module")
def hold(tmp_path_factory):
    """reach_and_hold exported by `pamarm ssp` (its OCP solved first), then as a Jacobi run of
    0.5 s from the plan written beside the archive: (archive, `pamarm run` frame, step)."""
    folder = tmp_path_factory.mktemp("hold")
    result = _pamarm_ssp(SCENARIOS / "reach_and_hold.toml", folder / "reach_and_hold.ssp")
    assert result.returncode == 0, result.stderr
    scenario = load_scenario(SCENARIOS / "reach_and_hold.toml").override({
        "blocks.hold.plan": str(folder / "reach_and_hold_optimal.csv"), "master.stop_time": 0.5,
        "master.algorithm": "jacobi", "master.output_interval": "1ms", "outputs.signals": ["*"]})
    archive = export_ssp(scenario, fmu_paths(scenario), folder / "jacobi.ssp", warn=lambda m: None)
    ours = run_scenario(scenario, folder / "run", plots=False, echo=lambda line: None)[0][1].frame
    return archive, ours, scenario.master["step"]


@pytest.mark.slow
@pytest.mark.parametrize("importer", IMPORTERS)
def test_reach_and_hold_in_the_importers_equals_pamarm_jacobi(hold, importer):
    """The tip cascade as a discrete-time FMU (its plan, the optimal reach solved first by
    `pamarm ssp`): reach_and_hold runs in the importers as `pamarm run` Jacobi runs it, to
    1e-9 over 0.5 s (the cascade's commands too, as libcosim reports them)."""
    archive, ours, step = hold
    names = HOLD_SIGNALS + (["hold.u[1]", "hold.u[5]"] if importer == "libcosimpy" else [])
    result = run_ssp(importer, archive, 0.5, step, names, SSP_PARAMETER_SET)
    assert np.abs(ours["valve5.spool_position"]).max() > 0.05   # the cascade drives the valves
    errors = _relative_errors(result, ours, names)
    assert max(errors.values()) <= 1e-9, errors
