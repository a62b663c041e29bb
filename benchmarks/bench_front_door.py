"""Front-door speed: the wall time of `pamarm --help` and of every subcommand's --help, and the
set-up of a cached `pamarm run scenarios/three_section_motions.toml` next to its stepping.

(a) Each --help is a fresh process of the `pamarm` console script beside this interpreter,
    HELP_REPEATS times: median and worst.
(b) Each run is a fresh process doing what `pamarm run` does for the scenario's first variant
    (load the scenario, fmu_paths, build_system, Master.run; no result files, no plots) and
    reporting the wall clock (and its own CPU time up to the graph) after each phase. Set-up is from the process launch to the first
    master step: interpreter and imports, scenario and FMU cache look-up, the graph, then
    Master.run's own set-up (FMU instantiation, initialization, the compiled loop; its stats'
    setup_time). Stepping is Master.run's stepping time. The FMUs are built by a first,
    unmeasured run, so every measured run finds them in the cache. RUN_REPEATS runs: median
    and worst.
Prints figures; asserts nothing.
"""

import argparse
import json
import os
import statistics
import subprocess
import sys
import time
from pathlib import Path

HELP_REPEATS = 5
RUN_REPEATS = 3
SCENARIO = Path(__file__).resolve().parents[1] / "scenarios" / "three_section_motions.toml"
PAMARM = Path(sys.executable).with_name("pamarm")

RUN_CHILD = r"""
import json, sys, time
from pamarm.scenarios.runner import build_system, fmu_paths, master_for
from pamarm.scenarios.spec import load_scenario
marks = {"interpreter and imports": time.time()}
cpu = {"interpreter and imports": time.process_time()}
_, scenario = load_scenario(sys.argv[1]).variants()[0]
paths = fmu_paths(scenario)
marks["scenario and FMU cache"] = time.time()
cpu["scenario and FMU cache"] = time.process_time()
system = build_system(scenario, paths)
marks["graph"] = time.time()
cpu["graph"] = time.process_time()
m = scenario.master
stats = master_for(scenario, system).run(m["stop_time"], m["start_time"], output_interval=m["output_interval"],
                                         signals=scenario.outputs["signals"], progress=False).stats
print(json.dumps({"marks": marks, "cpu": cpu, "stats": stats}))
"""
"""The child process of one measured run; prints the wall clock after each phase and the run's stats."""


def commands(parser: argparse.ArgumentParser, prefix=()):
    """Every command path of the CLI: () for `pamarm` itself, then ('fmu',), ('fmu', 'build'), ..."""
    yield prefix
    for action in parser._actions:
        if isinstance(action, argparse._SubParsersAction):
            for name, subparser in action.choices.items():
                yield from commands(subparser, prefix + (name,))


def help_seconds(command) -> list:
    """Wall times of HELP_REPEATS fresh `pamarm <command> --help` processes."""
    times = []
    for _ in range(HELP_REPEATS):
        started = time.perf_counter()
        subprocess.run([str(PAMARM), *command, "--help"], check=True, capture_output=True)
        times.append(time.perf_counter() - started)
    return times


def measured_run() -> dict:
    """Seconds of each phase of one fresh run process, from its launch to its first master step,
    plus its stepping and simulated time."""
    launched = time.time()
    result = subprocess.run([sys.executable, "-c", RUN_CHILD, str(SCENARIO)], check=True,
                            capture_output=True, text=True)
    report = json.loads(result.stdout.strip().splitlines()[-1])
    phases, previous = {}, launched
    for phase, stamp in report["marks"].items():
        phases[phase] = stamp - previous
        previous = stamp
    stats = report["stats"]
    phases["instantiate and initialize (Master.run)"] = stats["setup_time"]
    phases["set-up"] = sum(phases.values())
    phases["stepping"] = stats["wall_time"] - stats["setup_time"]
    phases["simulated"] = stats["simulated_time"]
    phases["CPU to the graph (imports, scenario, FMU cache, graph)"] = report["cpu"]["graph"]
    return phases


def main() -> int:
    from pamarm.cli import build_parser

    print(f"pamarm --help and every subcommand's --help: fresh processes, median and worst of {HELP_REPEATS}")
    worst = 0.0
    for command in commands(build_parser()):
        times = help_seconds(command)
        worst = max(worst, max(times))
        print(f"  pamarm {' '.join(command + ('--help',)):<32} median {statistics.median(times):6.3f} s"
              f"   worst {max(times):6.3f} s")
    print(f"  worst of all: {worst:.3f} s")

    print(f"  load average while measuring: {os.getloadavg()[0]:.1f} (2 cores; wall times grow with it, "
          f"CPU times much less)")
    measured_run()   # builds the FMUs if the cache lacks them
    runs = [measured_run() for _ in range(RUN_REPEATS)]
    print(f"cached `pamarm run {SCENARIO.name}` (first variant, {runs[0]['simulated']:g} s simulated), "
          f"fresh processes, median and worst of {RUN_REPEATS}:")
    for phase in runs[0]:
        if phase != "simulated":
            values = [run[phase] for run in runs]
            print(f"  {phase:<42} median {statistics.median(values):6.3f} s   worst {max(values):6.3f} s")
    return 0


if __name__ == "__main__":
    sys.exit(main())
