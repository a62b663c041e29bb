"""A scenario's optimal reaches: solve its [optimization] targets on the scenario's own plant
(pamarm.optimize on scenarios.plant.scenario_plant), write the plan, and point the playback
blocks that ask for "@optimal" at it. This is what `pamarm optimize` and the main job do.

The optimizer receives the Scenario object, never its path, so that variants and overrides
(the arm's build keys, optimization.intervals) reach the solve as they reach the FMUs.
"""

from dataclasses import dataclass
from pathlib import Path

import numpy as np

from .plant import scenario_plant
from .spec import OPTIMAL_PLAYBACK, Scenario, ScenarioError


@dataclass
class OptimalPlan:
    """The solved reaches of a scenario: one frame of all nodes, the trajectories in order,
    the playback CSV and the figure written."""

    frame: object
    trajectories: list
    csv: Path
    png: Path


def reach_problem(scenario: Scenario, intervals: int | None = None, compiled: bool = True):
    """The ReachProblem of the scenario: its plant and optimization.intervals (or `intervals`)."""
    from ..optimize import ReachProblem

    if scenario.optimization is None:
        raise ScenarioError(scenario.path, "optimization", None, "an [optimization] table")
    chosen = intervals if intervals is not None else scenario.optimization["intervals"]
    plant = scenario_plant(scenario, field="optimization")
    return ReachProblem(plant, chosen, compiled=compiled)


def optimize_scenario(scenario: Scenario, out_dir, intervals: int | None = None,
                      compiled: bool = True) -> OptimalPlan:
    """Solve the scenario's targets in turn, each from the end of the previous one (the
    first from the hanging arm); write <name>_optimal.csv and .png into out_dir."""
    from ..optimize import ReachTarget, concatenate, plot_trajectory, write_frame

    problem = reach_problem(scenario, intervals, compiled)
    for number, target in enumerate(scenario.optimization["targets"]):
        if "tip_position" not in target:
            raise ScenarioError(scenario.path, f"optimization.targets[{number}]", sorted(target),
                                "a tip_position target (section_angles targets are not optimized)")
    trajectories, start, x0 = [], 0.0, None
    for target in scenario.optimization["targets"]:
        trajectory = problem.solve(ReachTarget(tuple(target["tip_position"]), target["time"] - start),
                                   x0=x0, warm=trajectories[-1] if trajectories else None)
        trajectories.append(trajectory)
        start, x0 = target["time"], trajectory.states[-1]
    frame = concatenate(trajectories)
    out_dir = Path(out_dir)
    csv = write_frame(frame, out_dir / f"{scenario.name}_optimal.csv")
    png = plot_trajectory(frame, out_dir / f"{scenario.name}_optimal.png",
                          title=f"{scenario.name}: optimal reach")
    return OptimalPlan(frame, trajectories, csv, png)


def play_optimal(scenario: Scenario, out_dir, echo=print) -> OptimalPlan | None:
    """Solve the scenario's optimization if a block asks for "@optimal" (a playback file or a
    cascade's plan), point those blocks at the written plan and return it (else None)."""
    wanting = [(block, key) for block in scenario.blocks for key in ("file", "plan")
               if block.options.get(key) == OPTIMAL_PLAYBACK]
    if not wanting:
        return None
    plan = optimize_scenario(scenario, out_dir)
    for block, key in wanting:
        block.options[key] = str(Path(plan.csv).resolve())
    last = plan.trajectories[-1]
    echo(f"optimized {len(plan.trajectories)} reach(es): tip "
         f"{np.round(np.array(last.target.tip) * 1e3, 2).tolist()} mm reached in the OCP to "
         f"{last.tip_error * 1e3:.2e} mm ({sum(t.iterations for t in plan.trajectories)} IPOPT "
         f"iterations, {sum(t.solve_seconds for t in plan.trajectories):.2f} s); wrote {plan.csv}, {plan.png}")
    return plan


def reach_report(frame, plan: OptimalPlan) -> str:
    """Final co-simulated tip against the OCP's prediction and the target (mm)."""
    columns = [f"arm.tip_position[{k}]" for k in (1, 2, 3)]
    if not all(c in frame.columns for c in columns):
        return "reach: the arm's tip_position is not recorded; add it to [outputs] signals"
    tip = frame[columns].iloc[-1].to_numpy(dtype=float)
    predicted = plan.trajectories[-1].tip[-1]
    target = np.asarray(plan.trajectories[-1].target.tip)
    return (f"reach: co-simulated tip {np.round(tip * 1e3, 2).tolist()} mm; "
            f"{np.linalg.norm(tip - predicted) * 1e3:.3f} mm from the OCP prediction, "
            f"{np.linalg.norm(tip - target) * 1e3:.3f} mm from the target")
