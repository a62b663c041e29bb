"""Scenario files (TOML): what to co-simulate, how, and what to write; their validation.

A scenario names components (a registered component built to an FMU, or an FMU file, with
build keywords and start values), Python blocks (sources and controllers), connections, master
settings, the payload, outputs and plots, optional optimization targets and variants (a
product of alternative values for dotted keys). scenarios/README.md documents every key.
Every validation error names the file, the key and what was expected.
"""

import copy
import itertools
import tomllib
from dataclasses import dataclass, field
from pathlib import Path

from ..errors import InputError, require_bool, require_integer
from ..units import P_ATM, conversion, parse_quantity, parse_unit, quantity

START_HANGING = "hanging"
"""components.<arm>.start_at = "hanging": start the arm and the chambers that feed it at the
plant's hanging equilibrium (pamarm.scenarios.plant.hanging_starts)."""
ARM_COMPONENTS = ("arm", "arm_section")
"""The registry components that are an arm: the scenario's plant is built from one, and they
take start_at."""

OPTIMAL_PLAYBACK = "@optimal"
"""playback file = "@optimal": play what `pamarm optimize` computes for the [optimization]
targets, solved just before the co-simulation (pamarm.scenarios.optimal.play_optimal)."""

BLOCK_TYPES = ("constant", "step", "ramp", "table", "csv", "playback", "pid", "pressure_pid",
               "pressure_loop", "tip_cascade", "mpc", "state_feedback", "sum")
"""Kinds of [blocks.*]: sources, controllers (pressure_loop, tip_cascade and mpc are designed
on the scenario's own plant: its arm component and regulated supply) and sums."""
PLOT_KINDS = ("timeseries", "xy", "arm3d", "animation")
DEFAULT_FPS = 10
"""Frames per second of simulated time (and of playback) of an "animation" plot."""
MAX_FPS = 50
MAX_STEPS = 100_000_000
"""Most communication steps of one run: about an hour at the valve-step scenario's 26 000
steps/s, four at the three-section arm's 7 000. A step or stop time past it is a typo
('1ns', '1e9s'), refused before anything is built."""
MAX_ROWS = 1_000_000
"""Most recorded rows of one run (one per output interval): 1.4 GB in memory for the ~170
signals the three-section scenario records. A longer run sets master.output_interval."""
_TOP_KEYS = {"scenario", "master", "components", "blocks", "connections", "payload", "outputs",
             "plots", "optimization", "variants"}


class ScenarioError(InputError):
    """A key of a scenario file has a value that cannot be used; names the file and the key."""

    def __init__(self, source, key: str, value, expected: str):
        super().__init__(f"{source}: {key}", value, expected)


@dataclass
class ComponentSpec:
    """An FMU in the scenario: from the registry (`component` + `build`) or a file (`fmu`)."""

    name: str
    component: str | None
    fmu: str | None
    build: dict
    fmi_version: int
    fmi_type: str | None
    start: dict
    observe: list
    step_multiple: int
    start_at: str | None = None


@dataclass
class BlockSpec:
    """A Python block: a source, a controller or a sum; `options` are its keywords."""

    name: str
    type: str
    options: dict


@dataclass
class Link:
    """A connection 'unit.variable' -> 'unit.variable'."""

    source: str
    target: str
    loop_breaker: bool = False
    check_units: bool = True


@dataclass
class Scenario:
    """A validated scenario; `data` keeps the raw tables (for variants and SSP export)."""

    path: Path
    name: str
    description: str
    master: dict
    components: list
    blocks: list
    connections: list
    payload: dict | None
    outputs: dict
    plots: list
    optimization: dict | None
    variant_keys: dict
    data: dict = field(repr=False)

    def variants(self):
        """[(label, Scenario)] for the product of the variant values ([('', self)] without variants)."""
        if not self.variant_keys:
            return [("", self)]
        keys = list(self.variant_keys)
        result = []
        for number, values in enumerate(itertools.product(*self.variant_keys.values())):
            label = f"v{number:02d}_" + "_".join(_slug(v) for v in values)
            result.append((label, self.override(dict(zip(keys, values)), "variants")))
        return result

    def override(self, settings: dict, origin: str = "override") -> "Scenario":
        """The scenario with dotted keys set, e.g. {"payload.mass": "250g"}, validated again
        (without its variants). Errors name `origin` and the key."""
        data = copy.deepcopy(self.data)
        data.pop("variants", None)
        for key, value in settings.items():
            _assign(data, key, value, self.path, origin)
        return parse_scenario(data, self.path)

    def stopping_at(self, value, field: str = "stop_time") -> "Scenario":
        """The scenario, variants included, with master.stop_time replaced by `value` ('0.5s'
        or seconds), checked as the file's stop time is (after start_time, within MAX_STEPS
        and MAX_ROWS); errors name `field` (e.g. the command-line option --stop-time)."""
        seconds = _quantity_seconds(self.path, field, value)
        if not seconds > self.master["start_time"]:
            raise ScenarioError(self.path, field, value,
                                f"a time after the scenario's start_time ({self.master['start_time']:g} s)")
        check_run_length(self.path, {**self.master, "stop_time": seconds}, (field, value), (field, value))
        data = copy.deepcopy(self.data)
        data.setdefault("master", {})["stop_time"] = seconds
        return parse_scenario(data, self.path)


def check_run_length(source, master: dict, too_long: tuple, stop: tuple) -> None:
    """Refuse, before anything is built, a run that takes more than MAX_STEPS steps or
    records more than MAX_ROWS rows (the master would allocate them all), or whose span is
    not a whole number of steps.

    `master` is a parsed [master] table (seconds). The errors name (key, value as written):
    `too_long` for too many steps or rows (the step, or a stop time given on the command
    line), `stop` for a span that is not a whole number of steps; too many rows name
    master.output_interval when the scenario sets one.
    """
    step, span = master["step"], master["stop_time"] - master["start_time"]
    steps = span / step
    if steps > MAX_STEPS:
        raise ScenarioError(source, *too_long,
                            f"at most {MAX_STEPS:.0e} communication steps per run "
                            f"({span:g} s in steps of {step:g} s are {steps:.3g})")
    if abs(steps - round(steps)) > 1e-6 * max(1.0, steps):
        raise ScenarioError(source, *stop, f"start_time + a whole number of steps of {step:g} s")
    interval = master["output_interval"] or step
    rows = steps / round(interval / step) + 1
    if rows > MAX_ROWS:
        named = ("master.output_interval", interval) if master["output_interval"] else too_long
        raise ScenarioError(source, *named,
                            f"at most {MAX_ROWS:.0e} recorded rows per run ({span:g} s every "
                            f"{interval:g} s are {rows:.3g}): a shorter run or a longer "
                            f"master.output_interval")


def _slug(value) -> str:
    text = str(value) if not isinstance(value, list) else f"list{len(value)}"
    return "".join(c if c.isalnum() or c in ".-" else "-" for c in text)[:24]


def _assign(data, dotted, value, source, origin="variants"):
    parts = dotted.split(".")
    table = data
    for part in parts[:-1]:
        if not isinstance(table.get(part), dict):
            raise ScenarioError(source, f"{origin}.{dotted!r}", value, f"a key path into existing tables ({part!r} is not one)")
        table = table[part]
    table[parts[-1]] = value


def _quantity_seconds(source, key, value, positive=True, allow_zero=False):
    seconds = quantity(value, "s", f"{source}: {key}")
    if (positive and seconds < 0) or (seconds == 0 and not allow_zero):
        raise ScenarioError(source, key, value, "a positive time (e.g. '1ms' or 0.001)")
    return seconds


def _table(source, key, value):
    if not isinstance(value, dict):
        raise ScenarioError(source, key, value, "a table")
    return value


def _check_keys(source, prefix, table, allowed):
    for key in table:
        if key not in allowed:
            raise ScenarioError(source, f"{prefix}{key}", table[key], f"one of the keys {sorted(allowed)}")


def _checked(source, validator, key, value, *args, **keywords):
    """Run an errors.py validator (require_bool, require_integer, ...) on a scenario key;
    its InputError becomes a ScenarioError that names the file."""
    try:
        return validator(key, value, *args, **keywords)
    except InputError as error:
        raise ScenarioError(source, key, error.value, error.expected) from None


def _name(source, key, value):
    if not isinstance(value, str) or not value or "." in value or not value.replace("_", "a").isalnum():
        raise ScenarioError(source, key, value, "a name of letters, digits and '_'")
    return value


def load_scenario(path) -> Scenario:
    """Read and validate a scenario TOML file; raises ScenarioError naming the file and key."""
    path = Path(path)
    if not path.is_file():
        raise InputError("scenario", str(path), "an existing .toml file")
    try:
        data = tomllib.loads(path.read_text())
    except tomllib.TOMLDecodeError as error:
        raise ScenarioError(path, "(syntax)", str(error), "valid TOML") from None
    if not data:
        raise ScenarioError(path, "(file)", "", "a scenario (the file is empty; scenarios/README.md "
                            "lists the keys)")
    return parse_scenario(data, path)


def parse_scenario(data: dict, path=Path("<scenario>")) -> Scenario:
    """Validate the tables of a scenario (as read from TOML)."""
    source = Path(path)
    _check_keys(source, "", data, _TOP_KEYS)
    head = _table(source, "scenario", data.get("scenario", {}))
    _check_keys(source, "scenario.", head, {"name", "description"})
    name = head.get("name", source.stem)
    if not isinstance(name, str) or not name:
        raise ScenarioError(source, "scenario.name", name, "a non-empty string")
    master = _parse_master(source, _table(source, "master", data.get("master", {})))
    components = _parse_components(source, _table(source, "components", data.get("components", {})))
    blocks = _parse_blocks(source, _table(source, "blocks", data.get("blocks", {})))
    names = [c.name for c in components] + [s.name for s in blocks]
    duplicated = sorted({n for n in names if names.count(n) > 1})
    if duplicated:
        raise ScenarioError(source, "components/blocks", duplicated, "unit names used once")
    if not names:
        raise ScenarioError(source, "components", {}, "at least one component or block")
    connections = _parse_connections(source, data.get("connections", []), names)
    payload = _parse_payload(source, data.get("payload"), names)
    outputs = _parse_outputs(source, _table(source, "outputs", data.get("outputs", {})), name)
    plots = _parse_plots(source, data.get("plots", []))
    optimization = _parse_optimization(source, data.get("optimization"))
    variants = _table(source, "variants", data.get("variants", {}))
    for key, values in variants.items():
        if not isinstance(values, list) or not values:
            raise ScenarioError(source, f"variants.{key!r}", values, "a non-empty list of alternative values")
    return Scenario(source, name, head.get("description", ""), master, components, blocks,
                    connections, payload, outputs, plots, optimization, dict(variants), data)


def _parse_master(source, table):
    from ..cosim.master import ALGORITHMS

    _check_keys(source, "master.", table, {"algorithm", "step", "stop_time", "start_time", "iterate",
                                          "rtol", "atol", "max_iterations", "order", "output_interval",
                                          "input_derivatives"})
    algorithm = table.get("algorithm", "gauss-seidel")
    if algorithm not in ALGORITHMS:
        raise ScenarioError(source, "master.algorithm", algorithm, f"one of {list(ALGORITHMS)}")
    if "stop_time" not in table:
        raise ScenarioError(source, "master.stop_time", None, "a stop time (e.g. '2s')")
    result = {
        "algorithm": algorithm,
        "step": _quantity_seconds(source, "master.step", table.get("step", "1ms")),
        "stop_time": _quantity_seconds(source, "master.stop_time", table["stop_time"]),
        "start_time": _quantity_seconds(source, "master.start_time", table.get("start_time", 0.0),
                                        allow_zero=True),
        "iterate": _checked(source, require_bool, "master.iterate", table.get("iterate", False)),
        "input_derivatives": table.get("input_derivatives", False),
        "order": table.get("order"),
        "output_interval": (None if "output_interval" not in table else
                            _quantity_seconds(source, "master.output_interval", table["output_interval"])),
    }
    for key, default in (("rtol", 1e-6), ("atol", 1e-9)):
        value = table.get(key, default)
        if isinstance(value, bool) or not isinstance(value, (int, float)) or not value > 0:
            raise ScenarioError(source, f"master.{key}", value, "a positive number")
        result[key] = float(value)
    result["max_iterations"] = _checked(source, require_integer, "master.max_iterations",
                                        table.get("max_iterations", 20), 2)
    if result["order"] is not None and (not isinstance(result["order"], list)
                                        or not all(isinstance(n, str) for n in result["order"])):
        raise ScenarioError(source, "master.order", result["order"], "a list of unit names")
    derivatives = result["input_derivatives"]
    if not isinstance(derivatives, bool) and not (isinstance(derivatives, list) and all(isinstance(n, str) for n in derivatives)):
        raise ScenarioError(source, "master.input_derivatives", derivatives, "true, false or a list of unit names")
    if result["stop_time"] <= result["start_time"]:
        raise ScenarioError(source, "master.stop_time", table["stop_time"], "a time after start_time")
    interval = result["output_interval"]
    if interval is not None:
        multiple = interval / result["step"]
        if multiple < 1 or abs(multiple - round(multiple)) > 1e-6 * multiple:
            raise ScenarioError(source, "master.output_interval", table["output_interval"],
                                f"a whole multiple of the step ({result['step']:g} s)")
    check_run_length(source, result, ("master.step", table.get("step", "1ms")),
                     ("master.stop_time", table["stop_time"]))
    return result


def _parse_components(source, table):
    components = []
    for name, spec in table.items():
        prefix = f"components.{name}"
        _name(source, prefix, name)
        spec = _table(source, prefix, spec)
        _check_keys(source, prefix + ".", spec, {"component", "fmu", "build", "fmi_version", "fmi_type",
                                                "start", "start_at", "observe", "step_multiple"})
        if ("component" in spec) == ("fmu" in spec):
            raise ScenarioError(source, prefix, sorted(spec), "exactly one of 'component' (registry name) or 'fmu' (file)")
        fmu = spec.get("fmu")
        if fmu is not None:
            fmu_path = (source.parent / fmu) if not Path(fmu).is_absolute() else Path(fmu)
            if not fmu_path.is_file():
                raise ScenarioError(source, f"{prefix}.fmu", fmu, "an existing .fmu file (relative to the scenario)")
            fmu = str(fmu_path)
        component = spec.get("component")
        if component is not None and not isinstance(component, str):
            raise ScenarioError(source, f"{prefix}.component", component, "a registered component name")
        version = spec.get("fmi_version", 2)
        if version not in (2, 3):
            raise ScenarioError(source, f"{prefix}.fmi_version", version, "2 or 3")
        fmi_type = spec.get("fmi_type")
        if fmi_type not in (None, "CoSimulation", "ModelExchange"):
            raise ScenarioError(source, f"{prefix}.fmi_type", fmi_type, "'CoSimulation' or 'ModelExchange'")
        observe = spec.get("observe", [])
        if not isinstance(observe, list) or not all(isinstance(v, str) for v in observe):
            raise ScenarioError(source, f"{prefix}.observe", observe, "a list of variable names")
        multiple = _checked(source, require_integer, f"{prefix}.step_multiple", spec.get("step_multiple", 1), 1)
        start_at = spec.get("start_at")
        if start_at is not None and start_at != START_HANGING:
            raise ScenarioError(source, f"{prefix}.start_at", start_at, f"{START_HANGING!r}")
        if start_at is not None and component not in ARM_COMPONENTS:
            raise ScenarioError(source, f"{prefix}.start_at", start_at,
                                f"a key of a registry {' or '.join(ARM_COMPONENTS)} component "
                                "(the hanging state is its plant's)")
        components.append(ComponentSpec(name, component, fmu, _table(source, f"{prefix}.build", spec.get("build", {})),
                                    version, fmi_type, _table(source, f"{prefix}.start", spec.get("start", {})),
                                    observe, multiple, start_at))
    return components


_BLOCK_KEYS = {
    "constant": {"value", "values", "unit", "gauge"},
    "step": {"time", "initial", "final", "unit", "gauge", "output"},
    "ramp": {"start_time", "duration", "initial", "final", "unit", "gauge", "output"},
    "table": {"times", "values", "outputs", "unit", "gauge", "interpolation"},
    "csv": {"file", "columns", "time_column", "units", "interpolation"},
    "playback": {"file", "columns", "time_column", "units", "interpolation"},
    "pid": {"kp", "ki", "kd", "filter_time", "output_min", "output_max", "unit_in", "unit_out", "bias"},
    "pressure_pid": {"n", "kp", "ki", "kd", "filter_time", "tracking_time"},
    "pressure_loop": {"arm", "supply", "time_constant", "feedback_time"},
    "tip_cascade": {"arm", "supply", "plan"},
    "mpc": {"arm", "supply", "target", "plan", "sample_time", "horizon", "moves", "time_constant", "model",
            "tip_scale", "pressure_scale", "rate_scale", "pressure_min", "pressure_max", "step_limit",
            "estimate_time", "qp_solver", "initial_iterations", "substeps", "tracking_from", "delay",
            "compensate_delay"},
    "state_feedback": {"gain", "lqr", "states", "commands", "x_ref", "u_ref", "state_units", "command_units"},
    "sum": {"inputs", "weights", "unit", "output"},
}


def _parse_blocks(source, table):
    blocks = []
    for name, spec in table.items():
        prefix = f"blocks.{name}"
        _name(source, prefix, name)
        spec = dict(_table(source, prefix, spec))
        kind = spec.pop("type", None)
        if kind not in BLOCK_TYPES:
            raise ScenarioError(source, f"{prefix}.type", kind, f"one of {list(BLOCK_TYPES)}")
        _check_keys(source, prefix + ".", spec, _BLOCK_KEYS[kind])
        for key in ("file", "plan"):
            if key in spec and spec[key] != OPTIMAL_PLAYBACK:
                file = Path(spec[key]) if Path(spec[key]).is_absolute() else source.parent / spec[key]
                if not file.is_file():
                    raise ScenarioError(source, f"{prefix}.file", spec[key], "an existing CSV file (relative to the scenario)")
                spec[key] = str(file)
        required = {"constant": (), "step": ("time", "final"), "ramp": ("duration", "final"),
                    "table": ("times", "values"), "csv": ("file",), "playback": ("file",),
                    "pid": ("kp",), "pressure_pid": ("n", "kp"),
                    "pressure_loop": (), "tip_cascade": ("plan",), "mpc": (),
                    "state_feedback": ("states", "commands"), "sum": ("inputs",)}[kind]
        for key in required:
            if key not in spec:
                raise ScenarioError(source, f"{prefix}.{key}", None, f"a value (required for type {kind!r})")
        if kind == "constant" and ("value" in spec) == ("values" in spec):
            raise ScenarioError(source, prefix, sorted(spec), "exactly one of 'value' or 'values'")
        if kind == "mpc" and ("target" in spec) == ("plan" in spec):
            raise ScenarioError(source, prefix, sorted(spec),
                                "exactly one of 'target' (a circle) or 'plan' (a plan CSV or \"@optimal\")")
        if kind == "state_feedback" and ("gain" in spec) == ("lqr" in spec):
            raise ScenarioError(source, prefix, sorted(spec), "exactly one of 'gain' or 'lqr'")
        blocks.append(BlockSpec(name, kind, spec))
    return blocks


def _expand(spec, source, key):
    """Connections with `each = N` repeat N times with '{i}' replaced by 1..N."""
    each = spec.get("each")
    if each is None:
        return [spec]
    _checked(source, require_integer, f"{key}.each", each, 1)
    return [{k: (v.replace("{i}", str(i)) if isinstance(v, str) else v) for k, v in spec.items()}
            for i in range(1, each + 1)]


def _tables(source, name: str, items):
    """[(key 'name[k]', table)] of an array of tables [[name]]; anything else is refused."""
    if not isinstance(items, list):
        raise ScenarioError(source, name, items, f"an array of tables [[{name}]]")
    return [(f"{name}[{k}]", _table(source, f"{name}[{k}]", item)) for k, item in enumerate(items)]


def _parse_connections(source, items, names):
    links = []
    for key, raw in _tables(source, "connections", items):
        _check_keys(source, key + ".", raw, {"from", "to", "loop_breaker", "check_units", "each"})
        for spec in _expand(raw, source, key):
            for end in ("from", "to"):
                value = spec.get(end)
                if not isinstance(value, str) or "." not in value:
                    raise ScenarioError(source, f"{key}.{end}", value, "'unit.variable'")
                if value.partition(".")[0] not in names:
                    raise ScenarioError(source, f"{key}.{end}", value, f"a variable of one of the units {names}")
            links.append(Link(spec["from"], spec["to"],
                              _checked(source, require_bool, f"{key}.loop_breaker", spec.get("loop_breaker", False)),
                              _checked(source, require_bool, f"{key}.check_units", spec.get("check_units", True))))
    return links


def _parse_payload(source, table, names):
    if table is None:
        return None
    table = _table(source, "payload", table)
    _check_keys(source, "payload.", table, {"mass", "target"})
    target = table.get("target")
    if not isinstance(target, str) or target.partition(".")[0] not in names or "." not in target:
        raise ScenarioError(source, "payload.target", target, f"'unit.variable' of one of the units {names}")
    mass = quantity(table.get("mass", 0.0), "kg", f"{source}: payload.mass")
    if mass < 0:
        raise ScenarioError(source, "payload.mass", table.get("mass"), "a mass >= 0 (e.g. '250g')")
    return {"mass": mass, "target": target}


def _parse_outputs(source, table, name):
    _check_keys(source, "outputs.", table, {"directory", "formats", "signals"})
    formats = table.get("formats", ["csv", "parquet"])
    if not isinstance(formats, list) or not set(formats) <= {"csv", "parquet"} or not formats:
        raise ScenarioError(source, "outputs.formats", formats, "a list of 'csv' and/or 'parquet'")
    signals = table.get("signals")
    if signals is not None and (not isinstance(signals, list) or not all(isinstance(s, str) for s in signals)):
        raise ScenarioError(source, "outputs.signals", signals, "a list of names or patterns ('chamber*.p')")
    directory = table.get("directory", f"results/{name}")
    if not isinstance(directory, str):
        raise ScenarioError(source, "outputs.directory", directory, "a directory path")
    return {"directory": directory, "formats": formats, "signals": signals}


def _parse_plots(source, items):
    plots = []
    for key, spec in _tables(source, "plots", items):
        _check_keys(source, key + ".", spec, {"kind", "title", "signals", "x", "y", "times", "unit", "file", "fps"})
        kind = spec.get("kind")
        if kind not in PLOT_KINDS:
            raise ScenarioError(source, f"{key}.kind", kind, f"one of {list(PLOT_KINDS)}")
        if kind == "timeseries" and not (isinstance(spec.get("signals"), list) and spec["signals"]):
            raise ScenarioError(source, f"{key}.signals", spec.get("signals"), "a non-empty list of names or patterns")
        if kind == "xy" and not (isinstance(spec.get("x"), str) and isinstance(spec.get("y"), (str, list))):
            raise ScenarioError(source, f"{key}.x/y", [spec.get("x"), spec.get("y")], "signal names x and y")
        if kind == "arm3d":
            times = spec.get("times")
            if not isinstance(times, list) or not times:
                raise ScenarioError(source, f"{key}.times", times, "a non-empty list of times")
            spec = {**spec, "times": [_quantity_seconds(source, f"{key}.times", t, allow_zero=True) for t in times]}
        if kind in ("arm3d", "animation") and not isinstance(spec.get("unit"), str):
            raise ScenarioError(source, f"{key}.unit", spec.get("unit"), "the name of the arm unit")
        if kind == "animation":
            spec = {**spec, "fps": spec.get("fps", DEFAULT_FPS)}
            fps = spec["fps"]
            if isinstance(fps, bool) or not isinstance(fps, (int, float)) or not 0 < fps <= MAX_FPS:
                raise ScenarioError(source, f"{key}.fps", fps, f"frames per second in (0, {MAX_FPS}]")
        plots.append(spec)
    return plots


DEFAULT_INTERVALS = 50
"""Collocation intervals of a reach when optimization.intervals is not given."""

FORMULATIONS = ("collocation", "quasi-static", "equilibrium")
"""The reach formulations of pamarm.optimize (optimize.FORMULATIONS): Radau collocation on
the full plant, the plan on the arm's slow mechanics, or the plan through equilibria that
an mpc block tracks (docs/optimize.md)."""

DEFAULT_FORMULATION = "collocation"
"""What benchmarks/bench_optimize.py picks for the 2 s reaches (docs/optimize.md)."""


def _parse_optimization(source, table):
    """The [optimization] table: targets in time order (time in s, tip_position in m or
    section_angles, key: where the file has it, for messages), intervals an integer >= 2."""
    if table is None:
        return None
    table = _table(source, "optimization", table)
    _check_keys(source, "optimization.", table, {"targets", "intervals", "formulation"})
    targets = table.get("targets")
    if not isinstance(targets, list) or not targets:
        raise ScenarioError(source, "optimization.targets", targets, "a non-empty array of target tables")
    parsed = []
    for number, target in enumerate(targets):
        key = f"optimization.targets[{number}]"
        target = _table(source, key, target)
        _check_keys(source, f"{key}.", target, {"time", "tip_position", "section_angles"})
        if "time" not in target:
            raise ScenarioError(source, f"{key}.time", None, "the time at which the target holds")
        position = target.get("tip_position")
        angles = target.get("section_angles")
        if position is None and angles is None:
            raise ScenarioError(source, key, sorted(target), "tip_position = [x, y, z] or section_angles")
        parsed.append({**target, "time": _quantity_seconds(source, f"{key}.time", target["time"]),
                       "key": key})
        if position is not None:
            parsed[-1]["tip_position"] = _tip_position(source, f"{key}.tip_position", position)
    parsed.sort(key=lambda t: t["time"])
    for earlier, later in zip(parsed, parsed[1:]):
        if later["time"] == earlier["time"]:
            raise ScenarioError(source, "optimization.targets", [t["time"] for t in parsed],
                                "targets at distinct times")
    intervals = _checked(source, require_integer, "optimization.intervals",
                         table.get("intervals", DEFAULT_INTERVALS), 2)
    formulation = table.get("formulation", DEFAULT_FORMULATION)
    if formulation not in FORMULATIONS:
        raise ScenarioError(source, "optimization.formulation", formulation,
                            f"one of {list(FORMULATIONS)}")
    return {"targets": parsed, "intervals": intervals, "formulation": formulation}


def _tip_position(source, key, position) -> list:
    """[x, y, z] in m from three lengths (numbers in m or strings such as '10cm')."""
    if not isinstance(position, list) or len(position) != 3:
        raise ScenarioError(source, key, position, "three lengths [x, y, z] (m, or e.g. '10cm')")
    lengths = []
    for k, value in enumerate(position):
        try:
            lengths.append(parse_quantity(value, "length", f"{key}[{k}]"))
        except InputError as error:
            raise ScenarioError(source, error.field, error.value, error.expected) from None
    return lengths


def block_value(block: BlockSpec, key: str, default=None, unit_key="unit"):
    """A numeric option of a block in its unit (strings such as '414kPa' converted;
    gauge = true adds the atmosphere to pressures)."""
    value = block.options.get(key, default)
    unit = block.options.get(unit_key)
    field = f"blocks.{block.name}.{key}"
    if isinstance(value, list):
        return [block_value(BlockSpec(block.name, block.type, {**block.options, key: v}), key,
                               unit_key=unit_key) for v in value]
    number = quantity(value, unit, field)
    if block.options.get("gauge"):
        if not unit or parse_unit(unit).exponents != parse_unit("Pa").exponents:
            raise InputError(f"blocks.{block.name}.gauge", True, "a pressure unit (gauge adds the atmosphere)")
        number += conversion("Pa", unit)[0] * P_ATM
    return number
