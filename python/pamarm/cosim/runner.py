"""Run a scenario: build missing FMUs (cached), assemble the graph, co-simulate, write results,
plots and a summary. This is what `pamarm run scenarios/<name>.toml` does.
"""

import math
import re
from pathlib import Path

import numpy as np

from ..errors import InputError, require_integer
from ..scenario import OPTIMAL_PLAYBACK, Scenario, ScenarioError, stimulus_value
from .blocks import Constant, FunctionBlock, Pid, Ramp, StateFeedback, Step, Sum, Table
from .failures import CosimError
from .graph import System
from .master import Master
from .recorder import summary, write_results
from .slaves import FmuSlave
from ..units import P_ATM, quantity, to_si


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


def pressure_pid_block(name: str, options: dict, step: float):
    """Per-PAM pressure PIDs (pamarm.controllers.PressurePid) as one block sampled at the master
    step: inputs p[1..n] (measured) and p_set[1..n] (set points, same gauge/absolute basis,
    Pa), outputs u[1..n] (valve commands)."""
    from ..controllers import ControllerBlock, PressurePid

    n = require_integer(f"stimuli.{name}.n", options["n"], 1, expected="the number of PAMs (an integer >= 1)")
    gains = {k: options[k] for k in ("kp", "ki", "kd", "filter_time", "tracking_time") if k in options}
    gains.setdefault("ki", 0.0)
    gains.setdefault("kd", 0.0)
    controller = PressurePid(dt=step, n=n, **gains)
    index = range(1, n + 1)
    return ControllerBlock(name, controller, [f"p[{k}]" for k in index], [f"p_set[{k}]" for k in index],
                           [f"u[{k}]" for k in index], ["Pa"] * n, ["Pa"] * n, ["1"] * n)


def _actuated_arm(name: str, options: dict):
    """The CasADi plant a model-based controller block is designed on (its arm and supply)."""
    from ..arm.description import default_arm
    from ..arm.dynamics import DEFAULT_DAMPING, ArmModel
    from ..plant import ActuatedArm

    sections = require_integer(f"stimuli.{name}.n_sections", options["n_sections"], 1)
    supply = quantity(options["supply_pressure"], "Pa", f"stimuli.{name}.supply_pressure")
    damping = float(options.get("damping", DEFAULT_DAMPING))
    return ActuatedArm(ArmModel(default_arm(sections), damping=damping), supply_pressure=supply)


def _state_measurements(n: int):
    """Input names and units of a block that measures the whole plant state [q; qd; p; s]."""
    index = range(1, n + 1)
    names = ([f"q[{k}]" for k in index] + [f"qd[{k}]" for k in index]
             + [f"p[{k}]" for k in index] + [f"s[{k}]" for k in index])
    return names, ["m"] * n + ["m/s"] * n + ["Pa"] * n + ["1"] * n


def tip_cascade_block(name: str, options: dict, step: float):
    """The optimized plan as feedforward plus the tip feedback (pamarm.controllers
    TrackingCascade: flow-inversion pressure loops inside, LQR with tip integral outside),
    designed at the plan's final equilibrium. Inputs q[k], qd[k], p[k] (absolute Pa), s[k];
    outputs u[k] (valve commands)."""
    import pandas as pd

    from ..controllers import (ControllerBlock, Feedforward, TrackingCascade, design_cascade,
                               equilibrium, linearize)

    plant = _actuated_arm(name, options)
    plan = pd.read_csv(options["plan"], comment="#")
    feedforward = Feedforward.from_frame(plan, plant.n)
    final = feedforward.pressures[-1] - P_ATM
    point = equilibrium(plant, pressures=np.clip(final, 0.0, None))
    design = design_cascade(linearize(plant, point), point, step)
    controller = TrackingCascade(design.controller(plant), feedforward)
    measurements, units = _state_measurements(plant.n)
    return ControllerBlock(name, controller, measurements, [],
                           [f"u[{k}]" for k in range(1, plant.n + 1)], units, [], ["1"] * plant.n)


def pressure_loop_block(name: str, options: dict, step: float):
    """Per-PAM first-order pressure loops by valve-flow inversion
    (pamarm.controllers.PressureInversion): the chamber pressures follow the set points with
    the time constant of the optimizer's set-point model. Inputs q[k], qd[k] (arm), p[k]
    (chamber, absolute Pa), s[k] (valve spool), p_set[k] (gauge Pa); outputs u[k]. Stateless:
    a FunctionBlock, evaluated in C by the compiled loop."""
    from ..controllers import PressureInversion

    plant = _actuated_arm(name, options)
    tau = quantity(options.get("time_constant", plant.pressure_time_constant), "s",
                   f"stimuli.{name}.time_constant")
    controller = PressureInversion(plant, step, time_constant=tau, gauge=True)
    index = range(1, plant.n + 1)
    measurements, units = _state_measurements(plant.n)
    return FunctionBlock(name, controller.command_function, measurements + [f"p_set[{k}]" for k in index],
                         [f"u[{k}]" for k in index], units + ["Pa"] * plant.n, ["1"] * plant.n)


def _block(stimulus, master_step):
    """The Python block of a scenario stimulus."""
    o, name, kind = stimulus.options, stimulus.name, stimulus.type

    def value(key, default=None):
        return stimulus_value(stimulus, key, default)

    def seconds(key, default=0.0):
        return quantity(o.get(key, default), "s", f"stimuli.{name}.{key}")

    if kind == "constant":
        if "values" in o:
            values = {k: stimulus_value(stimulus.__class__(name, kind, {**o, "v": v}), "v") for k, v in o["values"].items()}
            return Constant(name, values, units={k: o.get("unit") for k in values})
        return Constant(name, {"value": value("value")}, units={"value": o.get("unit")})
    if kind == "step":
        return Step(name, seconds("time"), value("initial", 0.0), value("final"), o.get("unit"), o.get("output", "y"))
    if kind == "ramp":
        return Ramp(name, seconds("start_time"), seconds("duration"), value("initial", 0.0), value("final"),
                    o.get("unit"), o.get("output", "y"))
    if kind == "table":
        times = [quantity(t, "s", f"stimuli.{name}.times") for t in o["times"]]
        values = [value_row if isinstance(value_row, list) else [value_row] for value_row in value("values")]
        outputs = o.get("outputs", ["y"] if values and len(values[0]) == 1 else
                        [f"y{i + 1}" for i in range(len(values[0]) if values else 0)])
        return Table(name, times, values, outputs, o.get("unit"), o.get("interpolation", "linear"))
    if kind in ("csv", "playback"):
        return Table.from_csv(name, o["file"], o.get("columns"), o.get("time_column", "time"), o.get("units"),
                              o.get("interpolation", "linear" if kind == "csv" else "hold"))
    if kind == "pid":
        numbers = {k: float(o[k]) for k in ("kp", "ki", "kd", "filter_time", "output_min", "output_max", "bias") if k in o}
        return Pid(name, unit_in=o.get("unit_in"), unit_out=o.get("unit_out"), **numbers)
    if kind == "pressure_pid":
        return pressure_pid_block(name, o, master_step)
    if kind == "pressure_loop":
        return pressure_loop_block(name, o, master_step)
    if kind == "tip_cascade":
        return tip_cascade_block(name, o, master_step)
    if kind == "state_feedback":
        extra = {k: o[k] for k in ("x_ref", "u_ref", "state_units", "command_units") if k in o}
        if "lqr" in o:
            design = o["lqr"]
            missing = [k for k in ("A", "B", "Q", "R") if k not in design]
            if missing:
                raise InputError(f"stimuli.{name}.lqr", sorted(design), "matrices A, B, Q and R")
            return StateFeedback.lqr(name, design["A"], design["B"], design["Q"], design["R"],
                                     o["states"], o["commands"], **extra)
        return StateFeedback(name, o["gain"], o["states"], o["commands"], **extra)
    inputs = o["inputs"]
    names = [f"in{i + 1}" for i in range(inputs)] if isinstance(inputs, int) else list(inputs)
    return Sum(name, names, o.get("weights"), o.get("unit"), o.get("output", "y"))


def build_system(scenario: Scenario, paths: dict) -> System:
    """The co-simulation graph of a scenario with the FMUs at `paths`."""
    system = System(scenario.name)
    slaves = {}
    for component in scenario.components:
        slaves[component.name] = system.add(FmuSlave(
            component.name, paths[component.name], fmi_type=component.fmi_type,
            start_values=component.start, observe=component.observe, step_multiple=component.step_multiple))
    for stimulus in scenario.stimuli:
        system.add(_block(stimulus, scenario.master["step"]))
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


def play_optimal(scenario: Scenario, out_dir: Path, echo=print):
    """Solve the scenario's optimization if a playback stimulus asks for it; point the
    stimulus at the written table and return the trajectories (else None)."""
    wanting = [(s, key) for s in scenario.stimuli for key in ("file", "plan")
               if s.options.get(key) == OPTIMAL_PLAYBACK]
    if not wanting:
        return None
    from ..optimize.cli import optimize_scenario

    _, trajectories, csv, png = optimize_scenario(scenario.path, out_dir)
    for stimulus, key in wanting:
        stimulus.options[key] = str(Path(csv).resolve())
    last = trajectories[-1]
    echo(f"optimized {len(trajectories)} reach(es): tip {np.round(np.array(last.target.tip) * 1e3, 2).tolist()} mm "
         f"reached in the OCP to {last.tip_error * 1e3:.2e} mm ({sum(t.iterations for t in trajectories)} "
         f"IPOPT iterations, {sum(t.solve_seconds for t in trajectories):.2f} s); wrote {csv}, {png}")
    return trajectories


def reach_report(frame, trajectories) -> str:
    """Final co-simulated tip against the OCP's prediction and the target (mm)."""
    columns = [f"arm.tip_position[{k}]" for k in (1, 2, 3)]
    if not all(c in frame.columns for c in columns):
        return "reach: the arm's tip_position is not recorded; add it to [outputs] signals"
    tip = frame[columns].iloc[-1].to_numpy(dtype=float)
    predicted = trajectories[-1].tip[-1]
    target = np.asarray(trajectories[-1].target.tip)
    return (f"reach: co-simulated tip {np.round(tip * 1e3, 2).tolist()} mm; "
            f"{np.linalg.norm(tip - predicted) * 1e3:.3f} mm from the OCP prediction, "
            f"{np.linalg.norm(tip - target) * 1e3:.3f} mm from the target")


def _report(label, result, written):
    s = result.stats
    table = summary(result.frame)
    lines = [f"== {label}: {s['steps']} steps of {s['step_size']:g} s ({s['algorithm']}"
             f"{', iterated' if s['iterate'] else ''}), {s['wall_time']:.3g} s wall, "
             f"{s['real_time_factor']:.3g} x real time",
             table.to_string(float_format=lambda v: f"{v:.6g}", max_rows=40),
             "written: " + ", ".join(str(p) for p in written)]
    return "\n".join(lines)


def make_plots(scenario: Scenario, frame, stem: Path) -> list:
    """The scenario's [[plots]]: time series grouped by unit, x-y curves, 3D arm poses."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from .recorder import select_signals

    written = []
    columns = [c for c in frame.columns if c != "time"]
    units = frame.attrs.get("units", {})
    for number, spec in enumerate(scenario.plots):
        base = spec.get("file", f"{spec['kind']}{number}")
        path = stem.parent / f"{stem.name}_{base}.png"
        title = spec.get("title", scenario.name)
        if spec["kind"] == "timeseries":
            chosen = [columns[i] for i in select_signals(columns, spec["signals"])]
            groups = {}
            for column in chosen:
                groups.setdefault(units.get(column) or "", []).append(column)
            figure, axes = plt.subplots(len(groups), 1, sharex=True, figsize=(10, 2.8 * len(groups)), squeeze=False)
            for axis, (unit, names) in zip(axes[:, 0], groups.items()):
                for column in names:
                    axis.plot(frame["time"], frame[column], label=column)
                axis.set_ylabel(unit or "-")
                axis.legend(fontsize=6, loc="upper left", bbox_to_anchor=(1.01, 1.0),
                            ncol=1 + (len(names) - 1) // 10)
                axis.grid(True, alpha=0.3)
            axes[-1, 0].set_xlabel("time [s]")
            axes[0, 0].set_title(title)
        elif spec["kind"] == "xy":
            figure, axis = plt.subplots(figsize=(6, 4.5))
            ys = spec["y"] if isinstance(spec["y"], list) else [spec["y"]]
            for column in [spec["x"], *ys]:
                if column not in frame.columns:
                    raise InputError(f"plots[{number}]", column, f"a recorded signal ({columns[:8]} ...)")
            for y in ys:
                axis.plot(frame[spec["x"]], frame[y], label=y)
            axis.set_xlabel(f"{spec['x']} [{units.get(spec['x']) or '-'}]")
            axis.set_ylabel(", ".join(f"{y} [{units.get(y) or '-'}]" for y in ys))
            axis.legend(fontsize=7)
            axis.grid(True, alpha=0.3)
            axis.set_title(title)
        elif spec["kind"] == "arm3d":
            written += _arm_poses(spec, frame, stem, number)
            continue
        else:
            written.append(_arm_animation(spec, frame, stem, number))
            continue
        figure.tight_layout()
        figure.savefig(path, dpi=110)
        plt.close(figure)
        written.append(path)
    return written


def _arm_columns(spec, frame, number):
    """The default arm of the recorded unit's size and its recorded q[1]..q[3N] columns."""
    from ..arm.description import default_arm

    pattern = re.compile(re.escape(spec["unit"]) + r"\.q\[(\d+)\]$")
    found = sorted((int(m.group(1)), c) for c in frame.columns if (m := pattern.match(c)))
    columns = [c for _, c in found]
    if not columns or len(columns) % 3 or [k for k, _ in found] != list(range(1, len(columns) + 1)):
        raise InputError(f"plots[{number}].unit", spec["unit"],
                         "an arm unit whose recorded q[1]..q[3N] are the PAM length changes "
                         "(add them to its observe list)")
    return default_arm(len(columns) // 3), columns


def _arm_poses(spec, frame, stem, number):
    """3D pictures of the arm at the chosen times with the arm package's plot_arm."""
    from ..arm.plots import plot_arm

    description, columns = _arm_columns(spec, frame, number)
    written = []
    times = frame["time"].to_numpy()
    rows = sorted({int(np.argmin(np.abs(times - t))) for t in spec["times"]})
    for row in rows:
        q = frame[columns].iloc[row].to_numpy()
        path = stem.parent / f"{stem.name}_arm{number}_t{times[row]:.3f}.png"
        plot_arm(description, q, path, title=f"{spec.get('title', 'arm')} at t = {times[row]:.3g} s")
        written.append(Path(path))
    return written


def _arm_animation(spec, frame, stem, number):
    """GIF of the arm's motion played at real time, one frame per 1 / fps s of simulated time
    (fewer where the recorded rows are sparser; arm.plots.animate_arm)."""
    from ..arm.plots import animate_arm

    description, columns = _arm_columns(spec, frame, number)
    times = frame["time"].to_numpy()
    shown = np.arange(times[0], times[-1] + 0.5 / spec["fps"], 1.0 / spec["fps"])
    rows = np.unique([int(np.argmin(np.abs(times - t))) for t in shown])
    span = times[rows[-1]] - times[rows[0]]
    fps = (len(rows) - 1) / span if len(rows) > 1 and span > 0 else spec["fps"]
    path = stem.parent / f"{stem.name}_{spec.get('file', f'animation{number}')}.gif"
    animate_arm(description, times[rows], frame[columns].to_numpy()[rows], path,
                title=spec.get("title", "arm"), fps=fps)
    return Path(path)


def describe_failure(error: CosimError) -> str:
    """One line for the CLI: the error and whether results were kept."""
    kept = hasattr(error, "result") and not math.isnan(error.time)
    return f"{error}" + (" (results up to then written, marked incomplete)" if kept else "")
