"""The [[plots]] of a scenario from its recorded frame: time series grouped by unit, x-y
curves, 3D arm poses and the arm's motion as a GIF (pamarm.arm.plots)."""

import re
from pathlib import Path

import numpy as np

from ..errors import InputError
from ..cosim.recorder import select_signals
from .plant import ARM_COMPONENTS, arm_build
from .spec import Scenario


def make_plots(scenario: Scenario, frame, stem: Path) -> list:
    """The scenario's [[plots]]: time series grouped by unit, x-y curves, 3D arm poses."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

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
            written += _arm_poses(scenario, spec, frame, stem, number)
            continue
        else:
            written.append(_arm_animation(scenario, spec, frame, stem, number))
            continue
        figure.tight_layout()
        figure.savefig(path, dpi=110)
        plt.close(figure)
        written.append(path)
    return written


def _arm_columns(scenario, spec, frame, number):
    """The description of the plotted arm unit (its build, or the default arm of the recorded
    size for an arm from an FMU file) and its recorded q[1]..q[3N] columns."""
    from ..arm.description import PAMS_PER_SECTION, default_arm

    pattern = re.compile(re.escape(spec["unit"]) + r"\.q\[(\d+)\]$")
    found = sorted((int(m.group(1)), c) for c in frame.columns if (m := pattern.match(c)))
    columns = [c for _, c in found]
    if (not columns or len(columns) % PAMS_PER_SECTION
            or [k for k, _ in found] != list(range(1, len(columns) + 1))):
        raise InputError(f"plots[{number}].unit", spec["unit"],
                         "an arm unit whose recorded q[1]..q[3N] are the PAM length changes "
                         "(add them to its observe list)")
    if any(c.name == spec["unit"] and c.component in ARM_COMPONENTS for c in scenario.components):
        description = arm_build(scenario, spec["unit"], f"plots[{number}].unit").description()
        if description.n_q == len(columns):
            return description, columns
    return default_arm(len(columns) // PAMS_PER_SECTION), columns


def _arm_poses(scenario, spec, frame, stem, number):
    """3D pictures of the arm at the chosen times with the arm package's plot_arm."""
    from ..arm.plots import plot_arm

    description, columns = _arm_columns(scenario, spec, frame, number)
    written = []
    times = frame["time"].to_numpy()
    rows = sorted({int(np.argmin(np.abs(times - t))) for t in spec["times"]})
    for row in rows:
        q = frame[columns].iloc[row].to_numpy()
        path = stem.parent / f"{stem.name}_arm{number}_t{times[row]:.3f}.png"
        plot_arm(description, q, path, title=f"{spec.get('title', 'arm')} at t = {times[row]:.3g} s")
        written.append(Path(path))
    return written


def _arm_animation(scenario, spec, frame, stem, number):
    """GIF of the arm's motion played at real time, one frame per 1 / fps s of simulated time
    (fewer where the recorded rows are sparser; arm.plots.animate_arm)."""
    from ..arm.plots import animate_arm

    description, columns = _arm_columns(scenario, spec, frame, number)
    times = frame["time"].to_numpy()
    shown = np.arange(times[0], times[-1] + 0.5 / spec["fps"], 1.0 / spec["fps"])
    rows = np.unique([int(np.argmin(np.abs(times - t))) for t in shown])
    span = times[rows[-1]] - times[rows[0]]
    fps = (len(rows) - 1) / span if len(rows) > 1 and span > 0 else spec["fps"]
    path = stem.parent / f"{stem.name}_{spec.get('file', f'animation{number}')}.gif"
    animate_arm(description, times[rows], frame[columns].to_numpy()[rows], path,
                title=spec.get("title", "arm"), fps=fps)
    return Path(path)
