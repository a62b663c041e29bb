"""What a sweep point can run: the registry of named tasks with typed inputs and dictionary outputs.

Each task names a plain function of SI keyword inputs returning a flat dict of numbers (the
functions live in pamarm.sweep.computations); it must be deterministic so that a distributed
sweep equals the serial one point by point. Each task also names a planner: a function of the
same inputs, run on the client for every point before any point is computed, that checks the
point (a preset name, an index against the number of PAMs, a scenario key) and says which
outputs it will give and which files it reads. The sweep file is refused before any work when
a point is wrong or a collected or plotted output does not exist; pamarm.sweep.runner keys a
point's cached result on the bytes of the files it reads, so that an edited file is never
answered from the cache.
"""

import importlib
import math
import re
from dataclasses import dataclass, field
from pathlib import Path

from ..errors import InputError, require_bool, require_integer
from ..units import BASE_NAMES, DIMENSIONS, parse_quantity, parse_unit, to_si

SETTING_PREFIX = "set."
"""Inputs named set.<dotted.key> override a key of a scenario file, value as written there."""

SEED_MAX_GAUGE = 621.0e3
"""Highest gauge pressure (Pa) of the seed's tests, 90 psi: pamarm.arm.statics.P_MAX_GAUGE
(not imported: that module loads CasADi; tests/test_sweep_inputs.py checks they agree)."""


@dataclass(frozen=True)
class Input:
    """One input of a task: its kind and the SI values it accepts.

    `dimension` is a physical dimension of pamarm.units.DIMENSIONS (the value may carry a
    unit and is converted to SI) or one of "text", "file" (a path, made absolute), "integer",
    "boolean", "setting" (a scenario key's value, passed as written). `low`/`high` bound the
    SI value (integers: the count itself), closed unless `open`; `allowed` says the interval
    in the words the error message and the README use.
    """

    dimension: str
    low: float | None = None
    high: float | None = None
    allowed: str = ""
    open: bool = False

    def convert(self, key: str, value):
        """The value as the task takes it (SI for a quantity), or InputError naming the key
        and the value as written."""
        if self.dimension in ("text", "file") and not isinstance(value, str):
            raise InputError(key, value, "a string")
        if self.dimension == "text":
            return value
        if self.dimension == "file":
            path = Path(value).resolve()  # relative to the client's folder, not the worker's
            if not path.is_file():
                raise InputError(key, value, "an existing file (relative to the working folder)")
            return str(path)
        if self.dimension == "integer":
            return require_integer(key, value, self.low, self.high)
        if self.dimension == "boolean":
            return require_bool(key, value)
        if self.dimension == "setting":
            to_si(value, key)  # a quantity with an unknown unit is refused here
            return value
        si = parse_quantity(value, self.dimension, key)
        self.check(key, value, si)
        return si

    def check(self, key: str, shown, si: float) -> None:
        """Refuse an SI value outside [low, high] (or the open interval); `shown` is the
        value as the person wrote it (or a drawn value with its unit)."""
        too_low = self.low is not None and (si <= self.low if self.open else si < self.low)
        too_high = self.high is not None and (si >= self.high if self.open else si > self.high)
        if too_low or too_high:
            raise InputError(key, shown, self.allowed)

    @property
    def unit(self) -> str | None:
        """The SI unit of a quantity input (its table column's unit); None for the others."""
        return DIMENSIONS[self.dimension][0] if self.dimension in DIMENSIONS else None


TEXT, FILE, FLAG, SETTING = Input("text"), Input("file"), Input("boolean"), Input("setting")
COUNT = Input("integer", 1)
GAUGE_PRESSURE = Input("pressure", 0.0, SEED_MAX_GAUGE,
                       "a gauge pressure in [0, 621] kPa (the seed's test range)")
LENGTH = Input("length", 0.0, None, "a length > 0", open=True)
COORDINATE = Input("length")
MASS = Input("mass", 0.0, None, "a mass >= 0")
DURATION = Input("time", 0.0, None, "a time > 0", open=True)


_NUMBER = re.compile(r"^\s*[-+]?(?:\d+\.?\d*|\.\d+)(?:[eE][-+]?\d+)?")
"""The number in front of a quantity's unit (as pamarm.units reads it)."""


def si_unit_of(value) -> str | None:
    """The SI unit of a quantity written with a unit ('308kPa' -> 'Pa', '2 kg/s' ->
    'kg.s-1'), None for a plain number or text: the unit of a set.<key> column."""
    if not isinstance(value, str) or to_si(value, "value") == value:
        return None
    exponents = parse_unit(_NUMBER.sub("", value).strip()).exponents
    for si_unit, _ in DIMENSIONS.values():
        if parse_unit(si_unit).exponents == exponents:
            return si_unit
    return ".".join(f"{base}{power if power != 1 else ''}"
                    for base, power in zip(BASE_NAMES, exponents) if power) or "1"


@dataclass(frozen=True)
class PointPlan:
    """What one point gives and needs, known on the client before it runs: its outputs
    (name or glob pattern -> SI unit, None for none or unknown) and the files it reads
    (absolute paths; their bytes are part of the point's cache key)."""

    outputs: dict
    reads: tuple = ()


@dataclass(frozen=True)
class Task:
    """A sweepable computation: `function` and `planner` are 'module:callable' in pamarm,
    imported lazily; `inputs` maps each input name to its Input."""

    name: str
    function: str
    planner: str
    inputs: dict
    required: tuple
    description: str
    ships: str | None = field(default=None)
    settings: bool = False

    def input(self, key: str, name: str) -> Input:
        """The Input called `name` (a set.<key> for a task with settings), or InputError at `key`."""
        if self.settings and name.startswith(SETTING_PREFIX) and len(name) > len(SETTING_PREFIX):
            return SETTING
        if name not in self.inputs:
            raise InputError(key, name, f"an input of task {self.name!r}: {sorted(self.inputs)}")
        return self.inputs[name]

    def convert(self, key: str, name: str, value):
        return self.input(key, name).convert(key, value)

    def table_value(self, name: str, value):
        """An input as its table column holds it: a set.<key> quantity in SI ('308kPa' ->
        308000.0; the task itself receives it as written), any other value as is."""
        if self.settings and name.startswith(SETTING_PREFIX):
            return to_si(value, name)
        return value

    def check_inputs(self, source: str, inputs: dict) -> None:
        missing = [name for name in self.required if name not in inputs]
        if missing:
            raise InputError(f"{source}: base", sorted(inputs),
                             f"the inputs {missing} of task {self.name!r} in [base] or a grid")

    def callable(self):
        module, name = self.function.split(":")
        return getattr(importlib.import_module(module), name)

    def plan(self, inputs: dict) -> PointPlan:
        """Check one point's inputs with the task's planner: its outputs and the files it reads."""
        module, name = self.planner.split(":")
        return getattr(importlib.import_module(module), name)(**inputs)

    def prepare(self, spec) -> dict:
        """Files to ship to every worker (name -> bytes), built once on the client."""
        if self.ships is None:
            return {}
        module, name = self.ships.split(":")
        return getattr(importlib.import_module(module), name)(spec)

    def run(self, inputs: dict, shipped: dict) -> dict:
        arguments = dict(inputs)
        if self.ships is not None:
            arguments["shipped"] = shipped
        outputs = self.callable()(**arguments)
        return {k: (float(v) if isinstance(v, (int, float)) and not isinstance(v, bool) else v)
                for k, v in outputs.items()}


TASKS: dict[str, Task] = {}


def register(task: Task) -> Task:
    """Add a task to the registry under its name."""
    TASKS[task.name] = task
    return task


PAM_OVERRIDES = {
    "rest_length": LENGTH, "outer_radius": LENGTH, "bladder_thickness": LENGTH,
    "braid_angle": Input("angle", 0.0, math.pi / 2, "an angle in (0, 90) deg", open=True),
    "deadband_pressure": GAUGE_PRESSURE,
    "thickness_ratio": Input("dimensionless", 0.0, 1.0, "a ratio t0/R0 in (0, 1)", open=True),
}

register(Task(
    name="pam_metrics",
    function="pamarm.sweep.computations:pam_metrics",
    planner="pamarm.sweep.computations:plan_pam_metrics",
    inputs={"preset": TEXT, "model": TEXT, "pressure": GAUGE_PRESSURE, **PAM_OVERRIDES},
    required=("preset", "pressure"),
    description="isobaric PAM metrics (seed Sec. 3.4) of a preset with geometry overrides",
))

register(Task(
    name="arm_statics",
    function="pamarm.sweep.computations:arm_statics",
    planner="pamarm.sweep.computations:plan_arm_statics",
    inputs={"pressure": GAUGE_PRESSURE, "active_pam": Input("integer", 0), "payload": MASS,
            "n_sections": COUNT, "ossicles": FLAG, "buckling": FLAG, "slack": FLAG,
            "contact": FLAG},
    required=("pressure",),
    description="equilibrium of the seed's arm with one pressurized PAM (seed Secs. 5.4, 6.3)",
))

register(Task(
    name="arm_workspace",
    function="pamarm.sweep.computations:arm_workspace",
    planner="pamarm.sweep.computations:plan_arm_workspace",
    inputs={"payload": MASS, "ossicles": FLAG, "n_sections": COUNT, "n_steps": COUNT,
            "shrink": Input("dimensionless", 0.0, 1.0, "a fraction in [0, 1]"),
            "buckling": FLAG, "slack": FLAG, "contact": FLAG},
    required=(),
    description="bounded planar workspace of the 3**N one-active-PAM combinations (Sec. 6.3.2)",
))

register(Task(
    name="cosim",
    function="pamarm.sweep.computations:cosim_scenario",
    planner="pamarm.sweep.computations:plan_cosim",
    inputs={"scenario": FILE, "stop_time": DURATION},
    required=("scenario",),
    description="a co-simulation scenario with set.<key> overrides; final values collected",
    ships="pamarm.sweep.computations:ship_fmus",
    settings=True,
))

register(Task(
    name="reach_optimum",
    function="pamarm.sweep.computations:reach_optimum",
    planner="pamarm.sweep.computations:plan_reach_optimum",
    inputs={"tip_x": COORDINATE, "tip_y": COORDINATE, "tip_z": COORDINATE, "duration": DURATION,
            "n_sections": COUNT, "intervals": Input("integer", 2), "objective": TEXT},
    required=("tip_x", "tip_y", "tip_z"),
    description="optimal reach of the arm to a tip position (pamarm.optimize)",
))
