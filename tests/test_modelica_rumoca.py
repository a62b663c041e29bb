"""PAMArm models compiled and simulated by rumoca, a second Modelica compiler, equal the
project's CasADi models and FMUs over their experiments.

rumoca 0.10.2 (pamarm.modelica.rumoca_runner) compiles each example of
modelica/PAMArm/Examples and each model of modelica/PAMArm/Components and integrates it
with its own solver; pymoca and CasADi play no part in the Modelica run. Each run is
compared with two references: the CasADi models of tests/test_modelica_examples.py (the
same systems built from the project's CasADi components, or pamarm.plant.ActuatedArm;
for a component, its CasADi component driven by the same inputs), integrated by CVODES
at rtol 1e-12, and the FMUs (FMI 2 Model Exchange through fmpy's FMU2Model, the FMUs of
an example coupled as one ODE integrated by DOP853 at rtol 1e-12). Each trajectory
(every state and output, one by one) must agree to TRAJECTORY_TOLERANCE of its range
over the experiment; the worst measured is printed. A component has no experiment of its
own: rumoca_runner.experiment_source binds its inputs to functions of time (BINDINGS,
written in the common subset of Modelica and Python) over the FMU's default experiment."""

import ctypes
import dataclasses
import functools
import shutil
from pathlib import Path

import casadi as ca
import fmpy
from fmpy.fmi2 import FMU2Model
import numpy as np
import pytest
from scipy.integrate import solve_ivp

from pamarm.arm.description import default_arm
from pamarm.arm.dynamics import SEED_PHYSICS, ArmModel
from pamarm.components.arm import MAX_PRESSURE
from pamarm.components.pam_actuator import pam_actuator
from pamarm.components.pneumatics import (chamber_component, compressor_supply_component,
                                          proportional_valve_component,
                                          regulated_supply_component)
from pamarm.fmu import build_fmu
from pamarm.modelica import LIBRARY_FOLDER, generate, rumoca_runner
from pamarm.modelica.equivalence import pam_modifiers
from pamarm.pam.presets import load_preset
from pamarm.plant import ActuatedArm
from pamarm.pneumatics.chamber import ChamberParameters
from pamarm.pneumatics.valve import mpye_class_valve
from pamarm.units import P_ATM

from modelica_references import PAM_ISOMETRIC_STATES, pam_isometric_rhs

TRAJECTORY_TOLERANCE = 1e-6
"""Largest |rumoca - reference| of every trajectory, relative to the reference's range."""

REFERENCE_RTOL, REFERENCE_ATOL = 1e-12, 1e-14
"""CVODES tolerances of the references (at 1e-9 the reference itself is off by 2e-7)."""

PRESET = "small_contractile_1cm"
"""The PAM of the library's default models and of the arm."""


def _error(values, reference) -> float:
    """Largest |values - reference| of one trajectory relative to the reference's range
    (to 1e-9 of its magnitude for a signal that stays nearly constant)."""
    values, reference = np.asarray(values, float), np.asarray(reference, float)
    scale = max(np.ptp(reference), 1e-9 * np.max(np.abs(reference)), 1e-300)
    return float(np.max(np.abs(values - reference)) / scale)


def _errors(run, reference: dict) -> dict:
    """Name -> _error of every reference trajectory against the rumoca run's."""
    return {name: _error(run[name], values) for name, values in reference.items()}


def _check(label, run, reference: dict, times):
    assert np.allclose(run.times, times, rtol=0, atol=1e-12), "rumoca's output grid"
    errors = _errors(run, reference)
    worst = max(errors, key=errors.get)
    print(f"{label}: rumoca vs reference, worst {errors[worst]:.1e} ({worst}), "
          f"{len(errors)} trajectories, rumoca integration {run.seconds:.1f} s")
    assert errors[worst] < TRAJECTORY_TOLERANCE, errors
    return errors


def _cvodes(rhs, x0, times):
    """States on the time grid of x' = rhs(x) (CVODES, REFERENCE_RTOL)."""
    x = ca.MX.sym("x", len(x0))
    integrator = ca.integrator("reference", "cvodes", {"x": x, "ode": rhs(x)}, times[0],
                               times[1:], {"abstol": REFERENCE_ATOL, "reltol": REFERENCE_RTOL,
                                           "max_num_steps": 1000000})
    out = np.array(integrator(x0=x0)["xf"]).T.reshape(len(times) - 1, len(x0))
    return np.vstack([np.asarray(x0, dtype=float), out])


def _package_order(folder: str) -> list:
    return (Path(LIBRARY_FOLDER) / "PAMArm" / folder / "package.order").read_text().split()


FMU_RTOL, FMU_ATOL = 1e-12, 1e-14
"""Tolerances of the integration of the FMUs' Model Exchange derivatives (DOP853)."""


@functools.lru_cache(maxsize=None)
def _fmu_path(component: str, **build) -> Path:
    """FMI 2 FMU of a component (pamarm.fmu.build_fmu: cached builds)."""
    return build_fmu(component, fmi_version=2, **build)


class _Fmu:
    """One FMU instance in Model Exchange through fmpy's FMU2Model: start values set
    before initialization, then states, inputs and outputs by name."""

    def __init__(self, path, name, start=None):
        description = fmpy.read_model_description(str(path))
        self.references = {v.name: v.valueReference for v in description.modelVariables}
        self.n = description.numberOfContinuousStates
        self.folder = fmpy.extract(str(path))
        self.fmu = FMU2Model(guid=description.guid, unzipDirectory=self.folder,
                             modelIdentifier=description.modelExchange.modelIdentifier,
                             instanceName=name)
        self.fmu.instantiate()
        self.fmu.setupExperiment(startTime=0.0)
        if start:
            self.set(**start)
        self.fmu.enterInitializationMode()
        self.fmu.exitInitializationMode()
        self.fmu.enterContinuousTimeMode()
        self._x, self._dx = (ctypes.c_double * self.n)(), (ctypes.c_double * self.n)()
        if self.n:
            self.fmu.getContinuousStates(self._x, self.n)
        self.x0 = np.array(self._x)

    def set(self, **values):
        self.fmu.setReal([self.references[k] for k in values], [float(v) for v in values.values()])

    def get(self, *names):
        return self.fmu.getReal([self.references[k] for k in names])

    def set_states(self, t, x):
        self.fmu.setTime(t)
        if self.n:
            self._x[:] = list(x)
            self.fmu.setContinuousStates(self._x, self.n)

    def derivatives(self):
        if self.n:
            self.fmu.getDerivatives(self._dx, self.n)
        return np.array(self._dx)

    def close(self):
        try:
            self.fmu.terminate()
        except fmpy.fmi1.FMICallException:
            pass  # an FMU in the Error state refuses fmi2Terminate; it is freed all the same
        self.fmu.freeInstance()
        shutil.rmtree(self.folder, ignore_errors=True)


def _fmu_run(fmus: dict, couple, times, record: dict) -> dict:
    """The FMUs run as one ODE: their Model Exchange states side by side, couple(t) sets
    every input from the outputs (after the states), integrated by DOP853 at FMU_RTOL.
    Returns record's name -> trajectory on times of the FMU variable (instance, variable)."""
    parts = list(fmus.values())
    cuts = np.cumsum([0] + [f.n for f in parts])

    def rhs(t, x):
        for f, a, b in zip(parts, cuts[:-1], cuts[1:]):
            f.set_states(t, x[a:b])
        couple(t)
        return np.concatenate([f.derivatives() for f in parts])

    try:
        x0 = np.concatenate([f.x0 for f in parts])
        solution = solve_ivp(rhs, (times[0], times[-1]), x0, method="DOP853", t_eval=times,
                             rtol=FMU_RTOL, atol=FMU_ATOL, first_step=1e-7, max_step=1e-3)
        assert solution.status == 0, solution.message
        trajectories = {name: [] for name in record}
        for k, t in enumerate(times):
            rhs(t, solution.y[:, k])
            for name, (instance, variable) in record.items():
                trajectories[name].append(fmus[instance].get(variable)[0])
    finally:
        for f in parts:
            f.close()
    return {name: np.array(values) for name, values in trajectories.items()}


# ---------------------------------------------------------------- examples


def _pam_isometric_reference(times, start):
    """PAMIsometric from the CasADi components (supply, valve, chamber): the same system
    as in tests/test_modelica_examples.py."""
    rhs = pam_isometric_rhs()[0]
    states = _cvodes(rhs, [start[n] for n in PAM_ISOMETRIC_STATES], times)
    return dict(zip(PAM_ISOMETRIC_STATES, states.T))


def _pam_isometric_fmus(times):
    """PAMIsometric from the FMUs regulated_supply, proportional_valve and pam_chamber."""
    hold = 0.95 * load_preset(PRESET).rest_length
    fmus = {"supply": _Fmu(_fmu_path("regulated_supply"), "supply"),
            "valve": _Fmu(_fmu_path("proportional_valve"), "valve"),
            "chamber": _Fmu(_fmu_path("pam_chamber", preset=PRESET), "chamber",
                            {"L": hold, "L_dot": 0.0})}
    supply, valve, chamber = fmus.values()

    def couple(t):
        valve.set(u=1.0, p_supply=supply.get("p")[0], p_chamber=chamber.get("p")[0])
        to_chamber, from_supply = valve.get("m_flow_chamber", "m_flow_supply")
        chamber.set(m_flow=to_chamber)
        supply.set(m_flow=from_supply)

    return _fmu_run(fmus, couple, times, {
        "valve.spool": ("valve", "spool"), "chamber.pressure": ("chamber", "pressure"),
        "chamber.gained_mass": ("chamber", "gained_mass"),
        "supply.delivered_mass": ("supply", "delivered_mass")})


def test_pam_isometric_in_rumoca_equals_casadi_components_and_fmus():
    name = "PAMArm.Examples.PAMIsometric"
    assert rumoca_runner.experiment(name) == (0.0, 0.3)
    run = rumoca_runner.simulate(name, dt=0.005)
    times = np.linspace(0.0, 0.3, 61)
    start = {n: run[n][0] for n in run.states}
    assert start["chamber.pressure"] == P_ATM and start["valve.spool"] == 0.0
    reference = _pam_isometric_reference(times, start)
    _check(f"{name} (CasADi)", run, reference, times)
    _check(f"{name} (FMUs)", run, _pam_isometric_fmus(times), times)
    assert reference["chamber.pressure"][-1] > P_ATM + 0.5e6  # the chamber filled


def test_section_bending_in_rumoca_equals_arm_model_and_arm_section_fmu():
    name = "PAMArm.Examples.SectionBending"
    assert rumoca_runner.experiment(name) == (0.0, 0.2)
    run = rumoca_runner.simulate(name, dt=0.005)
    times = np.linspace(0.0, 0.2, 41)
    arm = generate.mirrored_arm(1)
    u = np.array([3e5, 0.0, 0.0, 0.1])
    names = [f"section.q{i}" for i in (1, 2, 3)] + [f"section.qd{i}" for i in (1, 2, 3)]
    assert all(run[n][0] == 0.0 for n in names)
    states = _cvodes(lambda x: arm.ode(x, u), np.zeros(6), times)
    _check(f"{name} (CasADi)", run, dict(zip(names, states.T)), times)
    fmus = {"section": _Fmu(_fmu_path("arm_section", damping=0.0), "section",
                            {"p[1]": P_ATM + 3e5, "p[2]": P_ATM, "p[3]": P_ATM,
                             "payload_mass": 0.1})}
    record = {f"section.{v}{k}": ("section", f"{v}[{k}]") for v in ("q", "qd") for k in (1, 2, 3)}
    _check(f"{name} (arm_section FMU)", run, _fmu_run(fmus, lambda t: None, times, record), times)
    assert np.mean(states[:, 0] - states[:, 1]) < 0.0  # the pressurized PAM shortens


def _valves_fmus(n_sections, times, commands):
    """The arm-through-valves example from the FMUs: the arm (arm_section or arm, damping
    0), a proportional_valve and pam_chamber per PAM, one regulated_supply."""
    n = len(commands)
    arm = ("arm_section", {}) if n_sections == 1 else ("arm", {"n_sections": n_sections})
    fmus = {"arm": _Fmu(_fmu_path(arm[0], damping=0.0, **arm[1]), "arm",
                        {"payload_mass": generate.EXAMPLE_LOAD,
                         **{f"p[{k + 1}]": P_ATM for k in range(n)}}),
            "supply": _Fmu(_fmu_path("regulated_supply"), "supply",
                           {"p_set": generate.EXAMPLE_SUPPLY})}
    for k in range(n):
        fmus[f"valve{k + 1}"] = _Fmu(_fmu_path("proportional_valve"), f"valve{k + 1}")
        fmus[f"chamber{k + 1}"] = _Fmu(_fmu_path("pam_chamber", preset=PRESET),
                                       f"chamber{k + 1}")
    arm_fmu, supply = fmus["arm"], fmus["supply"]
    lengths = [f"L[{k + 1}]" for k in range(n)]
    rates = [f"qd[{k + 1}]" for k in range(n)]

    def couple(t):
        values = arm_fmu.get(*lengths, *rates)
        p_supply, drawn = supply.get("p")[0], 0.0
        for k in range(n):
            chamber, valve = fmus[f"chamber{k + 1}"], fmus[f"valve{k + 1}"]
            chamber.set(L=values[k], L_dot=values[n + k])
            pressure = chamber.get("p")[0]
            arm_fmu.set(**{f"p[{k + 1}]": pressure})
            valve.set(u=commands[k], p_supply=p_supply, p_chamber=pressure)
            to_chamber, from_supply = valve.get("m_flow_chamber", "m_flow_supply")
            chamber.set(m_flow=to_chamber)
            drawn += from_supply
        supply.set(m_flow=drawn)

    record = {**{f"arm.{v}{k + 1}": ("arm", f"{v}[{k + 1}]") for v in ("q", "qd")
                 for k in range(n)},
              **{f"chamber{k + 1}.pressure": (f"chamber{k + 1}", "pressure") for k in range(n)},
              **{f"valve{k + 1}.spool": (f"valve{k + 1}", "spool") for k in range(n)},
              "supply.delivered_mass": ("supply", "delivered_mass")}
    return _fmu_run(fmus, couple, times, record)


@functools.lru_cache(maxsize=None)
def _valves_example(n_sections: int):
    """rumoca run of the arm-through-valves example and the ActuatedArm reference."""
    name = f"PAMArm.Examples.{generate.VARIANTS[n_sections]}ArmThroughValves"
    assert rumoca_runner.experiment(name) == (0.0, generate.EXAMPLE_STOP_TIME)
    dt = 0.005
    run = rumoca_runner.simulate(name, dt=dt)
    steps = int(round(generate.EXAMPLE_STOP_TIME / dt))
    times = dt * np.arange(steps + 1)
    description = default_arm(n_sections).replace(payload_mass=generate.EXAMPLE_LOAD)
    plant = ActuatedArm(ArmModel(description, **SEED_PHYSICS),
                        supply_pressure=generate.EXAMPLE_SUPPLY)
    n = plant.n
    names = ([f"arm.q{k + 1}" for k in range(n)] + [f"arm.qd{k + 1}" for k in range(n)]
             + [f"chamber{k + 1}.pressure" for k in range(n)]
             + [f"valve{k + 1}.spool" for k in range(n)])
    x0 = np.array([run[n][0] for n in names])
    assert np.array_equal(x0, np.concatenate([np.zeros(2 * n), np.full(n, P_ATM), np.zeros(n)]))
    commands = np.array([generate.example_command(k) for k in range(n)])
    states = plant.simulate(x0, np.tile(commands, (steps, 1)), dt, rtol=REFERENCE_RTOL,
                            atol=REFERENCE_ATOL * 10)
    reference = dict(zip(names, states.T))
    _check(f"{name} (CasADi)", run, reference, times)
    # the commanded valve fills its PAM towards the supply, the exhausting one stays vented:
    # about atmospheric, on average within 5 kPa, at every point within 30 kPa (the swing of
    # the undamped arm pumps it, measured -21 to +29 kPa gauge in the section)
    assert reference["chamber1.pressure"][-1] > P_ATM + 0.9 * (generate.EXAMPLE_SUPPLY - P_ATM)
    vented = reference["chamber3.pressure"] - P_ATM
    assert abs(np.mean(vented)) < 5e3 and np.max(np.abs(vented)) < 3e4
    assert run["supply.delivered_mass"][-1] > 0
    return run, times, commands


def test_section_arm_through_valves_in_rumoca_equals_actuated_arm():
    _valves_example(1)


def test_section_arm_through_valves_in_rumoca_equals_fmus():
    """The example's pressures stay within the arm FMU's input range (MAX_PRESSURE: the
    FMU refuses a p[k] above it, generate.EXAMPLE_SUPPLY is chosen for it)."""
    run, times, commands = _valves_example(1)
    assert max(run[f"chamber{k}.pressure"].max() for k in (1, 2, 3)) < MAX_PRESSURE
    _check("PAMArm.Examples.SectionArmThroughValves (FMUs)", run,
           _valves_fmus(1, times, commands), times)


@pytest.mark.slow
def test_three_section_arm_through_valves_in_rumoca_equals_actuated_arm_and_fmus():
    """About 100 s: rumoca compiles the 8 000 equations in 20 s and integrates in 20-45 s,
    the CasADi reference and the 20 FMUs coupled through fmpy take the rest."""
    run, times, commands = _valves_example(3)
    assert max(run[f"chamber{k}.pressure"].max() for k in range(1, 10)) < MAX_PRESSURE
    _check("PAMArm.Examples.ThreeSectionArmThroughValves (FMUs)", run,
           _valves_fmus(3, times, commands), times)


# -------------------------------------------------------------- components

_PAM = load_preset(PRESET)
_L0 = _PAM.rest_length
DEADBAND = _PAM.deadband_pressure
"""Dead band of the arm's PAMs (Pa): below it a PAM's pressure gives no force."""

BINDINGS = {
    "RegulatedSupply": {"m_flow": "2e-4*(1 + sin(10*time))"},
    "CompressorSupply": {"m_flow": "4e-5*(1 + sin(3*time))"},
    "ProportionalValve": {"u": "sin(15*time)", "p_supply": "7e5",
                          "p_chamber": "1.2e5 + 1e6*time"},
    "PamChamber": {"m_flow": "1e-4*cos(8*time)", "L": f"{_L0}*(0.95 + 0.03*sin(6*time))",
                   "L_dot": f"{_L0}*0.18*cos(6*time)"},
    "PamGaylord": {"L": f"{_L0}*(0.8 + 0.2*time)", "p": "101325 + 5e5*time"},
    "PamForceBalance": {"L": f"{_L0}*(0.8 + 0.2*time)", "p": "101325 + 5e5*time"},
    "PamMooneyRivlin": {"L": f"{_L0}*(0.8 + 0.2*time)", "p": "101325 + 5e5*time"},
    "SectionArm": {"payload": "0.1", "P1": f"{DEADBAND} + 3e5*sin(3*time)^2",
                   "P2": f"{DEADBAND} + 1e5*time", "P3": "0"},
    "ThreeSectionArm": {"payload": "0.05",
                        **{f"P{k}": f"{DEADBAND} + {1e5 * (k % 3)}*sin(4*time)^2" if k % 3
                           else "0" for k in range(1, 10)}},
}
"""Inputs of each component's experiment: Modelica expressions of time (Python reads them
with ^ as **). The arms' gauge pressures that move them are DEADBAND plus a swing (so that
the corrected pressure P' of Seed Eq. 2.3 swings as the pressure did without a dead band);
the others stay vented."""


def _python_expression(text: str, time, sin):
    return eval(text.replace("^", "**"), {"__builtins__": {}},  # noqa: S307 (our own text)
                {"time": time, "sin": sin, "cos": ca.cos if sin is ca.sin else np.cos})


def _pam_component(model):
    def make():
        return pam_actuator(PRESET, model)
    return make


COMPONENTS = {
    "RegulatedSupply": (regulated_supply_component, "supply.", 1.0, ("regulated_supply", {})),
    "CompressorSupply": (compressor_supply_component, "supply.", 1.0,
                         ("compressor_supply", {})),
    "ProportionalValve": (proportional_valve_component, "valve.", 0.5,
                          ("proportional_valve", {})),
    "PamChamber": (lambda: chamber_component(ChamberParameters(pam=_PAM)), "chamber.", 0.5,
                   ("pam_chamber", {"preset": PRESET})),
    "PamGaylord": (_pam_component("gaylord"), "pam.", 1.0,
                   ("pam_actuator", {"preset": PRESET, "model": "gaylord"})),
    "PamForceBalance": (_pam_component("force_balance"), "pam.", 1.0,
                        ("pam_actuator", {"preset": PRESET, "model": "force_balance"})),
    "PamMooneyRivlin": (_pam_component("mooney_rivlin"), "pam.", 1.0,
                        ("pam_actuator", {"preset": PRESET, "model": "mooney_rivlin"})),
}
"""Component model -> (CasADi component factory, Modelica instance prefix of its states,
stop time: the FMU's default experiment, (FMU component, build keywords))."""


def _component_fmu(fmu, component, bindings, times):
    """States and outputs (by name) of the component's FMU driven by the bindings."""
    path = _fmu_path(fmu[0], **fmu[1])
    fmus = {"c": _Fmu(path, fmu[0])}
    names = [v.name for v in component.inputs]

    def couple(t):
        fmus["c"].set(**{n: _python_expression(bindings[n], t, np.sin) for n in names})

    return _fmu_run(fmus, couple, times, {v.name: ("c", v.name) for v in
                                          [*component.states, *component.outputs]})


def _component_reference(component, bindings, times, x0):
    """States and outputs of a CasADi component driven by the bindings (as functions of
    time), on the grid: time is an extra state of the CVODES integration."""
    p = component.start_vectors()[2]

    def inputs(t, sin):
        return [_python_expression(bindings[v.name], t, sin) for v in component.inputs]

    if component.n_x:
        def rhs(z):
            u = ca.vertcat(*inputs(z[-1], ca.sin))
            return ca.vertcat(component.derivatives(z[:-1], u, p), 1.0)
        states = _cvodes(rhs, [*x0, times[0]], times)[:, :-1]
    else:
        states = np.zeros((len(times), 0))
    u = np.array([np.broadcast_to(v, times.shape) for v in inputs(times, np.sin)])
    outputs = np.array(component.outputs_fn.map(len(times))(states.T, u, p)).T
    return states, outputs


@pytest.mark.parametrize("model", list(COMPONENTS))
def test_component_in_rumoca_equals_casadi_component_and_fmu(model):
    factory, prefix, stop, fmu = COMPONENTS[model]
    component = factory()
    assert component.default_experiment[1] == stop
    name = f"PAMArm.Components.{model}"
    compiled = rumoca_runner.compile_model(name)
    # the PAM of the FMU, where it differs from the library's defaults (none does now;
    # pam.thickness_term is structural for rumoca: no override, and none needed)
    defaults = {p.name: p.value for p in compiled.parameters}
    params = {k: v for k, v in pam_modifiers(_PAM, prefix).items()
              if k in defaults and defaults[k] != v} if model.startswith("Pam") else None
    times = np.linspace(0.0, stop, 101)
    run = rumoca_runner.simulate(name, stop, dt=stop / 100, bindings=BINDINGS[model],
                                 params=params)
    states = [prefix + v.name for v in component.states]
    assert run.states == states
    x0 = [v.start for v in component.states]
    assert [run[s][0] for s in states] == pytest.approx(x0, rel=1e-15)
    x, y = _component_reference(component, BINDINGS[model], times, x0)
    reference = {**dict(zip(states, x.T)), **{v.name: y[:, k]
                                               for k, v in enumerate(component.outputs)}}
    _check(f"{name} (CasADi)", run, reference, times)
    by_fmu = _component_fmu(fmu, component, BINDINGS[model], times)
    by_fmu = {prefix + n if n in {v.name for v in component.states} else n: values
              for n, values in by_fmu.items()}
    _check(f"{name} ({fmu[0]} FMU)", run, by_fmu, times)


def _arm_component_run(n_sections, stop):
    """rumoca run of Components.{Section,ThreeSection}Arm driven by BINDINGS and the
    reference: generate.mirrored_arm(n).ode with u = [P1..Pn (gauge); payload]."""
    model = f"{generate.VARIANTS[n_sections]}Arm"
    name = f"PAMArm.Components.{model}"
    arm = generate.mirrored_arm(n_sections)
    n = arm.n_q
    times = np.linspace(0.0, stop, 101)
    run = rumoca_runner.simulate(name, stop, dt=stop / 100, bindings=BINDINGS[model])
    states = [f"arm.q{k + 1}" for k in range(n)] + [f"arm.qd{k + 1}" for k in range(n)]
    assert run.states == states
    assert all(run[s][0] == 0.0 for s in states)
    bindings = [BINDINGS[model][f"P{k + 1}"] for k in range(n)] + [BINDINGS[model]["payload"]]

    def rhs(z):
        u = ca.vertcat(*[_python_expression(b, z[-1], ca.sin) for b in bindings])
        return ca.vertcat(arm.ode(z[:-1], u), 1.0)

    x = _cvodes(rhs, np.zeros(2 * n + 1), times)[:, :-1]
    _check(f"{name} (CasADi)", run, dict(zip(states, x.T)), times)
    fmu = ("arm_section", {}) if n_sections == 1 else ("arm", {"n_sections": n_sections})
    fmus = {"arm": _Fmu(_fmu_path(fmu[0], damping=0.0, **fmu[1]), "arm")}

    def couple(t):
        values = [_python_expression(b, t, np.sin) for b in bindings]
        fmus["arm"].set(**{f"p[{k + 1}]": P_ATM + values[k] for k in range(n)},
                        payload_mass=values[n])

    record = {f"arm.{v}{k + 1}": ("arm", f"{v}[{k + 1}]") for v in ("q", "qd") for k in range(n)}
    _check(f"{name} ({fmu[0]} FMU)", run, _fmu_run(fmus, couple, times, record), times)
    return run


def test_section_arm_component_in_rumoca_equals_arm_model_and_fmu():
    """Over the arm FMUs' default experiment (2 s, pamarm.components.arm): the undamped
    section swings."""
    run = _arm_component_run(1, 2.0)
    assert np.ptp(run["arm.q1"]) > 5e-3


@pytest.mark.slow
def test_three_section_arm_component_in_rumoca_equals_arm_model_and_fmu():
    """0.2 s, not the FMU's 2 s (about 50 s: rumoca compiles in 20 s and integrates
    0.1 s of model time in about 10 s)."""
    _arm_component_run(3, 0.2)


def test_every_example_and_component_has_a_rumoca_test():
    """The package.order files list what the tests above must cover."""
    assert _package_order("Examples") == ["PAMIsometric", "SectionBending",
                                          "SectionArmThroughValves",
                                          "ThreeSectionArmThroughValves"]
    assert set(_package_order("Components")) == set(COMPONENTS) | {"SectionArm",
                                                                   "ThreeSectionArm"}
    assert set(BINDINGS) == set(_package_order("Components"))


def test_a_different_model_is_detected():
    """Negative control: the valve's rumoca run against a reference with a spool 1 %
    slower, and the section against the arm with 0.1 N.s/m of damping, fail the tolerance."""
    run = rumoca_runner.simulate("PAMArm.Components.ProportionalValve", 0.5, dt=0.005,
                                 bindings=BINDINGS["ProportionalValve"])
    valve = mpye_class_valve()
    slow = dataclasses.replace(valve, time_constant=1.01 * valve.time_constant)
    x, _ = _component_reference(proportional_valve_component(slow),
                                BINDINGS["ProportionalValve"], run.times, [0.0])
    assert _error(run["valve.spool"], x[:, 0]) > 100 * TRAJECTORY_TOLERANCE
    run = rumoca_runner.simulate("PAMArm.Examples.SectionBending", dt=0.005)
    arm = ArmModel(default_arm(1), damping=0.1, **SEED_PHYSICS)
    states = _cvodes(lambda x: arm.ode(x, np.array([3e5, 0.0, 0.0, 0.1])), np.zeros(6),
                     run.times)
    assert _error(run["section.qd1"], states[:, 3]) > 100 * TRAJECTORY_TOLERANCE
