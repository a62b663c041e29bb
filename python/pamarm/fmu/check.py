"""Check built FMUs: fmpy validation plus a smoke simulation as ME and as CS.

open_fmu() instantiates an FMU with fmpy's low-level classes and collects the log
messages, for tests, benchmarks and the check.
"""

from __future__ import annotations

import zipfile
from pathlib import Path

from fmpy import calloc, extract, free, read_model_description, simulate_fmu
from fmpy.fmi2 import (FMU2Model, FMU2Slave, fmi2CallbackAllocateMemoryTYPE,
                       fmi2CallbackFreeMemoryTYPE, fmi2CallbackFunctions, fmi2CallbackLoggerTYPE)
from fmpy.fmi3 import FMU3Model, FMU3Slave
from fmpy.validation import validate_fmu

from ..errors import InputError


class OpenFmu:
    """An instantiated FMU: .fmu (fmpy object), .vr (name -> value reference), .messages."""

    def __init__(self, path, interface="CoSimulation", instance_name="instance", unzip_dir=None,
                 logging_on=False):
        if interface not in ("CoSimulation", "ModelExchange"):
            raise InputError("interface", interface, "CoSimulation or ModelExchange")
        self.path = Path(path)
        self.description = read_model_description(str(path))
        self.version = int(self.description.fmiVersion[0])
        self.unzip_dir = unzip_dir or extract(str(path))
        self.vr = {v.name: v.valueReference for v in self.description.modelVariables}
        self.messages = []
        kind = self.description.coSimulation if interface == "CoSimulation" \
            else self.description.modelExchange
        classes = {(2, "CoSimulation"): FMU2Slave, (2, "ModelExchange"): FMU2Model,
                   (3, "CoSimulation"): FMU3Slave, (3, "ModelExchange"): FMU3Model}
        guid = self.description.guid if self.version == 2 else self.description.instantiationToken
        self.fmu = classes[(self.version, interface)](
            guid=guid, unzipDirectory=self.unzip_dir, modelIdentifier=kind.modelIdentifier,
            instanceName=instance_name)
        if self.version == 2:
            self._callbacks = fmi2CallbackFunctions()
            self._callbacks.logger = fmi2CallbackLoggerTYPE(self._log2)
            self._callbacks.allocateMemory = fmi2CallbackAllocateMemoryTYPE(calloc)
            self._callbacks.freeMemory = fmi2CallbackFreeMemoryTYPE(free)
            self.fmu.instantiate(callbacks=self._callbacks, loggingOn=logging_on)
        else:
            self.fmu.instantiate(loggingOn=logging_on, logMessage=self._log3)

    def _log2(self, environment, instance_name, status, category, message):
        self.messages.append((status, message.decode(errors="replace")))

    def _log3(self, environment, status, category, message):
        self.messages.append((status, message.decode(errors="replace")))

    def initialize(self, start_time=0.0, stop_time=None, tolerance=None, start_values=None):
        """Set start values, enter and exit initialization mode (CS: then in step mode)."""
        if self.version == 2:
            self.fmu.setupExperiment(tolerance=tolerance, startTime=start_time, stopTime=stop_time)
        if self.version == 3:
            self.fmu.enterInitializationMode(tolerance=tolerance, startTime=start_time,
                                             stopTime=stop_time)
        for name, value in (start_values or {}).items():
            self.set(name, value)
        if self.version == 2:
            self.fmu.enterInitializationMode()
        self.fmu.exitInitializationMode()

    def set(self, name, value):
        """Set one Float64 variable by name."""
        if self.version == 2:
            self.fmu.setReal([self.vr[name]], [float(value)])
        else:
            self.fmu.setFloat64([self.vr[name]], [float(value)])

    def get(self, *names):
        """Get Float64 variables by name (a list)."""
        vrs = [self.vr[n] for n in names]
        return self.fmu.getReal(vrs) if self.version == 2 else self.fmu.getFloat64(vrs)

    def free(self):
        self.fmu.freeInstance()


def smoke_run(path, stop_time=None) -> list:
    """Simulate the FMU as ME and as CS over its default experiment; return problems."""
    problems = []
    for fmi_type in ("ModelExchange", "CoSimulation"):
        try:
            result = simulate_fmu(str(path), fmi_type=fmi_type, stop_time=stop_time)
        except Exception as error:  # an importer failure is a finding, not a crash
            problems.append(f"{fmi_type}: {error}")
            continue
        for name in result.dtype.names:
            if not all(abs(v) < float("inf") for v in result[name]):
                problems.append(f"{fmi_type}: {name} is not finite")
    return problems


def check_fmu(path, stop_time=None) -> list:
    """Problems of one FMU: fmpy.validation.validate_fmu plus the smoke run; [] = fine."""
    problems = list(validate_fmu(str(path)))
    if not problems:
        problems += smoke_run(path, stop_time)
    return problems


def _require_fmu_archive(path: Path) -> None:
    """Refuse a file that is not an FMU archive (a zip holding modelDescription.xml) with
    one line naming it, before any FMU of the folder is checked."""
    try:
        with zipfile.ZipFile(path) as archive:
            archive.getinfo("modelDescription.xml")
    except (zipfile.BadZipFile, KeyError, OSError):
        raise InputError("fmu", str(path), "an FMU: a zip archive holding modelDescription.xml") \
            from None


def check_directory(directory) -> dict:
    """check_fmu for every .fmu in directory (or for the one .fmu file it names): {file name:
    problems}. A file that is no FMU archive raises InputError before anything is checked."""
    directory = Path(directory)
    files = [directory] if directory.suffix == ".fmu" and directory.is_file() \
        else sorted(directory.glob("*.fmu"))
    if not files:
        raise InputError("directory", str(directory), "a folder with .fmu files, or a .fmu file")
    for path in files:
        _require_fmu_archive(path)
    return {f.name: check_fmu(f) for f in files}
