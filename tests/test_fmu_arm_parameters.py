"""The arm FMU's tunable physical parameters (pamarm.components.arm_parameters): declared with
units and the defaults as start values, valid, and an FMU run with changed values (damping,
one section's rest length, a PAM's law, the payload) equals the CasADi model built with the
same values, in fmpy (ME and CS) and ecos; a bad value is an error status naming it."""

import math
import re

import casadi as ca
import numpy as np
import pytest
from fmpy import read_model_description, simulate_fmu
from fmpy.fmi1 import FMICallException
from fmpy.validation import validate_fmu

from pamarm.arm.build import ArmBuild
from pamarm.arm.description import default_arm
from pamarm.arm.dynamics import SEED_PHYSICS, ArmModel
from pamarm.components.arm import arm_component
from pamarm.components.arm_parameters import tunable_parameters
from pamarm.fmu import build_fmu
from pamarm.fmu.check import OpenFmu
from pamarm.fmu.importers import run_importer
from pamarm.pam.presets import load_preset
from pamarm.units import P_ATM

STOP, STEP = 1.0, 0.01
TOLERANCE = 1e-9
"""FMU solver tolerance; the CasADi reference runs CVODES at rtol 1e-10."""
REQUIRED = 1e-6
"""Required agreement: max |x_fmu - x_ref| / max |x_ref| per state over the run."""
GAUGE = (150e3, 50e3, 50e3)
"""The FMU's start pressures of the three PAMs of a section above their dead band (gauge
P_DB plus these; pamarm.components.arm.DEFAULT_PRESSURES)."""

CHANGED = {  # the case: damping, one section's length, the payload
    **{f"section[{i}].damping[{j}]": 80.0 for i in (1, 2, 3) for j in (1, 2, 3)},
    "section[2].rest_length": 0.26,
    "payload_mass": 0.05,
}
LAW_CHANGED = {  # a PAM's force law, a divider's mass, an ossicle stack that pre-stretches
    "section[1].pam.braid_angle": math.radians(69.0),
    "section[1].pam.E3I": 800e3,
    "section[3].divider_mass": 0.03,
    "section[2].ossicle_stack_gap": -0.002,
}


def _reference_model(values: dict) -> ArmModel:
    """The seed's arm built with `values` from its description and presets (not through the
    FMU's parameter list): ArmBuild's defaults (lumped, the seed's physics) otherwise."""
    arm = default_arm(3)
    sections = list(arm.sections)
    pams = [load_preset(s.pam_preset) for s in sections]
    damping = 50.0
    for name, value in values.items():
        if name == "payload_mass":
            continue
        section, field = name.split(".", 1)
        i = int(section[len("section["):-1]) - 1
        if field.startswith("damping"):
            damping = value   # all nine alike in CHANGED
        elif field == "pam.E3I":
            terms = list(pams[i].stress_intercepts)
            terms[2] = value
            pams[i] = pams[i].replace(stress_intercepts=tuple(terms))
        elif field.startswith("pam."):
            pams[i] = pams[i].replace(**{field[4:]: value})
        else:
            sections[i] = sections[i].replace(**{field: value})
    return ArmModel(arm.replace(sections=tuple(sections)), kinetic="lumped", damping=damping,
                    pams=pams, **SEED_PHYSICS)


def _reference_states(values: dict, t):
    """CVODES run of the reference model from rest at the FMU's start pressures."""
    model = _reference_model(values)
    n = model.n_q
    u = np.array([model.pams[k // 3].deadband_pressure + GAUGE[k % 3] for k in range(n)]
                 + [values.get("payload_mass", 0.0)])
    x = ca.MX.sym("x", 2 * n)
    integrator = ca.integrator("reference", "cvodes", {"x": x, "ode": model.ode(x, u)},
                               t[0], t[1:], {"abstol": 1e-12, "reltol": 1e-10})
    result = np.array(integrator(x0=np.zeros(2 * n))["xf"]).T
    return np.vstack([np.zeros(2 * n), result])


STATES = [f"q[{k}]" for k in range(1, 10)] + [f"qd[{k}]" for k in range(1, 10)]


def _relative_error(result, x_ref):
    x = np.column_stack([np.asarray(result[n])[-len(x_ref):] for n in STATES])
    scale = np.maximum(np.max(np.abs(x_ref), axis=0), 1e-12)
    return float(np.max(np.max(np.abs(x - x_ref), axis=0) / scale))


@pytest.fixture(scope="module")
def arm():
    t = np.linspace(0.0, STOP, int(round(STOP / STEP)) + 1)
    return {"t": t, 2: build_fmu("arm", 2), 3: build_fmu("arm", 3),
            "default": _reference_states({}, t), "changed": _reference_states(CHANGED, t),
            "law": _reference_states(LAW_CHANGED, t)}


@pytest.mark.parametrize("version", [2, 3])
def test_parameters_are_declared_with_units_and_the_defaults(arm, version):
    assert validate_fmu(str(arm[version])) == []
    variables = {v.name: v for v in read_model_description(str(arm[version])).modelVariables}
    section, pam = default_arm(3).sections[1], load_preset("small_contractile_1cm")
    expected = {  # name: (unit, start) from the description and the preset
        "section[2].rest_length": ("m", section.rest_length),
        "section[2].radius": ("m", section.radius),
        "section[2].mass": ("kg", section.mass),
        "section[2].divider_mass": ("kg", section.divider_mass),
        "section[2].ossicle_stiffness": ("N.m/rad", section.ossicle_stiffness),
        "section[2].ossicle_limit_angle": ("rad", section.ossicle_limit_angle),
        "section[2].ossicle_stack_stiffness": ("N/m", section.ossicle_stack_stiffness),
        "section[2].ossicle_stack_gap": ("m", section.ossicle_stack_gap),
        "section[2].damping[3]": ("N.s/m", 50.0),
        "section[2].pam.braid_angle": ("rad", pam.braid_angle),
        "section[2].pam.outer_radius": ("m", pam.outer_radius),
        "section[2].pam.E1I": ("Pa", pam.stress_intercepts[0]),
        "section[2].pam.E3S": (None, pam.stress_slopes[2]),
    }
    for name, (unit, start) in expected.items():
        variable = variables[name]
        assert (variable.causality, variable.variability) == ("parameter", "fixed"), name
        assert variable.unit == unit and float(variable.start) == start, name
    # the terms the preset's law does not have are no parameters
    assert "section[2].pam.E2I" not in variables
    assert variables["payload_mass"].causality == "input"


@pytest.mark.parametrize("version", [2, 3])
@pytest.mark.parametrize("case", ["changed", "law"])
def test_cosimulation_with_changed_parameters_equals_the_casadi_model(arm, version, case):
    values = CHANGED if case == "changed" else LAW_CHANGED
    result = simulate_fmu(str(arm[version]), fmi_type="CoSimulation", stop_time=STOP,
                          output_interval=STEP, output=STATES,
                          start_values={**values, "solver_tolerance": TOLERANCE})
    assert _relative_error(result, arm[case]) < REQUIRED
    # the changes matter: the default arm is far from the changed one
    assert _relative_error(result, arm["default"]) > 1e3 * REQUIRED


@pytest.mark.parametrize("version", [2, 3])
def test_model_exchange_with_changed_parameters_equals_the_casadi_model(arm, version):
    result = simulate_fmu(str(arm[version]), fmi_type="ModelExchange", stop_time=STOP,
                          output_interval=STEP, step_size=1e-3, relative_tolerance=1e-9,
                          output=STATES, start_values=CHANGED)
    assert _relative_error(result, arm["changed"]) < REQUIRED


def test_ecos_sets_the_parameters(arm):
    result = run_importer("ecospy", arm[2], STOP, STEP, {**CHANGED, "solver_tolerance": TOLERANCE},
                          STATES)
    np.testing.assert_allclose(result["time"], arm["t"][1:], atol=1e-9)
    assert _relative_error(result, arm["changed"][1:]) < REQUIRED


def _refused(fmu: OpenFmu, call) -> str:
    with pytest.raises(FMICallException, match="status 3"):
        call()
    return fmu.messages[-1][1]


@pytest.mark.parametrize("version", [2, 3])
def test_a_value_out_of_range_is_refused_naming_it(arm, version):
    fmu = OpenFmu(arm[version])
    message = _refused(fmu, lambda: fmu.set("section[2].rest_length", -0.1))
    assert "section[2].rest_length=-0.1 m is below its minimum 0 m" in message
    fmu.free()


@pytest.mark.parametrize("version", [2, 3])
@pytest.mark.parametrize("name, value, text", [
    ("section[2].rest_length", 0.0, "section[2].rest_length must be above 0 m"),
    ("section[1].pam.braid_angle", 0.5 * math.pi, "section[1].pam.braid_angle must be below"),
    ("section[3].divider_centre_offset", 0.05,
     "section[3].divider_centre_offset must not exceed section[3].divider_length"),
    ("section[1].pam.bladder_thickness", 0.005,
     "section[1].pam.bladder_thickness must be below section[1].pam.outer_radius"),
    ("section[2].ossicle_stack_gap", 0.3,
     "section[2].ossicle_stack_gap must be below section[2].rest_length"),
])
def test_a_value_the_model_cannot_take_is_an_error_status(arm, version, name, value, text):
    fmu = OpenFmu(arm[version])
    fmu.set(name, value)   # within [min, max]: accepted when set, refused by the model's checks

    def start():
        if fmu.version == 2:
            fmu.fmu.setupExperiment(startTime=0.0)
            fmu.fmu.enterInitializationMode()
        else:
            fmu.fmu.enterInitializationMode(startTime=0.0)
        fmu.fmu.exitInitializationMode()
        fmu.fmu.doStep(0.0, STEP)

    assert text in _refused(fmu, start)
    fmu.free()


def test_the_default_parameters_give_the_default_arm(arm):
    """Start values unchanged: the CasADi reference of the unchanged description (the
    parameters reach the generated code as numbers equal to the baked-in ones)."""
    result = simulate_fmu(str(arm[2]), fmi_type="CoSimulation", stop_time=STOP,
                          output_interval=STEP, output=STATES,
                          start_values={"solver_tolerance": TOLERANCE})
    assert _relative_error(result, arm["default"]) < REQUIRED
    assert P_ATM == float(next(v.start for v in read_model_description(str(arm[2])).modelVariables
                               if v.name == "p_atm"))


@pytest.mark.parametrize("build", [
    ArmBuild(n_sections=2, pam_model="mooney_rivlin"),
    ArmBuild(n_sections=1, pam_model="gaylord", ossicles=False),
    ArmBuild(n_sections=2, kinetic="quadrature", damping=20.0),
])
def test_every_parameter_reaches_the_equations(build):
    """For other builds (force laws, no ossicles: buckling, quadrature): the component's x' at
    the start values equals the numeric model's, and with every parameter scaled by 1.01 it
    equals the model built from the scaled description and presets (CasADi only, no FMU)."""
    component = arm_component(build)
    tunables = tunable_parameters(build)
    names = [v.name for v in component.parameters]
    assert names == ["p_atm"] + [t.variable.name for t in tunables]
    if build.pam_model == "mooney_rivlin":
        assert "section[1].pam.c10" in names and "section[1].pam.E1I" not in names
    if not build.ossicles:
        assert not any("ossicle" in n for n in names)
    rng = np.random.default_rng(7)
    n = component.n_x // 2
    x = np.concatenate([rng.uniform(-0.004, 0.004, n), rng.uniform(-0.05, 0.05, n)])
    u = np.array([v.start for v in component.inputs])
    u[-1] = 0.02
    gauge = np.concatenate([u[:n] - P_ATM, u[n:]])
    x0, _, p = component.start_vectors()
    reference = np.array(build.model().ode(x, gauge)).ravel()
    np.testing.assert_allclose(np.array(component.derivatives(x, u, p)).ravel(), reference,
                               rtol=1e-9, atol=1e-9 * np.max(np.abs(reference)))
    scaled = p * np.r_[1.0, np.full(len(tunables), 1.01)]
    model = build.model()
    sections = [dict() for _ in model.description.sections]
    pams = [dict() for _ in model.pams]
    for t in tunables:   # the names read here, independently of pamarm.arm.parameters
        section, _, field = t.variable.name.partition(".")
        i = int(section[len("section["):-1]) - 1
        if field.startswith("pam."):
            pams[i][field[4:]] = 1.01 * t.variable.start
        elif not field.startswith("damping"):
            sections[i][field] = 1.01 * t.variable.start
    presets = []
    for pam, changes in zip(model.pams, pams):
        terms = {side: [1.01 * v if f"E{k + 1}{letter}" in changes else v
                        for k, v in enumerate(getattr(pam, side))]
                 for side, letter in (("stress_intercepts", "I"), ("stress_slopes", "S"))}
        presets.append(pam.replace(**{k: v for k, v in changes.items() if not k.startswith("E")},
                                   **{side: tuple(v) for side, v in terms.items()}))
    changed = ArmModel(model.description.replace(sections=tuple(
        s.replace(**changes) for s, changes in zip(model.description.sections, sections))),
        kinetic=build.kinetic, damping=1.01 * build.damping, pams=presets,
        **{name: getattr(build, name) for name in SEED_PHYSICS})
    expected = np.array(changed.ode(x, gauge)).ravel()
    np.testing.assert_allclose(np.array(component.derivatives(x, u, scaled)).ravel(), expected,
                               rtol=1e-9, atol=1e-9 * np.max(np.abs(expected)))
    assert np.max(np.abs(expected - reference)) > 1e-4 * np.max(np.abs(reference))


BUILD_VALUES = {"section[2].rest_length": "26cm", "section[1].damping[2]": 70.0,
                "section[3].pam.E3I": "800kPa"}


def test_a_build_carries_parameter_values_to_the_model_and_the_fmu_starts():
    build = ArmBuild(parameters=BUILD_VALUES)
    assert build.keywords()["parameters"] == {"section[1].damping[2]": 70.0,
                                              "section[2].rest_length": 0.26,
                                              "section[3].pam.E3I": 800e3}
    assert ArmBuild.from_keywords(build.keywords()) == build
    arm = default_arm(3)
    sections = list(arm.sections)
    sections[1] = sections[1].replace(rest_length=0.26)
    pams = [load_preset(s.pam_preset) for s in sections]
    pams[2] = pams[2].replace(stress_intercepts=(1305e3, 0.0, 800e3, 0.0, 0.0))
    damping = np.full(9, 50.0)
    damping[1] = 70.0
    reference = ArmModel(arm.replace(sections=tuple(sections)), damping=damping, pams=pams,
                         **SEED_PHYSICS)
    rng = np.random.default_rng(3)
    x = np.concatenate([rng.uniform(-0.004, 0.004, 9), rng.uniform(-0.05, 0.05, 9)])
    u = np.array([GAUGE[k % 3] for k in range(9)] + [0.02])
    np.testing.assert_array_equal(np.array(build.model().ode(x, u)),
                                  np.array(reference.ode(x, u)))
    starts = {v.name: v.start for v in arm_component(build).parameters}
    assert starts["section[2].rest_length"] == 0.26 and starts["section[1].damping[2]"] == 70.0
    assert starts["section[3].pam.E3I"] == 800e3 and starts["section[1].pam.E3I"] == 602e3


@pytest.mark.parametrize("values, field", [
    ({"section[4].rest_length": 0.2}, "build.parameters.section[4].rest_length"),
    ({"section[1].colour": 1.0}, "build.parameters.section[1].colour"),
    ({"section[1].damping[4]": 1.0}, "build.parameters.section[1].damping[4]"),
    ({"section[1].pam.E9I": 1.0}, "build.parameters.section[1].pam.E9I"),
    ({"section[1].mass": "heavy"}, "build.parameters.section[1].mass"),
    ({"section[1].mass": -0.1}, "build.parameters.section[1].mass"),
    ({"section[2].pam.braid_angle": "95deg"}, "build.parameters.section[2].pam.braid_angle"),
])
def test_bad_build_parameters_are_one_line_naming_them(values, field):
    from pamarm.errors import InputError

    with pytest.raises(InputError, match=re.escape(field)):
        ArmBuild.from_keywords({"parameters": values})


def test_the_scenario_plant_takes_the_build_parameters():
    """The optimizer's and the model-based blocks' plant is built from the same values as the
    arm FMU of the scenario (pamarm.scenarios.plant)."""
    from pamarm.scenarios.plant import arm_build
    from pamarm.scenarios.spec import load_scenario

    scenario = load_scenario("scenarios/reach_and_hold.toml").override(
        {"components.arm.build.parameters": BUILD_VALUES})
    build = arm_build(scenario)
    assert build == ArmBuild(parameters=BUILD_VALUES)
    assert build.model().description.sections[1].rest_length == 0.26


def test_an_fmu_build_takes_parameter_values_as_start_values():
    path = build_fmu("arm_section", parameters={"section[1].rest_length": "26cm",
                                                "section[1].damping[1]": 70})
    assert validate_fmu(str(path)) == []
    starts = {v.name: float(v.start) for v in read_model_description(str(path)).modelVariables
              if v.causality == "parameter"}
    assert starts["section[1].rest_length"] == 0.26 and starts["section[1].damping[1]"] == 70.0
    assert starts["section[1].damping[2]"] == 50.0
