"""Performance metrics of a PAM (seed Ch. 2-3): blocked force, free stroke, cycle work,
volume, efficiency, work density, work under a load, dead band and hysteresis from data.

Stroke metrics follow the PAM's kind: a contractile PAM shortens from L0 (tension > 0),
an extensile one lengthens (force < 0); strokes, works and loads are reported as positive
magnitudes, as the seed plots them (Sec. 3.4.1).
"""

import numpy as np
from scipy.optimize import brentq

from ..errors import InputError, NoSolutionError, require_finite, require_nonnegative
from ..units import P_ATM
from .geometry import braid_length, internal_volume, length_limits
from .models import check_model, force
from .parameters import PamParameters

SCAN_POINTS = 400
"""Samples along the admissible stroke used to bracket the zero of the force."""

WORK_NODES = 32
"""Gauss-Legendre nodes for the work integral over the stroke (the force is smooth)."""


def _direction(p: PamParameters) -> float:
    """+1 if the PAM shortens when pressurized (contractile), -1 if it lengthens."""
    return 1.0 if p.kind == "contractile" else -1.0


def _stroke_end(p: PamParameters) -> float:
    """Length at which the bore closes in the working direction (the model's limit)."""
    L_min, L_max = length_limits(p)
    limit = L_min if p.kind == "contractile" else L_max
    return limit + 1e-6 * (p.rest_length - limit)


def blocked_force(p: PamParameters, P, model: str = "force_balance") -> float:
    """Force at the rest length L0 (seed Sec. 2.2.1; Seed Eqs. 2.8, 3.1 for the closed forms)."""
    return float(force(p, p.rest_length, require_finite("pressure", P), model))


def length_at_force(p: PamParameters, P, target, model: str = "force_balance") -> float:
    """Length on the working stroke where the force magnitude falls to `target` >= 0 N.

    Scans from L0 toward the bore-closing length, brackets the first crossing and refines
    it with Brent's method. Returns L0 when the blocked force does not exceed the target
    (below the dead band, or a load the PAM cannot lift); raises NoSolutionError when the
    force never falls to the target before the bladder fills the braid.
    """
    P = require_finite("pressure", P)
    target = require_nonnegative("load", target)
    check_model(model)
    sign = _direction(p)
    L0 = p.rest_length

    def excess(L):
        return sign * force(p, L, P, model) - target

    if excess(L0) <= 0.0:
        return L0
    lengths = np.linspace(L0, _stroke_end(p), SCAN_POINTS)
    values = excess(lengths)
    crossing = np.flatnonzero(values <= 0.0)
    if crossing.size == 0:
        raise NoSolutionError(
            f"{p.name}: no {'free contraction' if sign > 0 else 'free extension'} at "
            f"P={P:.6g} Pa ({model}): the force stays above {target:.6g} N down to the "
            f"bore-closing length {lengths[-1]:.6g} m")
    k = crossing[0]
    return float(brentq(excess, lengths[k - 1], lengths[k], xtol=1e-14 * L0, rtol=1e-13))


def free_length(p: PamParameters, P, model: str = "force_balance") -> float:
    """Length at zero force, the end of the free stroke (seed Sec. 2.2.1)."""
    return length_at_force(p, P, 0.0, model)


def free_stroke(p: PamParameters, P, model: str = "force_balance") -> float:
    """Free stroke |L_free - L0| / L0 for either kind (seed Figs. 3.17, 2.8)."""
    return abs(free_length(p, P, model) - p.rest_length) / p.rest_length


def free_contraction(p: PamParameters, P, model: str = "force_balance") -> float:
    """Free contraction (L0 - L_free) / L0 of a contractile PAM (seed Sec. 2.2.1, Fig. 2.8)."""
    if p.kind != "contractile":
        raise InputError("kind", p.kind, "a contractile PAM (use free_extension)")
    return free_stroke(p, P, model)


def free_extension(p: PamParameters, P, model: str = "force_balance") -> float:
    """Free extension (L_free - L0) / L0 of an extensile PAM (seed Sec. 3.2)."""
    if p.kind != "extensile":
        raise InputError("kind", p.kind, "an extensile PAM (use free_contraction)")
    return free_stroke(p, P, model)


def _work_between(p: PamParameters, P, L_end, model, nodes=WORK_NODES) -> float:
    """Work done by the PAM moving from L0 to L_end at constant pressure, -int F dL."""
    x, w = np.polynomial.legendre.leggauss(nodes)
    L0 = p.rest_length
    L = L0 + 0.5 * (L_end - L0) * (x + 1.0)
    return float(-0.5 * (L_end - L0) * np.dot(w, force(p, L, P, model)))


def cycle_work(p: PamParameters, P, model: str = "force_balance") -> float:
    """Isobaric actuation cycle work W_out: area under the force-stroke curve from blocked
    force to free stroke at constant pressure (seed Sec. 3.4.1, Fig. 3.9)."""
    return _work_between(p, P, free_length(p, P, model), model)


def _max_volume_between(p: PamParameters, L_a, L_b) -> float:
    """Largest V_int on [L_a, L_b]; V_int = pi L R^2 - V_B peaks at sin(theta) = 1/sqrt(3)."""
    low, high = min(L_a, L_b), max(L_a, L_b)
    peak = float(braid_length(p)) / np.sqrt(3.0)
    return float(internal_volume(p, min(max(peak, low), high)))


def max_internal_volume(p: PamParameters, P, model: str = "force_balance") -> float:
    """Largest internal volume over the isobaric cycle (seed Eq. 3.10, Figs. 3.10, 3.19)."""
    return _max_volume_between(p, p.rest_length, free_length(p, P, model))


def cycle_efficiency(p: PamParameters, P, model: str = "force_balance", p_atm: float = P_ATM) -> float:
    """eta_c = W_out / (dV P0 + V0 dP + dV dP) (Seed Eq. 3.11): V0 = V_int(L0), dV the volume
    change over the free stroke, P0 the atmosphere, dP the gauge test pressure."""
    P = require_finite("pressure", P)
    L_free = free_length(p, P, model)
    V0 = float(internal_volume(p, p.rest_length))
    dV = float(internal_volume(p, L_free)) - V0
    supplied = dV * p_atm + V0 * P + dV * P
    if supplied <= 0.0:
        return 0.0
    return _work_between(p, P, L_free, model) / supplied


def work_density(p: PamParameters, P, model: str = "force_balance") -> float:
    """Cycle work per maximum internal volume, J/m^3 (seed Sec. 3.4.1, Fig. 3.12)."""
    L_free = free_length(p, P, model)
    return _work_between(p, P, L_free, model) / _max_volume_between(p, p.rest_length, L_free)


def load_stroke(p: PamParameters, P, load, model: str = "force_balance") -> float:
    """Displacement (m, >= 0) of a PAM lifting a static load (N, >= 0) from L0 at pressure P
    (seed Fig. 3.14); 0 if the load exceeds the blocked force."""
    return abs(length_at_force(p, P, load, model) - p.rest_length)


def load_work(p: PamParameters, P, load, model: str = "force_balance") -> float:
    """Work (J) done on a static load: load times its displacement (seed Fig. 3.13)."""
    return float(load) * load_stroke(p, P, load, model)


def load_work_density(p: PamParameters, P, load, model: str = "force_balance") -> float:
    """Work on a static load per maximum internal volume of that stroke (seed Fig. 3.15)."""
    L_end = length_at_force(p, P, load, model)
    return float(load) * abs(L_end - p.rest_length) / _max_volume_between(p, p.rest_length, L_end)


SUMMARY_UNITS = {"pressure": "Pa", "blocked_force": "N", "free_length": "m", "free_stroke": "1",
                 "cycle_work": "J", "max_internal_volume": "m3", "cycle_efficiency": "1",
                 "work_density": "J/m3"}
"""SI unit of every number summary() returns (gauge pressure; strokes and efficiency as fractions)."""


def summary(p: PamParameters, P, model: str = "force_balance") -> dict:
    """The isobaric metrics of seed Sec. 3.4 at one gauge pressure, in SI, as a dict."""
    P = require_finite("pressure", P)
    L_free = free_length(p, P, model)
    work = _work_between(p, P, L_free, model)
    V_max = _max_volume_between(p, p.rest_length, L_free)
    return {
        "preset": p.name, "kind": p.kind, "model": model, "pressure": P,
        "blocked_force": blocked_force(p, P, model),
        "free_length": L_free,
        "free_stroke": abs(L_free - p.rest_length) / p.rest_length,
        "cycle_work": work,
        "max_internal_volume": V_max,
        "cycle_efficiency": cycle_efficiency(p, P, model),
        "work_density": work / V_max,
    }


def deadband_pressure(pressures, blocked_forces, min_force_fraction: float = 0.05,
                      clip: bool = True) -> float:
    """Dead-band pressure from measured blocked forces: fit F_B = k (P - P_DB) and extrapolate
    to zero force (Seed Eqs. 2.3, 2.8: the blocked force is linear in P').

    Points with a force below min_force_fraction of the largest are left out (below the
    dead band the PAM gives no force, which would bend the line). Negative results are
    set to 0 when clip is true, as the seed does in Fig. 2.9.
    """
    P = np.asarray(pressures, dtype=float)
    F = np.asarray(blocked_forces, dtype=float)
    if P.shape != F.shape or P.ndim != 1:
        raise InputError("blocked_forces", F.shape, f"one force per pressure ({P.shape})")
    if not (np.all(np.isfinite(P)) and np.all(np.isfinite(F))):
        raise InputError("pressures", "non-finite", "finite pressures and forces")
    used = np.abs(F) >= min_force_fraction * np.max(np.abs(F))
    if np.unique(P[used]).size < 2:
        raise InputError("pressures", P.tolist(), "at least two distinct pressures with force")
    slope, intercept = np.polyfit(P[used], F[used], 1)
    if slope == 0.0:
        raise NoSolutionError("blocked force does not change with pressure: no dead band")
    value = -intercept / slope
    return max(value, 0.0) if clip else float(value)


def _area(x, F) -> float:
    """Area under a curve F(x), ordered by x (trapezoidal rule)."""
    x, F = np.asarray(x, dtype=float), np.asarray(F, dtype=float)
    if x.shape != F.shape or x.ndim != 1 or x.size < 2:
        raise InputError("curve", x.shape, "matching 1-D arrays of at least two points")
    order = np.argsort(x)
    return float(np.trapezoid(F[order], x[order]))


def hysteresis(contracting_x, contracting_F, extending_x, extending_F) -> float:
    """Hysteresis eta = (H_load - H_unload) / H_load (Seed Eq. 2.2).

    H_load is the area under the contraction curve (loading: pressurized PAM shortening
    from blocked force to free contraction), H_unload the area under the extension curve.
    The force on extension lies above, so eta < 0, as in the seed's Table 2.3.
    """
    H_load = _area(contracting_x, contracting_F)
    if H_load == 0.0:
        raise InputError("contracting_F", "zero area", "a contraction curve with force")
    return (H_load - _area(extending_x, extending_F)) / H_load
