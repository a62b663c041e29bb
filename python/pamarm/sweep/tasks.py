"""What a sweep point can run: the registry of named tasks with typed inputs and dictionary outputs.

Each task names a plain function of SI keyword inputs returning a flat dict of numbers (the
functions live in pamarm.sweep.computations); it must be deterministic so that a distributed
sweep equals the serial one point by point. A task may also name a planner: a function of the
same inputs, run on the client for every point before any point is computed, that checks the
point and says which files it reads (pamarm.sweep.runner keys the point's cached result on
their bytes, so that an edited file is never answered from the cache).
"""

import importlib
from dataclasses import dataclass, field
from pathlib import Path

from ..errors import InputError, require_bool, require_integer
from ..units import parse_quantity

SETTING_PREFIX = "set."
"""Inputs named set.<dotted.key> override a key of a scenario file, value as written there."""


def convert_input(key: str, value, dimension: str):
    """Convert one sweep input: text as is, a file to its absolute path (relative to the
    working folder, so that a worker in another folder finds it), integers checked,
    physical quantities to SI."""
    if dimension in ("text", "file") and not isinstance(value, str):
        raise InputError(key, value, "a string")
    if dimension == "text":
        return value
    if dimension == "file":
        path = Path(value).resolve()
        if not path.is_file():
            raise InputError(key, value, "an existing file (relative to the working folder)")
        return str(path)
    if dimension == "integer":
        return require_integer(key, value)
    if dimension == "boolean":
        return require_bool(key, value)
    if dimension == "setting":
        return value
    return parse_quantity(value, dimension, key)


@dataclass(frozen=True)
class PointPlan:
    """What one point needs, known on the client before it runs: the files it reads
    (absolute paths; their bytes are part of the point's cache key)."""

    reads: tuple = ()


@dataclass(frozen=True)
class Task:
    """A sweepable computation: `function` is 'module:callable' in pamarm, imported lazily."""

    name: str
    function: str
    inputs: dict
    required: tuple
    description: str
    ships: str | None = field(default=None)
    settings: bool = False
    planner: str | None = None

    def dimension(self, key: str, name: str) -> str:
        if self.settings and name.startswith(SETTING_PREFIX) and len(name) > len(SETTING_PREFIX):
            return "setting"
        if name not in self.inputs:
            raise InputError(key, name, f"an input of task {self.name!r}: {sorted(self.inputs)}")
        return self.inputs[name]

    def convert(self, key: str, name: str, value):
        return convert_input(key, value, self.dimension(key, name))

    def check_inputs(self, source: str, inputs: dict) -> None:
        missing = [name for name in self.required if name not in inputs]
        if missing:
            raise InputError(f"{source}: base", sorted(inputs),
                             f"the inputs {missing} of task {self.name!r} in [base] or a grid")

    def callable(self):
        module, name = self.function.split(":")
        return getattr(importlib.import_module(module), name)

    def plan(self, inputs: dict) -> PointPlan:
        """Check one point's inputs and list the files it reads, with the task's planner
        ('module:callable', called with the inputs); a task without one reads no file."""
        if self.planner is None:
            return PointPlan()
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


PAM_OVERRIDES = {"rest_length": "length", "outer_radius": "length",
                 "bladder_thickness": "length", "braid_angle": "angle",
                 "deadband_pressure": "pressure", "thickness_ratio": "dimensionless"}

register(Task(
    name="pam_metrics",
    function="pamarm.sweep.computations:pam_metrics",
    inputs={"preset": "text", "model": "text", "pressure": "pressure", **PAM_OVERRIDES},
    required=("preset", "pressure"),
    description="isobaric PAM metrics (seed Sec. 3.4) of a preset with geometry overrides",
))

register(Task(
    name="arm_statics",
    function="pamarm.sweep.computations:arm_statics",
    inputs={"pressure": "pressure", "active_pam": "integer", "payload": "mass",
            "n_sections": "integer", "ossicles": "boolean", "buckling": "boolean"},
    required=("pressure",),
    description="equilibrium of the seed's arm with one pressurized PAM (seed Secs. 5.4, 6.3)",
))

register(Task(
    name="arm_workspace",
    function="pamarm.sweep.computations:arm_workspace",
    inputs={"payload": "mass", "ossicles": "boolean", "n_sections": "integer",
            "n_steps": "integer", "shrink": "dimensionless", "buckling": "boolean"},
    required=(),
    description="bounded planar workspace of the 3**N one-active-PAM combinations (Sec. 6.3.2)",
))

register(Task(
    name="cosim",
    function="pamarm.sweep.computations:cosim_scenario",
    inputs={"scenario": "file", "stop_time": "time"},
    required=("scenario",),
    description="a co-simulation scenario with set.<key> overrides; final values collected",
    ships="pamarm.sweep.computations:ship_fmus",
    settings=True,
    planner="pamarm.sweep.computations:plan_cosim",
))

register(Task(
    name="reach_optimum",
    function="pamarm.sweep.computations:reach_optimum",
    inputs={"tip_x": "length", "tip_y": "length", "tip_z": "length", "duration": "time",
            "n_sections": "integer", "intervals": "integer", "objective": "text"},
    required=("tip_x", "tip_y", "tip_z"),
    description="optimal reach of the arm to a tip position (pamarm.optimize)",
))
