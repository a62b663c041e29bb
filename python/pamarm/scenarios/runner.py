"""Run a scenario: check its inputs, build missing FMUs (cached), solve its optimal reaches
if it plays them, assemble the graph, co-simulate, write results, plots and a summary. This
is what `pamarm run scenarios/<name>.toml` does.
"""

import math
import sys
from pathlib import Path

from ..cosim.blocks import Constant
from ..cosim.failures import CosimError
from ..cosim.graph import System
from ..cosim.master import Master
from ..cosim.recorder import format_summary, incomplete_marker, write_results
from ..cosim.slaves import FmuSlave
from ..errors import require_integer
from .blocks import make_block
from .checks import check_run, check_signals, wants_optimal
from .optimal import format_reach, play_optimal, progress_printer, reach_summary
from .plant import build_keywords, start_values
from .plots import make_plots
from .spec import Scenario, ScenarioError


def fmu_paths(scenario: Scenario) -> dict:
    """unit name -> .fmu path; registry components are built by pamarm.fmu.build_fmu (cached),
    each distinct (component, FMI version, build keywords) once."""
    paths, built = {}, {}
    for component in scenario.components:
        if component.fmu:
            paths[component.name] = Path(component.fmu)
            continue
        try:
            from ..fmu import build_fmu
        except ImportError:
            raise ScenarioError(scenario.path, f"components.{component.name}.component", component.component,
                                "an FMU file: the FMU builder pamarm.fmu.build_fmu is not installed") from None
        keywords = build_keywords(scenario, component)
        key = (component.component, component.fmi_version, repr(sorted(keywords.items())))
        if key not in built:
            built[key] = Path(build_fmu(component.component, fmi_version=component.fmi_version, **keywords))
        paths[component.name] = built[key]
    return paths


def build_system(scenario: Scenario, paths: dict) -> System:
    """The co-simulation graph of a scenario with the FMUs at `paths`, each FMU started from
    its start values (plant.start_values: its start table over an arm's start_at)."""
    system = System(scenario.name)
    slaves = {}
    starts = start_values(scenario)
    for component in scenario.components:
        slaves[component.name] = system.add(FmuSlave(
            component.name, paths[component.name], fmi_type=component.fmi_type,
            start_values=starts[component.name], observe=component.observe,
            step_multiple=component.step_multiple))
    for spec in scenario.blocks:
        system.add(make_block(scenario, spec))
    for link in scenario.connections:
        system.connect(link.source, link.target, loop_breaker=link.loop_breaker, check_units=link.check_units)
    if scenario.payload:
        unit, _, variable = scenario.payload["target"].partition(".")
        element = system.elements[unit]
        if variable in element.inputs:
            system.add(Constant("payload", {"mass": scenario.payload["mass"]}, units={"mass": "kg"}))
            system.connect("payload.mass", scenario.payload["target"])
        elif unit in slaves:
            slaves[unit].start_values.update(slaves[unit].convert_start_values({variable: scenario.payload["mass"]}))
        else:
            raise ScenarioError(scenario.path, "payload.target", scenario.payload["target"],
                                "an input or parameter of an FMU component")
    return system


def master_for(scenario: Scenario, system: System) -> Master:
    """The master configured by the scenario's [master] table."""
    m = scenario.master
    return Master(system, m["step"], m["algorithm"], order=m["order"], iterate=m["iterate"],
                  rtol=m["rtol"], atol=m["atol"], max_iterations=m["max_iterations"],
                  input_derivatives=m["input_derivatives"])


def signal_names(system: System) -> list:
    """The 'unit.variable' names of every output of the assembled system, in the order the
    master records them (System.compile lays them out the same way)."""
    return [f"{element.name}.{variable}" for element in system.elements.values()
            for variable in element.outputs]


def run_scenario(scenario: Scenario, out_dir=None, *, plots: bool = True, progress=None, echo=print,
                 variants=None, stop_time=None, note=None, report=None) -> list:
    """Run the variants of a scenario (all, or the indices in `variants`); returns
    [(label, RunResult, written paths)]. stop_time overrides [master] stop_time ('0.5s' or
    seconds). `echo` gets the text report of each run, `report` (optional) its summary dict
    (run_summary), `note` (optional) what has finished and where, as the runs go.

    Bad input is refused before any work (scenarios.checks.check_run): the FMU builds, then
    the optimization, then the simulation, whose signals and plots are checked once the
    system is assembled. A run that fails or is interrupted (Ctrl-C) writes its results up
    to then, marked incomplete (write_results: attrs and <stem>.incomplete), tells `note`,
    and the CosimError or KeyboardInterrupt propagates (the CLI exits with 2 or 130).
    """
    note = note or (lambda text: None)
    base = scenario if stop_time is None else scenario.stopping_at(stop_time)
    every = base.variants()
    chosen = range(len(every)) if variants is None else list(variants)
    for index in chosen:
        require_integer("variants", index, 0, len(every) - 1, expected=f"variant indices 0..{len(every) - 1}")
    check_run([every[i][1] for i in chosen], out_dir)
    out_dir = Path(out_dir or scenario.outputs["directory"])
    runs = []
    for label, variant in (every[i] for i in chosen):
        name = label or variant.name
        done = _finished(runs, len(chosen), out_dir)
        note(f"{done}; {name} building its FMUs, nothing of it written")
        paths = fmu_paths(variant)
        if wants_optimal(variant):
            note(f"{done}; {name} optimizing its reaches, nothing of it written")
        optimal = play_optimal(variant, out_dir, echo, _optimizer_progress(variant, progress))
        note(f"{done}; {name} setting up, nothing of it written")
        system = build_system(variant, paths)
        check_signals(variant, signal_names(system))
        stem = out_dir / (label or "result")
        m = variant.master
        try:
            result = master_for(variant, system).run(m["stop_time"], m["start_time"],
                                                     output_interval=m["output_interval"],
                                                     signals=variant.outputs["signals"], progress=progress)
        except (CosimError, KeyboardInterrupt) as error:
            if hasattr(error, "result"):
                written = write_results(error.result.frame, stem, variant.outputs["formats"])
                stopped = error.result.stats["steps"] * m["step"] + m["start_time"]
                text = (f"{name} stopped at t={stopped:.6g} s, its results up to then written "
                        f"to {', '.join(map(str, written))}, marked by {incomplete_marker(stem)}")
                note(f"{done}; {text}")
                if isinstance(error, CosimError):
                    echo(f"run {text}")
            raise
        written = write_results(result.frame, stem, variant.outputs["formats"])
        if plots:
            written += make_plots(variant, result.frame, stem)
        runs.append((label, result, written))
        summary = run_summary(name, result, written, optimal, block_reports(system))
        echo(format_run(summary, result.frame))
        if "reach" in summary:
            echo(format_reach(summary["reach"]))
        if report is not None:
            report(summary)
    note(_finished(runs, len(chosen), out_dir))
    return runs


def _optimizer_progress(scenario: Scenario, progress):
    """The optimizer's progress lines (optimal.progress_printer) as the master's progress bar
    is shown: with progress=True, or by default on a terminal; None otherwise."""
    if scenario.optimization is None or progress is False:
        return None
    if progress or (progress is None and sys.stderr.isatty()):
        return progress_printer(len(scenario.optimization["targets"]))
    return None


def _finished(runs, total, out_dir) -> str:
    return f"{len(runs)}/{total} run(s) finished, written to {out_dir}"


def block_reports(system: System) -> dict:
    """{block name: its report()} of the blocks that report on their run (the mpc block:
    tracking error and solve times)."""
    return {name: element.report() for name, element in system.elements.items()
            if callable(getattr(element, "report", None))}


def run_summary(name: str, result, written, optimal=None, blocks=None) -> dict:
    """What `pamarm run --json` prints for one run: final values (SI) with their units,
    files written, steps, wall time, real-time factor, for a played optimal reach the
    co-simulated tip against the OCP's prediction and the target (reach_summary), and the
    reports of the blocks that give one (block_reports: "blocks")."""
    frame, stats = result.frame, result.stats
    units = frame.attrs.get("units", {})
    final = frame.iloc[-1]
    summary = {
        "run": name,
        "complete": bool(result.complete),
        "steps": stats["steps"], "step_s": stats["step_size"],
        "wall_time_s": stats["wall_time"], "real_time_factor": stats["real_time_factor"],
        "final": {column: float(final[column]) for column in frame.columns if column != "time"},
        "units": {column: units.get(column) or "1" for column in frame.columns},
        "written": [str(path) for path in written],
    }
    if optimal is not None:
        summary["reach"] = reach_summary(frame, optimal)
    if blocks:
        summary["blocks"] = blocks
    return summary


def format_run(summary: dict, frame) -> str:
    """The text report of a run: its stats, every signal's values (format_summary) and the
    files written."""
    lines = [f"== {summary['run']}: {summary['steps']} steps of {summary['step_s']:g} s, "
             f"{summary['wall_time_s']:.3g} s wall, {summary['real_time_factor']:.3g} x real time",
             format_summary(frame)]
    lines += [format_block_report(name, report) for name, report in summary.get("blocks", {}).items()]
    return "\n".join(lines + ["written: " + ", ".join(summary["written"])])


def format_block_report(name: str, report: dict) -> str:
    """One line of a block's report: the tracking error and solve times of an mpc block."""
    tracking, timing = report["tracking"], report["solve_time"]
    text = f"{name}: "
    if tracking["samples"]:
        text += (f"tip tracking error from {tracking['from_s']:g} s ({tracking['samples']} samples): "
                 f"RMS {tracking['rms_m'] * 1e3:.3g} mm, max {tracking['max_m'] * 1e3:.3g} mm; ")
    else:
        text += f"no sample from {tracking['from_s']:g} s to count the tracking error on; "
    if timing["samples"]:
        text += (f"solve time median {timing['median_s'] * 1e3:.3g} ms, 99th percentile "
                 f"{timing['p99_s'] * 1e3:.3g} ms, max {timing['max_s'] * 1e3:.3g} ms (CPU: "
                 f"median {timing['cpu_median_s'] * 1e3:.3g} ms, 99th percentile "
                 f"{timing['cpu_p99_s'] * 1e3:.3g} ms); ")
    return text + f"payload estimate {report['payload_estimate_kg'] * 1e3:.4g} g"


def describe_failure(error: CosimError) -> str:
    """One line for the CLI: the error and whether results were kept."""
    kept = hasattr(error, "result") and not math.isnan(error.time)
    return f"{error}" + (" (results up to then written, marked incomplete)" if kept else "")
