"""The PAM as an actuator: the seed's force laws over every length, slack where a braid
cannot carry load.

The laws of pamarm.pam.models (Seed Eqs. 1.1, 2.4/3.2, 4.26) describe a braid over a
bladder between the two lengths where the bore closes (pamarm.pam.geometry.bore_limits);
outside them the radius or the bore is imaginary and the law returns NaN. A solver's
iterate (a Newton step, an integrator's stage, an NLP's line search) can go there, so the
actuator force is defined for every length:

* Range. The law is evaluated at the clamped length L_c (clamped_length: a monotone C2
  clamp, pamarm.numeric.smooth_hinge), which equals L on [a + w_a, b] and stays inside the
  bore limits; a + w_a and b sit RANGE_MARGIN + RANGE_BLEND of the way from each bore limit
  towards L0, w_a and w_b are RANGE_BLEND of that distance. Past the clamp a linear stop
  k_stop (L - L_c) takes over, k_stop = 6 P_stop L0 / (4 pi N^2) the slope of the Gaylord
  term (Seed Eq. 1.1) at L0 and P_stop = STOP_PRESSURE. It is a numerical continuation, not
  physics: the braid's range ends where the bore closes. Inside [a + w_a, b] the force is
  the law's, bit for bit; the force is C2 in L everywhere.
* Slack. A braid can only pull along its fibres: a contractile PAM cannot push and an
  extensile PAM cannot pull (seed Sec. 2.2.1: past free contraction "the PAM no longer
  generates any force"). The law extrapolates past free contraction (negative tension of
  a contractile PAM, the "rubber column" of docs/arm_statics.md); the actuator force is
  s r(s F, SLACK_WIDTH) with s = +1 contractile, -1 extensile: exactly the law's force
  above SLACK_WIDTH, exactly 0 past free contraction, C2 between, and zero at the same
  free length as the law.

* Gas volume. The seed's internal volume V_int(L) = pi L R^2 - V_B (Seed Eq. 3.10) is
  positive only between the bore limits and NaN past the braid length (R = sqrt(B^2 - L^2)
  / (2 pi N)). actuator_volume takes it at the same clamped length and continues it past
  the clamp, V = V_int(L_c) / (1 + k_a e_a + k_b e_b) with e_b = smooth_hinge(L - b, w_b),
  e_a = smooth_hinge(a + w_a - L, w_a) the lengths past the law's range and k = |V_int'| /
  V_int the volume's relative slope at the range's ends: exactly V_int on [a + w_a, b],
  positive, C2 and falling away from the range at every length (like 1 / e far from it:
  an exponential would underflow to 0 for the small PAMs a few rest lengths out), so that
  a chamber compressed past its bore keeps p V^n finite (its pressure rises steeply) and
  no solver iterate meets NaN. Like the stop, a numerical continuation, not physics.

pamarm.pam.models.force stays the seed's law (metrics, identification and the reports find
free contraction as its zero); the arm (pamarm.arm.dynamics), the PAM FMU and the Modelica
PAM models (modelica/PAMArm/PAM) use actuator_force; the chambers (pamarm.pneumatics.chamber),
the arm FMU's and the PAM FMU's volume outputs use actuator_volume; metrics keep
pamarm.pam.geometry.internal_volume. Parameters may be CasADi symbols.
"""

import casadi as ca
import numpy as np

from ..numeric import fabs, smooth_hinge, smooth_ramp, where
from .geometry import bore_limits, braid_length, braid_turns, internal_volume
from .models import check_model, force_law
from .parameters import NEUTRAL_BRAID_ANGLE, PamParameters

RANGE_MARGIN = 0.05
"""Fraction of the distance from each bore limit to L0 left between the clamp and the limit."""

RANGE_BLEND = 0.05
"""Fraction of that distance over which the clamp blends from L to its plateau."""

STOP_PRESSURE = 1.0e6
"""Pa: the pressure whose Gaylord slope at L0 is the stiffness of the stop past the range."""

SLACK_WIDTH = 1.0
"""N: the force over which a slack PAM's force blends into the law's (C2)."""


def law_range(p: PamParameters) -> tuple:
    """(a, w_a, b, w_b): the law is used unchanged on [a + w_a, b] (module docstring)."""
    L_min, L_max = bore_limits(p)
    L0 = p.rest_length
    low, high = L0 - L_min, L_max - L0
    w_a, w_b = RANGE_BLEND * low, RANGE_BLEND * high
    return L_min + RANGE_MARGIN * low, w_a, L_max - RANGE_MARGIN * high - w_b, w_b


def clamped_length(p: PamParameters, L):
    """L_c = L + h(a + w_a - L, w_a) - h(L - b, w_b), h = pamarm.numeric.smooth_hinge:
    exactly L on [a + w_a, b], a + w_a / 2 below a, b + w_b / 2 above b + w_b, monotone, C2."""
    a, w_a, b, w_b = law_range(p)
    return L + smooth_hinge(a + w_a - L, w_a) - smooth_hinge(L - b, w_b)


def stop_stiffness(p: PamParameters):
    """k_stop = 6 P_stop L0 / (4 pi N^2) (N/m): the Gaylord slope dF/dL at L0 (Seed Eq. 1.1)."""
    N = braid_turns(p)
    return 6.0 * STOP_PRESSURE * p.rest_length / (4.0 * np.pi * N * N)


def extended_force(p: PamParameters, L, P_gauge, model: str = "force_balance"):
    """The law's tension at the clamped length plus the linear stop: defined for every L."""
    L_c = clamped_length(p, L)
    return force_law(p, L_c, P_gauge, model) + stop_stiffness(p) * (L - L_c)


def kind_sign(p: PamParameters):
    """+1 for a contractile braid (above 35.26 deg), -1 for an extensile one."""
    return where(p.braid_angle > NEUTRAL_BRAID_ANGLE, 1.0, -1.0)


def slack(p: PamParameters, tension):
    """s r(s F, SLACK_WIDTH): the force a braid can carry (module docstring)."""
    s = kind_sign(p)
    return s * smooth_ramp(s * tension, SLACK_WIDTH)


def actuator_force(p: PamParameters, L, P_gauge, model: str = "force_balance"):
    """PAM tension (N) at any length L (m) and gauge pressure P_gauge (Pa): the seed's law
    over its range, continued past it, slack past free contraction (module docstring)."""
    return slack(p, extended_force(p, L, P_gauge, check_model(model)))


def actuator_force_function(p: PamParameters, model: str = "force_balance") -> ca.Function:
    """CasADi Function F(L, P_gauge) -> actuator tension for the PAM p."""
    L, P = ca.SX.sym("L"), ca.SX.sym("P_gauge")
    return ca.Function(f"pam_actuator_force_{model}", [L, P],
                       [actuator_force(p, L, P, model)], ["L", "P_gauge"], ["F"])


def internal_volume_slope(p: PamParameters, L):
    """dV_int/dL = (B^2 - 3 L^2) / (4 pi N^2) (m^2), the derivative of Seed Eq. 3.10."""
    B, N = braid_length(p), braid_turns(p)
    return (B * B - 3.0 * L * L) / (4.0 * np.pi * N * N)


def actuator_volume(p: PamParameters, L):
    """Gas volume (m^3) inside the PAM at any length L (m): the seed's V_int (Seed Eq. 3.10)
    inside the law's range, continued positive, C2 and falling outside it (module
    docstring)."""
    a, w_a, b, w_b = law_range(p)
    e_a, e_b = smooth_hinge(a + w_a - L, w_a), smooth_hinge(L - b, w_b)
    k_a = fabs(internal_volume_slope(p, a + w_a)) / internal_volume(p, a + w_a)
    k_b = fabs(internal_volume_slope(p, b)) / internal_volume(p, b)
    return internal_volume(p, L + e_a - e_b) / (1.0 + k_a * e_a + k_b * e_b)
