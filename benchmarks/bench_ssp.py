"""Stepping time of the exported three_section_motions (`pamarm ssp`, the Jacobi master as the
importers run it) in pamarm, ecos (ecospy), libcosim (libcosimpy) and the FMU container of
fmu-manipulation-toolbox (in fmpy), side by side in one run: microseconds per 1 ms
communication step, median and worst of REPEATS runs each, loading and initialization left
out. The same system in each: supply, nine valves, nine chambers, the three-section arm, the
command table and the flow sum as FMUs.

Also the arm's own doStep inside the shipped three_section_motions (Gauss-Seidel, the chamber
pressures handed to the arm with their slopes): the arm FMU replayed alone on the inputs the
co-simulation gave it at every step, doStep timed alone (arm_in_three_section_motions).

Prints figures and the machine's load; asserts nothing.
"""

import ctypes
import os
import statistics
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

SCENARIO = Path(__file__).resolve().parents[1] / "scenarios" / "three_section_motions.toml"
STOP = 2.0
"""Seconds simulated per run: the fill of the distal and medial PAMs (the arm moving)."""
REPEATS = 5
H = 1e-3


def _scenario(**overrides):
    from pamarm.scenarios.spec import load_scenario

    return load_scenario(SCENARIO).override({"master.stop_time": STOP, **overrides})


def pamarm_per_step(scenario) -> float:
    """Seconds per step of `pamarm run` (the compiled loop, recording every 10 ms), stepping only."""
    from pamarm.scenarios.runner import run_scenario

    with tempfile.TemporaryDirectory() as out:
        stats = run_scenario(scenario, out, plots=False, progress=False, echo=lambda s: None,
                             variants=[0])[0][1].stats
    return (stats["wall_time"] - stats["setup_time"]) / (stats["simulated_time"] / H)


def container_per_step(container: Path) -> float:
    """Seconds per step of the container through fmpy's raw fmi2DoStep (after initialization)."""
    from fmpy import extract, read_model_description
    from fmpy.fmi2 import FMU2Slave

    description = read_model_description(str(container))
    slave = FMU2Slave(guid=description.guid, unzipDirectory=extract(str(container)),
                      modelIdentifier=description.coSimulation.modelIdentifier, instanceName="c")
    slave.instantiate()
    slave.setupExperiment(startTime=0.0, stopTime=STOP)
    slave.enterInitializationMode()
    slave.exitInitializationMode()
    n = int(round(STOP / H))
    component, step = slave.component, slave.fmi2DoStep
    start = time.perf_counter()
    for k in range(n):
        if step(component, k * H, H, 1) != 0:
            raise RuntimeError(f"container doStep {k} failed")
    elapsed = time.perf_counter() - start
    slave.terminate()
    slave.freeInstance()
    return elapsed / n


def arm_in_three_section_motions() -> dict:
    """The arm FMU's doStep per 1 ms step in the shipped three_section_motions (first variant,
    its 8 s, Gauss-Seidel, input derivatives for the arm), replayed: the co-simulation records the
    chamber pressures at every step; the arm FMU alone then gets at step n the pressures of
    t_n and their slope over the last step (what the master hands it) and its doStep is timed
    alone. Returns {"median", "worst"} over REPEATS replays, seconds per step, and "q_error":
    the largest difference of the replayed q from the co-simulation's (m): the replay did the
    co-simulation's work."""
    from fmpy import extract, read_model_description
    from fmpy.fmi2 import FMU2Slave

    from pamarm.scenarios.runner import fmu_paths, run_scenario

    from pamarm.scenarios.spec import load_scenario

    scenario = load_scenario(SCENARIO).override({"master.output_interval": "1ms"})
    with tempfile.TemporaryDirectory() as out:
        frame = run_scenario(scenario, out, plots=False, progress=False, echo=lambda s: None,
                             variants=[0])[0][1].frame
    pressures = np.column_stack([frame[f"chamber{k}.p"].to_numpy() for k in range(1, 10)])
    q_cosim = np.column_stack([frame[f"arm.q[{k}]"].to_numpy() for k in range(1, 10)])[1:]
    slopes = np.vstack([np.zeros((1, 9)), np.diff(pressures, axis=0) / H])
    path = fmu_paths(scenario)["arm"]
    description = read_model_description(str(path))
    references = {v.name: v.valueReference for v in description.modelVariables}
    vr = (ctypes.c_uint * 9)(*[references[f"p[{k}]"] for k in range(1, 10)])
    vr_q = (ctypes.c_uint * 9)(*[references[f"q[{k}]"] for k in range(1, 10)])
    q, q_error = (ctypes.c_double * 9)(), 0.0
    orders = (ctypes.c_int * 9)(*([1] * 9))
    directory = extract(str(path))
    figures = []
    for _ in range(REPEATS):
        slave = FMU2Slave(guid=description.guid, unzipDirectory=directory,
                          modelIdentifier=description.coSimulation.modelIdentifier, instanceName="arm")
        slave.instantiate()
        slave.setupExperiment(startTime=0.0)
        slave.enterInitializationMode()
        slave.fmi2SetReal(slave.component, vr, 9, (ctypes.c_double * 9)(*pressures[0]))
        slave.exitInitializationMode()
        component, spent = slave.component, 0.0
        for n in range(len(pressures) - 1):
            slave.fmi2SetReal(component, vr, 9, (ctypes.c_double * 9)(*pressures[n]))
            slave.fmi2SetRealInputDerivatives(component, vr, 9, orders, (ctypes.c_double * 9)(*slopes[n]))
            start = time.perf_counter()
            status = slave.fmi2DoStep(component, n * H, H, 1)
            spent += time.perf_counter() - start
            if status != 0:
                raise RuntimeError(f"arm doStep {n} failed")
            if not figures:
                slave.fmi2GetReal(component, vr_q, 9, q)
                q_error = max(q_error, float(np.max(np.abs(np.array(q) - q_cosim[n]))))
        slave.terminate()
        slave.freeInstance()
        figures.append(spent / (len(pressures) - 1))
    return {"median": statistics.median(figures), "worst": max(figures), "q_error": q_error}


def main() -> int:
    from pamarm.fmu.container import build_container
    from pamarm.fmu.importers import run_ssp
    from pamarm.scenarios.runner import fmu_paths
    from pamarm.scenarios.ssp import SSP_PARAMETER_SET, export_ssp

    scenario = _scenario(**{"master.algorithm": "jacobi", "master.input_derivatives": False})
    with tempfile.TemporaryDirectory() as folder:
        archive = export_ssp(scenario, fmu_paths(scenario), Path(folder) / "motions.ssp",
                             warn=lambda message: None)
        container = build_container(archive, Path(folder) / "motions_container.fmu")
        measures = {"pamarm run (Jacobi)": lambda: pamarm_per_step(scenario),
                    "ecos (ecospy)": lambda: float(run_ssp("ecospy", archive, STOP, H, [],
                                                           SSP_PARAMETER_SET)["seconds_per_step"]),
                    "libcosim (libcosimpy)": lambda: float(run_ssp("libcosimpy", archive, STOP, H, [],
                                                                   SSP_PARAMETER_SET)["seconds_per_step"]),
                    "FMU container in fmpy": lambda: container_per_step(container)}
        runs = {name: [] for name in measures}
        for _ in range(REPEATS):   # interleaved, so that a change of the machine's load hits all
            for name, measure in measures.items():
                runs[name].append(measure())
    load = os.getloadavg()
    print(f"three_section_motions exported ({STOP:g} s, 1 ms steps, 22 FMUs), {REPEATS} runs each, "
          f"load average {load[0]:.1f} / {load[1]:.1f} / {load[2]:.1f}:")
    reference = statistics.median(runs["pamarm run (Jacobi)"])
    for name, values in runs.items():
        median = statistics.median(values)
        print(f"  {name:24s} median {median * 1e6:6.1f} us/step, worst {max(values) * 1e6:6.1f}"
              f"  ({median / reference:.2f} x pamarm)")
    arm = arm_in_three_section_motions()
    print(f"arm doStep in three_section_motions (shipped: Gauss-Seidel, input derivatives, 1e-5), "
          f"replayed: median {arm['median'] * 1e6:.1f} us/step, worst {arm['worst'] * 1e6:.1f} "
          f"(replayed q within {arm['q_error']:.1e} m of the co-simulation's), load average "
          f"{os.getloadavg()[0]:.1f}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
