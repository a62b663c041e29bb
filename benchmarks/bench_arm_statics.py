"""Time of one forward and one inverse statics solve and of the 27-combination workspace,
on the arm of the seed's experiments (pamarm.arm.dynamics.SEED_PHYSICS).

Run: .venv/bin/python benchmarks/bench_arm_statics.py   (prints figures; no assertions)
"""

import os
import time

import numpy as np

from pamarm.arm import default_arm
from pamarm.arm.dynamics import SEED_PHYSICS, ArmModel
from pamarm.arm.experiments import with_ossicles
from pamarm.arm.statics import forward_statics, inverse_statics, single_pam_inverse
from pamarm.arm.workspace import workspace


def best_of(function, repeats=5):
    """Smallest wall time (s) of repeats calls (the first call builds and is timed apart)."""
    times = []
    for _ in range(repeats):
        start = time.perf_counter()
        function()
        times.append(time.perf_counter() - start)
    return min(times)


def main():
    print(f"load average {os.getloadavg()[0]:.1f} (2 cores)")
    for n in (1, 3):
        model = ArmModel(default_arm(n), **SEED_PHYSICS)
        pressures = np.zeros(3 * n)
        pressures[::4] = 200e3
        start = time.perf_counter()
        forward = forward_statics(model, pressures, 0.25)
        first = time.perf_counter() - start
        t_forward = best_of(lambda: forward_statics(model, pressures, 0.25))
        start = time.perf_counter()
        inverse_statics(model, theta=forward.theta, phi=forward.phi, payload=0.25)
        first_inverse = time.perf_counter() - start
        t_inverse = best_of(lambda: inverse_statics(model, theta=forward.theta,
                                                    phi=forward.phi, payload=0.25))
        seed = ArmModel(default_arm(n), **{**SEED_PHYSICS, "contact": False})  # idle lengths kept
        t_single = best_of(lambda: single_pam_inverse(seed, forward.theta, [0] * n, 0.25))
        print(f"{n} section(s): forward statics {t_forward * 1e3:.2f} ms "
              f"(first call incl. CasADi build {first * 1e3:.1f} ms); inverse min-pressure "
              f"IPOPT {t_inverse * 1e3:.1f} ms (first {first_inverse * 1e3:.0f} ms); "
              f"single-PAM rule {t_single * 1e3:.2f} ms")
    for ossicles in (True, False):
        model = ArmModel(with_ossicles(default_arm(3), ossicles), **SEED_PHYSICS)
        start = time.perf_counter()
        ws = workspace(model, 0.25, n_steps=8, ossicles=ossicles)
        elapsed = time.perf_counter() - start
        print(f"workspace, 27 combinations x 3 sections x 8 pressure steps, 250 g, "
              f"{'ossicles' if ossicles else 'no ossicles'}: {elapsed:.2f} s, "
              f"{len(ws.planar)} equilibria, area {ws.area * 1e4:.1f} cm^2")


if __name__ == "__main__":
    main()
