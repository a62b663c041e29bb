"""Checks of a scenario run made before any work, so that bad input costs a second, not a
build, an optimization or a simulation: each refusal is one ScenarioError naming the file,
the key and the value as written.

Before the FMU builds and the optimization (check_run, check_optimization):
- the result folder is not a file;
- every registry component's build table: known keys, values its factory accepts
  (components.<name>.build.<key>);
- every block that needs neither the plant nor the optimal plan (check_blocks);
- the regulated supply of a scenario with an arm within the arm's 0-621 kPa gauge
  (scenarios.plant.supply_pressure);
- the [optimization] targets the arm can hold (inverse statics, well under a second) before
  the collocation NLP is built.
The run's length (MAX_STEPS, MAX_ROWS) is checked when the file is read (spec.check_run_length).
Before the simulation, once the units' variables are known (check_signals): the
[outputs] signals and every [[plots]] signal match a recorded signal.
"""

from pathlib import Path
from typing import TYPE_CHECKING

from ..errors import InputError, NoSolutionError
from .plant import (ARM_COMPONENTS, SUPPLY_COMPONENT, arm_build, build_keywords, scenario_plant,
                    supply_pressure)
from .spec import OPTIMAL_PLAYBACK, Scenario, ScenarioError

if TYPE_CHECKING:   # for the annotations only: the plant is imported where it is built
    from ..plant import ActuatedArm


def check_directory(path, field: str, source=None) -> Path:
    """The folder results go into: refused when a file of that name exists (the run would
    fail after its work when it writes)."""
    folder = Path(path)
    if folder.exists() and not folder.is_dir():
        expected = "a directory for the results (a file of that name exists)"
        if source is None:
            raise InputError(field, str(path), expected)
        raise ScenarioError(source, field, str(path), expected)
    return folder


def check_run(variants, out_dir=None) -> None:
    """Everything a run of these variants (Scenario objects) needs that is known before
    building: the result folder, the build tables, the arm's supply, the blocks, the mpc
    blocks' targets, the optimal targets."""
    checked = set()
    for variant in variants:
        if out_dir is None:
            check_directory(variant.outputs["directory"], "outputs.directory", variant.path)
        check_builds(variant, checked)
        check_supplies(variant)
        check_blocks(variant)
        check_mpc_targets(variant)
        if wants_optimal(variant):
            check_optimization(variant)
    if out_dir is not None:
        check_directory(out_dir, "out_dir")


def wants_optimal(scenario: Scenario) -> bool:
    """Whether a block of the scenario plays "@optimal" (a playback file or a cascade's plan)."""
    return any(block.options.get(key) == OPTIMAL_PLAYBACK
               for block in scenario.blocks for key in ("file", "plan"))


def check_builds(scenario: Scenario, checked: set | None = None) -> None:
    """Every registry component's build table as its factory takes it, each distinct
    (component, build) once (`checked` carries them across variants).

    An arm's table is checked by ArmBuild and the arm component's size limit, without
    building its symbolic model (0.4 s); the other factories are cheap and build.
    """
    from ..components.arm import MAX_SECTIONS
    from ..components.base import create_component

    checked = set() if checked is None else checked
    for component in scenario.components:
        if component.component is None:
            continue
        keywords = build_keywords(scenario, component)
        key = (component.component, repr(sorted(keywords.items())))
        if key in checked:
            continue
        checked.add(key)
        field = f"components.{component.name}.build"
        if component.component in ARM_COMPONENTS:
            build = arm_build(scenario, component.name, field)
            if build.n_sections > MAX_SECTIONS:
                raise ScenarioError(scenario.path, f"{field}.n_sections", build.n_sections,
                                    f"at most {MAX_SECTIONS} sections (the arm FMU's code grows "
                                    "as the cube of the sections)")
            continue
        try:
            create_component(component.component, **keywords)
        except InputError as error:
            if error.field == "component":
                raise ScenarioError(scenario.path, f"components.{component.name}.component",
                                    error.value, error.expected) from None
            name = error.field.removeprefix("build.")
            raise ScenarioError(scenario.path, f"{field}.{name}", component.build.get(name, error.value),
                                error.expected) from None


def check_blocks(scenario: Scenario) -> None:
    """Every block that needs neither the plant nor the optimal plan, made as the run makes
    it (sources, PIDs, state feedback, sums: milliseconds each), and the mpc blocks'
    options (without their plant), so that a bad option is refused naming the file and
    blocks.<name>.<key>."""
    from .blocks import MODEL_BASED, make_block, mpc_parameters

    for block in scenario.blocks:
        if block.type != "mpc" and (block.type in MODEL_BASED
                                    or OPTIMAL_PLAYBACK in block.options.values()):
            continue
        try:
            if block.type == "mpc":
                mpc_parameters(scenario, block.name, block.options)   # its options, not its plant
            else:
                make_block(scenario, block)
        except InputError as error:
            field = error.field   # the cosim blocks name their own fields: "cmd.values"
            if field.startswith(f"{block.name}."):
                field = f"blocks.{field}"
            raise ScenarioError(scenario.path, field, error.value, error.expected) from None


def check_supplies(scenario: Scenario) -> None:
    """In a scenario with an arm, every regulated supply within the arm's pressure range
    (supply_pressure refuses one outside it, naming its build key)."""
    if any(c.component in ARM_COMPONENTS for c in scenario.components):
        for component in scenario.components:
            if component.component == SUPPLY_COMPONENT:
                supply_pressure(scenario, component.name)


def check_optimization(scenario: Scenario) -> "ActuatedArm":
    """The scenario's [optimization] as `pamarm optimize` solves it: tip targets that the
    arm can hold at rest with the pressures its supply gives (inverse statics up to the
    plant's pressure_limit; refused with the nearest reachable pose). Returns
    the plant it checked on, for the solve."""
    from ..arm.statics import inverse_statics

    if scenario.optimization is None:
        raise ScenarioError(scenario.path, "optimization", None, "an [optimization] table")
    plant = scenario_plant(scenario, field="optimization")
    for target in scenario.optimization["targets"]:
        if "tip_position" not in target:
            raise ScenarioError(scenario.path, target["key"], sorted(target),
                                "a tip_position target (section_angles targets are not optimized)")
        try:
            inverse_statics(plant.model, tip=target["tip_position"], payload=plant.payload,
                            pressure_max=plant.pressure_limit,
                            pressure_min=plant.pressure_floor)
        except NoSolutionError as error:
            raise ScenarioError(scenario.path, f"{target['key']}.tip_position", target["tip_position"],
                                f"a tip (m) the arm can hold: {error}") from None
    return plant


MPC_TARGET_CHECKS = 8
"""Points of an mpc block's circle checked for reachability (equally spaced over a lap)."""


def check_mpc_targets(scenario: Scenario) -> None:
    """Every mpc block's circle held at rest by the scenario's arm at MPC_TARGET_CHECKS points
    (inverse statics up to the plant's pressure_limit, the plant's payload): an MPC driven at a target it
    cannot reach saturates its set points and flails the arm, so such a target is refused,
    naming the point and the nearest reachable pose."""
    import numpy as np

    from ..arm.statics import inverse_statics
    from .blocks import mpc_parameters

    for block in scenario.blocks:
        if block.type != "mpc":
            continue
        _, target, _, _ = mpc_parameters(scenario, block.name, block.options)
        if not hasattr(target, "period"):
            continue              # a plan: its end is the optimization's target, checked there
        plant = scenario_plant(scenario, block.options.get("arm"), block.options.get("supply"),
                               f"blocks.{block.name}")
        times = target.period * np.arange(MPC_TARGET_CHECKS) / MPC_TARGET_CHECKS
        for time, point in zip(times, target.positions(times)):
            try:
                inverse_statics(plant.model, tip=point, payload=plant.payload,
                                pressure_max=plant.pressure_limit,
                                pressure_min=plant.pressure_floor)
            except NoSolutionError as error:
                raise ScenarioError(scenario.path, f"blocks.{block.name}.target", block.options["target"],
                                    f"a circle the arm can hold at rest; at t={time:g} s its "
                                    f"point {np.round(point, 4).tolist()} m is not: {error}") from None


def check_signals(scenario: Scenario, names: list) -> None:
    """The [outputs] signals and the [[plots]] signals against the variables of the
    assembled system (`names`, 'unit.variable'), before the simulation: a pattern that
    matches nothing is refused naming its key (outputs.signals, plots[k].signals, .x, .y,
    .unit)."""
    from ..cosim.recorder import select_signals
    from .plots import plot_columns

    try:
        recorded = [names[i] for i in select_signals(names, scenario.outputs["signals"])]
    except InputError as error:
        raise ScenarioError(scenario.path, error.field, error.value, error.expected) from None
    try:
        for number in range(len(scenario.plots)):
            plot_columns(scenario, number, ["time"] + recorded)
    except InputError as error:
        raise ScenarioError(scenario.path, error.field, error.value, error.expected) from None
