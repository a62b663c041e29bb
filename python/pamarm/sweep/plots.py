"""Plots a sweep file asks for: outputs against one input, one line per group value.

Axes are labelled with units: an input's or output's SI unit, pressures in kPa, or the
x_unit/group_unit the plot table names. Plot tables are checked with the sweep file, before
any point runs (pamarm.sweep.spec).
"""

from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402  (backend chosen first)

from ..errors import InputError  # noqa: E402
from ..units import DIMENSIONS, to_unit  # noqa: E402
from .checks import check_keys, check_outputs, column_unit  # noqa: E402

PLOT_KEYS = {"x", "y", "group", "x_unit", "group_unit", "title", "file"}
PICTURE_SUFFIXES = (".png", ".pdf", ".svg")
SHOWN_UNITS = {"pressure": "kPa"}
"""Units shown instead of the SI one when a plot table names none (pressures in kPa)."""


def _dimension(unit: str | None) -> str | None:
    """The dimension whose SI unit is exactly `unit` ('Pa' -> 'pressure'), None for others
    ('J/m3' stays as written: a work density is not shown as a pressure)."""
    for dimension, (si_unit, _) in DIMENSIONS.items():
        if unit == si_unit:
            return dimension
    return None


def check_plot(key: str, plot, task, units: dict, collect: tuple | None) -> dict:
    """Validate one [[plot]] table: x and group inputs of the task, y outputs the points give
    (and collect keeps), units of the inputs' dimensions, a picture file name."""
    check_keys(key, plot, PLOT_KEYS)
    for name in ("x", "y"):
        if name not in plot:
            raise InputError(f"{key}.{name}", None, "an input name (x) and output names (y)")
    for name in ("x", "group"):
        if name in plot:
            task.input(f"{key}.{name}", plot[name])
    y = check_outputs(f"{key}.y", plot["y"], units, task.name)
    for name in y:
        if collect and name not in collect:
            raise InputError(f"{key}.y", name, f"an output that sweep.collect keeps: {list(collect)}")
    for axis, unit_key in (("x", "x_unit"), ("group", "group_unit")):
        if unit_key in plot:
            input_unit = units.get(f"in.{plot.get(axis)}")
            dimension = _dimension(input_unit)
            if dimension is None:
                raise InputError(f"{key}.{unit_key}", plot[unit_key],
                                 f"no unit ({axis} = {plot.get(axis)!r} has unit {input_unit})")
            try:
                to_unit(1.0, plot[unit_key], dimension)
            except InputError:
                raise InputError(f"{key}.{unit_key}", plot[unit_key],
                                 f"a unit of {dimension}: {', '.join(DIMENSIONS[dimension][1])}") from None
    file = plot.get("file")
    if file is not None and (not isinstance(file, str) or Path(file).suffix not in PICTURE_SUFFIXES):
        raise InputError(f"{key}.file", file, f"a picture file name ending {', '.join(PICTURE_SUFFIXES)}")
    if not isinstance(plot.get("title", ""), str):
        raise InputError(f"{key}.title", plot["title"], "a string")
    return {**plot, "y": y}


def _shown_unit(si_unit: str | None, chosen: str | None = None) -> tuple[str | None, str | None]:
    """(unit to show, its dimension for to_unit or None when the values stay as they are)."""
    dimension = _dimension(si_unit)
    shown = chosen or (SHOWN_UNITS.get(dimension) if dimension else None)
    return (shown, dimension) if shown else (si_unit, None)


def _converted(values, unit, dimension):
    return to_unit(values, unit, dimension) if dimension else values


def _label(name: str, unit: str | None) -> str:
    return f"{name} [{unit}]" if unit and unit != "1" else name


def plot_file(output: Path, index: int, plot: dict) -> Path:
    """Where a plot goes: its `file` beside the output, else named after the output,
    <stem>.png for the first plot and <stem>.plot<index>.png for the others (two sweep
    outputs in one folder never share a default picture)."""
    default = f"{output.stem}.png" if index == 0 else f"{output.stem}.plot{index}.png"
    return output.parent / plot.get("file", default)


def _line_label(names: list, values: tuple, plot: dict, units: dict) -> str:
    """'payload = 110 g, ossicles = True': the inputs one line of a plot holds fixed."""
    parts = []
    for name, value in zip(names, values):
        chosen = plot.get("group_unit") if name == plot.get("group") else None
        unit, dimension = _shown_unit(units.get(f"in.{name}"), chosen)
        shown = _converted(value, unit, dimension)
        shown = f"{shown:g}" if isinstance(shown, float) else shown
        parts.append(f"{name} = {shown} {unit if unit not in (None, '1') else ''}".strip())
    return ", ".join(parts)


def plot_sweep(frame, plots: list, units: dict, output: Path, varied: tuple = ()) -> list[Path]:
    """Write one picture per plot table: each y output against x, one line per value of
    `group` and of every other varied input (a line never joins points that differ in
    anything but x)."""
    written = []
    good = frame[frame["status"] == "ok"]
    for index, plot in enumerate(plots):
        x_name = f"in.{plot['x']}"
        x_unit, x_dimension = _shown_unit(units.get(x_name), plot.get("x_unit"))
        held = list(dict.fromkeys(n for n in (plot.get("group"), *varied) if n and n != plot["x"]))
        figure, axes = plt.subplots(len(plot["y"]), 1, figsize=(8 if held else 6, 2.6 * len(plot["y"])),
                                    squeeze=False)
        lines = good.groupby([f"in.{n}" for n in held]) if held else [((), good)]
        for values, rows in lines:
            rows = rows.sort_values(x_name)
            label = _line_label(held, values, plot, units) if held else None
            for axis, y_name in zip(axes[:, 0], plot["y"]):
                y_unit, y_dimension = _shown_unit(column_unit(units, y_name))
                axis.plot(_converted(rows[x_name], x_unit, x_dimension),
                          _converted(rows[y_name], y_unit, y_dimension),
                          marker="o", markersize=3, label=label)
                axis.set_ylabel(_label(y_name, y_unit))
                axis.grid(True, alpha=0.3)
        axes[-1, 0].set_xlabel(_label(plot["x"], x_unit))
        if held:  # beside the axes: a legend of many lines would hide them
            axes[0, 0].legend(fontsize=7, loc="upper left", bbox_to_anchor=(1.01, 1.0))
        figure.suptitle(plot.get("title", ""))
        figure.tight_layout()
        path = plot_file(output, index, plot)
        path.parent.mkdir(parents=True, exist_ok=True)
        figure.savefig(path, dpi=110)
        plt.close(figure)
        written.append(path)
    return written
