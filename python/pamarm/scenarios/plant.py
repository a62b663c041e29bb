"""The CasADi plant of a scenario: the actuated arm built from the scenario's own arm
component and supply, so that the optimizer, the model-based blocks and the FMUs of one
scenario (with its variants and overrides) are the same plant. The models are imported
when a plant is asked for: a scenario that needs none starts stepping without them."""

from __future__ import annotations

import functools
from typing import TYPE_CHECKING

from ..units import P_ATM, to_si
from .spec import ARM_COMPONENTS, START_HANGING, Scenario, ScenarioError

if TYPE_CHECKING:   # for the annotations only: imported where used
    from ..arm.build import ArmBuild
    from ..plant import ActuatedArm

SUPPLY_COMPONENT = "regulated_supply"


def _registry_units(scenario: Scenario, kinds) -> list:
    return [c for c in scenario.components if c.component in kinds]


def build_keywords(scenario: Scenario, component) -> dict:
    """The component's build table in SI (units such as '701.325kPa' converted); a unit
    error names the file and components.<name>.build.<key>."""
    return {key: to_si(value, f"{scenario.path}: components.{component.name}.build.{key}")
            for key, value in component.build.items()}


def arm_build(scenario: Scenario, unit: str | None = None, field: str = "arm") -> "ArmBuild":
    """The ArmBuild of the scenario's arm component `unit` (default: its only arm
    component); `field` is the key named when there is none or the choice is ambiguous."""
    arms = _registry_units(scenario, ARM_COMPONENTS)
    chosen = [c for c in arms if unit is None or c.name == unit]
    if len(chosen) != 1:
        names = [c.name for c in arms]
        raise ScenarioError(scenario.path, field, unit,
                            f"the name of one arm component of the scenario ({names or 'none'})")
    from ..arm.build import ArmBuild

    component = chosen[0]
    keywords = build_keywords(scenario, component)
    if component.component == "arm_section":
        keywords["n_sections"] = 1
    return ArmBuild.from_keywords(keywords, f"{scenario.path}: components.{component.name}.build")


def supply_pressure(scenario: Scenario, unit: str | None = None, field: str = "supply") -> float | None:
    """Absolute pressure (Pa) of the scenario's regulated supply `unit` (default: its only
    one) as the arm's supply; None when the scenario has no regulated supply and none is
    asked for. Refused outside the arm's 0-621 kPa gauge (pamarm.arm.statics.P_MAX_GAUGE):
    the PAMs' force laws are measured only up to there, and the arm FMU's p[k] stops at it."""
    supplies = _registry_units(scenario, (SUPPLY_COMPONENT,))
    chosen = [c for c in supplies if unit is None or c.name == unit]
    if unit is None and not supplies:
        return None
    if len(chosen) != 1:
        raise ScenarioError(scenario.path, field, unit,
                            f"the name of one regulated supply of the scenario "
                            f"({[c.name for c in supplies] or 'none'})")
    from ..arm.statics import P_MAX_GAUGE
    from ..components.pneumatics import DEFAULT_SUPPLY_PRESSURE

    component = chosen[0]
    pressure = float(build_keywords(scenario, component).get("pressure", DEFAULT_SUPPLY_PRESSURE))
    if not P_ATM <= pressure <= P_ATM + P_MAX_GAUGE:
        raise ScenarioError(scenario.path, f"components.{component.name}.build.pressure",
                            component.build.get("pressure", pressure),
                            f"an absolute pressure in [{P_ATM:g}, {P_ATM + P_MAX_GAUGE:g}] Pa: "
                            f"0-{P_MAX_GAUGE / 1e3:g} kPa gauge, the range the seed tests the "
                            "arm's PAMs in")
    return pressure


def scenario_plant(scenario: Scenario, arm: str | None = None, supply: str | None = None,
                   field: str = "plant") -> "ActuatedArm":
    """ActuatedArm.from_build of the scenario's arm component, fed at its regulated supply's
    pressure (the plant's default supply when the scenario has none). One plant per build
    and supply: the checks, the optimizer and the model-based blocks of a run share it."""
    build = arm_build(scenario, arm, f"{field}.arm")
    return _actuated_arm(build, supply_pressure(scenario, supply, f"{field}.supply"))


@functools.lru_cache(maxsize=8)
def _actuated_arm(build: "ArmBuild", pressure: float | None) -> "ActuatedArm":
    """The plant of a build and a supply pressure (None: the plant's default), built once:
    its CasADi functions take seconds to make and are shared by whoever uses them."""
    from ..plant import ActuatedArm

    options = {} if pressure is None else {"supply_pressure": pressure}
    return ActuatedArm.from_build(build, **options)


def arm_starts(scenario: Scenario, arm, q, pressures) -> dict:
    """{unit name: {variable: start value}} that start the arm component `arm` (a
    ComponentSpec) at the PAM length changes q (m: its q[k]) and each pam_chamber whose p
    feeds its p[k] at pressures[k] (absolute Pa: the chamber's state `pressure`); qd and
    the valve spools keep their start values (0). What a plan's start
    (optimal.start_at_plan) and start_at = "hanging" (hanging_starts) set."""
    starts = {arm.name: {f"q[{k}]": float(value) for k, value in enumerate(q, 1)}}
    feeds = {link.target: link.source for link in scenario.connections}
    components = {c.name: c for c in scenario.components}
    for k, value in enumerate(pressures, 1):
        unit, _, variable = feeds.get(f"{arm.name}.p[{k}]", "").partition(".")
        chamber = components.get(unit)
        if chamber is not None and chamber.component == "pam_chamber" and variable == "p":
            starts.setdefault(unit, {})["pressure"] = float(value)
    return starts


def hanging_starts(scenario: Scenario) -> dict:
    """The start values (as arm_starts) of every arm component with start_at = "hanging": the
    hanging equilibrium at rest of its plant (ActuatedArm.hanging_state: every chamber at
    its PAM's pressure_floor, the top of the dead band, valves closed) carrying its
    payload at the start (start_payload). {} without one."""
    starts = {}
    for arm in scenario.components:
        if arm.start_at != START_HANGING:
            continue
        field = f"components.{arm.name}.start_at"
        supplies = _registry_units(scenario, (SUPPLY_COMPONENT,))
        plant = _actuated_arm(arm_build(scenario, arm.name, field),
                              supply_pressure(scenario) if len(supplies) == 1 else None)
        state = plant.hanging_state(start_payload(scenario, arm.name))
        for unit, values in arm_starts(scenario, arm, state[plant.layout.q], state[plant.layout.p]).items():
            starts.setdefault(unit, {}).update(values)
    return starts


SOURCE_BLOCKS = ("constant", "step", "ramp", "table", "csv", "playback")
"""Block types whose output depends on time only: known before the co-simulation runs."""


def start_payload(scenario: Scenario, arm: str) -> float:
    """The payload (kg) on the arm component `arm` at the master's start time: the [payload]
    mass if [payload] targets its payload_mass, else the start value of a source block
    (SOURCE_BLOCKS) wired to it, converted from the block's unit as the co-simulation's
    graph converts it (mpc_track's step: 0 before 6 s); 0 when nothing feeds it. Anything
    else that feeds it is refused: its value is known only once the co-simulation runs."""
    target = f"{arm}.payload_mass"
    payload = scenario.payload
    if payload and payload["target"] == target:
        return float(payload["mass"])
    link = next((link for link in scenario.connections if link.target == target), None)
    if link is None:
        return 0.0
    source = link.source
    name, _, output = source.partition(".")
    spec = next((block for block in scenario.blocks if block.name == name), None)
    field = f"components.{arm}.start_at"
    if spec is None or spec.type not in SOURCE_BLOCKS:
        raise ScenarioError(scenario.path, field, START_HANGING,
                            f"a payload known at the start: {target} is fed by {source}, not by "
                            f"[payload] or a source block ({', '.join(SOURCE_BLOCKS)})")
    from ..units import conversion
    from .blocks import make_block

    block = make_block(scenario, spec)
    start, stop = scenario.master["start_time"], scenario.master["stop_time"]
    block.initialize(start, stop)
    block.update_outputs(start)
    if output not in block.outputs:
        raise ScenarioError(scenario.path, "connections", source,
                            f"an output of block {name} ({', '.join(block.outputs)})")
    index = block.outputs.index(output)
    unit = block.output_units[index]     # none, or a link without checks: SI as the graph passes it
    try:
        scale, offset = (1.0, 0.0) if unit is None or not link.check_units else conversion(unit, "kg")
    except ValueError as error:
        raise ScenarioError(scenario.path, f"blocks.{name}.unit", unit, f"a mass unit ({error})") from None
    return scale * float(block.y[index]) + offset


def start_values(scenario: Scenario) -> dict:
    """{component name: start values} the FMUs start from: each component's start table
    (with a plan's start, optimal.start_at_plan) over the hanging starts (hanging_starts)."""
    hanging = hanging_starts(scenario)
    return {c.name: {**hanging.get(c.name, {}), **c.start} for c in scenario.components}
