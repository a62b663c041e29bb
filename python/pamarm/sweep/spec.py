"""Sweep files (TOML): what varies, what runs for each point, what is collected.

    [sweep]
    name = "braid_angle_study"      # names the output and the cache of finished points
    task = "pam_metrics"            # one of pamarm.sweep.tasks.TASKS
    output = "results/sweeps/braid_angle_study.parquet"   # relative to the working folder
    collect = ["blocked_force", "free_stroke"]   # optional; default all outputs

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
    file = "angles.png"             # optional; default <output stem>.png (.plot<n>.png after the first)

Everything is checked before any point runs, and every error is one line naming the file, the
key and the value: unknown keys, values outside an input's range (Input.allowed), every point
with its task's planner, and the outputs `collect` and the plots name against those the
points give.
"""

import itertools
import tomllib
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from ..errors import InputError, PamarmError, require_integer
from ..units import DIMENSIONS, parse_quantity
from .checks import check_keys, check_outputs
from .plots import check_plot
from .tasks import TASKS, si_unit_of

TABLES = {"sweep", "base", "grid", "random", "plot"}
SWEEP_KEYS = {"name", "task", "output", "collect"}
GRID_KEYS = {"name", "values", "start", "stop", "num"}
RANDOM_KEYS = {"seed", "samples", "vary"}
LAWS = {"uniform": ("low", "high"), "normal": ("mean", "std")}
"""The keys each table of a sweep file takes (a [random.vary.<input>] law: distribution and
its two parameters); any other key is refused."""


@dataclass(frozen=True)
class SweepSpec:
    """A validated sweep: the task, its fixed inputs and the points to run (SI values), with
    the plan of every point (its outputs, the files it reads) in the order of `points`.

    `units` maps the table's columns (in.<input> and the outputs, names or glob patterns)
    to their SI units, None where there is none."""

    name: str
    task: str
    base: dict
    points: list = field(repr=False)
    plans: list = field(repr=False)
    varied: tuple = ()
    collect: tuple | None = None
    output: Path | None = None
    plots: tuple = ()
    units: dict = field(default_factory=dict, repr=False)

    def inputs(self, point: dict) -> dict:
        """The full input dictionary of one point: base values overridden by the point."""
        return {**self.base, **point}


def _axis_values(key: str, axis: dict, task, name: str) -> list:
    """The values of one [[grid]] axis, converted and checked by the task's Input."""
    check_keys(key, axis, GRID_KEYS)
    the_input = task.input(key, name)
    if "values" in axis:
        values = axis["values"]
        if not isinstance(values, list) or not values:
            raise InputError(f"{key}.values", values, "a non-empty list")
        return [the_input.convert(f"{key}.values", v) for v in values]
    missing = [k for k in ("start", "stop", "num") if k not in axis]
    if missing:
        raise InputError(key, axis, "either 'values' or 'start', 'stop' and 'num'")
    if the_input.dimension not in DIMENSIONS:
        raise InputError(f"{key}.start", axis["start"], "'values' (start/stop/num span quantities)")
    start = the_input.convert(f"{key}.start", axis["start"])
    stop = the_input.convert(f"{key}.stop", axis["stop"])
    num = require_integer(f"{key}.num", axis["num"], 1)
    return [float(v) for v in np.linspace(start, stop, num)]


def _random_draws(source: str, random, task) -> tuple[list[str], list[dict]]:
    """[random]: names of the drawn inputs and one dict of draws per sample; every draw is
    checked against its Input's range (a normal law can leave it)."""
    check_keys(f"{source}: random", random, RANDOM_KEYS)
    seed = require_integer(f"{source}: random.seed", random.get("seed", 0), 0)
    samples = require_integer(f"{source}: random.samples", random.get("samples"), 1)
    vary = random.get("vary")
    if not isinstance(vary, dict) or not vary:
        raise InputError(f"{source}: random.vary", vary, "a table of inputs to draw")
    generator = np.random.default_rng(seed)
    columns = {}
    for name, law in vary.items():
        key = f"{source}: random.vary.{name}"
        the_input = task.input(key, name)
        if the_input.dimension not in DIMENSIONS:
            raise InputError(key, name, "a quantity input (draws are real numbers)")
        kind = law.get("distribution") if isinstance(law, dict) else None
        if kind not in LAWS:
            raise InputError(f"{key}.distribution", kind, f"one of {sorted(LAWS)}")
        check_keys(key, law, {"distribution", *LAWS[kind]})
        parameters = [parse_quantity(law.get(part), the_input.dimension, f"{key}.{part}")
                      for part in LAWS[kind]]
        if kind == "uniform":
            low, high = parameters
            if low > high:
                raise InputError(f"{key}.low", law["low"], f"a value <= high ({law['high']!r})")
            draws = generator.uniform(low, high, samples)
        else:
            mean, std = parameters
            if std < 0:
                raise InputError(f"{key}.std", law["std"], "a spread >= 0")
            draws = generator.normal(mean, std, samples)
        for number, draw in enumerate(draws):
            the_input.check(f"{key} (draw {number + 1} of {samples})",
                            f"{draw:.6g} {the_input.unit}", draw)
        columns[name] = draws
    names = list(columns)
    return names, [{n: float(columns[n][k]) for n in names} for k in range(samples)]


def _shown(point: dict, task) -> str:
    """A point's varied inputs for a message: 'braid_angle=1.0472 rad, preset=...'."""
    parts = []
    for name, value in point.items():
        unit = task.input(name, name).unit
        parts.append(f"{name}={value:.6g} {unit}" if unit else f"{name}={value!r}")
    return ", ".join(parts)


def _plans(source: str, task, base: dict, points: list) -> list:
    """The plan of every point; the first wrong point is refused, named by its inputs."""
    plans = []
    for number, point in enumerate(points):
        try:
            plans.append(task.plan({**base, **point}))
        except InputError as error:
            where = f" ({_shown(point, task)})" if point else ""
            raise InputError(f"{source}: point {number + 1} of {len(points)}{where}: {error.field}",
                             error.value, error.expected) from None
    return plans


def _column_units(task, base: dict, points: list, plans: list) -> dict:
    """SI unit of every column: in.<input> from its Input (a set.<key> from the first value
    written with a unit), the outputs from the plans."""
    units = {}
    for inputs in [base, *points]:
        for name, value in inputs.items():
            the_input = task.input(name, name)
            unit = si_unit_of(value) if the_input.dimension == "setting" else the_input.unit
            if units.get(f"in.{name}") is None:
                units[f"in.{name}"] = unit
    for plan in plans:
        for name, unit in plan.outputs.items():
            units.setdefault(name, unit)
    return units


def check_output(key: str, value) -> Path:
    """The result table's path: a .parquet file, not an existing folder."""
    if not isinstance(value, str) or Path(value).suffix != ".parquet" or Path(value).is_dir():
        raise InputError(key, value, "a .parquet file path")
    return Path(value)


def parse_sweep(data: dict, source: str = "<sweep>") -> SweepSpec:
    """Validate a sweep dictionary (as read from TOML) into a SweepSpec: every key, value,
    point, collected output and plot, before any point is computed."""
    for table in data:
        if table not in TABLES:
            raise InputError(f"{source}: {table}", data[table], f"one of the tables {sorted(TABLES)}")
    head = data.get("sweep")
    if not isinstance(head, dict):
        raise InputError(f"{source}: sweep", head, "a [sweep] table with name and task")
    check_keys(f"{source}: sweep", head, SWEEP_KEYS)
    name = head.get("name")
    if not isinstance(name, str) or not name:
        raise InputError(f"{source}: sweep.name", name, "a non-empty string")
    task_name = head.get("task")
    if task_name not in TASKS:
        raise InputError(f"{source}: sweep.task", task_name, f"one of {sorted(TASKS)}")
    task = TASKS[task_name]
    base = data.get("base", {})
    if not isinstance(base, dict):
        raise InputError(f"{source}: base", base, "a table of task inputs")
    base = {k: task.convert(f"{source}: base.{k}", k, v) for k, v in base.items()}
    grid = data.get("grid", [])
    if not isinstance(grid, list):
        raise InputError(f"{source}: grid", grid, "an array of tables [[grid]]")
    axes = []
    for axis in grid:
        axis_name = axis.get("name") if isinstance(axis, dict) else None
        if not isinstance(axis_name, str):
            raise InputError(f"{source}: grid.name", axis_name, "the name of a task input")
        axes.append((axis_name, _axis_values(f"{source}: grid.{axis_name}", axis, task, axis_name)))
    points = [dict(zip([a for a, _ in axes], combo))
              for combo in itertools.product(*[values for _, values in axes])]
    varied = [a for a, _ in axes]
    if "random" in data:
        names, draws = _random_draws(source, data["random"], task)
        points = [{**point, **draw} for point in points for draw in draws]
        varied += names
    twice = sorted({n for n in varied if varied.count(n) > 1})
    if twice:
        raise InputError(f"{source}: grid/random", twice, "inputs varied by one axis or law each")
    task.check_inputs(source, {**base, **(points[0] if points else {})})
    plans = _plans(source, task, base, points)
    units = _column_units(task, base, points, plans)
    collect = head.get("collect")
    if collect is not None:
        if not isinstance(collect, list) or not collect:
            raise InputError(f"{source}: sweep.collect", collect, "a non-empty list of output names")
        collect = tuple(check_outputs(f"{source}: sweep.collect", collect, units, task_name))
    output = check_output(f"{source}: sweep.output", head.get("output", f"results/sweeps/{name}.parquet"))
    plots = data.get("plot", [])
    if not isinstance(plots, list):
        raise InputError(f"{source}: plot", plots, "an array of tables [[plot]]")
    plots = tuple(check_plot(f"{source}: plot[{i}]", plot, task, units, collect)
                  for i, plot in enumerate(plots))
    return SweepSpec(name=name, task=task_name, base=base, points=points, plans=plans,
                     varied=tuple(varied), collect=collect, output=output, plots=plots,
                     units=units)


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
