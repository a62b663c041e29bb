"""Sweep files (TOML): what varies, what runs for each point, what is collected.

    [sweep]
    name = "braid_angle_study"      # names the output and the cache of finished points
    task = "pam_metrics"            # one of pamarm.sweep.tasks.TASKS
    output = "results/sweeps/braid_angle_study.parquet"   # relative to the working folder
    collect = ["blocked_force", "free_contraction"]       # optional; default all outputs

    [base]                          # inputs held fixed (units accepted)
    preset = "small_contractile_1cm"

    [[grid]]                        # axes of a cartesian product
    name = "braid_angle"
    values = ["40deg", "50deg"]     # or: start = "40deg", stop = "80deg", num = 9

    [random]                        # optional random draws, combined with every grid point
    seed = 1
    samples = 20
    [random.vary.rest_length]       # uniform: low/high; normal: mean/std
    distribution = "normal"
    mean = "27cm"
    std = "2mm"

    [[plot]]                        # optional: outputs against an input, PNG beside the output
    x = "braid_angle"
    x_unit = "deg"
    y = ["blocked_force", "free_stroke"]
    group = "pressure"              # one line per value of this input
    group_unit = "kPa"
    file = "braid_angle_study.png"
"""

import itertools
import tomllib
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from ..errors import InputError, PamarmError
from ..units import parse_quantity
from .plots import check_plot
from .tasks import TASKS, convert_input


@dataclass(frozen=True)
class SweepSpec:
    """A validated sweep: the task, its fixed inputs and the points to run (SI values), with
    the plan of every point (the files it reads), in the order of `points`."""

    name: str
    task: str
    base: dict
    points: list = field(repr=False)
    plans: list = field(repr=False)
    varied: tuple = ()
    collect: tuple | None = None
    output: Path | None = None
    plots: tuple = ()

    def inputs(self, point: dict) -> dict:
        """The full input dictionary of one point: base values overridden by the point."""
        return {**self.base, **point}


def _axis_values(source: str, axis: dict, dimension: str) -> list:
    key = f"{source}: grid.{axis.get('name', '?')}"
    if "values" in axis:
        values = axis["values"]
        if not isinstance(values, list) or not values:
            raise InputError(f"{key}.values", values, "a non-empty list")
        return [convert_input(f"{key}.values", v, dimension) for v in values]
    missing = [k for k in ("start", "stop", "num") if k not in axis]
    if missing:
        raise InputError(key, axis, "either 'values' or 'start', 'stop' and 'num'")
    start = parse_quantity(axis["start"], dimension, f"{key}.start")
    stop = parse_quantity(axis["stop"], dimension, f"{key}.stop")
    num = axis["num"]
    if not isinstance(num, int) or num < 1:
        raise InputError(f"{key}.num", num, "an integer >= 1")
    return [float(v) for v in np.linspace(start, stop, num)]


def _random_draws(source: str, random: dict, task) -> tuple[list[str], list[dict]]:
    seed = random.get("seed", 0)
    samples = random.get("samples")
    if not isinstance(samples, int) or samples < 1:
        raise InputError(f"{source}: random.samples", samples, "an integer >= 1")
    vary = random.get("vary")
    if not isinstance(vary, dict) or not vary:
        raise InputError(f"{source}: random.vary", vary, "a table of inputs to draw")
    generator = np.random.default_rng(seed)
    columns = {}
    for name, law in vary.items():
        key = f"{source}: random.vary.{name}"
        dimension = task.dimension(key, name)
        kind = law.get("distribution")
        if kind == "uniform":
            low = parse_quantity(law.get("low"), dimension, f"{key}.low")
            high = parse_quantity(law.get("high"), dimension, f"{key}.high")
            columns[name] = generator.uniform(low, high, samples)
        elif kind == "normal":
            mean = parse_quantity(law.get("mean"), dimension, f"{key}.mean")
            std = parse_quantity(law.get("std"), dimension, f"{key}.std")
            columns[name] = generator.normal(mean, std, samples)
        else:
            raise InputError(f"{key}.distribution", kind, "'uniform' or 'normal'")
    names = list(columns)
    return names, [{n: float(columns[n][k]) for n in names} for k in range(samples)]


def parse_sweep(data: dict, source: str = "<sweep>") -> SweepSpec:
    """Validate a sweep dictionary (as read from TOML) into a SweepSpec."""
    known = {"sweep", "base", "grid", "random", "plot"}
    for key in data:
        if key not in known:
            raise InputError(f"{source}: {key}", "...", f"one of the tables {sorted(known)}")
    head = data.get("sweep")
    if not isinstance(head, dict):
        raise InputError(f"{source}: sweep", head, "a [sweep] table with name and task")
    name = head.get("name")
    if not isinstance(name, str) or not name:
        raise InputError(f"{source}: sweep.name", name, "a non-empty string")
    task_name = head.get("task")
    if task_name not in TASKS:
        raise InputError(f"{source}: sweep.task", task_name, f"one of {sorted(TASKS)}")
    task = TASKS[task_name]
    base = {k: task.convert(f"{source}: base.{k}", k, v) for k, v in data.get("base", {}).items()}
    grid = data.get("grid", [])
    if not isinstance(grid, list):
        raise InputError(f"{source}: grid", grid, "an array of tables [[grid]]")
    axes = []
    for axis in grid:
        axis_name = axis.get("name") if isinstance(axis, dict) else None
        if not isinstance(axis_name, str):
            raise InputError(f"{source}: grid.name", axis_name, "the name of a task input")
        dimension = task.dimension(f"{source}: grid.{axis_name}", axis_name)
        axes.append((axis_name, _axis_values(source, axis, dimension)))
    points = [dict(zip([a for a, _ in axes], combo))
              for combo in itertools.product(*[values for _, values in axes])]
    varied = [a for a, _ in axes]
    if "random" in data:
        names, draws = _random_draws(source, data["random"], task)
        points = [{**point, **draw} for point in points for draw in draws]
        varied += names
    collect = head.get("collect")
    if collect is not None and not (isinstance(collect, list) and all(isinstance(c, str) for c in collect)):
        raise InputError(f"{source}: sweep.collect", collect, "a list of output names")
    output = head.get("output", f"results/sweeps/{name}.parquet")
    output = Path(output)
    task.check_inputs(source, {**base, **(points[0] if points else {})})
    plans = [task.plan({**base, **point}) for point in points]
    plots = data.get("plot", [])
    if not isinstance(plots, list):
        raise InputError(f"{source}: plot", plots, "an array of tables [[plot]]")
    plots = tuple(check_plot(source, i, plot, task) for i, plot in enumerate(plots))
    return SweepSpec(name=name, task=task_name, base=base, points=points, plans=plans,
                     varied=tuple(varied),
                     collect=tuple(collect) if collect else None, output=output, plots=plots)


def load_sweep(path) -> SweepSpec:
    """Read and validate a sweep file; errors name the file, the key and what was expected."""
    path = Path(path)
    if not path.is_file():
        raise InputError("sweep file", str(path), "an existing TOML file")
    try:
        data = tomllib.loads(path.read_text())
    except tomllib.TOMLDecodeError as error:
        raise PamarmError(f"{path}: not valid TOML: {error}") from None
    return parse_sweep(data, source=str(path))
