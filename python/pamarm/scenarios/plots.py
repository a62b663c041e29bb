"""The [[plots]] of a scenario from its recorded frame: time series grouped by unit, x-y
curves, 3D arm poses and the arm's motion as a GIF (pamarm.arm.plots). plot_columns says
what each plot draws; the runner asks it before the simulation, so a plot signal that is
not recorded is refused before the work."""

import re
from pathlib import Path

import numpy as np

from ..cosim.recorder import select_signals, shown_unit
from ..errors import InputError
from .plant import ARM_COMPONENTS, arm_build
from .spec import Scenario


def _display(unit: str | None):
    """(factor, axis label) that show values recorded in `unit`: Pa as kPa, none as '-'."""
    factor, shown = shown_unit(unit)
    return factor, shown or "-"


def plot_columns(scenario: Scenario, number: int, columns: list) -> list:
    """The recorded columns plot `number` draws (`columns`: 'time' and the recorded
    signals); for an arm plot the q[1]..q[3N] of its unit. Raises InputError naming
    plots[k].signals, .x, .y or .unit when one is not recorded, so that runner checks every
    plot before the simulation with the same rules make_plots draws by."""
    spec = scenario.plots[number]
    key = f"plots[{number}]"
    if spec["kind"] == "timeseries":
        signals = [c for c in columns if c != "time"]
        return [signals[i] for i in select_signals(signals, spec["signals"], f"{key}.signals")]
    if spec["kind"] == "xy":
        ys = spec["y"] if isinstance(spec["y"], list) else [spec["y"]]
        for field, column in [("x", spec["x"])] + [("y", y) for y in ys]:
            if column not in columns:
                raise InputError(f"{key}.{field}", column, _recorded(columns))
        return [spec["x"], *ys]
    from ..arm.description import PAMS_PER_SECTION

    pattern = re.compile(re.escape(spec["unit"]) + r"\.q\[(\d+)\]$")
    found = sorted((int(m.group(1)), c) for c in columns if (m := pattern.match(c)))
    if (not found or len(found) % PAMS_PER_SECTION
            or [k for k, _ in found] != list(range(1, len(found) + 1))):
        raise InputError(f"{key}.unit", spec["unit"],
                         "an arm unit whose recorded q[1]..q[3N] are the PAM length changes "
                         "(add them to its observe list and to [outputs] signals)")
    return [c for _, c in found]


def _recorded(columns) -> str:
    """'a recorded signal (first names ...)' for a message."""
    shown = ", ".join(columns[:12]) + (", ..." if len(columns) > 12 else "")
    return f"a recorded signal ({shown}; [outputs] signals chooses them)"


def make_plots(scenario: Scenario, frame, stem: Path) -> list:
    """The scenario's [[plots]]: time series grouped by unit, x-y curves, 3D arm poses and
    the arm's motion; pressures shown in kPa. Returns the files written."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    written = []
    columns = list(frame.columns)
    units = frame.attrs.get("units", {})
    for number, spec in enumerate(scenario.plots):
        drawn = plot_columns(scenario, number, columns)
        base = spec.get("file", f"{spec['kind']}{number}")
        path = stem.parent / f"{stem.name}_{base}.png"
        title = spec.get("title", scenario.name)
        if spec["kind"] == "timeseries":
            groups = {}
            for column in drawn:
                groups.setdefault(units.get(column) or "", []).append(column)
            figure, axes = plt.subplots(len(groups), 1, sharex=True, figsize=(10, 2.8 * len(groups)), squeeze=False)
            for axis, (unit, names) in zip(axes[:, 0], groups.items()):
                factor, label = _display(unit)
                for column in names:
                    axis.plot(frame["time"], factor * frame[column], label=column)
                axis.set_ylabel(label)
                axis.legend(fontsize=6, loc="upper left", bbox_to_anchor=(1.01, 1.0),
                            ncol=1 + (len(names) - 1) // 10)
                axis.grid(True, alpha=0.3)
            axes[-1, 0].set_xlabel("time [s]")
            axes[0, 0].set_title(title)
        elif spec["kind"] == "xy":
            figure, axis = plt.subplots(figsize=(6, 4.5))
            x, ys = drawn[0], drawn[1:]
            x_factor, x_label = _display(units.get(x))
            for y in ys:
                axis.plot(x_factor * frame[x], _display(units.get(y))[0] * frame[y], label=y)
            axis.set_xlabel(f"{x} [{x_label}]")
            axis.set_ylabel(", ".join(f"{y} [{_display(units.get(y))[1]}]" for y in ys))
            axis.legend(fontsize=7)
            axis.grid(True, alpha=0.3)
            axis.set_title(title)
        elif spec["kind"] == "arm3d":
            written += _arm_poses(scenario, spec, frame, stem, number, drawn)
            continue
        else:
            written.append(_arm_animation(scenario, spec, frame, stem, number, drawn))
            continue
        figure.tight_layout()
        figure.savefig(path, dpi=110)
        plt.close(figure)
        written.append(path)
    return written


def _arm_description(scenario, spec, columns, number):
    """The description of the plotted arm unit: its build, or the default arm of the
    recorded size (`columns`: its q[1]..q[3N]) for an arm from an FMU file."""
    from ..arm.description import PAMS_PER_SECTION, default_arm

    if any(c.name == spec["unit"] and c.component in ARM_COMPONENTS for c in scenario.components):
        description = arm_build(scenario, spec["unit"], f"plots[{number}].unit").description()
        if description.n_q == len(columns):
            return description
    return default_arm(len(columns) // PAMS_PER_SECTION)


def _arm_poses(scenario, spec, frame, stem, number, columns):
    """3D pictures of the arm at the chosen times with the arm package's plot_arm."""
    from ..arm.plots import plot_arm

    description = _arm_description(scenario, spec, columns, number)
    written = []
    times = frame["time"].to_numpy()
    rows = sorted({int(np.argmin(np.abs(times - t))) for t in spec["times"]})
    for row in rows:
        q = frame[columns].iloc[row].to_numpy()
        path = stem.parent / f"{stem.name}_arm{number}_t{times[row]:.3f}.png"
        plot_arm(description, q, path, title=f"{spec.get('title', 'arm')} at t = {times[row]:.3g} s")
        written.append(Path(path))
    return written


def _arm_animation(scenario, spec, frame, stem, number, columns):
    """GIF of the arm's motion played at real time, one frame per 1 / fps s of simulated time
    (fewer where the recorded rows are sparser; arm.plots.animate_arm)."""
    from ..arm.plots import animate_arm

    description = _arm_description(scenario, spec, columns, number)
    times = frame["time"].to_numpy()
    shown = np.arange(times[0], times[-1] + 0.5 / spec["fps"], 1.0 / spec["fps"])
    rows = np.unique([int(np.argmin(np.abs(times - t))) for t in shown])
    span = times[rows[-1]] - times[rows[0]]
    fps = (len(rows) - 1) / span if len(rows) > 1 and span > 0 else spec["fps"]
    path = stem.parent / f"{stem.name}_{spec.get('file', f'animation{number}')}.gif"
    animate_arm(description, times[rows], frame[columns].to_numpy()[rows], path,
                title=spec.get("title", "arm"), fps=fps)
    return Path(path)
