"""PAMArm examples simulated through pymoca agree with the same systems built from the FMUs.

Single-FMU examples (SectionBending: the arm_section FMU) are integrated by fmpy and agree
to the solver tolerance. Examples coupling several FMUs (PAMIsometric: supply, valve,
chamber and PAM actuator; SectionArmThroughValves: arm section, three valves and
chambers, supply) run on the orchestrator with Gauss-Seidel coupling, which is first
order in the communication step h: the tests check that the difference to the pymoca
trajectory is small and shrinks in proportion to h (so it is coupling error, not a
different model). The three-section arm (too slow to simulate through pymoca in a test)
is compared with the arm FMU's compiled derivatives at random states.
"""

import ctypes

import fmpy
from fmpy.fmi2 import FMU2Model
import numpy as np
import pytest

from pamarm.cosim import Constant, FmuSlave, Master, System
from pamarm.fmu import build_fmu
from pamarm.modelica import generate, translate
from pamarm.pam.presets import load_preset
from pamarm.units import P_ATM

PRESET = "small_contractile_1cm"
COARSE, FINE = 1e-3, 2.5e-4
"""Communication steps (s) of the coupled runs; FINE = COARSE / 4."""


@pytest.fixture(scope="module")
def fmus():
    """FMI 2 FMUs of the components the examples are made of (cached builds)."""
    return {"supply": build_fmu("regulated_supply", fmi_version=2),
            "valve": build_fmu("proportional_valve", fmi_version=2),
            "chamber": build_fmu("pam_chamber", fmi_version=2, preset=PRESET),
            "pam": build_fmu("pam_actuator", fmi_version=2, preset=PRESET, model="force_balance"),
            "section": build_fmu("arm_section", fmi_version=2, damping=0.0)}


def _error(frame, signal, times, reference):
    """Largest |FMU - pymoca| over the grid, relative to the range of the pymoca signal."""
    values = np.interp(times, frame["time"], frame[signal])
    return float(np.max(np.abs(values - reference)) / (np.ptp(reference) + 1e-300))


def _pam_isometric_system(fmus, hold_length):
    system = System("pam_isometric")
    system.add(Constant("command", {"u": 1.0}, units={"u": "1"}))
    system.add(FmuSlave("supply", fmus["supply"]))
    system.add(FmuSlave("chamber", fmus["chamber"], start_values={"L": hold_length, "L_dot": 0.0}))
    system.add(FmuSlave("valve", fmus["valve"]))
    system.add(FmuSlave("pam", fmus["pam"], start_values={"L": hold_length}))
    system.connect("command.u", "valve.u")
    system.connect("supply.p", "valve.p_supply")
    system.connect("chamber.p", "valve.p_chamber")
    system.connect("valve.m_flow_chamber", "chamber.m_flow")
    system.connect("valve.m_flow_supply", "supply.m_flow", loop_breaker=True)
    system.connect("chamber.p", "pam.p")
    return system


def test_pam_isometric_fmus_converge_to_pymoca(fmus):
    model = translate("PAMArm.Examples.PAMIsometric")
    times = np.linspace(0.0, 0.3, 301)
    states = model.simulate(times)
    pressure = states[:, model.states.index("chamber.pressure")]
    variables = np.array(model.variables_fn.map(len(times))(
        states.T, np.zeros((0, len(times))), model.parameter_values)).T
    tension = variables[:, model.variable_names.index("pam.F")]
    hold = model.parameter_values[model.parameters.index("L_hold")]
    assert hold == pytest.approx(0.95 * load_preset(PRESET).rest_length)
    errors = {}
    for h in (COARSE, FINE):
        frame = Master(_pam_isometric_system(fmus, hold), h, "gauss-seidel",
                       order=["command", "supply", "chamber", "valve", "pam"]).run(0.3).frame
        errors[h] = (_error(frame, "chamber.p", times, pressure),
                     _error(frame, "pam.F", times, tension))
    print("PAMIsometric, FMUs vs pymoca (p, F):", errors)
    assert max(errors[FINE]) < 5e-3
    assert all(coarse > 3.0 * fine for coarse, fine in zip(errors[COARSE], errors[FINE]))
    assert pressure[-1] > P_ATM + 0.5e6


@pytest.mark.parametrize("fmi_type, tolerance", [("ModelExchange", 1e-6), ("CoSimulation", 1e-5)])
def test_section_bending_arm_fmu_equals_pymoca(fmus, fmi_type, tolerance):
    model = translate("PAMArm.Examples.SectionBending")
    times = np.linspace(0.0, 0.2, 41)
    states = model.simulate(times)
    value = dict(zip(model.parameters, model.parameter_values))
    result = fmpy.simulate_fmu(
        str(fmus["section"]), fmi_type=fmi_type, stop_time=0.2, output_interval=0.005,
        relative_tolerance=1e-10,
        start_values={"p[1]": P_ATM + value["P_active"], "p[2]": P_ATM, "p[3]": P_ATM,
                      "payload_mass": value["load"]},
        output=[f"{name}[{k}]" for name in ("q", "qd") for k in (1, 2, 3)])
    worst = 0.0
    for name in ("q", "qd"):
        for k in (1, 2, 3):
            reference = states[:, model.states.index(f"section.{name}{k}")]
            values = np.interp(times, result["time"], result[f"{name}[{k}]"])
            worst = max(worst, float(np.max(np.abs(values - reference)) / np.ptp(reference)))
    print(f"SectionBending, arm_section FMU ({fmi_type}) vs pymoca: {worst:.1e}")
    assert worst < tolerance


def _valves_system(fmus):
    """SectionArmThroughValves from FMUs: arm section, a valve and a chamber per PAM, supply."""
    system = System("section_arm_through_valves")
    system.add(Constant("command", {f"u{k}": generate.example_command(k - 1) for k in (1, 2, 3)},
                        units={f"u{k}": "1" for k in (1, 2, 3)}))
    system.add(FmuSlave("supply", fmus["supply"], start_values={"p_set": generate.EXAMPLE_SUPPLY}))
    system.add(FmuSlave("arm", fmus["section"],
                        start_values={"payload_mass": generate.EXAMPLE_LOAD,
                                      **{f"p[{k}]": P_ATM for k in (1, 2, 3)}},
                        observe=[f"{name}[{k}]" for name in ("q", "qd") for k in (1, 2, 3)]))
    rest = load_preset(PRESET).rest_length
    for k in (1, 2, 3):
        system.add(FmuSlave(f"chamber{k}", fmus["chamber"], start_values={"L": rest, "L_dot": 0.0}))
        system.add(FmuSlave(f"valve{k}", fmus["valve"]))
        system.connect(f"command.u{k}", f"valve{k}.u")
        system.connect("supply.p", f"valve{k}.p_supply")
        system.connect(f"chamber{k}.p", f"valve{k}.p_chamber")
        system.connect(f"valve{k}.m_flow_chamber", f"chamber{k}.m_flow")
        system.connect(f"chamber{k}.p", f"arm.p[{k}]")
        system.connect(f"arm.L[{k}]", f"chamber{k}.L")
        system.connect(f"arm.qd[{k}]", f"chamber{k}.L_dot")
    return system


def test_section_arm_through_valves_fmus_converge_to_pymoca(fmus):
    model = translate("PAMArm.Examples.SectionArmThroughValves")
    times = np.linspace(0.0, generate.EXAMPLE_STOP_TIME, 301)
    states = model.simulate(times)
    signals = {**{f"arm.{n}[{k}]": f"arm.{n}{k}" for n in ("q", "qd") for k in (1, 2, 3)},
               **{f"chamber{k}.p": f"chamber{k}.pressure" for k in (1, 2, 3)}}
    errors = {}
    for h in (COARSE, FINE):
        frame = Master(_valves_system(fmus), h, "gauss-seidel",
                       order=["command", "supply", "chamber*", "valve*", "arm"]).run(
                           generate.EXAMPLE_STOP_TIME).frame
        errors[h] = {s: _error(frame, s, times, states[:, model.states.index(m)])
                     for s, m in signals.items()}
    print("SectionArmThroughValves, FMUs vs pymoca:",
          {h: f"{max(e.values()):.1e}" for h, e in errors.items()})
    # measured 1.1e-1 at COARSE, 2.4e-2 at FINE (arm.qd[3]): PAM 3, vented, inside its dead
    # band, swings less (qd[3] over 1.66 m/s; 2.47 m/s without the dead band, where FINE gave
    # 1.9e-2 of it), its absolute error smaller (0.040 m/s, 0.047 without)
    assert max(errors[FINE].values()) < 2.5e-2
    assert all(errors[COARSE][s] > 3.0 * errors[FINE][s] for s in signals)


def _arm_fmu_derivatives(path, samples):
    """der([q; qd]) of the arm FMU (Model Exchange) at each (q, qd, absolute p, payload)."""
    description = fmpy.read_model_description(str(path))
    reference = {v.name: v.valueReference for v in description.modelVariables}
    n_x = description.numberOfContinuousStates
    fmu = FMU2Model(guid=description.guid, unzipDirectory=fmpy.extract(str(path)),
                    modelIdentifier=description.modelExchange.modelIdentifier, instanceName="arm")
    fmu.instantiate()
    fmu.setupExperiment(startTime=0.0)
    fmu.enterInitializationMode()
    fmu.exitInitializationMode()
    fmu.enterContinuousTimeMode()
    n = n_x // 2
    inputs = [reference[f"p[{k + 1}]"] for k in range(n)] + [reference["payload_mass"]]
    derivatives = []
    for x, pressures, payload in samples:
        fmu.setReal(inputs, [*pressures, payload])
        fmu.setContinuousStates((ctypes.c_double * n_x)(*x), n_x)
        rates = (ctypes.c_double * n_x)()
        fmu.getDerivatives(rates, n_x)
        derivatives.append(np.array(rates))
    fmu.terminate()
    fmu.freeInstance()
    return np.array(derivatives)


def test_three_section_arm_equals_arm_fmu():
    model = translate("PAMArm.Components.ThreeSectionArm")
    n = 9
    rng = np.random.default_rng(11)
    samples = [(np.concatenate([rng.uniform(-0.025, 0.01, n), rng.uniform(-0.2, 0.2, n)]),
                P_ATM + rng.uniform(0.0, 5e5, n), rng.uniform(0.0, 0.3)) for _ in range(20)]
    fmu = _arm_fmu_derivatives(build_fmu("arm", fmi_version=2, damping=0.0), samples)
    order = [model.states.index(f"arm.{name}{k + 1}") for name in ("q", "qd") for k in range(n)]
    worst = {"q'": 0.0, "q''": 0.0}
    for (x, pressures, payload), expected in zip(samples, fmu):
        state = np.array(model.start, dtype=float)
        state[order] = x
        inputs = np.zeros(len(model.inputs))
        for k in range(n):
            inputs[model.inputs.index(f"P{k + 1}")] = pressures[k] - P_ATM
        inputs[model.inputs.index("payload")] = payload
        rates = np.array(model.derivatives(state, inputs, model.parameter_values)).ravel()[order]
        residual = np.abs(rates - expected) / (np.abs(expected) + 1e-12 * np.abs(expected).max())
        worst["q'"] = max(worst["q'"], residual[:n].max())
        worst["q''"] = max(worst["q''"], residual[n:].max())
    print("ThreeSectionArm, Modelica vs arm FMU:", worst)
    assert worst["q'"] < 1e-12
    assert worst["q''"] < 1e-7  # M^-1 amplifies rounding (as in test_modelica_arm)
