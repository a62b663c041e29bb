"""Co-simulation speed: orchestrator overhead per FMU per step against fmpy's raw calls, and the
real-time factor of the three-section arm with nine valves, nine chambers and a supply.

FMUs: the project's own (pamarm.fmu.build_fmu) when the builder is installed; otherwise any
FMI 2 Co-Simulation FMU given as PAMARM_BENCH_FMU (e.g. a Reference FMU such as VanDerPol).
Prints figures; asserts nothing.
"""

import ctypes
import os
import sys
import time
from pathlib import Path

from fmpy import extract, read_model_description
from fmpy.fmi2 import FMU2Slave

from pamarm.cosim import FmuSlave, Master, System

STEPS = 20000
H = 1e-3
REPEATS = 3


def raw_fmpy_per_step(path: Path) -> float:
    """Seconds per step of SetReal + DoStep + GetReal through fmpy's FMU2Slave with preallocated arrays."""
    md = read_model_description(str(path))
    directory = extract(str(path))
    fmu = FMU2Slave(guid=md.guid, unzipDirectory=directory,
                    modelIdentifier=md.coSimulation.modelIdentifier, instanceName="raw")
    fmu.instantiate()
    fmu.setupExperiment(startTime=0.0)
    fmu.enterInitializationMode()
    fmu.exitInitializationMode()
    inputs = [v.valueReference for v in md.modelVariables if v.causality == "input" and v.type == "Real"]
    outputs = [v.valueReference for v in md.modelVariables if v.causality == "output" and v.type == "Real"]
    vr_in, vr_out = (ctypes.c_uint * len(inputs))(*inputs), (ctypes.c_uint * len(outputs))(*outputs)
    u, y = (ctypes.c_double * len(inputs))(), (ctypes.c_double * len(outputs))()
    c = fmu.component
    t = 0.0
    start = time.perf_counter()
    for n in range(STEPS):
        if inputs:
            fmu.fmi2SetReal(c, vr_in, len(inputs), u)
        fmu.fmi2DoStep(c, t, H, 1)
        fmu.fmi2GetReal(c, vr_out, len(outputs), y)
        t += H
    elapsed = time.perf_counter() - start
    fmu.terminate()
    fmu.freeInstance()
    return elapsed / STEPS


def orchestrator_per_step(path: Path, copies: int = 1) -> float:
    """Seconds per FMU per step of the Master running `copies` unconnected instances (recording on)."""
    system = System()
    for i in range(copies):
        system.add(FmuSlave(f"fmu{i}", path))
    result = Master(system, H, "jacobi").run(STEPS * H, progress=False)
    return result.stats["wall_time"] / STEPS / copies


def arm_real_time_factor():
    """Stats of the best of REPEATS runs of scenarios/three_section_motions.toml (first variant, its
    8 s: fill, hold and exhaust) = supply + 9 valves + 9 chambers + 3-section arm at 1 ms."""
    import tempfile

    from pamarm.scenarios.runner import run_scenario
    from pamarm.scenarios.spec import load_scenario

    path = Path(__file__).resolve().parents[1] / "scenarios" / "three_section_motions.toml"
    scenario = load_scenario(path)
    with tempfile.TemporaryDirectory() as out:
        runs = [run_scenario(scenario, out, plots=False, progress=False, echo=lambda s: None, variants=[0])[0][1].stats
                for _ in range(REPEATS)]
    return max(runs, key=lambda stats: stats["stepping_real_time_factor"])


def pneumatics_real_time_factor():
    """Real-time factor of supply + 9 valves + 9 chambers alone (chambers at rest length), 1 ms."""
    from pamarm.cosim import Sum, Table
    from pamarm.fmu import build_fmu

    system = System()
    system.add(FmuSlave("supply", build_fmu("regulated_supply", fmi_version=2, pressure=653.325e3)))
    system.add(Table("commands", [0.0, 0.1, 0.1, 1.0], [[0.0] * 9, [0.0] * 9, [1.0] * 9, [1.0] * 9],
                     [f"y{i}" for i in range(1, 10)], "1", "hold"))
    system.add(Sum("drawn", [f"in{i}" for i in range(1, 10)], unit="kg/s"))
    for i in range(1, 10):
        system.add(FmuSlave(f"valve{i}", build_fmu("proportional_valve", fmi_version=2)))
        system.add(FmuSlave(f"chamber{i}", build_fmu("pam_chamber", fmi_version=2)))
        system.connect(f"commands.y{i}", f"valve{i}.u")
        system.connect("supply.p", f"valve{i}.p_supply")
        system.connect(f"chamber{i}.p", f"valve{i}.p_chamber")
        system.connect(f"valve{i}.m_flow_chamber", f"chamber{i}.m_flow")
        system.connect(f"valve{i}.m_flow_supply", f"drawn.in{i}")
    system.connect("drawn.y", "supply.m_flow", loop_breaker=True)
    return max((Master(system, H).run(1.0, progress=False).stats for _ in range(REPEATS)),
               key=lambda stats: stats["stepping_real_time_factor"])


def main():
    path = os.environ.get("PAMARM_BENCH_FMU")
    if path is None:
        try:
            from pamarm.fmu import build_fmu
        except ImportError:
            print("no FMU: install the FMU builder (pamarm.fmu) or set PAMARM_BENCH_FMU to an FMI 2 CS FMU")
            return 0
        path = build_fmu("proportional_valve", fmi_version=2)
    path = Path(path)
    raw = min(raw_fmpy_per_step(path) for _ in range(3))
    ours = min(orchestrator_per_step(path) for _ in range(3))
    ours4 = min(orchestrator_per_step(path, 4) for _ in range(3))
    marginal = (4 * ours4 - ours) / 3
    print(f"FMU {path.name}: fmpy raw SetReal+DoStep+GetReal {raw * 1e6:.2f} us/step")
    print(f"orchestrator, 1 FMU:  {ours * 1e6:.2f} us per FMU per step  ({ours / raw:.2f} x raw)")
    print(f"orchestrator, 4 FMUs: {ours4 * 1e6:.2f} us per FMU per step  ({ours4 / raw:.2f} x raw)")
    print(f"marginal cost of one more FMU: {marginal * 1e6:.2f} us per step  ({marginal / raw:.2f} x raw)")
    stats = pneumatics_real_time_factor()
    steps = stats["simulated_time"] / H
    print(f"supply + 9 valves + 9 chambers (CS), 1 ms, valves opening: {stats['units']} units, "
          f"{stats['stepping_real_time_factor']:.1f} x real time stepping "
          f"({(stats['wall_time'] - stats['setup_time']) / steps * 1e6:.1f} us per step), "
          f"{stats['real_time_factor']:.1f} x with {stats['setup_time'] * 1e3:.0f} ms setup")
    try:
        stats = arm_real_time_factor()
    except Exception as error:  # the arm FMUs may not be buildable here
        print(f"three-section arm real-time factor: not measured ({error})")
    else:
        steps = stats["simulated_time"] / H
        print(f"three-section arm + supply + 9 valves + 9 chambers, 1 ms: {stats['units']} units, "
              f"{stats['stepping_real_time_factor']:.1f} x real time stepping "
              f"({(stats['wall_time'] - stats['setup_time']) / steps * 1e6:.1f} us per step), "
              f"{stats['real_time_factor']:.1f} x with {stats['setup_time'] * 1e3:.0f} ms setup "
              f"({stats['simulated_time']:.0f} s simulated)")
    return 0


if __name__ == "__main__":
    sys.exit(main())
