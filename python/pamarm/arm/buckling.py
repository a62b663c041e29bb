"""Unpressurized PAMs that no ossicle structure braces: the bladder tube as a buckling
column (Seed Secs. 5.1-5.2).

A braided PAM cannot push (pamarm.pam.actuator: its braid goes slack past free
contraction); what a compressed PAM still carries is its latex tube, a thin column between
two end fittings. The seed adds ossicles because "the unpressurized PAMs are likely to
buckle" (Sec. 5.2). In a section without ossicles each PAM's compression delta = -q (its
length change, shortened) is resisted by the tube's force-compression law

    F(delta) = F_cr tanh(k delta / F_cr) + k_post delta

k = E A / L0 the tube's axial stiffness before buckling (E = E_1I of the bladder law,
Seed Eq. 2.12, A = pi (R0^2 - (R0 - t0)^2)), F_cr = 4 pi^2 E I / L0^2 the Euler load of a
clamped-clamped tube (I = pi (R0^4 - (R0 - t0)^4) / 4: the bending stiffness of the tube,
the braid adds none), and k_post = F_cr / (2 L0) the initial post-buckling slope of the
elastica (P / P_cr = 1 + Delta / (2 L), Koiter's first-order result for a clamped or
pinned column). Force and stiffness are continuous through the buckling point (a smooth
knee near delta = F_cr / k), the force is zero at zero compression and rises
monotonically. Its potential U = (F_cr^2 / k) ln cosh(k delta / F_cr) + k_post delta^2 / 2
is taken at delta = smooth_hinge(-q, COLUMN_ONSET), so that the stiffness also starts
smoothly at zero compression (the tension side belongs to the braid's law). No parameter
is fitted: all come from the PAM's preset.
"""

import numpy as np

from ..numeric import exp, is_symbolic, log1p, smooth_hinge, tanh

COLUMN_ONSET = 1.0e-4
"""m: the compression over which the tube's stiffness starts (pamarm.numeric.smooth_hinge)."""


def _tube(p):
    """(area, second moment) of the bladder tube at rest, outer radius R0, wall t0."""
    outer, inner = p.outer_radius, p.outer_radius - p.bladder_thickness
    return np.pi * (outer ** 2 - inner ** 2), 0.25 * np.pi * (outer ** 4 - inner ** 4)


def buckling_load(p) -> float:
    """Euler load F_cr = 4 pi^2 E I / L0^2 (N) of the unpressurized tube, clamped-clamped."""
    _, second_moment = _tube(p)
    load = 4.0 * np.pi ** 2 * p.stress_intercepts[0] * second_moment / p.rest_length ** 2
    return load if is_symbolic(load) else float(load)


def column_constants(p, confinement=1.0, post_slope=None) -> tuple:
    """(F_cr, k, k_post): buckling load (N, confinement times Euler's), axial and
    post-buckling stiffness (N/m; the elastica's F_cr / (2 L0) unless post_slope is given,
    as the study of benchmarks/bench_bare_sections.py does)."""
    area, _ = _tube(p)
    critical = confinement * buckling_load(p)
    post = critical / (2.0 * p.rest_length) if post_slope is None else post_slope
    return critical, p.stress_intercepts[0] * area / p.rest_length, post


def column_force(p, compression, confinement=1.0, post_slope=None):
    """Compressive force (N, positive pushes) of the tube at a compression delta >= 0 (m)."""
    critical, axial, post = column_constants(p, confinement, post_slope)
    return critical * tanh(axial * compression / critical) + post * compression


def _log_cosh(x):
    """ln cosh x = x + ln(1 + exp(-2x)) - ln 2 for x >= 0 (no overflow)."""
    return x + log1p(exp(-2.0 * x)) - np.log(2.0)


def column_potential(p, q, confinement=1.0, post_slope=None):
    """Energy (J) of the tube of a PAM whose length changed by q (compressed for q < 0)."""
    critical, axial, post = column_constants(p, confinement, post_slope)
    delta = smooth_hinge(-q, COLUMN_ONSET)
    return critical * critical / axial * _log_cosh(axial * delta / critical) \
        + 0.5 * post * delta * delta
