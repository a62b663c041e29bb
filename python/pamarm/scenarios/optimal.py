"""A scenario's optimal reaches: solve its [optimization] targets on the scenario's own plant
(pamarm.optimize on scenarios.plant.scenario_plant), write the plan, and point the playback
blocks that ask for "@optimal" at it. This is what `pamarm optimize` and the main job do.

The optimizer receives the Scenario object, never its path, so that variants and overrides
(the arm's build keys, optimization.intervals and formulation) reach the solve as they
reach the FMUs.
"""

from dataclasses import dataclass
from pathlib import Path

import numpy as np

from .checks import check_optimization
from .spec import OPTIMAL_PLAYBACK, Scenario


@dataclass
class OptimalPlan:
    """The solved reaches of a scenario: one frame of all nodes, the trajectories in order,
    the playback CSV and the figure written."""

    frame: object
    trajectories: list
    csv: Path
    png: Path


def reach_problem(scenario: Scenario, intervals: int | None = None, compiled: bool = True,
                  progress=None, formulation: str | None = None):
    """The reach NLP of the scenario: its plant, optimization.intervals (or `intervals`) and
    optimization.formulation (or `formulation`: "collocation", a ReachProblem, or
    "quasi-static", a QuasiStaticReach), built after its targets passed
    checks.check_optimization. `progress` is called with None as the NLP is built, then
    goes to ReachProblem (called with the IPOPT iterations of a solve)."""
    from ..errors import InputError

    plant = check_optimization(scenario)     # before the optimizer (casadi, scipy, pandas)
    from ..optimize import FORMULATIONS      # is imported: a refusal costs under a second

    chosen = intervals if intervals is not None else scenario.optimization["intervals"]
    kind = formulation if formulation is not None else scenario.optimization["formulation"]
    if kind not in FORMULATIONS:
        raise InputError("formulation", kind, f"one of {list(FORMULATIONS)}")
    if progress is not None:
        progress(None)
    return FORMULATIONS[kind](plant, chosen, compiled=compiled, progress=progress)


def optimize_scenario(scenario: Scenario, out_dir, intervals: int | None = None,
                      compiled: bool = True, progress=None,
                      formulation: str | None = None) -> OptimalPlan:
    """Solve the scenario's targets in turn, each from the end of the previous one (the
    first from the hanging arm); write <name>_optimal.csv and .png into out_dir.

    The targets are checked before the collocation NLP is built (reach_problem: a tip the
    arm cannot hold is refused in about a second). `progress`, if given, is
    called as progress(target number from 1, its IPOPT iterations so far) every
    PROGRESS_ITERATIONS iterations (iterations None while the NLP is built).
    """
    current = [1]
    counter = None if progress is None else (lambda iterations: progress(current[0], iterations))
    problem = reach_problem(scenario, intervals, compiled, counter, formulation)
    from ..optimize import ReachTarget, concatenate, plot_trajectory, write_frame

    trajectories, start, x0 = [], 0.0, None
    for number, target in enumerate(scenario.optimization["targets"], 1):
        current[0] = number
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


def progress_printer(targets: int, stream=None):
    """A `progress` for optimize_scenario: prints 'optimizing: target 1/2, 40 IPOPT
    iterations, 6.1 s' (or 'building the collocation NLP') to stderr, rewritten in place on
    a terminal, a line each otherwise."""
    import sys
    import time

    stream = stream or sys.stderr
    started = time.perf_counter()
    live = stream.isatty()

    def show(number, iterations):
        done = ("building the collocation NLP" if iterations is None
                else f"{iterations} IPOPT iterations")
        text = f"optimizing: target {number}/{targets}, {done}, {time.perf_counter() - started:.1f} s"
        stream.write(f"\r{text}\x1b[K" if live else text + "\n")
        stream.flush()

    return show


def end_progress(stream=None) -> None:
    """End a progress line that progress_printer rewrote in place on a terminal."""
    import sys

    stream = stream or sys.stderr
    if stream.isatty():
        stream.write("\r\x1b[K")
        stream.flush()


def play_optimal(scenario: Scenario, out_dir, echo=print, progress=None) -> OptimalPlan | None:
    """Solve the scenario's optimization if a block asks for "@optimal" (a playback file, a
    cascade's or an MPC's plan), point those blocks at the written plan and start the arm at
    the plan's start (use_plan), and return the plan (else None).
    `progress`: as for optimize_scenario (e.g. progress_printer)."""
    wanting = [(block, key) for block in scenario.blocks for key in ("file", "plan")
               if block.options.get(key) == OPTIMAL_PLAYBACK]
    if not wanting:
        return None
    try:
        plan = optimize_scenario(scenario, out_dir, progress=progress)
    finally:
        if progress is not None:
            end_progress()
    use_plan(scenario, plan)
    last = plan.trajectories[-1]
    echo(f"optimized {len(plan.trajectories)} reach(es): tip "
         f"{np.round(np.array(last.target.tip) * 1e3, 2).tolist()} mm reached in the OCP to "
         f"{last.tip_error * 1e3:.2e} mm ({sum(t.iterations for t in plan.trajectories)} IPOPT "
         f"iterations, {sum(t.solve_seconds for t in plan.trajectories):.2f} s); wrote {plan.csv}, {plan.png}")
    return plan


def use_plan(scenario: Scenario, plan: OptimalPlan) -> None:
    """Point the scenario's blocks that ask for "@optimal" at the written plan and start its
    arm at the plan's start (start_at_plan): what the run plays after the solve."""
    for block in scenario.blocks:
        for key in ("file", "plan"):
            if block.options.get(key) == OPTIMAL_PLAYBACK:
                block.options[key] = str(Path(plan.csv).resolve())
    start_at_plan(scenario, plan.trajectories[0])


def start_at_plan(scenario: Scenario, trajectory) -> None:
    """Start the scenario's arm component where the plan starts: its q[k] start values the
    plan's first state (the hanging arm at rest, its chambers at their dead band, for a
    first reach), and the pressure of each pam_chamber whose p feeds the arm's p[k] the
    plan's (plant.arm_starts); start values the components' start tables set are kept.
    Otherwise the arm FMU starts at q = 0, out of equilibrium, and drops 0.2 mm as the plan
    begins, and chambers at atmospheric pressure fill through the dead band while the plan
    moves."""
    from .plant import ARM_COMPONENTS, arm_starts

    arms = [c for c in scenario.components if c.component in ARM_COMPONENTS]
    if len(arms) != 1:
        return
    state = trajectory.states[0]
    components = {c.name: c for c in scenario.components}
    for unit, values in arm_starts(scenario, arms[0], state[trajectory.layout.q],
                                   state[trajectory.layout.p]).items():
        for variable, value in values.items():
            components[unit].start.setdefault(variable, value)


def reach_summary(frame, plan: OptimalPlan) -> dict:
    """The co-simulated tip (m) against the OCP's plan and the target: at the end
    (from_prediction_m, from_target_m), the largest distance from the planned tip over the
    plan's nodes (path_m; the co-simulated tip interpolated linearly between the recorded
    rows at each node's time) and the tip's speed over the last recorded interval
    (tip_speed_m_s); None values when the arm's tip_position is not recorded."""
    columns = [f"arm.tip_position[{k}]" for k in (1, 2, 3)]
    target = np.asarray(plan.trajectories[-1].target.tip)
    if not all(c in frame.columns for c in columns):
        return {"target_m": target.tolist(), "tip_m": None, "from_prediction_m": None,
                "from_target_m": None, "path_m": None, "tip_speed_m_s": None}
    times = frame["time"].to_numpy(dtype=float)
    tips = frame[columns].to_numpy(dtype=float)
    tip, predicted = tips[-1], plan.trajectories[-1].tip[-1]
    nodes = plan.frame["time"].to_numpy(dtype=float)
    inside = nodes <= times[-1] + 1e-9
    planned = plan.frame[[f"tip.{axis}" for axis in "xyz"]].to_numpy(dtype=float)[inside]
    played = np.column_stack([np.interp(nodes[inside], times, tips[:, k]) for k in range(3)])
    speed = (float(np.linalg.norm(tips[-1] - tips[-2]) / (times[-1] - times[-2]))
             if len(times) > 1 else None)
    return {"target_m": target.tolist(), "tip_m": tip.tolist(),
            "from_prediction_m": float(np.linalg.norm(tip - predicted)),
            "from_target_m": float(np.linalg.norm(tip - target)),
            "path_m": float(np.max(np.linalg.norm(played - planned, axis=1))),
            "tip_speed_m_s": speed}


def format_reach(reach: dict) -> str:
    """reach_summary as one line in mm."""
    if reach["tip_m"] is None:
        return "reach: the arm's tip_position is not recorded; add it to [outputs] signals"
    speed = "" if reach["tip_speed_m_s"] is None else \
        f", moving {reach['tip_speed_m_s'] * 1e3:.2f} mm/s at the end"
    return (f"reach: co-simulated tip {np.round(np.array(reach['tip_m']) * 1e3, 2).tolist()} mm; "
            f"{reach['from_prediction_m'] * 1e3:.3f} mm from the OCP prediction, "
            f"{reach['from_target_m'] * 1e3:.3f} mm from the target; path within "
            f"{reach['path_m'] * 1e3:.3f} mm of the plan at its nodes{speed}")
