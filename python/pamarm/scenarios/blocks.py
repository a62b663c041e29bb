"""The [blocks.*] tables of a scenario as co-simulation blocks: sources (constant, step,
ramp, table, CSV playback), controllers (PID, per-PAM pressure PIDs, the pressure loops, the
tip cascade and the nonlinear MPC designed on the scenario's own plant, state feedback) and
sums."""

import numpy as np

from ..cosim.blocks import Constant, Pid, Ramp, StateFeedback, Step, Sum, Table
from ..errors import InputError, require_finite, require_integer
from ..units import P_ATM, quantity
from .plant import scenario_plant
from .spec import OPTIMAL_PLAYBACK, BlockSpec, Scenario, block_value


def read_table(path):
    """A CSV table (comment lines start with '#') as a DataFrame; a '# units: time=s,
    pam[1].p_set=Pa, ...' line, as the optimizer's plans carry (optimize.write_frame),
    gives its columns' units in attrs, so that played set points keep their unit."""
    import pandas as pd

    frame = pd.read_csv(path, comment="#")
    with open(path) as handle:
        for line in handle:
            if not line.startswith("#"):
                break
            if line.startswith("# units:"):
                pairs = (item.strip().rpartition("=") for item in line[len("# units:"):].split(","))
                frame.attrs["units"] = {column: unit for column, _, unit in pairs if column}
    return frame


def pressure_pid_block(name: str, options: dict, step: float):
    """Per-PAM pressure PIDs (pamarm.controllers.PressurePid) as one block sampled at the master
    step: inputs p[1..n] (measured) and p_set[1..n] (set points, same gauge/absolute basis,
    Pa), outputs u[1..n] (valve commands)."""
    from ..controllers import ControllerBlock, PressurePid

    n = require_integer(f"blocks.{name}.n", options["n"], 1, expected="the number of PAMs (an integer >= 1)")
    gains = {k: options[k] for k in ("kp", "ki", "kd", "filter_time", "tracking_time") if k in options}
    gains.setdefault("ki", 0.0)
    gains.setdefault("kd", 0.0)
    controller = PressurePid(dt=step, n=n, **gains)
    index = range(1, n + 1)
    return ControllerBlock(name, controller, [f"p[{k}]" for k in index], [f"p_set[{k}]" for k in index],
                           [f"u[{k}]" for k in index], ["Pa"] * n, ["Pa"] * n, ["1"] * n)


def _plant(scenario: Scenario, name: str, options: dict):
    """The CasADi plant a model-based block is designed on: the scenario's arm component
    (`arm`, default its only one) fed by its regulated supply (`supply`)."""
    return scenario_plant(scenario, options.get("arm"), options.get("supply"), f"blocks.{name}")


def tip_cascade_block(scenario: Scenario, name: str, options: dict, step: float):
    """The optimized plan as feedforward plus the tip feedback (pamarm.controllers
    TrackingCascade: flow-inversion pressure loops inside, LQR with tip integral outside),
    designed at the plan's final equilibrium. Inputs q[k], qd[k], p[k] (absolute Pa), s[k];
    outputs u[k] (valve commands)."""
    import pandas as pd

    from ..controllers import (ControllerBlock, Feedforward, TrackingCascade, design_cascade,
                               equilibrium, linearize)

    plant = _plant(scenario, name, options)
    plan = pd.read_csv(options["plan"], comment="#")
    feedforward = Feedforward.from_frame(plan, plant.n)
    final = feedforward.pressures[-1] - P_ATM
    point = equilibrium(plant, pressures=np.clip(final, 0.0, None))
    design = design_cascade(linearize(plant, point), point, step)
    controller = TrackingCascade(design.controller(plant), feedforward)
    measurements, units = plant.layout.names(), plant.layout.units()
    return ControllerBlock(name, controller, measurements, [],
                           [f"u[{k}]" for k in range(1, plant.n + 1)], units, [], ["1"] * plant.n)


def pressure_loop_block(scenario: Scenario, name: str, options: dict, step: float):
    """Per-PAM model-following pressure loops (pamarm.controllers.ModelFollowingLoop): the
    chamber pressures follow the optimizer's set-point model p' = (p_set - p) / tau, which
    the block integrates itself, by valve-flow inversion of its rate, the inverse spool lag
    and feedback (feedback_time) on the error left. Inputs q[k], qd[k] (arm), p[k] (chamber,
    absolute Pa), s[k] (valve spool), p_set[k] (gauge Pa); outputs u[k]. Sampled at the
    master step."""
    from ..controllers import ControllerBlock, ModelFollowingLoop
    from ..controllers.following import DEFAULT_FEEDBACK_TIME, JACOBI_FEEDBACK_TIME

    plant = _plant(scenario, name, options)
    tau = quantity(options.get("time_constant", plant.pressure_time_constant), "s",
                   f"blocks.{name}.time_constant")
    jacobi = scenario.master["algorithm"] == "jacobi"
    feedback = quantity(options.get("feedback_time", JACOBI_FEEDBACK_TIME if jacobi else DEFAULT_FEEDBACK_TIME),
                        "s", f"blocks.{name}.feedback_time")
    try:
        controller = ModelFollowingLoop(plant, step, tau, feedback, spool_inverse=not jacobi, gauge=True)
    except InputError as error:
        raise InputError(f"blocks.{name}.{error.field}", error.value, error.expected) from None
    index = range(1, plant.n + 1)
    return ControllerBlock(name, controller, plant.layout.names(), [f"p_set[{k}]" for k in index],
                           [f"u[{k}]" for k in index], plant.layout.units(), ["Pa"] * plant.n,
                           ["1"] * plant.n)


def mpc_parameters(scenario: Scenario, name: str, options: dict, time_constant: float = 0.05):
    """The mpc block's settings (pamarm.controllers.mpc.MpcSettings), its target (a
    CircleTarget, or the PlannedPath of its plan; None while the plan is "@optimal", not yet
    solved), the time its tracking error is counted from (default: one lap of a circle, the
    start of a plan) and its sample in master steps, validated without the plant
    (scenarios.checks refuses bad options before any work); errors name
    blocks.<name>.<key>. time_constant: the default of the pressure loop's time constant
    (the plant's, as the pressure_loop block's default)."""
    def field(key):
        return f"blocks.{name}.{key}"

    target = _mpc_target(options, field)
    settings, multiple = _mpc_settings(scenario, name, options, time_constant)
    mpc_delay(options, settings.dt, field)
    default_from = target.period if hasattr(target, "period") else 0.0
    tracking_from = quantity(options.get("tracking_from", default_from), "s", field("tracking_from"))
    if tracking_from < 0:
        raise InputError(field("tracking_from"), options["tracking_from"], "a time >= 0 (s)")
    return settings, target, tracking_from, multiple


def mpc_delay(options: dict, dt: float, field) -> int:
    """The mpc block's computation delay in samples (MpcBlock.delay_samples): 0 (`delay`
    0, the default: set points act at the sample they were measured at) or 1 (`delay` = its
    sample time: one sample later, the solve's time at its bound); `compensate_delay` (a
    bool, only with a delay) is checked here too."""
    delay = quantity(options.get("delay", 0.0), "s", field("delay"))
    compensate = options.get("compensate_delay", False)
    if not isinstance(compensate, bool):
        raise InputError(field("compensate_delay"), compensate, "true or false")
    if delay == 0.0:
        if compensate:
            raise InputError(field("compensate_delay"), compensate,
                             "a delay to compensate (delay = the sample time)")
        return 0
    if abs(delay - dt) <= 1e-9 * dt:
        return 1
    raise InputError(field("delay"), options["delay"],
                     f"0 or the sample time ({dt:g} s): a computation delay of no or one sample")


def _mpc_target(options: dict, field):
    """The mpc block's target: its circle table, or the PlannedPath of its plan CSV (None
    for "@optimal" before the scenario's optimization has written it)."""
    from ..controllers.targets import CircleTarget, PlannedPath

    if "plan" in options:
        if options["plan"] == OPTIMAL_PLAYBACK:
            return None
        try:
            return PlannedPath.from_frame(read_table(options["plan"]))
        except InputError as error:
            raise InputError(field("plan"), options["plan"],
                             f"a plan CSV ({error.field}: {error.expected})") from None
    target = options.get("target")
    if not isinstance(target, dict) or not {"centre", "radius", "period"} <= set(target):
        raise InputError(field("target"), target,
                         "a table { centre = [x, y, z], radius, period } (the circle the tip follows)")
    unknown = sorted(set(target) - {"centre", "radius", "period", "phase"})
    if unknown:
        raise InputError(field(f"target.{unknown[0]}"), target[unknown[0]],
                         "one of the keys centre, radius, period, phase")
    centre = target["centre"]
    if not isinstance(centre, list) or len(centre) != 3:
        raise InputError(field("target.centre"), centre, "3 coordinates (lengths)")
    try:
        circle = CircleTarget(tuple(quantity(c, "m", field(f"target.centre[{k}]")) for k, c in enumerate(centre)),
                              quantity(target["radius"], "m", field("target.radius")),
                              quantity(target["period"], "s", field("target.period")),
                              quantity(target.get("phase", 0.0), "rad", field("target.phase")))
    except InputError as error:
        if error.field.startswith("blocks."):
            raise
        raise InputError(field(f"target.{error.field}"), error.value, error.expected) from None
    return circle


def _mpc_settings(scenario: Scenario, name: str, options: dict, time_constant: float):
    """The mpc block's MpcSettings and its sample in master steps."""
    from ..controllers.mpc import MpcSettings

    def field(key):
        return f"blocks.{name}.{key}"

    def value(key, unit, default):
        return quantity(options.get(key, default), unit, field(key))

    if scenario.master["algorithm"] != "gauss-seidel":
        raise InputError("master.algorithm", scenario.master["algorithm"],
                         f"'gauss-seidel' with an mpc block (blocks.{name}: its set points act "
                         "at the sample they are measured at, which needs the feedthrough "
                         "re-evaluation Jacobi does not do)")
    master_step = scenario.master["step"]
    dt = value("sample_time", "s", "20ms")
    multiple = dt / master_step
    if dt <= 0 or abs(multiple - round(multiple)) > 1e-9 * multiple or round(multiple) < 1:
        raise InputError(field("sample_time"), options.get("sample_time", "20ms"),
                         f"a positive whole multiple of the master step ({master_step:g} s)")
    keywords = {"dt": dt,
                "time_constant": value("time_constant", "s", time_constant),
                "tip_scale": value("tip_scale", "m", "1mm"),
                "pressure_scale": value("pressure_scale", "Pa", "300kPa"),
                "rate_scale": value("rate_scale", "Pa", "20kPa"),
                "pressure_max": value("pressure_max", "Pa", "621kPa"),
                "step_limit": value("step_limit", "Pa", "50kPa"),
                "estimate_time": value("estimate_time", "s", "100ms")}
    if "pressure_min" in options:   # else each PAM's dead band (ActuatedArm.pressure_floor)
        keywords["pressure_min"] = value("pressure_min", "Pa", "0kPa")
    for key in ("horizon", "moves", "initial_iterations", "substeps", "model", "qp_solver"):
        if key in options:
            keywords[key] = options[key]
    for key in ("horizon", "moves", "initial_iterations", "substeps"):
        if key in keywords:
            require_integer(field(key), keywords[key], 1)
    try:
        settings = MpcSettings(**keywords)
    except InputError as error:
        raise InputError(field(error.field), options.get(error.field, error.value), error.expected) from None
    return settings, int(round(multiple))


def mpc_block(scenario: Scenario, name: str, options: dict):
    """The nonlinear MPC by real-time iterations (pamarm.controllers.mpc.RtiMpc) on the
    scenario's own plant, sampled every sample_time: inputs q[k], qd[k], p[k] (absolute Pa);
    outputs p_set[k] (gauge Pa, for a pressure_loop block of the same time_constant),
    target[1..3], error (m), payload_estimate (kg); `delay` = the sample time makes the set
    points act one sample late, `compensate_delay` solves from a sample ahead (mpc_delay)."""
    from ..controllers.block import MpcBlock
    from ..controllers.mpc import RtiMpc

    plant = _plant(scenario, name, options)
    settings, target, tracking_from, multiple = mpc_parameters(scenario, name, options,
                                                               plant.pressure_time_constant)
    if target is None:
        raise InputError(f"blocks.{name}.plan", options["plan"],
                         "a plan CSV (\"@optimal\" is replaced by the solved plan before the run)")
    controller = RtiMpc(plant, target, settings)
    delay = mpc_delay(options, settings.dt, lambda key: f"blocks.{name}.{key}")
    return MpcBlock(name, controller, multiple, tracking_from, delay,
                    bool(options.get("compensate_delay", False)))


MODEL_BASED = ("pressure_loop", "tip_cascade", "mpc")
"""Kinds of block designed on the scenario's plant (a CasADi model built for them)."""


def make_block(scenario: Scenario, spec: BlockSpec):
    """The co-simulation block (pamarm.cosim.blocks, pamarm.controllers) of a [blocks.*]
    table, sampled at the scenario's master step."""
    o, name, kind = spec.options, spec.name, spec.type
    master_step = scenario.master["step"]

    def value(key, default=None):
        return block_value(spec, key, default)

    def seconds(key, default=0.0):
        return quantity(o.get(key, default), "s", f"blocks.{name}.{key}")

    if kind == "constant":
        if "values" in o:
            values = {k: block_value(BlockSpec(name, kind, {**o, "v": v}), "v") for k, v in o["values"].items()}
            return Constant(name, values, units={k: o.get("unit") for k in values})
        return Constant(name, {"value": value("value")}, units={"value": o.get("unit")})
    if kind == "step":
        return Step(name, seconds("time"), value("initial", 0.0), value("final"), o.get("unit"), o.get("output", "y"))
    if kind == "ramp":
        return Ramp(name, seconds("start_time"), seconds("duration"), value("initial", 0.0), value("final"),
                    o.get("unit"), o.get("output", "y"))
    if kind == "table":
        times = [quantity(t, "s", f"blocks.{name}.times") for t in o["times"]]
        values = [value_row if isinstance(value_row, list) else [value_row] for value_row in value("values")]
        outputs = o.get("outputs", ["y"] if values and len(values[0]) == 1 else
                        [f"y{i + 1}" for i in range(len(values[0]) if values else 0)])
        return Table(name, times, values, outputs, o.get("unit"), o.get("interpolation", "linear"))
    if kind in ("csv", "playback"):
        return Table.from_dataframe(name, read_table(o["file"]), o.get("columns"),
                                    o.get("time_column", "time"), o.get("units"),
                                    o.get("interpolation", "linear" if kind == "csv" else "hold"))
    if kind == "pid":
        numbers = {k: require_finite(f"blocks.{name}.{k}", o[k])
                   for k in ("kp", "ki", "kd", "filter_time", "output_min", "output_max", "bias") if k in o}
        return Pid(name, unit_in=o.get("unit_in"), unit_out=o.get("unit_out"), **numbers)
    if kind == "pressure_pid":
        return pressure_pid_block(name, o, master_step)
    if kind == "pressure_loop":
        return pressure_loop_block(scenario, name, o, master_step)
    if kind == "tip_cascade":
        return tip_cascade_block(scenario, name, o, master_step)
    if kind == "mpc":
        return mpc_block(scenario, name, o)
    if kind == "state_feedback":
        extra = {k: o[k] for k in ("x_ref", "u_ref", "state_units", "command_units") if k in o}
        if "lqr" in o:
            design = o["lqr"]
            missing = [k for k in ("A", "B", "Q", "R") if k not in design]
            if missing:
                raise InputError(f"blocks.{name}.lqr", sorted(design), "matrices A, B, Q and R")
            return StateFeedback.lqr(name, design["A"], design["B"], design["Q"], design["R"],
                                     o["states"], o["commands"], **extra)
        return StateFeedback(name, o["gain"], o["states"], o["commands"], **extra)
    inputs = o["inputs"]
    names = [f"in{i + 1}" for i in range(inputs)] if isinstance(inputs, int) else list(inputs)
    return Sum(name, names, o.get("weights"), o.get("unit"), o.get("output", "y"))
