"""A scenario as an SSP archive (System Structure and Parameterization 1.0) for OMSimulator,
libcosim and ecos: SystemStructure.ssd, the FMUs in resources/, start values as parameter
bindings, unit conversions as linear transformations, the master's step and stop time in the
DefaultExperiment. The Python blocks go in as FMUs of their laws
(pamarm.scenarios.block_fmus), constants as parameter bindings; a block without an FMU form
is refused naming it and why.

What SSP 1.0 has no place for (the Gauss-Seidel order, input derivatives, iteration, step
multiples) is named in a warning: importers then run every FMU in parallel at one step
(Jacobi), so their results equal `pamarm run` with `algorithm = "jacobi"`."""

import sys
import xml.etree.ElementTree as ET
import zipfile
from pathlib import Path

from ..cosim.master import Master
from ..errors import InputError
from ..units import conversion, quantity
from .block_fmus import NO_FMU_FORM, block_fmu
from .plant import start_values
from .spec import Scenario

SSP_PARAMETER_SET = "start"
"""Name of every component's parameter set in an exported SSP (ecos applies one name at init)."""

NAMESPACES = {"ssd": "http://ssp-standard.org/SSP1/SystemStructureDescription",
              "ssc": "http://ssp-standard.org/SSP1/SystemStructureCommon",
              "ssv": "http://ssp-standard.org/SSP1/SystemStructureParameterValues",
              "osp": "http://opensimulationplatform.com/SSP/OSPAnnotations"}
"""XML namespaces of the SSD with the prefixes importers expect literally (libcosim matches
the prefixed tag names, e.g. osp:FixedStepAlgorithm)."""

OSP_ANNOTATION = "com.opensimulationplatform"
"""Annotation type of the DefaultExperiment's step size: the Open Simulation Platform's
<osp:Algorithm><osp:FixedStepAlgorithm baseStepSize=.../>, which libcosim reads (SSP 1.0's
DefaultExperiment has start and stop times only)."""


def _warn_on_stderr(message: str) -> None:
    print(f"pamarm: warning: {message}", file=sys.stderr)


def master_settings_lost(scenario: Scenario) -> list:
    """The scenario's co-simulation settings an SSP cannot carry, one sentence each naming the
    setting: importers step all FMUs in parallel at one step, without input derivatives."""
    master = scenario.master
    lost = []
    if master["algorithm"] != "jacobi":
        order = f" with order {master['order']}" if master["order"] else ""
        lost.append(f"master.algorithm = {master['algorithm']!r}{order}: SSP has no master "
                    "algorithm; importers step every FMU in parallel (Jacobi), so compare with "
                    "algorithm = \"jacobi\"")
    if master["input_derivatives"]:
        lost.append(f"master.input_derivatives = {master['input_derivatives']!r}: SSP cannot ask "
                    "an importer to hand the FMUs input derivatives")
    if master["iterate"]:
        lost.append("master.iterate = true (with rtol, atol, max_iterations): SSP cannot ask an "
                    "importer to repeat a step until the coupling converges")
    lost += [f"components.{c.name}.step_multiple = {c.step_multiple}: the SSP steps every FMU at "
             "the master step" for c in scenario.components if c.step_multiple != 1]
    return lost


def export_ssp(scenario: Scenario, fmu_paths: dict, out_path, warn=_warn_on_stderr) -> Path:
    """Write the scenario as an SSP archive: SystemStructure.ssd, the FMUs in resources/, the
    start values as parameter bindings, unit conversions as linear transformations, the
    master's start and stop time and (as an OSP annotation) its step in the DefaultExperiment.

    Constant blocks become parameter bindings of the inputs they drive; every other block
    becomes a component, the FMU of its law (block_fmus.block_fmu), with its ports in its
    declared units or, where it declares none, in those of the FMU ports it is connected to.
    A block without an FMU form (block_fmus.NO_FMU_FORM) or with an unresolvable unit raises
    InputError naming it, before anything is built. A playback or plan of "@optimal" is
    solved first (optimal.play_optimal), its plan written beside the archive and its start
    bound as the arm's and chambers' start values, as `pamarm run` starts there. The
    connections are checked as `pamarm run` checks them (names, units: one-line errors), and
    each must start at an output of its FMU (SSP connects outputs only). Every component's
    bindings form a parameter set named SSP_PARAMETER_SET, so ecos applies them all with
    `init(parameter_set="start")`. The master settings an SSP cannot carry
    (master_settings_lost) go to `warn`, one message each.
    """
    ns = NAMESPACES
    for prefix, uri in ns.items():
        ET.register_namespace(prefix, uri)
    for spec in scenario.blocks:
        if spec.type in NO_FMU_FORM:
            raise InputError(f"blocks.{spec.name}", spec.type,
                             f"a block with an FMU form (this is {NO_FMU_FORM[spec.type]})")
    from fmpy import read_model_description

    from .checks import wants_optimal
    from .optimal import play_optimal
    from .runner import build_system

    out_path = Path(out_path)
    # the blocks are designed for the coupling the importers run (Jacobi): the pressure
    # loop's gains depend on it (scenarios.blocks.pressure_loop_block)
    coupled = scenario.override({"master.algorithm": "jacobi"})
    if wants_optimal(coupled):
        play_optimal(coupled, out_path.parent, echo=lambda line: None)
    system = build_system(coupled, fmu_paths)
    system.compile()
    constants = {s.name for s in scenario.blocks if s.type == "constant"}
    paths = {c.name: Path(fmu_paths[c.name]) for c in scenario.components}
    for spec in scenario.blocks:
        if spec.name not in constants:
            block = system.elements[spec.name]
            units_in, units_out = _block_units(scenario, system, block)
            paths[spec.name] = block_fmu(block, units_in, units_out, scenario.master["start_time"],
                                         sample=scenario.master["step"])
    # the SSD lists the components in the master's order (the scenario's Gauss-Seidel order:
    # the arm before the chambers it feeds): an importer that initializes the FMUs one after
    # another (the fmu-manipulation-toolbox container, which cuts a loop at its first FMU)
    # then hands the chambers the arm's PAM lengths, not zeros
    descriptions = {name: read_model_description(str(paths[name]))
                    for name in Master.ordered_names(system.elements, scenario.master["order"])
                    if name in paths}
    _require_outputs(scenario, descriptions)
    for message in master_settings_lost(scenario):
        warn(message)
    root = ET.Element(f"{{{ns['ssd']}}}SystemStructureDescription", {"version": "1.0", "name": scenario.name})
    system_element = ET.SubElement(root, f"{{{ns['ssd']}}}System", {"name": scenario.name})
    elements = ET.SubElement(system_element, f"{{{ns['ssd']}}}Elements")
    bound = start_values(coupled) | {name: {} for name in paths if name not in fmu_paths}
    for link in scenario.connections:
        unit, _, variable = link.source.partition(".")
        if unit in constants:
            target_unit, _, target_var = link.target.partition(".")
            bound[target_unit][target_var] = _constant_at_target(system.elements[unit], variable,
                                                                 descriptions, link)
    if scenario.payload:
        unit, _, variable = scenario.payload["target"].partition(".")
        bound[unit][variable] = scenario.payload["mass"]
    for name, md in descriptions.items():
        variables = {v.name: v for v in md.modelVariables}
        element = ET.SubElement(elements, f"{{{ns['ssd']}}}Component", {
            "name": name, "type": "application/x-fmu-sharedlibrary",
            "source": f"resources/{name}.fmu"})
        connectors = ET.SubElement(element, f"{{{ns['ssd']}}}Connectors")
        for v in md.modelVariables:
            if v.causality in ("input", "output") and v.type in ("Real", "Float64"):
                connector = ET.SubElement(connectors, f"{{{ns['ssd']}}}Connector",
                                          {"name": v.name, "kind": v.causality})
                attributes = {"unit": v.unit} if v.unit else {}
                ET.SubElement(connector, f"{{{ns['ssc']}}}Real", attributes)
        if bound[name]:
            bindings = ET.SubElement(element, f"{{{ns['ssd']}}}ParameterBindings")
            binding = ET.SubElement(bindings, f"{{{ns['ssd']}}}ParameterBinding")
            values = ET.SubElement(binding, f"{{{ns['ssd']}}}ParameterValues")
            parameter_set = ET.SubElement(values, f"{{{ns['ssv']}}}ParameterSet",
                                          {"version": "1.0", "name": SSP_PARAMETER_SET})
            parameters = ET.SubElement(parameter_set, f"{{{ns['ssv']}}}Parameters")
            for key, value in bound[name].items():
                if key not in variables:
                    raise InputError(f"components.{name}.start", key, "a variable of the FMU")
                parameter = ET.SubElement(parameters, f"{{{ns['ssv']}}}Parameter", {"name": key})
                kind = variables[key].type
                if kind in ("Real", "Float64"):
                    number = quantity(value, variables[key].unit, f"components.{name}.start.{key}")
                    ET.SubElement(parameter, f"{{{ns['ssv']}}}Real", {"value": repr(float(number))})
                elif kind == "Boolean":
                    ET.SubElement(parameter, f"{{{ns['ssv']}}}Boolean", {"value": str(bool(value)).lower()})
                else:
                    ET.SubElement(parameter, f"{{{ns['ssv']}}}Integer", {"value": str(int(value))})
    connections = ET.SubElement(system_element, f"{{{ns['ssd']}}}Connections")
    for link in scenario.connections:
        start_unit, _, start_var = link.source.partition(".")
        end_unit, _, end_var = link.target.partition(".")
        if start_unit in constants:
            continue
        connection = ET.SubElement(connections, f"{{{ns['ssd']}}}Connection", {
            "startElement": start_unit, "startConnector": start_var,
            "endElement": end_unit, "endConnector": end_var})
        scale, offset = _link_conversion(descriptions, link)
        if (scale, offset) != (1.0, 0.0):
            ET.SubElement(connection, f"{{{ns['ssc']}}}LinearTransformation",
                          {"factor": repr(scale), "offset": repr(offset)})
    master = scenario.master
    experiment = ET.SubElement(root, f"{{{ns['ssd']}}}DefaultExperiment",
                               {"startTime": repr(master["start_time"]),
                                "stopTime": repr(master["stop_time"])})
    annotations = ET.SubElement(experiment, f"{{{ns['ssd']}}}Annotations")
    annotation = ET.SubElement(annotations, f"{{{ns['ssc']}}}Annotation", {"type": OSP_ANNOTATION})
    algorithm = ET.SubElement(annotation, f"{{{ns['osp']}}}Algorithm")
    ET.SubElement(algorithm, f"{{{ns['osp']}}}FixedStepAlgorithm",
                  {"baseStepSize": repr(master["step"])})
    out_path.parent.mkdir(parents=True, exist_ok=True)
    with zipfile.ZipFile(out_path, "w", zipfile.ZIP_DEFLATED) as archive:
        archive.writestr("SystemStructure.ssd", ET.tostring(root, encoding="unicode", xml_declaration=True))
        for name, path in paths.items():
            archive.write(path, f"resources/{name}.fmu")
    return out_path


def _block_units(scenario: Scenario, system, block) -> tuple:
    """(input units, output units) of a block's FMU: the block's own, and where it declares
    none the unit of the port it is connected to (an FMU port without a unit is
    dimensionless, "1"); InputError naming the port when neither side declares one."""
    def partner_unit(port, ends):
        for link in scenario.connections:
            near, far = (link.target, link.source) if ends == "input" else (link.source, link.target)
            if near == f"{block.name}.{port}":
                unit, _, variable = far.partition(".")
                other = system.elements[unit]
                names, units = ((other.outputs, other.output_units) if ends == "input"
                                else (other.inputs, other.input_units))
                found = units[names.index(variable)]
                if found is not None or other.strict_units:
                    return found or "1"
        raise InputError(f"blocks.{block.name}.{port}", None,
                         "a unit: declare one (`unit`), or connect the port to an FMU port")

    return ([unit or partner_unit(port, "input") for port, unit in zip(block.inputs, block.input_units)],
            [unit or partner_unit(port, "output") for port, unit in zip(block.outputs, block.output_units)])


def _require_outputs(scenario: Scenario, descriptions: dict) -> None:
    """Refuse a connection from an FMU variable that is not an output: `pamarm run` reads an
    observed local variable, an SSP importer connects outputs only."""
    for link in scenario.connections:
        unit, _, variable = link.source.partition(".")
        if unit not in descriptions:
            continue
        causality = next(v.causality for v in descriptions[unit].modelVariables if v.name == variable)
        if causality != "output":
            raise InputError(f"connection {link.source} -> {link.target}", link.source,
                             f"an output of the FMU ({variable} is {causality}: an SSP connects "
                             "outputs only)")


def _constant_at_target(block, output: str, descriptions: dict, link) -> float:
    """The value a constant block's output gives the FMU input it drives, in the input's unit
    (the block holds it in its own unit, gauge already added)."""
    k = block.outputs.index(output)
    value, unit = float(block.y[k]), block.output_units[k]
    if unit is None or not link.check_units:
        return value
    target, _, variable = link.target.partition(".")
    md = descriptions[target]
    target_unit = next(v.unit for v in md.modelVariables if v.name == variable)
    scale, offset = conversion(unit, target_unit, (), md.unitDefinitions)
    return scale * value + offset


def _link_conversion(descriptions, link):
    def unit(end):
        name, _, variable = end.partition(".")
        md = descriptions[name]
        for v in md.modelVariables:
            if v.name == variable:
                return v.unit, md.unitDefinitions
        raise InputError("connection", end, "a variable of the FMU")

    if not link.check_units:
        return 1.0, 0.0
    (a, da), (b, db) = unit(link.source), unit(link.target)
    return conversion(a, b, da, db)
