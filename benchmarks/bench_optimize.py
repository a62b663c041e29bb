"""Reach OCP speed and playback over a spread of targets (issue 15), per formulation:
convergence, cold solve median and max, warm (targets moved 5 mm) median, and the plan
played on the full dynamic plant (CVODES on ActuatedArm.setpoint_ode of the arm FMU's
ArmBuild, set points held per interval, then held 1 s as in scenarios/reach_target.toml):
tip at the end of the hold ("rest") and along the path against the plan, median and max.
The equilibrium plan (no inertia) is played as scenarios/reach_tracked.toml plays it: its
tip path tracked by the NMPC with that scenario's mpc settings (controllers.simulation.
track_plan, on the same plant); its open-loop playback is printed beside it.
The targets (pamarm.arm.workspace.spread_targets, fixed seed) are equilibria of random pressures on the FMU's arm, so all are
reachable: near the hanging tip, mid, large, the far side (proximal and distal sections
bent against each other) and the boundary (a PAM at 621 kPa).

Also (collocation only, the bench reach and five reaches of earlier passes): solve time and
IPOPT iterations vs intervals, the Hessian and degree levers, the re-integration error of
each degree, and inverse statics per pose.

Run: .venv/bin/python benchmarks/bench_optimize.py [--formulation equilibrium collocation quasi-static]
     [--duration 2] [--targets 20] [--only 1 12 18] [--intervals 20 50 100] [--degree 2]
     [--levers] [--reaches] [--accuracy]
(--only: just those rows of the spread, numbered as in docs/optimize.md's tables.)
"""

import argparse
import time
from pathlib import Path

import numpy as np

from pamarm.arm.build import ArmBuild
from pamarm.arm.description import default_arm
from pamarm.arm.dynamics import ArmModel
from pamarm.arm.statics import inverse_statics
from pamarm.arm.workspace import spread_targets
from pamarm.controllers.simulation import track_plan
from pamarm.errors import NoSolutionError
from pamarm.optimize import DEFAULT_DAMPING, FORMULATIONS, ReachProblem, ReachTarget
from pamarm.plant import ActuatedArm
from pamarm.scenarios import load_scenario
from pamarm.scenarios.blocks import mpc_parameters

OFFSET = np.array([0.03, 0.01, -0.03])
"""The reach: from the hanging tip to 3 cm sideways, 1 cm across, 3 cm up, in 2 s."""

SCENARIO_TIP = (0.10, 0.03, 0.82)
"""The main job's target (scenarios/reach_target.toml)."""

REACHES = {"bench": OFFSET, "sideways": np.array([-0.04, 0.02, -0.02]),
           "up": np.array([0.0, -0.03, -0.04]), "near": np.array([0.01, 0.0, -0.005])}
"""Tip offsets from the hanging tip of the --reaches table (plus the main job's target):
cold iteration counts move by tens from one reach to the next."""


TRACKED = Path(__file__).resolve().parents[1] / "scenarios" / "reach_tracked.toml"


def tracking_settings():
    """The MpcSettings of reach_tracked.toml's mpc block (the plan's tracker)."""
    scenario = load_scenario(TRACKED)
    block = next(b for b in scenario.blocks if b.type == "mpc")
    return mpc_parameters(scenario, block.name, block.options)[0]


HOLD_SECONDS = 1.0
"""The hold after the reach before the tip counts as at rest (reach_target.toml: 2 s + 1 s)."""


PLAYBACK_TOLERANCES = {"rtol": 1e-8, "atol": 1e-10}
"""CVODES tolerances of the playback: micrometres on the tip, a few times faster than the
plant's defaults."""


def playback_errors(plant, trajectory):
    """(rest, path) distances (m) of the full plant's tip from the plan: at the end of a
    HOLD_SECONDS hold, and the largest over the plan's nodes."""
    rest, distances = playback_distances(plant, trajectory)
    return rest, float(np.max(distances))


def playback_distances(plant, trajectory):
    """(rest, distances): the full plant's tip from the plan at the end of a HOLD_SECONDS
    hold (m) and at each of the plan's nodes (N + 1,) (m), the plan played open loop."""
    dt = trajectory.time[1] - trajectory.time[0]
    states = plant.simulate(trajectory.states[0], trajectory.commands, dt, controls="setpoint",
                            **PLAYBACK_TOLERANCES)
    held = plant.simulate(states[-1], np.tile(trajectory.commands[-1], (10, 1)),
                          HOLD_SECONDS / 10, controls="setpoint", **PLAYBACK_TOLERANCES)

    def tip(x):
        return np.asarray(plant.model.tip_position(x[:plant.n])).ravel()

    distances = np.array([np.linalg.norm(tip(x) - t) for x, t in zip(states, trajectory.tip)])
    return float(np.linalg.norm(tip(held[-1]) - trajectory.tip[-1])), distances


def spread(plant, formulation, duration, count, only=None):
    """The issue-15 figures of one formulation over `count` spread targets (only: just the
    targets of these indices); prints a row per target and the summary (wall seconds and
    process CPU seconds of each solve). The equilibrium rows also give the time of the
    largest open-loop distance from the plan."""
    hanging = np.asarray(plant.model.tip_position(plant.hanging_state()[:plant.n])).ravel()
    started = time.perf_counter()
    problem = FORMULATIONS[formulation](plant, 50)
    settings = tracking_settings() if formulation == "equilibrium" else None
    chosen = f"{count}" if only is None else f"{len(only)} of {count}"
    print(f"{formulation}: built in {time.perf_counter() - started:.1f} s; {chosen} targets, "
          f"{duration} s reaches")
    print("  # kind      reach_mm cold_it cold_s cold_cpu warm_it warm_s rest_mm path_mm")
    rows = []
    for index, (kind, tip) in enumerate(spread_targets(plant.model, count, payload=plant.payload)):
        if only is not None and index not in only:
            continue
        row = {"kind": kind, "reach": np.linalg.norm(tip - hanging)}
        try:
            wall, cpu = time.perf_counter(), time.process_time()
            cold = problem.solve(ReachTarget(tuple(tip), duration))
            row.update(cold_s=time.perf_counter() - wall, cold_cpu=time.process_time() - cpu,
                       cold_it=cold.iterations, tip_error=cold.tip_error)
            inward = 0.005 * (hanging - tip) / np.linalg.norm(hanging - tip)
            wall = time.perf_counter()
            warm = problem.solve(ReachTarget(tuple(tip + inward), duration), warm=cold)
            row.update(warm_s=time.perf_counter() - wall, warm_it=warm.iterations)
            row["rest"], distances = playback_distances(plant, cold)
            row["path"] = float(np.max(distances))
            if formulation == "equilibrium":
                row["open_rest"], row["open_path"] = row["rest"], row["path"]
                row["open_at"] = float(cold.time[int(np.argmax(distances))])
                tracked = track_plan(plant, cold, settings, HOLD_SECONDS, **PLAYBACK_TOLERANCES)
                row.update(rest=tracked["rest"], path=tracked["path"],
                           mpc_ms=1e3 * np.median(tracked["solve_times"]),
                           mpc_p99_ms=1e3 * np.percentile(tracked["solve_times"], 99))
        except NoSolutionError as error:
            row["failed"] = str(error)[:100]
        rows.append(row)
        if "failed" in row:
            print(f"{index:3d} {kind:9s} {1e3 * row['reach']:8.1f} failed: {row['failed']}")
        elif "rest" in row:
            print(f"{index:3d} {kind:9s} {1e3 * row['reach']:8.1f} {row['cold_it']:7d} {row['cold_s']:6.2f} "
                  f"{row['cold_cpu']:8.2f} {row['warm_it']:7d} {row['warm_s']:6.3f} "
                  f"{1e3 * row['rest']:7.3f} {1e3 * row['path']:7.2f}"
                  + (f"  open loop {1e3 * row['open_rest']:.2f} / {1e3 * row['open_path']:.2f} mm"
                     f" (at {row['open_at']:.2f} s), mpc {row['mpc_ms']:.1f} ms"
                     if "mpc_ms" in row else ""), flush=True)
    solved = [r for r in rows if "rest" in r]
    if not solved:
        print(f"{formulation}, {duration} s: converged 0/{len(rows)}")
        return

    def stat(key, scale=1.0):
        values = scale * np.array([r[key] for r in solved])
        return f"median {np.median(values):.3g}, max {np.max(values):.3g}"

    print(f"{formulation}, {duration} s: converged {len(solved)}/{len(rows)} "
          f"(cold and warm); tip error max {max(r['tip_error'] for r in solved):.2g} m")
    print(f"  cold s {stat('cold_s')} (cpu {stat('cold_cpu')}); iterations {stat('cold_it')}")
    print(f"  warm s {stat('warm_s')}; iterations {stat('warm_it')}")
    print(f"  playback rest mm {stat('rest', 1e3)}; path mm {stat('path', 1e3)}"
          + (" (tracked by the NMPC)" if formulation == "equilibrium" else ""))
    if formulation == "equilibrium":
        print(f"  open loop: rest mm {stat('open_rest', 1e3)}; path mm {stat('open_path', 1e3)}")
        print(f"  mpc step ms {stat('mpc_ms')}; 99th percentile per reach {stat('mpc_p99_ms')}")


def reach(plant, intervals, degree, hessian, compiled=True, tip=None, problem=None):
    """(build s, cold iterations, cold s, warm iterations, warm s) of the reach (default: the
    hanging tip + OFFSET) and a 5 mm nearby target warm started from it."""
    if tip is None:
        tip = np.asarray(plant.model.tip_position(plant.hanging_state()[:plant.n])).ravel() \
            + OFFSET
    started = time.perf_counter()
    if problem is None:
        problem = ReachProblem(plant, intervals, degree, hessian=hessian, compiled=compiled)
    build = time.perf_counter() - started
    target = ReachTarget(tuple(tip), duration=2.0)
    try:
        cold = problem.solve(target)
        warm = problem.solve(ReachTarget(tuple(np.array(target.tip) + [0.005, 0, 0]), 2.0),
                             warm=cold)
    except NoSolutionError as error:
        return build, str(error)[:90]
    return build, cold.iterations, cold.solve_seconds, warm.iterations, warm.solve_seconds


def reintegration_error(plant, intervals, degree, tip):
    """(largest, final) distance (m) of the CVODES re-integrated tip from the OCP's path."""
    trajectory = ReachProblem(plant, intervals, degree).solve(ReachTarget(tuple(tip), 2.0))
    dt = trajectory.time[1] - trajectory.time[0]
    states = plant.simulate(trajectory.states[0], trajectory.commands, dt, controls="setpoint")
    tips = np.array([np.asarray(plant.model.tip_position(x[:plant.n])).ravel()
                     for x in states])
    distance = np.linalg.norm(tips - trajectory.tip, axis=1)
    return distance.max(), distance[-1]


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--formulation", nargs="+", choices=sorted(FORMULATIONS),
                        default=["equilibrium", "quasi-static", "collocation"])
    parser.add_argument("--duration", type=float, default=2.0, help="reach duration (s)")
    parser.add_argument("--targets", type=int, default=20, help="spread targets (0: none)")
    parser.add_argument("--only", type=int, nargs="+", metavar="INDEX",
                        help="just these of the spread targets (0-based, as the docs' #)")
    parser.add_argument("--intervals", type=int, nargs="+", default=[],
                        help="collocation cold/warm on the bench reach at these intervals")
    parser.add_argument("--degree", type=int, default=2)
    parser.add_argument("--levers", action="store_true", help="also compare Hessian modes")
    parser.add_argument("--reaches", action="store_true",
                        help="cold and warm solves of five reaches per Hessian mode (50 x 2)")
    parser.add_argument("--accuracy", action="store_true",
                        help="re-integration error per degree and intervals")
    args = parser.parse_args()
    if args.only is not None and not all(0 <= i < args.targets for i in args.only):
        parser.error(f"--only: indices of the {args.targets} spread targets (0..{args.targets - 1})")
    if args.targets:
        fmu_plant = ActuatedArm.from_build(ArmBuild())
        for formulation in args.formulation:
            spread(fmu_plant, formulation, args.duration, args.targets,
                   None if args.only is None else set(args.only))
    if not (args.intervals or args.levers or args.reaches or args.accuracy):
        return
    plant = ActuatedArm(ArmModel(default_arm(3), damping=DEFAULT_DAMPING))
    tip = np.asarray(plant.model.tip_position(plant.hanging_state()[:plant.n])).ravel()
    times = []
    for k in range(5):
        started = time.perf_counter()
        inverse_statics(plant.model, tip=tuple(tip + OFFSET * (1 + 0.1 * k)))
        times.append(time.perf_counter() - started)
    print(f"inverse statics per pose: {1e3 * np.median(times):.1f} ms (median of 5)")
    print("intervals degree hessian        build_s  cold_it cold_s  warm_it warm_s")
    for intervals in args.intervals:
        result = reach(plant, intervals, args.degree, "static")
        print(f"{intervals:9d} {args.degree:6d} static        " + _row(result))
    if args.levers:
        for hessian, degree in (("coupled", 2), ("exact", 2), ("limited-memory", 2),
                                ("static", 3), ("static", 1)):
            result = reach(plant, 50, degree, hessian)
            print(f"{50:9d} {degree:6d} {hessian:14s}" + _row(result))
    if args.reaches:
        print("reach     hessian        build_s  cold_it cold_s  warm_it warm_s")
        reaches = {name: tip + offset for name, offset in REACHES.items()}
        reaches["scenario"] = np.array(SCENARIO_TIP)
        for hessian in ("static", "coupled", "exact"):
            problem = ReachProblem(plant, 50, 2, hessian=hessian)
            for name, target in reaches.items():
                result = reach(plant, 50, 2, hessian, tip=target, problem=problem)
                print(f"{name:9s} {hessian:14s}" + _row(result))
    if args.accuracy:
        print("target    intervals degree  max_mm  final_mm (re-integrated tip vs OCP)")
        for name, target in (("bench", tip + OFFSET), ("scenario", np.array(SCENARIO_TIP))):
            for intervals, degree in ((20, 1), (50, 1), (20, 2), (50, 2), (20, 3), (50, 3)):
                try:
                    largest, final = reintegration_error(plant, intervals, degree, target)
                except NoSolutionError:
                    print(f"{name:9s} {intervals:9d} {degree:6d}  failed")
                    continue
                print(f"{name:9s} {intervals:9d} {degree:6d} {1e3 * largest:7.3f} "
                      f"{1e3 * final:8.3f}")


def _row(result):
    if isinstance(result[1], str):
        return f"{result[0]:7.1f}  failed: {result[1]}"
    build, cold_it, cold_s, warm_it, warm_s = result
    return f"{build:7.1f}  {cold_it:7d} {cold_s:6.2f}  {warm_it:7d} {warm_s:6.2f}"


if __name__ == "__main__":
    main()
