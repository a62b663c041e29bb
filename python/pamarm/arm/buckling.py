"""Buckling of PAMs that no ossicle structure braces (Seed Secs. 5.1-5.2).

The seed adds ossicles because "the unpressurized PAMs are likely to buckle" (Sec. 5.2):
a thin latex tube between two plates carries almost no compression. In a section without
ossicles a PAM's compressive force is therefore capped at its Euler load; with ossicles
the spokes brace the PAMs and the force law applies unchanged.
"""

import casadi as ca
import numpy as np

from ..numeric import is_symbolic


def buckling_load(p) -> float:
    """Euler load (N) of the unpressurized PAM as a clamped-clamped tube.

    F_cr = 4 pi^2 E I / L0^2 with E the bladder's linear modulus at zero pressure (E_1I,
    Seed Eq. 2.12) and I = pi (R0^4 - (R0 - t0)^4) / 4; the braid adds no bending stiffness.
    """
    outer, inner = p.outer_radius, p.outer_radius - p.bladder_thickness
    second_moment = 0.25 * np.pi * (outer ** 4 - inner ** 4)
    load = 4.0 * np.pi ** 2 * p.stress_intercepts[0] * second_moment / p.rest_length ** 2
    return load if is_symbolic(load) else float(load)


def unbraced_tension(tension, critical_load: float):
    """Tension of an unbraced PAM: unchanged when pulling, capped smoothly at -F_cr when pushing.

    F for F >= 0, F_cr tanh(F / F_cr) for F < 0: value, slope and curvature agree at F = 0
    (C2), so the generalized force stays smooth for Newton and tight integrators.
    """
    if isinstance(tension, (ca.SX, ca.MX, ca.DM)):
        return ca.if_else(tension >= 0.0, tension, critical_load * ca.tanh(tension / critical_load))
    tension = np.asarray(tension, dtype=float)
    return np.where(tension >= 0.0, tension, critical_load * np.tanh(tension / critical_load))
