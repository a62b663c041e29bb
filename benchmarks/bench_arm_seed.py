"""The arm against the seed's experiments: Ch. 5 calibration and Ch. 6 validation table.

Calibrates pam_confinement on Ch. 5 (the bare section's 500 g at 30 deg), checks the other
Ch. 5 statements, then runs the Ch. 6 workspace study unchanged (8 pressure steps per
section, the seed's five loads) and prints the table of docs/arm_statics.md with the
goals of issue 16 and the wall times (with the machine's load).

Run: .venv/bin/python benchmarks/bench_arm_seed.py   (prints figures; no assertions)
"""

import os
import time

from pamarm.arm import default_arm
from pamarm.arm.dynamics import SEED_PHYSICS, ArmModel
from pamarm.arm.experiments import (bending_experiment, calibrate_confinement, ch5_statements,
                                    pressure_for_angle, seed_comparison)
from pamarm.arm.workspace import workspace

STACK_STIFFNESSES = (2e4, 1e5, 1e6)
"""N/m: the ossicle stack's axial stiffness over the range docs/arm_statics.md states the
Ch. 5 statements hold for (the seed gives no number; the default is 2e4)."""


def with_stack_stiffness(description, stiffness):
    """The arm with every section's ossicle_stack_stiffness set."""
    return description.replace(sections=tuple(s.replace(ossicle_stack_stiffness=stiffness)
                                              for s in description.sections))


def stack_sensitivity():
    """The Ch. 5 statements and the ossicle arm's area kept at 250 g (Ch. 6) per stack
    stiffness: does the undocumented stiffness decide them?"""
    for stiffness in STACK_STIFFNESSES:
        rows = ch5_statements(with_stack_stiffness(default_arm(1), stiffness))
        arm = ArmModel(with_stack_stiffness(default_arm(3), stiffness), **SEED_PHYSICS)
        areas = [workspace(arm, load).area for load in (0.0, 0.25)]
        print(f"stack {stiffness:.0e} N/m: " + "; ".join(
            f"{r['model']} ({'holds' if r['holds'] else 'fails'})" for r in rows)
            + f"; ossicle arm keeps {100 * areas[1] / areas[0]:.0f} % of its area at 250 g")


def main():
    print(f"load average {os.getloadavg()[0]:.1f} (2 cores)")
    start = time.perf_counter()
    confinement = calibrate_confinement()
    print(f"pam_confinement calibrated on Ch. 5: {confinement:.3g} (default "
          f"{default_arm(1).sections[0].pam_confinement:g}), {time.perf_counter() - start:.1f} s")
    start = time.perf_counter()
    curves = bending_experiment(loads=(0.0, 0.05, 0.25, 0.5, 1.134, 2.268))
    reach = curves.groupby(["load_g", "ossicles"])["theta_deg"].max().unstack()
    needed = pressure_for_angle(curves, [30.0]).pivot_table(
        index="load_g", columns="ossicles", values="pressure_kPa", dropna=False)
    print("largest angle (deg) [no ossicles, ossicles] and kPa for 30 deg, per load (g):")
    needed.columns = [f"kPa for 30 deg, ossicles={flag}" for flag in needed.columns]
    print(reach.join(needed).round(1).to_string())
    print(f"Ch. 5 experiment: {time.perf_counter() - start:.1f} s")
    start = time.perf_counter()
    stack_sensitivity()
    print(f"stack stiffness sensitivity: {time.perf_counter() - start:.1f} s")
    start = time.perf_counter()
    table, validation = seed_comparison()
    elapsed = time.perf_counter() - start
    print(table.to_string(index=False))
    print("unloaded ratio over the shrink sweep:",
          ", ".join(f"{s:g}: {r:.3g}" for s, r in validation["unloaded_sweep"].items()))
    print(validation["table"].to_string(index=False))
    print(f"Ch. 5 statements + Ch. 6 study (10 workspaces of 675 equilibria): {elapsed:.1f} s, "
          f"load average {os.getloadavg()[0]:.1f}")


if __name__ == "__main__":
    main()
