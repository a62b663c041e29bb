"""The coupled arm system (supply, valves, chambers, one-section arm FMUs) against the lead's
monolithic CasADi integration (pamarm.plant.ActuatedArm), master algorithms on it, and
failures of FMUs inside a scenario run (NaN input, partial results marked incomplete).
"""

from pathlib import Path

import numpy as np
import pytest

from pamarm.arm.build import ArmBuild
from pamarm.cosim import CosimError, FmuSlave, Master, System
from pamarm.cosim.element import Element
from pamarm.cosim.recorder import read_results
from pamarm.scenarios.runner import build_system, fmu_paths, master_for, run_scenario
from pamarm.fmu import build_fmu
from pamarm.plant import ActuatedArm
from pamarm.scenarios.spec import load_scenario
from pamarm.units import P_ATM

SCENARIOS = Path(__file__).resolve().parents[1] / "scenarios"
HORIZON = 0.4
"""PAM 1 fills from 0.2 s for FILL and holds: pressure rise, bending, settling."""
FILL = 0.03
"""PAM 1's first fill (s). The scenario's 15 ms from vented chambers bent the section 20 mm
without a dead band; with the PAMs' 186.8 kPa dead band it bends it 6 mm, and from chambers
at the dead band (pre-charged, as ActuatedArm.hanging_state) 17 mm: 30 ms from there bend
it 21 mm (PAM 1 at 370 kPa gauge)."""


def _single_section_loads(floor):
    """single_section_loads' first variant with its chambers pre-charged to the gauge
    pressures `floor` (n,) and PAM 1's first fill lasting FILL."""
    _, scenario = load_scenario(SCENARIOS / "single_section_loads.toml").variants()[0]
    times = list(scenario.data["blocks"]["commands"]["times"])
    assert times[1:3] == [0.2, 0.215]   # the first fill of PAM 1
    times[2] = times[1] + FILL
    return scenario.override({"blocks.commands.times": times,
                              **{f"components.chamber{k + 1}.start": {"pressure": float(P_ATM + p)}
                                 for k, p in enumerate(floor)}})


@pytest.fixture(scope="module")
def reference():
    scenario = load_scenario(SCENARIOS / "single_section_loads.toml")
    arm = next(c for c in scenario.components if c.name == "arm")
    plant = ActuatedArm.from_build(ArmBuild(n_sections=1, damping=arm.build["damping"]),
                                   supply_pressure=653.325e3)
    # at rest straight, the chambers at the PAMs' dead band (ActuatedArm.pressure_floor)
    x0 = np.concatenate([np.zeros(6), P_ATM + plant.pressure_floor, np.zeros(3)])
    return plant, x0


def coupled_errors(reference, algorithm, step):
    """max |q - q_ref| / max |q_ref| and max |p - p_ref| / max (p_ref - P_ATM) of single_section_loads."""
    plant, x0 = reference
    scenario = _single_section_loads(plant.pressure_floor)
    scenario.master.update(step=step, algorithm=algorithm, output_interval=None)
    system = build_system(scenario, fmu_paths(scenario))
    frame = master_for(scenario, system).run(HORIZON, signals=["commands.y*", "arm.q[*", "chamber*.p"]).frame
    commands = frame[[f"commands.y{k}" for k in (1, 2, 3)]].to_numpy()[:-1]
    states = plant.simulate(x0, commands, step)
    q = frame[[f"arm.q[{k}]" for k in (1, 2, 3)]].to_numpy()
    p = frame[[f"chamber{k}.p" for k in (1, 2, 3)]].to_numpy()
    assert np.max(states[:, 6]) > x0[6] + 1e5 and np.max(np.abs(states[:, :3])) > 0.02  # it did move
    return (np.max(np.abs(q - states[:, :3])) / np.max(np.abs(states[:, :3])),
            np.max(np.abs(p - states[:, 6:9])) / np.max(states[:, 6:9] - P_ATM))


def test_coupled_arm_agrees_with_the_monolithic_actuated_arm_and_gauss_seidel_beats_jacobi(reference):
    steps = (1e-3, 5e-4)
    seidel = np.array([coupled_errors(reference, "gauss-seidel", h) for h in steps])
    jacobi = np.array([coupled_errors(reference, "jacobi", h) for h in steps])
    # stated tolerance (relative max errors): q <= 30 h/s, p <= 60 h/s (measured 15-25 h/s,
    # 19-26 h/s; 8-14 h/s and 49 h/s without the dead band, from vented chambers and a 15 ms fill)
    assert np.all(seidel <= np.array(steps)[:, None] * [30.0, 60.0])
    assert np.all(seidel[1] < 0.7 * seidel[0])  # shrinks with the step
    assert np.all(seidel[:, 0] <= jacobi[:, 0])  # the arm's motion: Gauss-Seidel at least as accurate
    assert np.all(seidel[:, 1] <= 1.1 * jacobi[:, 1])  # pressures: about equal (valve-chamber coupling)


class NanAfter(Element):
    """A valve command that becomes NaN from `time` on (a broken controller)."""

    def __init__(self, name, time):
        super().__init__(name, outputs=["y"], output_units=["1"])
        self.time = time

    def update_outputs(self, time):
        self.y[0] = np.nan if time >= self.time - 1e-12 else 0.5


def test_nan_input_names_the_fmu_the_call_the_variable_and_the_time():
    system = System()
    system.add(FmuSlave("valve", build_fmu("proportional_valve", fmi_version=2)))
    system.add(NanAfter("cmd", 0.05))
    system.connect("cmd.y", "valve.u")
    with pytest.raises(CosimError, match=r"unit 'valve': fmi2SetReal\(u=nan\) failed at "
                                         r"t=0\.05 s: status Error: valve: u=nan is not a finite number") as caught:
        Master(system, 1e-3).run(0.1)
    frame = caught.value.result.frame
    assert frame.attrs["complete"] is False and "t=0.05" in frame.attrs["error"]
    # the last consistent communication point before the NaN is kept
    assert frame["time"].iloc[-1] == pytest.approx(0.049) and frame["valve.spool_position"].iloc[-1] > 0.4


def test_failing_scenario_run_writes_the_results_up_to_the_failure_marked_incomplete(tmp_path):
    text = (SCENARIOS / "valve_step.toml").read_text()
    text = text.replace('order = ["cmd", "supply", "chamber", "valve"]',
                        'order = ["cmd", "length", "supply", "chamber", "valve"]')
    text += ('\n[blocks.length]\ntype = "ramp"\nstart_time = "0.2s"\nduration = "0.1s"\n'
             'initial = "27cm"\nfinal = "-1cm"\nunit = "m"\n\n'
             '[[connections]]\nfrom = "length.y"\nto = "chamber.L"\n')
    path = tmp_path / "broken.toml"
    path.write_text(text)
    lines = []
    with pytest.raises(CosimError, match=r"unit 'chamber': .* failed at t=0\.2\d* s") as caught:
        run_scenario(load_scenario(path), tmp_path / "out", plots=False, echo=lines.append)
    assert "incomplete" in lines[-1]
    for suffix in ("csv", "parquet"):
        frame = read_results(tmp_path / "out" / f"result.{suffix}")
        assert frame.attrs["complete"] is False and "chamber" in frame.attrs["error"]
        assert 0.2 <= frame["time"].iloc[-1] <= caught.value.time + 1e-9
        assert frame["chamber.p_gauge"].max() > 3e5  # the filling before the failure is kept


def test_input_derivatives_into_the_arm_bring_the_three_section_cosimulation_closer_to_the_monolithic_arm():
    """three_section_motions over 3 s (PAM 7 fills from 0.5 s, PAM 4 from 1.5 s, PAM 1 from
    2.5 s) at 1 ms against ActuatedArm integrated with the same valve commands: with the chamber
    pressures handed to the arm FMU with their slopes (fmi2SetRealInputDerivatives) the PAM
    lengths and pressures follow the monolithic system more closely. Largest errors, relative:
    lengths 9.7e-3 -> 8.6e-3, pressures 1.8e-2 -> 1.6e-2, both at the fills' starts, where
    the valve opening dominates; RMS over the run: lengths 1.5e-3 -> 7.7e-4, pressures 6.0e-3
    -> 7.6e-4. Without the PAMs' dead band the held pressures of the vented PAMs, pumped
    +-10 kPa by the motion, pulled the lengths off between the fills (largest 7.9e-2 -> 8.8e-3);
    below the dead band they give no force."""
    horizon = 3.0
    scenario = load_scenario(SCENARIOS / "three_section_motions.toml")
    description = next(c for c in scenario.components if c.name == "arm").build
    plant = ActuatedArm.from_build(ArmBuild(n_sections=3, damping=description["damping"]),
                                   supply_pressure=653.325e3)
    errors, rms, reference = {}, {}, None
    for derivatives in (False, ["arm"]):
        _, variant = scenario.override({"master.input_derivatives": derivatives}).variants()[0]
        variant.master.update(output_interval=None)
        frame = master_for(variant, build_system(variant, fmu_paths(variant))).run(
            horizon, signals=["commands.y*", "arm.q[*", "chamber*.p"]).frame
        if reference is None:
            commands = frame[[f"commands.y{k}" for k in range(1, 10)]].to_numpy()[:-1]
            x0 = np.concatenate([np.zeros(18), np.full(9, P_ATM), np.zeros(9)])
            reference = plant.simulate(x0, commands, variant.master["step"])
        q = frame[[f"arm.q[{k}]" for k in range(1, 10)]].to_numpy()
        p = frame[[f"chamber{k}.p" for k in range(1, 10)]].to_numpy()
        scale = np.max(np.abs(reference[:, :9])), np.max(reference[:, 18:27] - P_ATM)
        deviations = np.abs(q - reference[:, :9]), np.abs(p - reference[:, 18:27])
        errors[bool(derivatives)] = tuple(np.max(d) / s for d, s in zip(deviations, scale))
        rms[bool(derivatives)] = tuple(np.sqrt(np.mean(d ** 2)) / s for d, s in zip(deviations, scale))
    assert np.max(np.abs(reference[:, :9])) > 0.01  # the arm moved
    assert errors[True][0] < 0.95 * errors[False][0]
    assert errors[True][1] < errors[False][1]
    assert rms[True][0] < 0.6 * rms[False][0] and rms[True][1] < 0.2 * rms[False][1]
    assert errors[True][0] < 0.01 and errors[True][1] < 0.02
