"""FMU slaves on the project's own FMUs (pamarm.fmu.build_fmu, cached): the orchestrator
against fmpy.simulate_fmu on single FMUs (FMI 2 and 3, Co-Simulation and Model Exchange),
unit and name checks, loops of direct feedthrough, the valve_step co-simulation against the
monolithic pneumatic ODE (pamarm.pneumatics.system), and a failing FMU.
"""

from pathlib import Path

import fmpy
import numpy as np
import pytest

from pamarm.cosim import CosimError, FmuSlave, GraphError, Master, Ramp, System, Table
from pamarm.errors import InputError
from pamarm.fmu import build_fmu

SCENARIOS = Path(__file__).resolve().parents[1] / "scenarios"

# A chamber driven by piecewise-constant mass flow and length (steps on communication points).
TIMES = [0.0, 0.02, 0.02, 0.05, 0.05, 0.1]
M_FLOW = [0.0, 0.0, 2e-4, 2e-4, -1e-4, -1e-4]
LENGTH = [0.27, 0.27, 0.26, 0.26, 0.25, 0.25]


@pytest.mark.parametrize("fmi_version", [2, 3])
@pytest.mark.parametrize("fmi_type, tolerance", [("CoSimulation", 1e-12), ("ModelExchange", 1e-7)])
def test_single_fmu_reproduces_fmpy_simulate_fmu(fmi_version, fmi_type, tolerance):
    path = build_fmu("pam_chamber", fmi_version=fmi_version)
    h = 1e-3
    signal = np.array(list(zip(TIMES, M_FLOW, LENGTH)), dtype=[("time", float), ("m_flow", float), ("L", float)])
    expected = fmpy.simulate_fmu(str(path), fmi_type=fmi_type, stop_time=0.1, output_interval=h,
                                 step_size=h if fmi_type == "CoSimulation" else None,
                                 relative_tolerance=1e-8, input=signal, output=["p", "V"])
    system = System()
    system.add(FmuSlave("chamber", path, fmi_type=fmi_type, relative_tolerance=1e-8))
    system.add(Table("signal", TIMES, np.column_stack([M_FLOW, LENGTH]), ["m_flow", "L"], ["kg/s", "m"], "hold"))
    system.connect("signal.m_flow", "chamber.m_flow")
    system.connect("signal.L", "chamber.L")
    frame = Master(system, h).run(0.1).frame
    assert frame["chamber.p"].iloc[-1] > 1.05e5  # the flow steps did change the pressure
    smooth = np.min(np.abs(expected["time"][:, None] - np.array([0.02, 0.05])), axis=1) > 1e-9
    for name in ("p", "V"):  # V follows L directly: compare it away from the input steps
        got = np.interp(expected["time"], frame["time"], frame[f"chamber.{name}"])
        where = smooth if name == "V" else slice(None)
        assert np.max(np.abs(got - expected[name])[where]) <= tolerance * np.max(np.abs(expected[name]))


def test_dimensionless_units_connect_and_other_dimensions_are_refused():
    path = build_fmu("proportional_valve", fmi_version=2)
    for unit, command in (("1", 0.5), (None, 0.5), ("%", 50.0)):
        system = System()
        system.add(FmuSlave("valve", path))
        system.add(Table("cmd", [0.0, 1.0], [command, command], ["y"], unit))
        system.connect("cmd.y", "valve.u")  # valve.u is declared without a unit: dimensionless
        frame = Master(system, 1e-3).run(0.05, signals=["valve.spool_position"]).frame
        assert frame["valve.spool_position"].iloc[-1] == pytest.approx(0.5, rel=1e-3)
    wrong = System()
    wrong.add(FmuSlave("valve", path))
    wrong.add(Table("cmd", [0.0, 1.0], [1.0, 1.0], ["y"], "Pa"))
    wrong.connect("cmd.y", "valve.u")
    with pytest.raises(GraphError, match=r"cmd.y -> valve.u: unit Pa has a different dimension from 1 \(dimensionless\)"):
        wrong.compile()


def test_unknown_start_value_unit_mismatch_and_feedthrough_loop_are_refused():
    path = build_fmu("proportional_valve", fmi_version=2)
    with pytest.raises(InputError, match=r"a.start.tua.*did you mean tau"):
        FmuSlave("a", path, start_values={"tua": 1e-3})
    with pytest.raises(InputError, match=r"a.start.tau"):
        FmuSlave("a", path, start_values={"tau": "5kPa"})
    system = System()
    system.add(FmuSlave("a", path))
    system.add(FmuSlave("b", path))
    system.connect("a.m_flow_chamber", "b.p_chamber")
    with pytest.raises(GraphError, match=r"unit kg/s has a different dimension from Pa"):
        system.compile()
    system = System()
    system.add(FmuSlave("a", path))
    system.add(FmuSlave("b", path))
    system.connect("a.m_flow_chamber", "b.p_chamber", check_units=False)
    system.connect("b.m_flow_chamber", "a.p_chamber", check_units=False)
    with pytest.raises(GraphError, match=r"loop without a loop breaker: a.m_flow_chamber -> b.p_chamber -> b.m_flow_chamber -> a.p_chamber"):
        system.compile()


def _valve_step_errors(algorithm, steps, order):
    from pamarm.scenarios.runner import build_system, fmu_paths, master_for
    from pamarm.pam.presets import load_preset
    from pamarm.pneumatics.chamber import ChamberParameters
    from pamarm.pneumatics.supply import RegulatedSupply
    from pamarm.pneumatics.system import pneumatic_system
    from pamarm.pneumatics.valve import mpye_class_valve
    from pamarm.scenarios.spec import load_scenario

    scenario = load_scenario(SCENARIOS / "valve_step.toml")
    pam = load_preset("small_contractile_1cm")
    monolithic = pneumatic_system(RegulatedSupply(pressure=653.325e3), mpye_class_valve(),
                                  [ChamberParameters(pam=pam)])
    errors = []
    for step in steps:
        scenario.master.update(step=step, stop_time=1.0, algorithm=algorithm, order=order)
        system = build_system(scenario, fmu_paths(scenario))
        frame = master_for(scenario, system).run(1.0, signals=["cmd.y", "chamber.p"]).frame
        t = frame["time"].to_numpy()
        commands = frame["cmd.y"].to_numpy()[:-1]
        u = np.column_stack([commands, np.full_like(commands, pam.rest_length), np.zeros_like(commands)])
        _, y = monolithic.simulate(t, u)
        p = y[:, monolithic.index("chamber[1].p", "output")]
        errors.append(np.max(np.abs(frame["chamber.p"].to_numpy() - p)) / np.max(p))
    return np.array(errors)


def test_valve_step_agrees_with_the_monolithic_pneumatic_ode_to_first_order_in_the_step():
    steps = (2e-3, 1e-3, 5e-4)
    order = ["cmd", "supply", "chamber", "valve"]
    gauss_seidel = _valve_step_errors("gauss-seidel", steps, order)
    jacobi = _valve_step_errors("jacobi", steps, order)
    # stated tolerance: max |p - p_ref| / max p_ref <= 20 h/s (first order; measured ~13 h/s)
    assert np.all(gauss_seidel <= 20.0 * np.array(steps))
    ratios = gauss_seidel[:-1] / gauss_seidel[1:]
    assert np.all((ratios > 1.6) & (ratios < 2.6))
    assert np.all(gauss_seidel <= jacobi)


def test_failing_fmu_names_the_unit_the_call_and_the_time():
    path = build_fmu("pam_chamber", fmi_version=2)
    system = System()
    system.add(FmuSlave("chamber", path))
    system.add(Ramp("length", 0.1, 0.1, 0.27, -1.0, unit="m"))  # a negative PAM length from t = 0.1 s
    system.connect("length.y", "chamber.L")
    with pytest.raises(CosimError, match=r"unit 'chamber': fmi2\w+.* failed at t=0\.1\d* s") as caught:
        Master(system, 1e-3).run(0.5)
    assert caught.value.result.frame.attrs["complete"] is False
