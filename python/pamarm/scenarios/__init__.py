"""The scenario layer: scenario files (spec), the plant they describe, their blocks, runs,
optimal reaches, plots and SSP export. It stands over the libraries (cosim, optimize,
controllers, fmu) and passes Scenario objects, never paths, down to them.

    scenario = load_scenario("scenarios/reach_target.toml")
    variant = scenario.override({"components.arm.build.damping": 10.0})
    run_scenario(variant, "results/reach")   # optimizes on the variant's arm, then plays it
"""

from .spec import BlockSpec, ComponentSpec, Scenario, ScenarioError, load_scenario, parse_scenario

__all__ = ["BlockSpec", "ComponentSpec", "Scenario", "ScenarioError", "load_scenario",
           "parse_scenario"]
