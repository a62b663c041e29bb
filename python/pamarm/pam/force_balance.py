"""Force-balance PAM model with a polynomial bladder law (Seed Eqs. 2.3-2.12, 3.2, 5.1).

F = P' (3 L^2 - B^2) / (4 pi N^2)                      Gaylord term
  + P' (V_B / L - t L^2 / (2 pi R N^2))                non-constant thickness (Eq. 2.4 only)
  + sigma_z V_B / L - sigma_c t L^2 / (2 pi R N^2)     bladder stresses

with sigma = sum_i (E_iI + E_iS P) eps^i (Eq. 2.12) for the axial and circumferential
strains (Eqs. 2.10, 2.11). The seed's Ch. 3 and Ch. 5 form (Eqs. 3.2, 5.1) drops the
thickness term (DESIGN slip 8); `PamParameters.thickness_term` chooses.
"""

import numpy as np

from ..numeric import smooth_ramp, tan
from .geometry import bladder_thickness, bladder_volume, braid_length, braid_turns, radius
from .parameters import N_POWERS, PamParameters

DEADBAND_WIDTH = 1.0e3
"""Pa: width of the smooth transition of P' at the dead band (far below test pressures)."""


def corrected_pressure(P, P_DB, width=DEADBAND_WIDTH):
    """Corrected pressure P' = P - P_DB above the dead band, 0 below (Seed Eq. 2.3).

    Below P_DB the PAM gives no force (seed Sec. 2.2.1), so P' = max(P - P_DB, 0), its
    corner replaced on [P_DB, P_DB + width] by pamarm.numeric.smooth_ramp (C2, monotone,
    never above P - P_DB, exactly 0 below P_DB and exactly P - P_DB above P_DB + width):
    IPOPT and FMU directional derivatives see no kink.
    """
    return smooth_ramp(P - P_DB, width)


def axial_strain(p: PamParameters, L):
    """Axial strain eps_z = L / L0 - 1 (Seed Eqs. 2.10, 3.4)."""
    return L / p.rest_length - 1.0


def circumferential_strain(p: PamParameters, L):
    """Circumferential strain of the bladder mid-surface (R - t/2)/(R0 - t0/2) - 1 (Seed Eq. 2.11)."""
    R, t = radius(p, L), bladder_thickness(p, L)
    return (R - 0.5 * t) / (p.outer_radius - 0.5 * p.bladder_thickness) - 1.0


def bladder_stress(p: PamParameters, strain, P):
    """Bladder stress sigma = sum_i (E_iI + E_iS P) eps^i over the powers present (Seed Eq. 2.12)."""
    stress = 0.0 * strain
    for i in range(N_POWERS):
        if i + 1 in p.stress_powers:
            stress = stress + (p.stress_intercepts[i] + p.stress_slopes[i] * P) * strain ** (i + 1)
    return stress


def force_balance_force(p: PamParameters, L, P, deadband_width=DEADBAND_WIDTH):
    """PAM tension at length L and gauge pressure P (Seed Eq. 2.4, or Eq. 3.2/5.1 without the
    thickness term). The stress law takes the gauge pressure P, the pressure terms P'.
    """
    B, N = braid_length(p), braid_turns(p)
    R, t, VB = radius(p, L), bladder_thickness(p, L), bladder_volume(p)
    P_corr = corrected_pressure(P, p.deadband_pressure, deadband_width)
    hoop_lever = t * L * L / (2.0 * np.pi * R * N * N)
    sigma_z = bladder_stress(p, axial_strain(p, L), P)
    sigma_c = bladder_stress(p, circumferential_strain(p, L), P)
    force = P_corr * (3.0 * L * L - B * B) / (4.0 * np.pi * N * N)
    if p.thickness_term:
        force = force + P_corr * (VB / L - hoop_lever)
    return force + sigma_z * VB / L - sigma_c * hoop_lever


def blocked_force_closed_form(p: PamParameters, P, deadband_width=DEADBAND_WIDTH):
    """Blocked force at L0, where both strains vanish (Seed Eq. 2.8; Gaylord's Eq. 3.1 if the
    thickness term is off): P' [pi R0^2 (2 tan^2 - 1) + pi (2 R0 t0 - t0^2) - 2 pi t0 R0 tan^2].
    """
    R0, t0 = p.outer_radius, p.bladder_thickness
    tan2 = tan(p.braid_angle) ** 2
    P_corr = corrected_pressure(P, p.deadband_pressure, deadband_width)
    area = np.pi * R0 * R0 * (2.0 * tan2 - 1.0)
    if p.thickness_term:
        area = area + np.pi * (2.0 * R0 * t0 - t0 * t0) - 2.0 * np.pi * t0 * R0 * tan2
    return P_corr * area
