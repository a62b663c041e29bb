"""Workspace of the arm: tip traces of every one-active-PAM-per-section motion (Seed Sec. 6.3.2).

Each of the 3**N combinations of one active PAM per section is ramped over pressure in the
seed's order (distal section first, then towards the base, Sec. 6.3), the equilibrium tip
positions form a cone-like set (Fig. 6.9); its projection on the plane perpendicular to
gravity is bounded with shapely's concave hull (Fig. 6.10) and the bounded areas of the arm
with and without ossicles are compared (Fig. 6.11).

`spread_targets` draws reachable tip targets over the workspace (equilibria of random
pressures), the target set of the reach benchmarks and of the co-simulated reach test.
"""

from dataclasses import dataclass, field
from itertools import product

import numpy as np
import shapely

from ..errors import (InputError, NoSolutionError, require_finite, require_integer,
                      require_nonnegative, require_number)
from .description import PAMS_PER_SECTION
from .statics import P_MAX_GAUGE, PressureRamp, dead_bands, forward_statics

SEED_SHRINK = 0.091
"""Shrink factor of Seed Sec. 6.3.2 (0 = convex hull), chosen there as the minimum-ratio one."""

SEED_WORKSPACE_LOADS = (0.0, 0.050, 0.110, 0.170, 0.250)
"""Tip loads (kg) of the seed's three-section tests (Sec. 6.3, Fig. 6.11)."""


def combinations(n_sections: int):
    """All 3**N tuples of one active PAM index (0, 1, 2) per section, proximal first."""
    if int(n_sections) != n_sections or n_sections < 1:
        raise InputError("n_sections", n_sections, "an integer >= 1")
    return list(product(range(PAMS_PER_SECTION), repeat=int(n_sections)))


def plane_basis(gravity):
    """Two orthonormal vectors spanning the plane perpendicular to gravity (projection plane)."""
    g = np.asarray(gravity, dtype=float).ravel()
    norm = np.linalg.norm(g)
    if g.shape != (3,) or not np.isfinite(norm) or norm == 0.0:
        raise InputError("gravity", gravity, "a finite, non-zero 3-vector")
    g = g / norm
    helper = np.array([1.0, 0.0, 0.0]) if abs(g[0]) < 0.9 else np.array([0.0, 1.0, 0.0])
    e1 = helper - g * (helper @ g)
    e1 /= np.linalg.norm(e1)
    e2 = np.cross(g, e1)
    return np.vstack([e1, e2])


def planar_projection(points, gravity):
    """Project 3D tip points (k, 3) on the plane perpendicular to gravity: (k, 2)."""
    return np.asarray(points, dtype=float).reshape(-1, 3) @ plane_basis(gravity).T


def bounded_region(points_2d, shrink: float = SEED_SHRINK):
    """Region bounding planar points: shapely concave hull, shrink 0 = convex hull (Seed Sec. 6.3.2).

    shrink follows the seed's convention (MATLAB boundary: 0 convex, 1 tightest); shapely's
    ratio runs the other way, so ratio = 1 - shrink. The two algorithms differ (alpha shape
    vs. edge-length concave hull), so the same number bounds a similar, not identical, region.
    """
    shrink = require_finite("shrink", shrink)
    if not 0.0 <= shrink <= 1.0:
        raise InputError("shrink", shrink, "a number in [0, 1]")
    points = np.asarray(points_2d, dtype=float).reshape(-1, 2)
    points = points[np.all(np.isfinite(points), axis=1)]
    if len(points) < 3:
        return shapely.Polygon()
    return shapely.concave_hull(shapely.MultiPoint(points), ratio=1.0 - shrink)


@dataclass
class Workspace:
    """Tip traces of all one-active-PAM combinations at one load, with the bounded planar area."""

    payload: float
    ossicles: bool
    traces: dict = field(repr=False)
    planar: np.ndarray = field(repr=False)
    region: object = field(repr=False)
    area: float = 0.0
    unconverged: int = 0

    @property
    def points(self):
        """All equilibrium tip positions (k, 3), every combination stacked."""
        return np.vstack([t for t in self.traces.values()])


def tip_trace(model, combination, payload=0.0, p_max=P_MAX_GAUGE, n_steps=8):
    """Tip positions while the active PAMs are ramped 0 -> p_max, distal section first (Seed Sec. 6.3).

    Returns (tip points (k, 3), number of steps whose equilibrium did not converge).
    """
    n = len(combination)
    ramp = PressureRamp(model, payload)
    pressures = np.zeros(PAMS_PER_SECTION * n)
    tips = [ramp.tip()]
    failures = 0
    for section in reversed(range(n)):
        index = PAMS_PER_SECTION * section + combination[section]
        for level in np.linspace(p_max / n_steps, p_max, n_steps):
            pressures[index] = level
            solution = ramp.advance(pressures)
            failures += 0 if solution.converged else 1
            tips.append(solution.tip)
    return np.array(tips), failures


def workspace(model, payload=0.0, *, p_max=P_MAX_GAUGE, n_steps=8, shrink=SEED_SHRINK,
              gravity=None, ossicles=True):
    """Sweep all 3**N one-active-PAM combinations and bound their planar projection (Seed Sec. 6.3.2)."""
    payload = require_nonnegative("payload", payload)
    p_max = require_finite("p_max", p_max)
    if not 0.0 < p_max <= P_MAX_GAUGE:
        raise InputError("p_max", p_max, f"a gauge pressure in (0, {P_MAX_GAUGE:g}] Pa")
    require_integer("n_steps", n_steps, 1)
    require_number("shrink", shrink, 0.0, 1.0)
    traces, failures = {}, 0
    for combination in combinations(model.description.n_sections):
        trace, failed = tip_trace(model, combination, payload, p_max, n_steps)
        traces[combination] = trace
        failures += failed
    points = np.vstack(list(traces.values()))
    planar = planar_projection(points, model.description.gravity if gravity is None else gravity)
    region = bounded_region(planar, shrink)
    return Workspace(payload=payload, ossicles=ossicles, traces=traces, planar=planar,
                     region=region, area=float(region.area), unconverged=failures)


TARGET_SEED = 15
"""The random seed of the spread target set (benchmarks/bench_optimize.py, bench_reach_cosim.py,
tests/test_reach_cosim.py)."""

TARGET_KINDS = {"near": (0.02, 0.1), "mid": (0.05, 0.25), "large": (0.2, 0.6),
                "far side": (0.1, 0.4), "boundary": (0.05, 0.25)}
"""Target kinds in turn and their gauge pressure range (fractions of the range from the PAM's
dead band to P_MAX_GAUGE)."""


def spread_targets(model, count: int, seed: int = TARGET_SEED, payload: float = 0.0) -> list:
    """`count` reachable tips (m) with their kind, [(kind, tip)], the TARGET_KINDS in turn:
    equilibria (forward statics, Seed Eqs. 5.21-5.22) of random gauge pressures on one or
    two PAMs per section, drawn as fractions of the range above each PAM's dead band; "far
    side": the proximal section bent against the distal ones; "boundary": a PAM at
    P_MAX_GAUGE (621 kPa). Pressure draws without an equilibrium are skipped, so the list
    depends on the model and the seed only."""
    require_integer("count", count, 0)
    rng = np.random.default_rng(seed)
    n = model.n_q
    floor = dead_bands(model)
    targets = []
    while len(targets) < count:
        kind = list(TARGET_KINDS)[len(targets) % len(TARGET_KINDS)]
        low, high = TARGET_KINDS[kind]
        pressures = np.zeros(n)
        first = int(rng.integers(PAMS_PER_SECTION))
        for i in range(n // PAMS_PER_SECTION):
            pams = rng.choice(PAMS_PER_SECTION, size=int(rng.integers(1, 3)), replace=False)
            if kind == "far side":
                pams = [first] if i == 0 else [(first + 1 + int(rng.integers(2))) % PAMS_PER_SECTION]
            chosen = PAMS_PER_SECTION * i + np.asarray(pams)
            fractions = rng.uniform(low, high, len(pams))
            pressures[chosen] = floor[chosen] + fractions * (P_MAX_GAUGE - floor[chosen])
        if kind == "boundary":
            pressures[int(np.argmax(pressures))] = P_MAX_GAUGE
        try:
            tip = forward_statics(model, pressures, payload).tip
        except NoSolutionError:
            continue
        targets.append((kind, np.asarray(tip, dtype=float)))
    return targets
