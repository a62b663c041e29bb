"""Braid and bladder geometry of a PAM as a function of its length (seed Ch. 2-4).

The braid is inextensible: its fibre length B and number of turns N are fixed by the
rest state, and the outer radius R(L) follows from L^2 + (2 pi N R)^2 = B^2. The bladder
is incompressible: its volume V_B is fixed, which gives the thickness t(L). All
functions accept floats, numpy arrays or CasADi SX/MX for the length L.
"""

import numpy as np

from ..numeric import acos, asin, cos, sin, sqrt
from .parameters import PamParameters


def braid_length(p: PamParameters):
    """Braid fibre length B = L0 / sin(theta0) (Seed Eqs. 2.6, 3.6)."""
    return p.rest_length / sin(p.braid_angle)


def braid_turns(p: PamParameters):
    """Turns of one braid fibre N = B cos(theta0) / (2 pi R0) (Seed Eqs. 2.6, 3.7)."""
    return braid_length(p) * cos(p.braid_angle) / (2.0 * np.pi * p.outer_radius)


def radius(p: PamParameters, L):
    """Outer radius R(L) = sqrt(B^2 - L^2) / (2 pi N) (Seed Eqs. 3.8, 4.25)."""
    B = braid_length(p)
    return sqrt(B * B - L * L) / (2.0 * np.pi * braid_turns(p))


def braid_angle(p: PamParameters, L):
    """Current braid angle theta(L) with sin(theta) = L / B (Seed Eq. 2.6)."""
    return asin(L / braid_length(p))


def bladder_volume(p: PamParameters):
    """Bladder volume V_B = pi L0 (R0^2 - (R0 - t0)^2), constant (Seed Eq. 2.7)."""
    R0, t0 = p.outer_radius, p.bladder_thickness
    return np.pi * p.rest_length * (2.0 * R0 * t0 - t0 * t0)


def bladder_thickness(p: PamParameters, L):
    """Bladder thickness by incompressibility t = R - sqrt(R^2 - V_B/(pi L)) (Seed Eq. 3.9)."""
    R = radius(p, L)
    return R - sqrt(R * R - bladder_volume(p) / (np.pi * L))


def inner_radius(p: PamParameters, L):
    """Bladder inner radius r = R - t = sqrt(R^2 - V_B/(pi L)) (Seed Eq. 4.25, text below)."""
    R = radius(p, L)
    return sqrt(R * R - bladder_volume(p) / (np.pi * L))


def internal_volume(p: PamParameters, L):
    """Gas volume inside the bladder V_int = pi L (R - t)^2 = pi L R^2 - V_B (Seed Eq. 3.10)."""
    R = radius(p, L)
    return np.pi * L * R * R - bladder_volume(p)


def volume_ratio(t, R):
    """Bladder-to-PAM volume ratio V_B/V = (t/R)(2 - t/R) (Seed Eq. 2.1)."""
    ratio = t / R
    return ratio * (2.0 - ratio)


def bore_limits(p: PamParameters) -> tuple:
    """Lengths (L_min, L_max) where the bladder fills the braid and the bore closes.

    V_int(L) = (L B^2 - L^3) / (4 pi N^2) - V_B (Seed Eq. 3.10) vanishes at the roots of
    L^3 - B^2 L + 4 pi N^2 V_B = 0; the model is defined between its two positive roots.
    They are taken in closed (trigonometric) form, so that the limits are expressions of the
    parameters for CasADi symbols too (the PAM FMU's tunable parameters, pamarm.pam.actuator):
    L_k = 2 (B / sqrt 3) cos(phi / 3 - 2 pi k / 3), cos(phi) = -3 sqrt(3) 4 pi N^2 V_B / (2 B^3),
    with k = 0 the largest root (L_max < B) and k = 1 the small positive one (L_min).
    """
    B, N, VB = braid_length(p), braid_turns(p), bladder_volume(p)
    phi = acos(-1.5 * np.sqrt(3.0) * 4.0 * np.pi * N * N * VB / (B * B * B))
    scale = 2.0 * B / np.sqrt(3.0)
    return (scale * cos(phi / 3.0 - 2.0 * np.pi / 3.0), scale * cos(phi / 3.0))


def length_limits(p: PamParameters) -> tuple:
    """bore_limits(p) as floats (L_min, L_max) for numeric parameters."""
    L_min, L_max = bore_limits(p)
    return float(L_min), float(L_max)
