"""Model-structure search: every bladder law of powers 1..5 that includes the linear term.

Seed Sec. 2.4, Fig. 2.10 and Table 2.4: the laws are fitted to the same data and ranked by
error and number of terms, so that a law with few terms and a low error can be chosen. The
geometry grid (stage 1 of pamarm.pam.identification) is shared by all sixteen laws.
"""

import math
import time

import pandas as pd

from ..errors import NoSolutionError, PamarmError
from .force_map import ForceMap
from .identification import (CONVERGED_STATUSES, Identification, _grid_stage, _polish, _problem,
                             _result, all_structures, structure_name)
from .parameters import PamParameters


def search_structures(data: ForceMap, structures=None, *, base: PamParameters | None = None,
                      fitted=None, thickness_term: bool | None = None) -> list:
    """Fit every force-balance structure (default: all 16 with the linear term, seed Fig. 2.10).

    Returns Identification results ranked by Delta (Seed Eq. 2.14), then number of terms;
    a structure whose fit did not converge keeps its IPOPT status and is ranked last.
    """
    structures = all_structures() if structures is None else [tuple(s) for s in structures]
    started = time.perf_counter()
    problem = _problem(data, "force_balance", base, fitted, thickness_term)
    best, n_grid = _grid_stage(problem, structures)
    grid_seconds = (time.perf_counter() - started) / len(structures)
    solver, low, high = problem.solver()
    results = []
    for powers in structures:
        _, z0, c0 = best[powers]
        if z0 is None:
            raise PamarmError(f"{data.source}: the force-balance model is undefined at every "
                              "candidate geometry (check rest length and diameters)")
        began = time.perf_counter()
        z, c, status = _polish(problem, solver, low, high, z0, c0, powers)
        seconds = grid_seconds + time.perf_counter() - began
        results.append(_result(problem, z, c, powers, status, seconds, n_grid))
    if not any(r.status in CONVERGED_STATUSES for r in results):
        raise NoSolutionError(f"{data.source}: no structure's fit converged (IPOPT "
                              f"{', '.join(sorted({r.status for r in results}))})")
    return rank(results)


def rank(results) -> list:
    """Order results by Delta, then by number of terms (fewer first); fits that did not
    converge come after every converged one, so the first result is always a converged fit."""
    return sorted(results, key=lambda r: (r.status not in CONVERGED_STATUSES,
                                          round(r.errors.delta_percent, 6), r.n_terms))


def search_table(results) -> pd.DataFrame:
    """One row per structure: terms, Delta, RMS and max error, Delta_FB, Delta_FC, Delta_IC."""
    rows = []
    for rank_index, result in enumerate(results, start=1):
        e, p = result.errors, result.parameters
        rows.append({"rank": rank_index, "structure": structure_name(result.model, result.powers),
                     "n_terms": result.n_terms, "delta_percent": e.delta_percent,
                     "rms_percent": e.rms_percent, "max_percent": e.max_percent,
                     "blocked_force_percent": e.blocked_force,
                     "free_contraction_percent": e.free_contraction,
                     "ic25_percent": e.intermediate.get(0.25),
                     "ic50_percent": e.intermediate.get(0.50),
                     "ic75_percent": e.intermediate.get(0.75),
                     "braid_angle_deg": math.degrees(p.braid_angle),
                     "bladder_thickness_m": p.bladder_thickness,
                     "deadband_pressure_Pa": p.deadband_pressure, "status": result.status})
    return pd.DataFrame(rows)


def best_with_fewest_terms(results, tolerance_percent: float = 0.05) -> Identification:
    """The structure with the fewest terms whose Delta is within tolerance of the best (Fig. 2.10)."""
    best = min(r.errors.delta_percent for r in results)
    close = [r for r in results if r.errors.delta_percent <= best + tolerance_percent]
    return min(close, key=lambda r: (r.n_terms, r.errors.delta_percent))
