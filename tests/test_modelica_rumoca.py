"""PAMArm models compiled and simulated by rumoca, a second Modelica compiler, equal the
project's references over their experiments.

rumoca 0.10.2 (pamarm.modelica.rumoca_runner) compiles each example of
modelica/PAMArm/Examples and each model of modelica/PAMArm/Components and integrates it
with its own solver; pymoca and CasADi play no part in the Modelica run. The references
are those of tests/test_modelica_examples.py (the same systems built from the project's
CasADi components, which are the FMUs' equations, and pamarm.plant.ActuatedArm) and, for
the components, the CasADi component of each FMU driven by the same inputs; all are
integrated by CVODES at rtol 1e-12. Each trajectory (every state and output, one by one)
must agree to TRAJECTORY_TOLERANCE of its range over the experiment; the worst measured
is printed. A component has no experiment of its own: rumoca_runner.experiment_source
binds its inputs to functions of time (BINDINGS, written in the common subset of Modelica
and Python) over the FMU's default experiment.
"""

import dataclasses
from pathlib import Path

import casadi as ca
import numpy as np
import pytest

from pamarm.arm.description import default_arm
from pamarm.arm.dynamics import ArmModel
from pamarm.components.pam_actuator import pam_actuator
from pamarm.components.pneumatics import (chamber_component, compressor_supply_component,
                                          proportional_valve_component,
                                          regulated_supply_component)
from pamarm.modelica import LIBRARY_FOLDER, generate, rumoca_runner
from pamarm.modelica.equivalence import pam_modifiers
from pamarm.pam.presets import load_preset
from pamarm.plant import ActuatedArm
from pamarm.pneumatics.chamber import ChamberParameters
from pamarm.pneumatics.valve import mpye_class_valve
from pamarm.units import P_ATM

TRAJECTORY_TOLERANCE = 1e-6
"""Largest |rumoca - reference| of every trajectory, relative to the reference's range."""

REFERENCE_RTOL, REFERENCE_ATOL = 1e-12, 1e-14
"""CVODES tolerances of the references (at 1e-9 the reference itself is off by 2e-7)."""

RUMOCA_RTOL = 1e-10
"""rumoca's relative tolerance (rumoca_runner's default)."""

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


def _cvodes(rhs, x0, times, p=None):
    """States on the time grid of x' = rhs(x) (CVODES, REFERENCE_RTOL)."""
    x = ca.MX.sym("x", len(x0))
    integrator = ca.integrator("reference", "cvodes", {"x": x, "ode": rhs(x)}, times[0],
                               times[1:], {"abstol": REFERENCE_ATOL, "reltol": REFERENCE_RTOL,
                                           "max_num_steps": 1000000})
    out = np.array(integrator(x0=x0)["xf"]).T.reshape(len(times) - 1, len(x0))
    return np.vstack([np.asarray(x0, dtype=float), out])


def _package_order(folder: str) -> list:
    return (Path(LIBRARY_FOLDER) / "PAMArm" / folder / "package.order").read_text().split()


# ---------------------------------------------------------------- examples


def _pam_isometric_reference(times, start):
    """PAMIsometric from the CasADi components (supply, valve, chamber): the same system
    as in tests/test_modelica_examples.py."""
    pam = load_preset(PRESET)
    valve, supply = proportional_valve_component(), regulated_supply_component()
    chamber = chamber_component(ChamberParameters(pam=pam))
    pv, ps, pc = (c.start_vectors()[2] for c in (valve, supply, chamber))
    L = 0.95 * pam.rest_length
    p_supply = float(supply.outputs_fn([0.0], [0.0], ps)[0])

    def rhs(x):
        spool, pressure = x[0], x[1]
        flows = valve.outputs_fn(spool, ca.vertcat(1.0, p_supply, pressure), pv)
        dspool = valve.derivatives(spool, ca.vertcat(1.0, p_supply, pressure), pv)
        dchamber = chamber.derivatives(ca.vertcat(pressure, x[2]),
                                       ca.vertcat(flows[1], L, 0.0), pc)
        return ca.vertcat(dspool, dchamber, flows[0])

    names = ["valve.spool", "chamber.pressure", "chamber.gained_mass", "supply.delivered_mass"]
    states = _cvodes(rhs, [start[n] for n in names], times)
    return dict(zip(names, states.T))


def test_pam_isometric_in_rumoca_equals_casadi_components():
    name = "PAMArm.Examples.PAMIsometric"
    assert rumoca_runner.experiment(name) == (0.0, 0.3)
    run = rumoca_runner.simulate(name, dt=0.005)
    times = np.linspace(0.0, 0.3, 61)
    start = {n: run[n][0] for n in run.states}
    assert start["chamber.pressure"] == P_ATM and start["valve.spool"] == 0.0
    reference = _pam_isometric_reference(times, start)
    _check(name, run, reference, times)
    assert reference["chamber.pressure"][-1] > P_ATM + 0.5e6  # the chamber filled


def test_section_bending_in_rumoca_equals_arm_model():
    name = "PAMArm.Examples.SectionBending"
    assert rumoca_runner.experiment(name) == (0.0, 0.2)
    run = rumoca_runner.simulate(name, dt=0.005)
    times = np.linspace(0.0, 0.2, 41)
    arm = ArmModel(default_arm(1))
    u = np.array([3e5, 0.0, 0.0, 0.1])
    names = [f"section.q{i}" for i in (1, 2, 3)] + [f"section.qd{i}" for i in (1, 2, 3)]
    assert all(run[n][0] == 0.0 for n in names)
    states = _cvodes(lambda x: arm.ode(x, u), np.zeros(6), times)
    reference = dict(zip(names, states.T))
    _check(name, run, reference, times)
    assert np.mean(states[:, 0] - states[:, 1]) < 0.0  # the pressurized PAM shortens


def _valves_example(n_sections: int):
    """rumoca run of the arm-through-valves example and the ActuatedArm reference."""
    name = f"PAMArm.Examples.{generate.VARIANTS[n_sections]}ArmThroughValves"
    assert rumoca_runner.experiment(name) == (0.0, generate.EXAMPLE_STOP_TIME)
    dt = 0.005
    run = rumoca_runner.simulate(name, dt=dt)
    steps = int(round(generate.EXAMPLE_STOP_TIME / dt))
    times = dt * np.arange(steps + 1)
    description = default_arm(n_sections).replace(payload_mass=generate.EXAMPLE_LOAD)
    plant = ActuatedArm(ArmModel(description), supply_pressure=generate.EXAMPLE_SUPPLY)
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
    _check(name, run, reference, times)
    # the commanded valve fills its PAM towards the supply, the exhausting one stays vented
    assert reference["chamber1.pressure"][-1] > P_ATM + 0.9 * (generate.EXAMPLE_SUPPLY - P_ATM)
    assert reference["chamber3.pressure"][-1] < P_ATM + 1e4
    assert run["supply.delivered_mass"][-1] > 0


def test_section_arm_through_valves_in_rumoca_equals_actuated_arm():
    _valves_example(1)


@pytest.mark.slow
def test_three_section_arm_through_valves_in_rumoca_equals_actuated_arm():
    """About 70 s: rumoca compiles the 8 000 equations in 20 s and integrates in 45 s."""
    _valves_example(3)


# -------------------------------------------------------------- components

_PAM = load_preset(PRESET)
_L0 = _PAM.rest_length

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
    "SectionArm": {"payload": "0.1", "P1": "3e5*sin(3*time)^2", "P2": "1e5*time",
                   "P3": "0"},
    "ThreeSectionArm": {"payload": "0.05", **{f"P{k}": f"{1e5 * (k % 3)}*sin(4*time)^2"
                                              for k in range(1, 10)}},
}
"""Inputs of each component's experiment: Modelica expressions of time (Python reads them
with ^ as **)."""


def _python_expression(text: str, time, sin):
    return eval(text.replace("^", "**"), {"__builtins__": {}},  # noqa: S307 (our own text)
                {"time": time, "sin": sin, "cos": ca.cos if sin is ca.sin else np.cos})


def _pam_component(model):
    def make():
        return pam_actuator(PRESET, model)
    return make


COMPONENTS = {
    "RegulatedSupply": (regulated_supply_component, "supply.", 1.0),
    "CompressorSupply": (compressor_supply_component, "supply.", 1.0),
    "ProportionalValve": (proportional_valve_component, "valve.", 0.5),
    "PamChamber": (lambda: chamber_component(ChamberParameters(pam=_PAM)), "chamber.", 0.5),
    "PamGaylord": (_pam_component("gaylord"), "pam.", 1.0),
    "PamForceBalance": (_pam_component("force_balance"), "pam.", 1.0),
    "PamMooneyRivlin": (_pam_component("mooney_rivlin"), "pam.", 1.0),
}
"""Component model -> (CasADi component factory, Modelica instance prefix of its states,
stop time: the FMU's default experiment)."""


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
def test_component_in_rumoca_equals_casadi_component(model):
    factory, prefix, stop = COMPONENTS[model]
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
    _check(name, run, reference, times)


def _arm_component_run(n_sections, stop):
    """rumoca run of Components.{Section,ThreeSection}Arm driven by BINDINGS and the
    reference: ArmModel(default_arm(n)).ode with u = [P1..Pn (gauge); payload]."""
    model = f"{generate.VARIANTS[n_sections]}Arm"
    name = f"PAMArm.Components.{model}"
    arm = ArmModel(default_arm(n_sections))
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
    _check(name, run, dict(zip(states, x.T)), times)
    return run


def test_section_arm_component_in_rumoca_equals_arm_model():
    """Over the arm FMUs' default experiment (2 s, pamarm.components.arm): the undamped
    section swings."""
    run = _arm_component_run(1, 2.0)
    assert np.ptp(run["arm.q1"]) > 5e-3


@pytest.mark.slow
def test_three_section_arm_component_in_rumoca_equals_arm_model():
    """0.2 s (rumoca: 20 s to compile, about 30 s to integrate), not the FMU's 2 s."""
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
    component = proportional_valve_component()
    run = rumoca_runner.simulate("PAMArm.Components.ProportionalValve", 0.5, dt=0.005,
                                 bindings=BINDINGS["ProportionalValve"])
    slow = dataclasses.replace(mpye_class_valve(), time_constant=1.01 * mpye_class_valve().time_constant)
    x, _ = _component_reference(proportional_valve_component(slow), BINDINGS["ProportionalValve"],
                                run.times, [0.0])
    assert _error(run["valve.spool"], x[:, 0]) > 100 * TRAJECTORY_TOLERANCE
    run = rumoca_runner.simulate("PAMArm.Examples.SectionBending", dt=0.005)
    arm = ArmModel(default_arm(1), damping=0.1)
    states = _cvodes(lambda x: arm.ode(x, np.array([3e5, 0.0, 0.0, 0.1])), np.zeros(6), run.times)
    assert _error(run["section.qd1"], states[:, 3]) > 100 * TRAJECTORY_TOLERANCE
    assert component.n_x == 1
