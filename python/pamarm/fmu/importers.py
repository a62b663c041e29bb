"""Run an FMI 2 CS FMU, or a whole system as an SSP archive, in the independent importers
ecos (ecospy) and libcosim (libcosimpy).

Each run happens in a subprocess: a crash of an importer cannot take the caller down,
and ecos gets libtbb.so.12 (from the tbb wheel) on LD_LIBRARY_PATH. Both return the
values of the requested variables after every communication step.
"""

from __future__ import annotations

import json
import os
import subprocess
import sys
import time
from pathlib import Path

import numpy as np

from ..errors import InputError, PamarmError

IMPORTERS = ("ecospy", "libcosimpy")


def _library_path() -> str:
    """Folders holding libtbb.so.12 in this environment (the tbb wheel puts it in <prefix>/lib)."""
    folders = [Path(sys.prefix) / "lib", Path(sys.base_prefix) / "lib"]
    found = [str(f) for f in folders if (f / "libtbb.so.12").exists()]
    return ":".join(found + [os.environ.get("LD_LIBRARY_PATH", "")]).strip(":")


def run_importer(importer: str, path, stop_time: float, step_size: float,
                 start_values: dict | None = None, outputs: list | None = None,
                 timeout: float = 300.0) -> dict:
    """Simulate the FMU in importer from 0 to stop_time; return {"time": ..., name: array}."""
    return _run_request({"importer": importer, "path": str(Path(path).resolve()),
                         "stop_time": stop_time, "step_size": step_size,
                         "start_values": start_values or {}, "outputs": outputs or []}, timeout)


def run_ssp(importer: str, path, stop_time: float, step_size: float, outputs: list,
            parameter_set: str, timeout: float = 300.0) -> dict:
    """Simulate an SSP archive (pamarm.scenarios.ssp.export_ssp) in importer for stop_time
    from its DefaultExperiment's start; outputs are "unit.variable" names. ecos takes
    step_size and applies parameter_set at init; libcosim takes the step and the parameter
    values from the SSD itself (step_size only sets how many steps make stop_time). Returns
    {"time": ..., name: array} after every step, and "seconds_per_step": the importer's
    time per step with the reads, over the steps after the first (libcosim initializes in
    its first)."""
    return _run_request({"importer": importer, "ssp": str(Path(path).resolve()),
                         "stop_time": stop_time, "step_size": step_size, "outputs": outputs,
                         "parameter_set": parameter_set}, timeout)


def _run_request(request: dict, timeout: float) -> dict:
    """Run one request in a subprocess (python -m pamarm.fmu.importers) and parse its result."""
    importer = request["importer"]
    if importer not in IMPORTERS:
        raise InputError("importer", importer, f"one of {IMPORTERS}")
    env = dict(os.environ, LD_LIBRARY_PATH=_library_path())
    result = subprocess.run([sys.executable, "-m", "pamarm.fmu.importers", json.dumps(request)],
                            capture_output=True, text=True, env=env, timeout=timeout)
    lines = [line for line in result.stdout.splitlines() if line.startswith("{")]
    if result.returncode != 0 or not lines:
        raise PamarmError(f"{importer} failed (exit {result.returncode}): {result.stderr[-2000:]}")
    data = json.loads(lines[-1])
    return {k: np.array(v) for k, v in data.items()}


def _value_references(path: str) -> dict:
    from fmpy import read_model_description
    return {v.name: v.valueReference for v in read_model_description(path).modelVariables}


def _run_ecospy(request: dict) -> dict:
    from ecospy import EcosSimulation, EcosSimulationStructure
    instance = "model"
    structure = EcosSimulationStructure()
    structure.add_model(instance, request["path"])
    if request["start_values"]:
        structure.add_parameter_set("start", {f"{instance}::{k}": v
                                              for k, v in request["start_values"].items()})
    simulation = EcosSimulation(structure=structure, step_size=request["step_size"])
    simulation.init(parameter_set="start" if request["start_values"] else None)
    n = int(round(request["stop_time"] / request["step_size"]))
    rows = {name: [] for name in request["outputs"]}
    times = []
    for _ in range(n):
        times.append(simulation.step())
        for name in rows:
            rows[name].append(simulation.get_real(f"{instance}::{name}"))
    simulation.terminate()
    simulation.free()
    return {"time": times, **rows}


def _run_libcosimpy(request: dict) -> dict:
    from libcosimpy.CosimExecution import CosimExecution
    from libcosimpy.CosimObserver import CosimObserver
    from libcosimpy.CosimSlave import CosimLocalSlave
    vrs = _value_references(request["path"])
    execution = CosimExecution.from_step_size(step_size=round(request["step_size"] * 1e9))
    index = execution.add_local_slave(CosimLocalSlave(fmu_path=request["path"],
                                                      instance_name="model"))
    for name, value in request["start_values"].items():
        execution.real_initial_value(index, vrs[name], float(value))
    observer = CosimObserver.create_last_value()
    execution.add_observer(observer)
    n = int(round(request["stop_time"] / request["step_size"]))
    refs = [vrs[name] for name in request["outputs"]]
    times, rows = [], {name: [] for name in request["outputs"]}
    for k in range(n):
        if not execution.step():
            raise PamarmError(f"libcosim step {k} failed")
        times.append((k + 1) * request["step_size"])
        for name, value in zip(request["outputs"], observer.last_real_values(index, refs)):
            rows[name].append(value)
    return {"time": times, **rows}


def _run_ssp_ecospy(request: dict) -> dict:
    from ecospy import EcosSimulation
    simulation = EcosSimulation(step_size=request["step_size"], ssp_path=request["ssp"])
    simulation.init(parameter_set=request["parameter_set"])
    names = {name: name.replace(".", "::", 1) for name in request["outputs"]}
    times, rows = [], {name: [] for name in names}
    n = int(round(request["stop_time"] / request["step_size"]))
    for k in range(n):
        simulation.step()
        times.append(simulation.get_time())
        for name, identifier in names.items():
            rows[name].append(simulation.get_real(identifier))
        if k == 0:
            start = time.perf_counter()
    stepping = (time.perf_counter() - start) / max(1, n - 1)
    simulation.terminate()
    simulation.free()
    return {"time": times, **rows, "seconds_per_step": stepping}


def _run_ssp_libcosimpy(request: dict) -> dict:
    from libcosimpy.CosimExecution import CosimExecution
    from libcosimpy.CosimObserver import CosimObserver
    execution = CosimExecution.from_ssp_file(ssp_path=request["ssp"])
    observer = CosimObserver.create_last_value()
    execution.add_observer(observer)
    read = []   # (name, slave index, value reference)
    for name in request["outputs"]:
        unit, _, variable = name.partition(".")
        index = execution.slave_index_from_instance_name(unit)
        references = {v.name.decode(): v.reference for v in execution.slave_variables(index)}
        read.append((name, index, references[variable]))
    times, rows = [], {name: [] for name in request["outputs"]}
    n = int(round(request["stop_time"] / request["step_size"]))
    for k in range(n):
        if not execution.step():
            raise PamarmError(f"libcosim step {k} failed")
        times.append((k + 1) * request["step_size"])
        for name, index, reference in read:
            rows[name].append(observer.last_real_values(index, [reference])[0])
        if k == 0:
            start = time.perf_counter()
    return {"time": times, **rows, "seconds_per_step": (time.perf_counter() - start) / max(1, n - 1)}


def main(argv=None) -> int:
    """Subprocess entry point: one JSON request in argv, one JSON result line on stdout."""
    request = json.loads((argv or sys.argv[1:])[0])
    runners = ({"ecospy": _run_ssp_ecospy, "libcosimpy": _run_ssp_libcosimpy} if "ssp" in request
               else {"ecospy": _run_ecospy, "libcosimpy": _run_libcosimpy})
    print(json.dumps(runners[request["importer"]](request)))
    return 0


if __name__ == "__main__":
    sys.exit(main())
