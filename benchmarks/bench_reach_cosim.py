"""The optimal reach played in the FMU co-simulation over the spread of targets (issue 15):
for each target a variant of a reach scenario (supply, nine valves, nine chambers, the arm),
solved cold by the scenario's formulation, then co-simulated for the 2 s reach and a 1 s
hold:
- scenarios/reach_target.toml (the default): the collocation plan's set points held per
  interval through the pressure_loop block (open loop);
- --scenario reach_tracked: the plan through equilibria, its tip path tracked by the NMPC
  (the mpc block) on the seed's physics.
Per target and as median / max over the set:
- rest: the co-simulated tip at 3 s against the plan's final tip (mm),
- path: the largest distance of the co-simulated tip from the planned tip at the plan's
  nodes (mm),
- speed: the tip's speed at 3 s (mm/s),
- dp (open loop only): the largest and the RMS difference of the chamber pressures from the
  planned pressure model p' = (u - p) / tau with the plan's set points held (kPa; 1 ms
  samples),
- plant path: the same plan on the CasADi set-point plant (CVODES: bench_optimize's
  playback_errors, or track_plan for the tracked scenario), the floor of the co-simulated path.
The targets are pamarm.arm.workspace.spread_targets (seed 15) on the scenario's plant, as
benchmarks/bench_optimize.py; `--main` plays the scenario's own target only.

Run: .venv/bin/python benchmarks/bench_reach_cosim.py [--targets 20] [--main]
     [--scenario reach_target|reach_tracked] [--algorithm gauss-seidel|jacobi]
"""

import argparse
import os
import tempfile
import time
from pathlib import Path

import numpy as np

from bench_optimize import PLAYBACK_TOLERANCES, playback_errors, tracking_settings

from pamarm.arm.workspace import spread_targets
from pamarm.controllers.following import reference_pressures
from pamarm.controllers.simulation import track_plan
from pamarm.errors import PamarmError
from pamarm.scenarios.optimal import optimize_scenario, reach_summary, use_plan
from pamarm.scenarios.plant import scenario_plant
from pamarm.scenarios.runner import build_system, fmu_paths, master_for
from pamarm.scenarios.spec import load_scenario
from pamarm.units import P_ATM

SCENARIOS = Path(__file__).resolve().parents[1] / "scenarios"


def play(scenario, out_dir):
    """(plan, summary, dp_max, dp_rms, solve wall s, cosim wall s, plant path m) of one
    scenario variant."""
    started = time.perf_counter()
    plan = optimize_scenario(scenario, out_dir)
    solved = time.perf_counter() - started
    tracked = any(block.type == "mpc" for block in scenario.blocks)
    use_plan(scenario, plan)                        # as pamarm run (play_optimal) does
    n = scenario_plant(scenario).n
    system = build_system(scenario, fmu_paths(scenario))
    started = time.perf_counter()
    result = master_for(scenario, system).run(scenario.master["stop_time"], 0.0, output_interval=1e-3,
                                              signals=["chamber*.p", "arm.tip_position*"])
    played = time.perf_counter() - started
    frame = result.frame
    if tracked:
        plant_path = track_plan(scenario_plant(scenario), plan.trajectories[-1], tracking_settings(),
                                **PLAYBACK_TOLERANCES)["path"]
        return plan, reach_summary(frame, plan), np.nan, np.nan, solved, played, plant_path
    pressures = frame[[f"chamber{k}.p" for k in range(1, n + 1)]].to_numpy(float)
    nodes = plan.frame
    set_points = nodes[[f"pam[{k}].p_set" for k in range(1, n + 1)]].to_numpy(float) + P_ATM
    start = nodes[[f"pam[{k}].p_gauge" for k in range(1, n + 1)]].to_numpy(float)[0] + P_ATM
    tau = scenario_plant(scenario).pressure_time_constant
    model = reference_pressures(frame["time"].to_numpy(float), nodes["time"].to_numpy(float),
                                set_points, start, tau)
    error = pressures - model
    _, plant_path = playback_errors(scenario_plant(scenario), plan.trajectories[-1])
    return (plan, reach_summary(frame, plan), float(np.abs(error).max()),
            float(np.sqrt(np.mean(error ** 2))), solved, played, plant_path)


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--targets", type=int, default=20)
    parser.add_argument("--main", action="store_true", help="the scenario's own target only")
    parser.add_argument("--scenario", choices=["reach_target", "reach_tracked"], default="reach_target")
    parser.add_argument("--algorithm", choices=["gauss-seidel", "jacobi"], default=None,
                        help="the master algorithm (default: the scenario's, Gauss-Seidel)")
    args = parser.parse_args()
    base = load_scenario(SCENARIOS / f"{args.scenario}.toml")
    if args.algorithm:
        base = base.override({"master.algorithm": args.algorithm})
    plant = scenario_plant(base)
    hanging = np.asarray(plant.model.tip_position(plant.hanging_state()[:plant.n])).ravel()
    if args.main:
        cases = [(base.name, np.array(base.optimization["targets"][0]["tip_position"]))]
    else:
        cases = spread_targets(plant.model, args.targets, payload=plant.payload)
    print(f"{base.name}: load {os.getloadavg()[0]:.2f}; {len(cases)} targets, master "
          f"{base.master['algorithm']}")
    print("kind      reach_mm solve_s cosim_s rest_mm path_mm speed_mm_s dp_max_kPa dp_rms_kPa "
          "plant_path_mm")
    rows = []
    with tempfile.TemporaryDirectory() as folder:
        for number, (kind, tip) in enumerate(cases):
            reach = 1e3 * np.linalg.norm(tip - hanging)
            scenario = base.override({"optimization.targets": [{"time": 2.0, "tip_position": tip.tolist()}]})
            try:
                _, summary, dp_max, dp_rms, solved, played, plant_path = play(scenario, Path(folder) / str(number))
            except PamarmError as error:     # not converged, or refused by the target check
                print(f"{kind:9s} {reach:8.1f} failed: {str(error)[:90]}", flush=True)
                continue
            row = (1e3 * summary["from_prediction_m"], 1e3 * summary["path_m"],
                   1e3 * summary["tip_speed_m_s"], 1e-3 * dp_max, 1e-3 * dp_rms, 1e3 * plant_path)
            rows.append(row)
            print(f"{kind:9s} {reach:8.1f} {solved:7.1f} {played:7.2f} " +
                  " ".join(f"{v:{w}.3f}" for v, w in zip(row, (7, 7, 10, 10, 10, 13))), flush=True)
    if not rows:
        return
    values = np.array(rows)
    print(f"played {len(rows)}/{len(cases)} (the others: not converged or refused); load "
          f"{os.getloadavg()[0]:.2f}")
    for k, name in enumerate(("rest mm", "path mm", "tip speed mm/s", "dp max kPa", "dp rms kPa",
                              "plant path mm")):
        print(f"  {name:15s} median {np.median(values[:, k]):.3g}, max {values[:, k].max():.3g}")


if __name__ == "__main__":
    main()
