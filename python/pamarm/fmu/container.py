"""An exported SSP (pamarm.scenarios.ssp.export_ssp) as one FMU: the FMU container of
fmu-manipulation-toolbox, which embeds the system's FMUs and steps them in parallel at one
step (its default mode), as the Jacobi master does.

The toolbox's SSP reader takes the components and connections only, so build_container adds
what it leaves out: the step (the SSD's OSP annotation; the container would take the FMUs'
default step instead) and the parameter bindings (as start values of the embedded FMUs). A
connection with a unit conversion (LinearTransformation), which the container would wire
without it, is refused naming the connection. Every connected signal is exposed as a local
variable of the container, named "<component>.<variable>", so that it can be read.
fmu-manipulation-toolbox is imported here only (a test extra, like the importers).
"""

from __future__ import annotations

import shutil
import tempfile
import xml.etree.ElementTree as ET
import zipfile
from pathlib import Path

from ..errors import InputError

SSD = "{http://ssp-standard.org/SSP1/SystemStructureDescription}"
SSV = "{http://ssp-standard.org/SSP1/SystemStructureParameterValues}"
SSC = "{http://ssp-standard.org/SSP1/SystemStructureCommon}"
OSP = "{http://opensimulationplatform.com/SSP/OSPAnnotations}"


def read_system(ssp_path) -> dict:
    """What build_container needs of an SSP archive: {"step": s, "start": {component:
    {variable: value}}, "conversions": ["a.x -> b.y", ...]} (conversions: the connections
    with a LinearTransformation)."""
    with zipfile.ZipFile(ssp_path) as archive:
        root = ET.fromstring(archive.read("SystemStructure.ssd"))
    algorithm = root.find(f"{SSD}DefaultExperiment//{OSP}FixedStepAlgorithm")
    if algorithm is None:
        raise InputError("SystemStructure.ssd DefaultExperiment", str(ssp_path),
                         "an osp:FixedStepAlgorithm baseStepSize (as pamarm ssp writes)")
    start = {}
    for component in root.iter(f"{SSD}Component"):
        values = start.setdefault(component.get("name"), {})
        for parameter in component.iter(f"{SSV}Parameter"):
            value = next(iter(parameter))
            values[parameter.get("name")] = value.get("value")
    conversions = [f"{c.get('startElement')}.{c.get('startConnector')} -> "
                   f"{c.get('endElement')}.{c.get('endConnector')}"
                   for c in root.iter(f"{SSD}Connection") if c.find(f"{SSC}LinearTransformation") is not None]
    return {"step": float(algorithm.get("baseStepSize")), "start": start, "conversions": conversions}


def build_container(ssp_path, out_path, multi_thread: bool = False) -> Path:
    """Write the FMU container (FMI 2 Co-Simulation) of the SSP archive to out_path: its FMUs
    stepped in parallel at the SSD's step, with the SSD's parameter values as start values
    and every connected signal readable as "<component>.<variable>". multi_thread: one
    thread per embedded FMU (the toolbox's -mt). Raises InputError for a connection with a
    unit conversion."""
    from fmu_manipulation_toolbox.assembly import Assembly

    system = read_system(ssp_path)
    if system["conversions"]:
        raise InputError("connection", system["conversions"][0],
                         "a connection without unit conversion (the container wires "
                         "LinearTransformations as plain links)")
    out_path = Path(out_path)
    with tempfile.TemporaryDirectory() as scratch:
        folder = Path(scratch)
        shutil.copy(ssp_path, folder / "system.ssp")
        assembly = Assembly("system.ssp", default_step_size=system["step"], default_mt=multi_thread,
                            fmu_directory=folder)
        root = assembly.root
        root.auto_local = True
        for component, values in system["start"].items():
            for variable, value in values.items():
                root.add_start_value(f"{component}.fmu", variable, value)
        assembly.make_fmu()
        out_path.parent.mkdir(parents=True, exist_ok=True)
        shutil.move(str(folder / "system.fmu"), out_path)
    return out_path
