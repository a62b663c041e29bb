"""Controller design and closed-loop figures on the seed's arm (1 and 3 sections).

Part 2 (cascade): flow-inversion pressure loops under the tip LQR on pressure set points,
on the three-section arm with 2 N s/m damping per PAM, 20 g and 50 g payload steps.

Times linearization, PID and LQR design and reports; runs the discrete tip LQR on the
nonlinear plant (CVODES, rtol 1e-6, 1 ms samples) through a 20 g payload step and prints
the tip error and the wall time per sample. Prints figures; no limits.
Run: .venv/bin/python benchmarks/bench_controllers.py
"""

import time

import numpy as np

from pamarm.arm.description import default_arm
from pamarm.arm.dynamics import ArmModel
from pamarm.arm.statics import forward_statics
from pamarm.controllers import (cascade_report, closed_loop, design_cascade, design_lqr,
                                equilibrium, linearize, lqr_report, pid_report,
                                tune_pressure_pid)
from pamarm.plant import ActuatedArm

DT = 1e-3
STEPS = 800
JUMP = 100
PAYLOAD = 0.02


def timed(function):
    start = time.perf_counter()
    value = function()
    return value, time.perf_counter() - start


def main():
    for sections in (1, 3):
        plant = ActuatedArm(ArmModel(default_arm(sections)))
        band = plant.model.pams[0].deadband_pressure      # pressures above the dead band
        tip = forward_statics(plant.model, band + np.array([200e3, 100e3, 100e3] * sections)).tip
        point, t_eq = timed(lambda: equilibrium(plant, tip=tip))
        linear, t_lin = timed(lambda: linearize(plant, point))
        gains, t_pid = timed(lambda: tune_pressure_pid(linear))
        pid, t_pid_report = timed(lambda: pid_report(linear, gains, DT))
        design, t_lqr = timed(lambda: design_lqr(linear, point, DT))
        report, t_report = timed(lambda: lqr_report(design))
        print(f"--- {sections} section(s), {linear.nstates} states, target tip "
              f"{np.round(tip * 1e3, 1).tolist()} mm, pressures "
              f"{np.round(point.statics.pressures / 1e3, 1).tolist()} kPa")
        print(f"equilibrium {t_eq:.3f} s, linearize {t_lin:.3f} s, PID tune {t_pid * 1e3:.1f} ms"
              f" + report {t_pid_report:.3f} s, LQR {t_lqr:.3f} s + report {t_report:.3f} s")
        print(f"pressure loops: PM {pid['phase_margin_deg'].min():.1f} deg, GM "
              f"{pid['gain_margin_db'].min():.1f} dB, overshoot {pid['overshoot_pct'].max():.1f} %,"
              f" settling {pid['settling_time'].max() * 1e3:.0f} ms")
        margins = report["margins"]
        print(f"LQR: max |pole| {report['max_pole_radius']:.4f}, loop-at-a-time gain margin x"
              f"{margins['upper_gain_margin'].min():.2f}, phase margin "
              f"{margins['phase_margin_deg'].min():.1f} deg, tip step settling "
              f"{report['reference_step']['settling_time'].max():.3f} s, payload peak "
              f"{np.abs(report['payload_step']['peak_per_kg']).max() * PAYLOAD * 1e3:.3f} mm "
              f"(linear)")
        payloads = np.where(np.arange(STEPS) < JUMP, 0.0, PAYLOAD)
        run, t_run = timed(lambda: closed_loop(plant, design.controller(plant), point.x, tip,
                                               payloads, DT))
        error = np.linalg.norm(run[["tip_x", "tip_y", "tip_z"]].to_numpy() - tip, axis=1)
        command = np.nanmax(np.abs(run[[c for c in run.columns if c.startswith("u")]].to_numpy()))
        print(f"nonlinear closed loop, {PAYLOAD * 1e3:.0f} g payload step at {JUMP * DT:.2f} s: "
              f"peak tip error {error[JUMP:].max() * 1e3:.3f} mm, at {STEPS * DT:.1f} s "
              f"{error[-1] * 1e3:.4f} mm, max |command| {command:.3f}; "
              f"{t_run / STEPS * 1e3:.2f} ms wall per 1 ms sample")


CASCADE_POSE = np.array([200e3, 100e3, 100e3] + [100e3] * 6)
"""Gauge pressures of the cascade's target pose above the PAMs' dead band (as in
tests/test_controllers_cascade.py)."""


def cascade():
    plant = ActuatedArm(ArmModel(default_arm(3), damping=2.0))
    point = equilibrium(plant, pressures=plant.model.pams[0].deadband_pressure + CASCADE_POSE)
    linear = linearize(plant, point)
    design, t_design = timed(lambda: design_cascade(linear, point, DT))
    for mass in (0.02, 0.05):
        report, t_report = timed(lambda: cascade_report(design, payload_mass=mass))
        valve, setpoint = report["valve_margins"], report["setpoint_margins"]
        payloads = np.where(np.arange(STEPS) < JUMP, 0.0, mass)
        run, t_run = timed(lambda: closed_loop(plant, design.controller(plant), point.x,
                                               point.tip, payloads, DT))
        error = np.linalg.norm(run[["tip_x", "tip_y", "tip_z"]].to_numpy() - point.tip, axis=1)
        print(f"--- cascade, 3 sections, tip {np.round(point.tip * 1e3, 1).tolist()} mm, "
              f"{mass * 1e3:.0f} g step: design {t_design:.3f} s, report {t_report:.2f} s; max "
              f"|pole| {report['max_pole_radius']:.4f}; gain margin x"
              f"{valve['upper_gain_margin'].min():.2f} (valves) x"
              f"{setpoint['upper_gain_margin'].min():.2f} (set points), phase margin "
              f"{min(valve['phase_margin_deg'].min(), setpoint['phase_margin_deg'].min()):.1f} deg;"
              f" linear peak {report['payload_peak'] * 1e3:.3f} mm; nonlinear peak "
              f"{error[JUMP:].max() * 1e3:.3f} mm, at {STEPS * DT:.1f} s {error[-1] * 1e3:.4f} mm;"
              f" {t_run / STEPS * 1e3:.2f} ms wall per sample")


if __name__ == "__main__":
    main()
    cascade()
