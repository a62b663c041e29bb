"""A scenario as an SSP archive (System Structure and Parameterization 1.0) for OMSimulator,
libcosim and ecos: SystemStructure.ssd, the FMUs in resources/, start values as parameter
bindings, unit conversions as linear transformations."""

import xml.etree.ElementTree as ET
import zipfile
from pathlib import Path

from ..errors import InputError
from ..units import conversion, quantity
from .spec import Scenario

SSP_PARAMETER_SET = "start"
"""Name of every component's parameter set in an exported SSP (ecos applies one name at init)."""


def export_ssp(scenario: Scenario, fmu_paths: dict, out_path) -> Path:
    """Write the scenario as an SSP archive: SystemStructure.ssd, the FMUs in resources/, the
    start values as parameter bindings, unit conversions as linear transformations.

    Only constant blocks can be expressed (as parameter bindings of the inputs they drive);
    other Python blocks raise InputError naming them. Every component's bindings form a
    parameter set named SSP_PARAMETER_SET, so ecos applies them all with
    `init(parameter_set="start")`.
    """
    ns = {"ssd": "http://ssp-standard.org/SSP1/SystemStructureDescription",
          "ssc": "http://ssp-standard.org/SSP1/SystemStructureCommon",
          "ssv": "http://ssp-standard.org/SSP1/SystemStructureParameterValues"}
    for prefix, uri in ns.items():
        ET.register_namespace(prefix, uri)
    constants = {s.name: s for s in scenario.blocks if s.type == "constant"}
    others = [s.name for s in scenario.blocks if s.type != "constant"]
    if others:
        raise InputError("ssp export", others, "a scenario whose blocks are all constants (Python blocks have no FMU)")
    from fmpy import read_model_description

    descriptions = {c.name: read_model_description(str(fmu_paths[c.name])) for c in scenario.components}
    root = ET.Element(f"{{{ns['ssd']}}}SystemStructureDescription", {"version": "1.0", "name": scenario.name})
    system = ET.SubElement(root, f"{{{ns['ssd']}}}System", {"name": scenario.name})
    elements = ET.SubElement(system, f"{{{ns['ssd']}}}Elements")
    bound = {c.name: dict(c.start) for c in scenario.components}
    for link in scenario.connections:
        unit, _, variable = link.source.partition(".")
        if unit in constants:
            block = constants[unit]
            values = block.options.get("values", {"value": block.options.get("value")})
            target_unit, _, target_var = link.target.partition(".")
            bound[target_unit][target_var] = values[variable] if isinstance(values, dict) else values
    if scenario.payload:
        unit, _, variable = scenario.payload["target"].partition(".")
        bound[unit][variable] = scenario.payload["mass"]
    for component in scenario.components:
        md = descriptions[component.name]
        variables = {v.name: v for v in md.modelVariables}
        element = ET.SubElement(elements, f"{{{ns['ssd']}}}Component", {
            "name": component.name, "type": "application/x-fmu-sharedlibrary",
            "source": f"resources/{component.name}.fmu"})
        connectors = ET.SubElement(element, f"{{{ns['ssd']}}}Connectors")
        for v in md.modelVariables:
            if v.causality in ("input", "output") and v.type in ("Real", "Float64"):
                connector = ET.SubElement(connectors, f"{{{ns['ssd']}}}Connector",
                                          {"name": v.name, "kind": v.causality})
                attributes = {"unit": v.unit} if v.unit else {}
                ET.SubElement(connector, f"{{{ns['ssc']}}}Real", attributes)
        if bound[component.name]:
            bindings = ET.SubElement(element, f"{{{ns['ssd']}}}ParameterBindings")
            binding = ET.SubElement(bindings, f"{{{ns['ssd']}}}ParameterBinding")
            values = ET.SubElement(binding, f"{{{ns['ssd']}}}ParameterValues")
            parameter_set = ET.SubElement(values, f"{{{ns['ssv']}}}ParameterSet",
                                          {"version": "1.0", "name": SSP_PARAMETER_SET})
            parameters = ET.SubElement(parameter_set, f"{{{ns['ssv']}}}Parameters")
            for key, value in bound[component.name].items():
                if key not in variables:
                    raise InputError(f"components.{component.name}.start", key, "a variable of the FMU")
                parameter = ET.SubElement(parameters, f"{{{ns['ssv']}}}Parameter", {"name": key})
                kind = variables[key].type
                if kind in ("Real", "Float64"):
                    number = quantity(value, variables[key].unit, f"components.{component.name}.start.{key}")
                    ET.SubElement(parameter, f"{{{ns['ssv']}}}Real", {"value": repr(float(number))})
                elif kind == "Boolean":
                    ET.SubElement(parameter, f"{{{ns['ssv']}}}Boolean", {"value": str(bool(value)).lower()})
                else:
                    ET.SubElement(parameter, f"{{{ns['ssv']}}}Integer", {"value": str(int(value))})
    connections = ET.SubElement(system, f"{{{ns['ssd']}}}Connections")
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
    ET.SubElement(root, f"{{{ns['ssd']}}}DefaultExperiment",
                  {"startTime": repr(master["start_time"]), "stopTime": repr(master["stop_time"])})
    out_path = Path(out_path)
    out_path.parent.mkdir(parents=True, exist_ok=True)
    with zipfile.ZipFile(out_path, "w", zipfile.ZIP_DEFLATED) as archive:
        archive.writestr("SystemStructure.ssd", ET.tostring(root, encoding="unicode", xml_declaration=True))
        for component in scenario.components:
            archive.write(fmu_paths[component.name], f"resources/{component.name}.fmu")
    return out_path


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
