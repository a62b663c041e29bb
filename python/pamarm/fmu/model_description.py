"""modelDescription.xml (FMI 2.0 and 3.0) and buildDescription.xml of a component FMU.

Value references follow fmu/src/model.h: 0 time, then states, derivatives, inputs,
outputs, parameters and the co-simulation tolerance. Units carry their SI base-unit
exponents and the display units of pamarm.components.DISPLAY_UNITS.
"""

from __future__ import annotations

import datetime
from xml.sax.saxutils import quoteattr

from .. import __version__
from ..components.base import DISPLAY_UNITS, Component, Variable
from ..errors import InputError
from .codegen import nominal

BASE_UNITS = {
    "1": {}, "s": {"s": 1}, "m": {"m": 1}, "m2": {"m": 2}, "m3": {"m": 3}, "kg": {"kg": 1},
    "K": {"K": 1}, "rad": {"rad": 1}, "N": {"kg": 1, "m": 1, "s": -2},
    "Pa": {"kg": 1, "m": -1, "s": -2}, "Pa/s": {"kg": 1, "m": -1, "s": -3},
    "m/s": {"m": 1, "s": -1}, "m/s2": {"m": 1, "s": -2}, "rad/s": {"rad": 1, "s": -1},
    "m3/s": {"m": 3, "s": -1}, "kg/s": {"kg": 1, "s": -1}, "N.s/m": {"kg": 1, "s": -1},
    "J": {"kg": 1, "m": 2, "s": -2}, "W": {"kg": 1, "m": 2, "s": -3},
    "J/(kg.K)": {"m": 2, "s": -2, "K": -1}, "m3/(s.Pa)": {"kg": -1, "m": 4, "s": 1},
    "kg/m3": {"kg": 1, "m": -3}, "s.m4/kg": {"kg": -1, "m": 4, "s": 1},
    "N.m/rad": {"kg": 1, "m": 2, "s": -2, "rad": -1}, "N/m": {"kg": 1, "s": -2},
}
"""SI base-unit exponents of every unit a component may declare."""

TOLERANCE_NAME = "solver_tolerance"


def _attributes(**values) -> str:
    return "".join(f" {k}={quoteattr(str(v))}" for k, v in values.items() if v is not None)


def _number(value: float) -> str:
    return repr(float(value))


def variable_layout(component: Component) -> list:
    """(value reference, role, Variable) of every variable except time, in VR order."""
    layout, vr = [], 1
    derivative_variables = [Variable(f"der({v.name})", _rate_unit(v.unit),
                                     f"time derivative of {v.name}", 0.0)
                            for v in component.states]
    for role, group in (("state", component.states), ("derivative", derivative_variables),
                        ("input", component.inputs), ("output", component.outputs),
                        ("parameter", component.parameters)):
        for variable in group:
            layout.append((vr, role, variable))
            vr += 1
    layout.append((vr, "tolerance", Variable(TOLERANCE_NAME, "1",
                                             "relative tolerance of the co-simulation solver",
                                             component.tolerance, min=1e-15, max=1.0)))
    return layout


def _rate_unit(unit: str) -> str:
    rates = {"m": "m/s", "m/s": "m/s2", "Pa": "Pa/s", "rad": "rad/s", "kg": "kg/s", "m3": "m3/s",
             "1": "1"}
    return rates.get(unit, f"{unit}/s")


def _unit_definitions(component: Component, layout) -> str:
    used = sorted({v.unit for _, _, v in layout})
    lines = ["  <UnitDefinitions>"]
    for unit in used:
        if unit not in BASE_UNITS:
            raise InputError(f"{component.name}.unit", unit, f"one of {sorted(BASE_UNITS)}")
        lines.append(f"    <Unit{_attributes(name=unit)}>")
        lines.append(f"      <BaseUnit{_attributes(**BASE_UNITS[unit])}/>")
        for display, (base, factor, offset) in DISPLAY_UNITS.items():
            if base == unit:
                lines.append(f"      <DisplayUnit{_attributes(name=display, factor=_number(factor), offset=_number(offset))}/>")
        lines.append("    </Unit>")
    lines.append("  </UnitDefinitions>")
    return "\n".join(lines)


def _variable_attributes(role: str, variable: Variable, state_ref, states_are_outputs: bool,
                         discrete: bool = False):
    """(causality, variability, initial, type attributes) of one variable; the states have
    causality output when the component says so (Component.states_are_outputs: FMI 2 and 3
    allow a continuous state to be an output), else local; a discrete-time model's states
    (Component.sample > 0) are discrete."""
    real = {"unit": variable.unit if variable.unit != "1" else None,
            "displayUnit": variable.display_unit}
    if role in ("state", "input", "parameter", "tolerance"):
        real["start"] = _number(variable.start)
    if role in ("input", "parameter", "tolerance"):
        real["min"] = None if variable.min is None else _number(variable.min)
        real["max"] = None if variable.max is None else _number(variable.max)
    if role == "state" and not discrete:
        real["nominal"] = _number(nominal(variable))
    if role == "derivative":
        real["derivative"] = state_ref
    causality, variability, initial = {
        "state": ("output" if states_are_outputs else "local",
                  "discrete" if discrete else "continuous", "exact"),
        "derivative": ("local", "continuous", "calculated"),
        "input": ("input", "continuous", None),
        "output": ("output", "continuous", "calculated"),
        "parameter": ("parameter", "fixed", "exact"),
        "tolerance": ("parameter", "fixed", "exact"),
    }[role]
    return causality, variability, initial, real


def model_description(component: Component, fmi_version: int, model_identifier: str,
                      token: str, source_files: list, dependencies: list) -> str:
    """The modelDescription.xml text of the component for FMI 2.0 or 3.0; the solver_tolerance
    start and the DefaultExperiment tolerance are component.tolerance, as in the binary
    (pamarm.fmu.codegen.write_model_sources). A discrete-time model (Component.sample > 0) is
    Co-Simulation only, at a fixed communication step (its sample, the DefaultExperiment's
    stepSize), with discrete states and no derivatives."""
    discrete = component.sample > 0.0
    layout = [entry for entry in variable_layout(component)
              if not (discrete and entry[1] == "derivative")]
    if discrete:
        start, stop, _ = component.default_experiment
        component_experiment = (start, stop, component.sample)
    else:
        component_experiment = component.default_experiment
    start, stop, step = component_experiment
    stamp = datetime.datetime(2025, 1, 1, tzinfo=datetime.timezone.utc).strftime("%Y-%m-%dT%H:%M:%SZ")
    head = _attributes(
        fmiVersion="2.0" if fmi_version == 2 else "3.0", modelName=component.name,
        description=component.description,
        guid=token if fmi_version == 2 else None,
        instantiationToken=token if fmi_version == 3 else None,
        generationTool=f"pamarm {__version__}", generationDateAndTime=stamp,
        variableNamingConvention="structured",
        numberOfEventIndicators="0" if fmi_version == 2 else None)
    lines = ['<?xml version="1.0" encoding="UTF-8"?>', f"<fmiModelDescription{head}>"]
    if fmi_version == 2:
        capabilities = dict(canGetAndSetFMUstate="true", canSerializeFMUstate="true",
                            providesDirectionalDerivative="true")
        files = "".join(f"\n      <File{_attributes(name=f)}/>" for f in source_files)
        if not discrete:
            lines.append(f"  <ModelExchange{_attributes(modelIdentifier=model_identifier, completedIntegratorStepNotNeeded='true', **capabilities)}>")
            lines.append(f"    <SourceFiles>{files}\n    </SourceFiles>\n  </ModelExchange>")
        # canInterpolateInputs: fmi2SetRealInputDerivatives of order 1 (fmu/src/model.c)
        variable_step = "false" if discrete else "true"
        lines.append(f"  <CoSimulation{_attributes(modelIdentifier=model_identifier, canHandleVariableCommunicationStepSize=variable_step, canInterpolateInputs=variable_step, **capabilities)}>")
        lines.append(f"    <SourceFiles>{files}\n    </SourceFiles>\n  </CoSimulation>")
    else:
        capabilities = dict(canGetAndSetFMUState="true", canSerializeFMUState="true",
                            providesDirectionalDerivatives="true",
                            providesAdjointDerivatives="true")
        if not discrete:
            lines.append(f"  <ModelExchange{_attributes(modelIdentifier=model_identifier, needsCompletedIntegratorStep='false', **capabilities)}/>")
        lines.append(f"  <CoSimulation{_attributes(modelIdentifier=model_identifier, canHandleVariableCommunicationStepSize='false' if discrete else 'true', fixedInternalStepSize=_number(component.sample) if discrete else None, **capabilities)}/>")
    lines.append(_unit_definitions(component, layout))
    lines.append('  <LogCategories>\n    <Category name="logStatusError" description="errors"/>\n'
                 '    <Category name="logAll" description="every FMI call"/>\n  </LogCategories>')
    lines.append(f"  <DefaultExperiment{_attributes(startTime=_number(start), stopTime=_number(stop), tolerance=_number(component.tolerance), stepSize=_number(step))}/>")
    lines.append("  <ModelVariables>")
    index_of = {}  # value reference -> FMI 2 ScalarVariable index (1-based)
    time = _attributes(name="time", valueReference=0, causality="independent",
                       variability="continuous", description="simulation time")
    if fmi_version == 2:
        lines.append(f"    <ScalarVariable{time}>\n      <Real/>\n    </ScalarVariable>")
    else:
        lines.append(f"    <Float64{time}/>")
    index_of[0] = 1
    state_refs = [vr for vr, role, _ in layout if role == "state"]
    for position, (vr, role, variable) in enumerate(layout):
        index_of[vr] = position + 2
        state_ref = None
        if role == "derivative":
            state_vr = state_refs[vr - 1 - component.n_x]
            state_ref = index_of[state_vr] if fmi_version == 2 else state_vr
        causality, variability, initial, real = _variable_attributes(
            role, variable, state_ref, component.states_are_outputs, discrete)
        common = _attributes(name=variable.name, valueReference=vr, description=variable.description,
                             causality=causality, variability=variability, initial=initial)
        if fmi_version == 2:
            lines.append(f"    <ScalarVariable{common}>\n      <Real{_attributes(**real)}/>\n    </ScalarVariable>")
        else:
            lines.append(f"    <Float64{common}{_attributes(**real)}/>")
    lines.append("  </ModelVariables>")
    lines.append(_model_structure(component, layout, fmi_version, index_of, dependencies))
    lines.append("</fmiModelDescription>\n")
    return "\n".join(lines)


def _model_structure(component, layout, fmi_version, index_of, dependencies) -> str:
    """Outputs, derivatives and initial unknowns with their dependencies on states and inputs.
    A state that is an output depends on itself only; it is no initial unknown (its initial
    value is exact)."""
    knowns = [vr for vr, role, _ in layout if role in ("state", "input")]
    states = [vr for vr, role, _ in layout if role == "state"]
    derivatives = [vr for vr, role, _ in layout if role == "derivative"]
    computed = [vr for vr, role, _ in layout if role == "output"]
    # dependencies has a row per x' then per y; a discrete-time model declares no x'
    unknown_deps = dict(zip(derivatives + computed, dependencies[component.n_x - len(derivatives):]))
    state_outputs = states if component.states_are_outputs else []
    unknown_deps.update({vr: [knowns.index(vr)] for vr in state_outputs})
    outputs = state_outputs + computed

    def ref(vr):
        return index_of[vr] if fmi_version == 2 else vr

    def element(tag3, vr, with_dependencies=True):
        deps = " ".join(str(ref(knowns[j])) for j in unknown_deps[vr]) if with_dependencies else None
        if fmi_version == 2:
            return f"      <Unknown{_attributes(index=ref(vr), dependencies=deps)}/>"
        return f"    <{tag3}{_attributes(valueReference=vr, dependencies=deps)}/>"

    lines = ["  <ModelStructure>"]
    if fmi_version == 2:
        for tag, group, with_deps in (("Outputs", outputs, True), ("Derivatives", derivatives, True),
                                      ("InitialUnknowns", sorted(computed + derivatives), False)):
            if group:
                lines.append(f"    <{tag}>")
                lines.extend(element(None, vr, with_deps) for vr in group)
                lines.append(f"    </{tag}>")
    else:
        lines.extend(element("Output", vr) for vr in outputs)
        lines.extend(element("ContinuousStateDerivative", vr) for vr in derivatives)
        lines.extend(element("InitialUnknown", vr, False) for vr in sorted(computed + derivatives))
    lines.append("  </ModelStructure>")
    return "\n".join(lines)


def build_description(model_identifier: str, source_files: list, fmi_version: int) -> str:
    """buildDescription.xml (FMI 3.0 format; also shipped in FMI 2 FMUs): flat sources/."""
    files = "\n".join(f"      <SourceFile{_attributes(name=f)}/>" for f in source_files)
    return ('<?xml version="1.0" encoding="UTF-8"?>\n'
            f'<fmiBuildDescription fmiVersion="3.0">\n'
            f"  <BuildConfiguration{_attributes(modelIdentifier=model_identifier, description=f'FMI {fmi_version}.0 binary, C99, link with -lm')}>\n"
            '    <SourceFileSet language="C99">\n'
            f"{files}\n"
            "    </SourceFileSet>\n"
            '    <Library name="m"/>\n'
            "  </BuildConfiguration>\n"
            "</fmiBuildDescription>\n")
