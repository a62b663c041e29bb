"""Time one full identification on the Festo DMSP-20-300 data and the model-structure search.

Prints seconds (best of a few runs) and the fit errors, for docs/pam_identification.md.
Force evaluations per second are in bench_pam_models.py.
"""

import time

from pamarm.pam.force_map import festo_force_map_path, read_force_map
from pamarm.pam.identification import identify
from pamarm.pam.structure_search import search_structures

FESTO = festo_force_map_path()


def best_time(fn, repeats):
    times, result = [], None
    for _ in range(repeats):
        started = time.perf_counter()
        result = fn()
        times.append(time.perf_counter() - started)
    return min(times), result


def main():
    data = read_force_map(FESTO)
    for model, powers in (("force_balance", (1, 3)), ("force_balance", (1, 4)),
                          ("mooney_rivlin", ())):
        seconds, result = best_time(lambda: identify(data, model, powers or (1,)), 3)
        e = result.errors
        print(f"identification {model} {powers or ''}: {seconds:.2f} s "
              f"(grid {result.grid_points} geometries + IPOPT {result.status}); "
              f"RMS {e.rms_percent:.2f} %, max {e.max_percent:.2f} %")
    for thickness_term in (False, True):
        seconds, results = best_time(lambda: search_structures(data, thickness_term=thickness_term), 1)
        best = results[0]
        print(f"structure search (16 laws, thickness term {thickness_term}): {seconds:.2f} s; "
              f"best {'&'.join(f'E{i}' for i in best.powers)} RMS {best.errors.rms_percent:.2f} %")


if __name__ == "__main__":
    main()
