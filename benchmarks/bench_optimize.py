"""Reach OCP speed: solve time and IPOPT iterations vs intervals (cold and warm), the
Hessian and degree levers, the same over five reaches per Hessian mode, the
re-integration error of each degree, and inverse statics per pose, for the seed's
three-section arm.

Run: .venv/bin/python benchmarks/bench_optimize.py [--intervals 20 50 100] [--degree 2]
     [--levers] [--reaches] [--accuracy]
"""

import argparse
import time

import numpy as np

from pamarm.arm.description import default_arm
from pamarm.arm.dynamics import ArmModel
from pamarm.arm.statics import inverse_statics
from pamarm.errors import NoSolutionError
from pamarm.optimize import DEFAULT_DAMPING, ReachProblem, ReachTarget
from pamarm.plant import ActuatedArm

OFFSET = np.array([0.03, 0.01, -0.03])
"""The reach: from the hanging tip to 3 cm sideways, 1 cm across, 3 cm up, in 2 s."""

SCENARIO_TIP = (0.10, 0.03, 0.82)
"""The main job's target (scenarios/reach_target.toml)."""

REACHES = {"bench": OFFSET, "sideways": np.array([-0.04, 0.02, -0.02]),
           "up": np.array([0.0, -0.03, -0.04]), "near": np.array([0.01, 0.0, -0.005])}
"""Tip offsets from the hanging tip of the --reaches table (plus the main job's target):
cold iteration counts move by tens from one reach to the next."""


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
    parser.add_argument("--intervals", type=int, nargs="+", default=[20, 50, 100])
    parser.add_argument("--degree", type=int, default=2)
    parser.add_argument("--levers", action="store_true", help="also compare Hessian modes")
    parser.add_argument("--reaches", action="store_true",
                        help="cold and warm solves of five reaches per Hessian mode (50 x 2)")
    parser.add_argument("--accuracy", action="store_true",
                        help="re-integration error per degree and intervals")
    args = parser.parse_args()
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
