"""Closed-loop NMPC figures: scenarios/mpc_track.toml in the full FMU co-simulation (supply,
9 valves, 9 chambers, the arm; the tip on a 5 cm circle, 4 s lap, 100 g payload at 6 s).

Prints the tip tracking error after the first lap (from 4 s: RMS, max, mean; at the MPC's
20 ms samples, from the block's report, and at every 10 ms output row against the circle),
the error in the second after the payload step and in the last lap, the start (the
chambers' gauge pressures at 0 s; the error in the first second: RMS, at 0.25, 0.5 and 1 s,
and from when it stays under 1 mm), how closely the chambers follow the MPC's pressure
model over a sample, the MPC's solve time per sample (median, 99th percentile, max over
every sample of the run; wall clock, and the thread's CPU time, which the other processes
of a loaded machine do not inflate) and the machine's load. With --compare it also runs the
quasi-static prediction model, qpOASES in place of the box QP and one prediction stage per
sample, with --horizons other horizons and numbers of set-point moves (the choices the
defaults were measured against), with --delay the set points acting one sample late (the
solve's time at its bound, uncompensated). Goals (issue 15): RMS < 2 mm, median < 10 ms, 99th
percentile < 20 ms. Prints figures; no limits.
Run: .venv/bin/python benchmarks/bench_mpc.py [--compare] [--horizons] [--delay]
"""

import argparse
import os
import tempfile
from pathlib import Path

import numpy as np

from pamarm.errors import PamarmError
from pamarm.scenarios import load_scenario
from pamarm.scenarios.blocks import mpc_parameters
from pamarm.scenarios.runner import run_scenario
from pamarm.units import quantity

SCENARIO = Path(__file__).resolve().parents[1] / "scenarios" / "mpc_track.toml"
HORIZONS = [(8, 4), (10, 3), (12, 4), (15, 5), (25, 6), (15, 15)]
"""(horizon, moves) of --horizons, beside the default 10 samples and 5 moves."""


def rms(values) -> float:
    return float(np.sqrt(np.mean(np.square(values))))


def run(overrides: dict) -> dict:
    """One run of mpc_track (with overrides): the block's report and the frame's errors."""
    scenario = load_scenario(SCENARIO).override(overrides)
    block = next(b for b in scenario.blocks if b.type == "mpc")
    _, circle, _, _ = mpc_parameters(scenario, block.name, block.options)
    load = next(b for b in scenario.blocks if b.name == "load")
    step = quantity(load.options["time"], "s", "blocks.load.time")
    reports = []
    with tempfile.TemporaryDirectory() as out:
        runs = run_scenario(scenario, out, plots=False, echo=lambda text: None, report=reports.append)
    frame = runs[0][1].frame
    t = frame["time"].to_numpy()
    tip = frame[[f"arm.tip_position[{k}]" for k in (1, 2, 3)]].to_numpy()
    error = np.linalg.norm(tip - circle.positions(t), axis=1)
    report = reports[0]["blocks"][block.name]

    def window(start, stop):
        chosen = error[(t >= start - 1e-9) & (t < stop - 1e-9)]
        return rms(chosen), float(chosen.max())

    settings, _, _, _ = mpc_parameters(scenario, block.name, block.options)
    return {"report": report, "after_first_lap": window(report["tracking"]["from_s"], t[-1] + 1),
            "after_step": window(step, step + 1.0), "last_lap": window(t[-1] - 4.0, t[-1] + 1),
            "start": start_transient(frame, t, error, step),
            "pressure_model": pressure_model_error(frame, block.name, settings),
            "wall": runs[0][1].stats["wall_time"]}


def start_transient(frame, t, error, until) -> dict:
    """The start: the chambers' gauge pressures in the first row (Pa: min, max), the tip's
    error over the first second (RMS; at 0.25, 0.5 and 1 s) and the time from which it stays
    under 1 mm up to `until` (the payload step; None if it never does)."""
    chambers = [c for c in frame.columns if c.startswith("chamber") and c.endswith(".p_gauge")]
    first = frame[chambers].to_numpy()[0]
    before = t < until - 1e-9
    over = np.flatnonzero(error[before] >= 1e-3)
    settled = (float(t[0]) if not len(over) else
               None if over[-1] == np.count_nonzero(before) - 1 else float(t[over[-1] + 1]))
    at = {when: float(np.interp(when, t, error)) for when in (0.25, 0.5, 1.0)}
    return {"pressures": (float(first.min()), float(first.max())),
            "rms": rms(error[t < 1.0 - 1e-9]), "at": at, "under_1mm_from": settled}


def pressure_model_error(frame, name, settings):
    """How closely the chambers follow the MPC's pressure model over one sample: the gauge
    pressure at each sample against P_k a + (1 - a) u_k from the previous sample's pressure
    and set point (a = exp(-dt / tau)); RMS and max over every chamber and sample (Pa).
    Why the MPC sets pressure set points rather than valve commands: this is all the model
    error the pressure loops leave."""
    t = frame["time"].to_numpy()
    samples = np.isclose(np.mod(t + 1e-9, settings.dt), 0.0, atol=1e-6)
    chambers = sorted(c for c in frame.columns if c.startswith("chamber") and c.endswith(".p_gauge"))
    pressure = frame[chambers].to_numpy()[samples]
    set_points = frame[[f"{name}.p_set[{k}]" for k in range(1, len(chambers) + 1)]].to_numpy()[samples]
    a = np.exp(-settings.dt / settings.time_constant)
    error = pressure[1:] - (a * pressure[:-1] + (1.0 - a) * set_points[:-1])
    return rms(error), float(np.abs(error).max())


def show(label: str, figures: dict) -> None:
    report = figures["report"]
    tracking, timing = report["tracking"], report["solve_time"]
    load = os.getloadavg()[0]
    print(f"{label} (load {load:.2f}; run {figures['wall']:.1f} s wall)")
    print(f"  tracking from {tracking['from_s']:g} s, MPC samples ({tracking['samples']}): "
          f"RMS {tracking['rms_m'] * 1e3:.3f} mm, max {tracking['max_m'] * 1e3:.3f} mm, "
          f"mean {tracking['mean_m'] * 1e3:.3f} mm")
    (r1, m1), (r2, m2), (r3, m3) = figures["after_first_lap"], figures["after_step"], figures["last_lap"]
    print(f"  every 10 ms output row: RMS {r1 * 1e3:.3f} mm, max {m1 * 1e3:.3f} mm; "
          f"first second after the payload step RMS {r2 * 1e3:.3f} mm, max {m2 * 1e3:.3f} mm; "
          f"last lap RMS {r3 * 1e3:.3f} mm, max {m3 * 1e3:.3f} mm")
    print(f"  MPC step over {timing['samples']} samples: median {timing['median_s'] * 1e3:.2f} ms, "
          f"99th percentile {timing['p99_s'] * 1e3:.2f} ms, max {timing['max_s'] * 1e3:.1f} ms "
          f"(wall clock); CPU time median {timing['cpu_median_s'] * 1e3:.2f} ms, 99th percentile "
          f"{timing['cpu_p99_s'] * 1e3:.2f} ms; its QP alone (CPU) median "
          f"{timing['qp_cpu_median_s'] * 1e3:.3f} ms, 99th percentile {timing['qp_cpu_p99_s'] * 1e3:.3f} ms"
          + (f", {timing['qp_iterations_median']:g} iterations in the median (max "
             f"{timing['qp_iterations_max']})" if "qp_iterations_median" in timing else "")
          + (f"; the delay's one-sample prediction (CPU) median "
             f"{timing['prediction_cpu_median_s'] * 1e3:.3f} ms, 99th percentile "
             f"{timing['prediction_cpu_p99_s'] * 1e3:.3f} ms" if "prediction_cpu_median_s" in timing else ""))
    start = figures["start"]
    settled = "never" if start["under_1mm_from"] is None else f"from {start['under_1mm_from']:.2f} s"
    print(f"  start: chambers at {start['pressures'][0] / 1e3:.1f}-{start['pressures'][1] / 1e3:.1f} kPa "
          f"gauge at 0 s; tip error over the first second RMS {start['rms'] * 1e3:.2f} mm, at 0.25 / "
          f"0.5 / 1 s {' / '.join(f'{e * 1e3:.2f}' for e in start['at'].values())} mm; under 1 mm "
          f"{settled}")
    model_rms, model_max = figures["pressure_model"]
    print(f"  payload estimate {report['payload_estimate_kg'] * 1e3:.1f} g (true 100 g); chambers "
          f"against the MPC's pressure model over one sample: RMS {model_rms / 1e3:.3f} kPa, "
          f"max {model_max / 1e3:.2f} kPa")


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--compare", action="store_true",
                        help="also run the quasi-static model, qpOASES and one stage per sample")
    parser.add_argument("--horizons", action="store_true",
                        help="also run other horizons and numbers of set-point moves")
    parser.add_argument("--delay", action="store_true",
                        help="also run with the set points acting one sample late (delay = 20 ms)")
    arguments = parser.parse_args()
    show("mpc_track (inertial model, box QP)", run({}))
    if arguments.delay:
        show("mpc_track, set points one sample (20 ms) late", run({"blocks.mpc.delay": "20ms"}))
        show("mpc_track, one sample late, compensated (solved from the state predicted a sample ahead)",
             run({"blocks.mpc.delay": "20ms", "blocks.mpc.compensate_delay": True}))
    if arguments.compare:
        try:
            show("mpc_track, quasi-static model", run({"blocks.mpc.model": "quasi_static"}))
        except PamarmError as error:   # singular at q = 0 with vented chambers (seed physics)
            print(f"mpc_track, quasi-static model: {error}")
        show("mpc_track, qpOASES", run({"blocks.mpc.qp_solver": "qpoases"}))
        show("mpc_track, one prediction stage per sample", run({"blocks.mpc.substeps": 1}))
    if arguments.horizons:
        for horizon, moves in HORIZONS:
            show(f"mpc_track, horizon {horizon} samples, {moves} moves",
                 run({"blocks.mpc.horizon": horizon, "blocks.mpc.moves": moves}))


if __name__ == "__main__":
    main()
