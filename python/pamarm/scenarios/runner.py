"""Run a scenario: solve its optimal reaches if it plays them, build missing FMUs (cached),
assemble the graph, co-simulate, write results, plots and a summary. This is what
`pamarm run scenarios/<name>.toml` does.
"""

import math
from pathlib import Path

from ..cosim.blocks import Constant
from ..cosim.failures import CosimError
from ..cosim.graph import System
from ..cosim.master import Master
from ..cosim.recorder import summary, write_results
from ..cosim.slaves import FmuSlave
from ..errors import InputError, require_integer
from ..units import to_si
from .blocks import make_block
from .optimal import play_optimal, reach_report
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
        keywords = {k: to_si(v, f"components.{component.name}.build.{k}") for k, v in component.build.items()}
        key = (component.component, component.fmi_version, repr(sorted(keywords.items())))
        if key not in built:
            built[key] = Path(build_fmu(component.component, fmi_version=component.fmi_version, **keywords))
        paths[component.name] = built[key]
    return paths


def build_system(scenario: Scenario, paths: dict) -> System:
    """The co-simulation graph of a scenario with the FMUs at `paths`."""
    system = System(scenario.name)
    slaves = {}
    for component in scenario.components:
        slaves[component.name] = system.add(FmuSlave(
            component.name, paths[component.name], fmi_type=component.fmi_type,
            start_values=component.start, observe=component.observe, step_multiple=component.step_multiple))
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


def run_scenario(scenario: Scenario, out_dir=None, *, plots: bool = True, progress=None, echo=print,
                 variants=None, stop_time=None) -> list:
    """Run the variants of a scenario (all, or the indices in `variants`); returns
    [(label, RunResult, written paths)]. stop_time overrides [master] stop_time (seconds).

    A failing run writes its results up to the failure (marked incomplete), then the
    CosimError propagates (the CLI prints it and exits with status 2).
    """
    out_dir = Path(out_dir or scenario.outputs["directory"])
    runs = []
    every = scenario.variants()
    chosen = range(len(every)) if variants is None else list(variants)
    for index in chosen:
        require_integer("variants", index, 0, len(every) - 1, expected=f"variant indices 0..{len(every) - 1}")
    for label, variant in (every[i] for i in chosen):
        if stop_time is not None:
            if not stop_time > variant.master["start_time"]:
                raise InputError("stop_time", stop_time, "a time after the scenario's start_time")
            variant.master["stop_time"] = float(stop_time)
        optimal = play_optimal(variant, out_dir, echo)
        paths = fmu_paths(variant)
        system = build_system(variant, paths)
        stem = out_dir / (label or "result")
        m = variant.master
        try:
            result = master_for(variant, system).run(m["stop_time"], m["start_time"],
                                                     output_interval=m["output_interval"],
                                                     signals=variant.outputs["signals"], progress=progress)
        except CosimError as error:
            if hasattr(error, "result"):
                written = write_results(error.result.frame, stem, variant.outputs["formats"])
                echo(f"run {label or variant.name} stopped; results up to t={error.time:.6g} s written "
                     f"(incomplete) to {', '.join(map(str, written))}")
            raise
        written = write_results(result.frame, stem, variant.outputs["formats"])
        if plots:
            written += make_plots(variant, result.frame, stem)
        runs.append((label, result, written))
        echo(_report(label or variant.name, result, written))
        if optimal is not None:
            echo(reach_report(result.frame, optimal))
    return runs


def _report(label, result, written):
    s = result.stats
    table = summary(result.frame)
    lines = [f"== {label}: {s['steps']} steps of {s['step_size']:g} s ({s['algorithm']}"
             f"{', iterated' if s['iterate'] else ''}), {s['wall_time']:.3g} s wall, "
             f"{s['real_time_factor']:.3g} x real time",
             table.to_string(float_format=lambda v: f"{v:.6g}", max_rows=40),
             "written: " + ", ".join(str(p) for p in written)]
    return "\n".join(lines)


def describe_failure(error: CosimError) -> str:
    """One line for the CLI: the error and whether results were kept."""
    kept = hasattr(error, "result") and not math.isnan(error.time)
    return f"{error}" + (" (results up to then written, marked incomplete)" if kept else "")
