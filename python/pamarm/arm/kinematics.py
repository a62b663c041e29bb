"""Constant-curvature kinematics of the PAM arm, smooth through the straight pose.

Each bending section is described by its length change dh and its bending vector
b = theta (cos phi, sin phi), which are *linear* in the three PAM length changes
(Seed Eqs. 5.7-5.9, 6.3-6.6 with the factor 2 of Eq. 6.4). Every pose quantity is then
written through entire functions of theta^2 = bx^2 + by^2 (exact trigonometry away from
0, a Taylor series near 0; Seed Eqs. 5.15-5.16 with the signs corrected, DESIGN slip 2),
so positions, rotations and their derivatives of any order exist at theta = 0.

Functions work on floats, numpy arrays and CasADi SX/MX alike.
"""

import math
from math import factorial
from typing import NamedTuple

import casadi as ca
import numpy as np

from ..numeric import cos, is_symbolic, matmul, sin, sqrt, where
from .description import PAMS_PER_SECTION

_SERIES_BELOW = 1e-2
"""theta^2 below which the Taylor series replaces the exact expression (theta < 0.1)."""

_SERIES_TERMS = 6
"""Terms of the series; the truncation error at theta^2 = 1e-2 is below 1e-20."""

_SAFE_ARGUMENT = 1.0
"""theta^2 fed to the exact branch where the series is used, so it never sees 0/0."""


def cc_series(x, m: int):
    """f_m(x) = sum_n (-x)^n / (2n + m)!, x = theta^2, smooth for all x >= 0.

    f_0 = cos(theta), f_1 = sin(theta)/theta, f_2 = (1 - cos theta)/theta^2,
    f_3 = (theta - sin theta)/theta^3: the shape functions of Seed Eqs. 5.13-5.17,
    6.10-6.14 (the series of Eqs. 5.15/6.13 with corrected signs, DESIGN slip 2).
    """
    if m not in (0, 1, 2, 3):
        raise ValueError(f"m={m!r}: expected 0, 1, 2 or 3")
    series = 0.0
    for n in reversed(range(_SERIES_TERMS)):
        series = series * (-x) + 1.0 / factorial(2 * n + m)
    safe = where(x < _SERIES_BELOW, _SAFE_ARGUMENT, x)
    t = sqrt(safe)
    exact = (cos(t), sin(t) / t, (1.0 - cos(t)) / safe, (t - sin(t)) / (safe * t))[m]
    return where(x < _SERIES_BELOW, series, exact)


def _stack(rows, symbolic: bool):
    """Stack 3 scalars (a vector) or 3 lists of 3 (a matrix) with the right library.

    numpy results carry the broadcast shape of the entries last: (3, ...) or (3, 3, ...).
    """
    matrix = isinstance(rows[0], (list, tuple))
    if symbolic:
        if matrix:
            return ca.vertcat(*[ca.horzcat(*row) for row in rows])
        return ca.vertcat(*rows)
    entries = [e for row in rows for e in row] if matrix else list(rows)
    stacked = np.stack(np.broadcast_arrays(*[np.asarray(e, dtype=float) for e in entries]))
    return stacked.reshape((3, 3) + stacked.shape[1:]) if matrix else stacked


def shape_matrix(r: float, pam_angles) -> np.ndarray:
    """A with [dl_1, dl_2, dl_3] = A [dh, bx, by]: row j = [1, -r cos phi_j, -r sin phi_j].

    The linearized constant-curvature length of PAM j, Seed Eq. 5.23 with the sign that
    makes a shortened PAM lie on the inside of the bend (DESIGN slip 5).
    """
    angles = np.asarray(pam_angles, dtype=float)
    return np.column_stack([np.ones(PAMS_PER_SECTION), -r * np.cos(angles), -r * np.sin(angles)])


def _unit_shape_inverse(pam_angles) -> list:
    """Inverse of shape_matrix(1, pam_angles) in closed form (adjugate over determinant).

    Row j of the matrix is [1, -cos phi_j, -sin phi_j]; its determinant is
    sin(phi_2 - phi_1) + sin(phi_3 - phi_2) + sin(phi_1 - phi_3), nonzero for three distinct
    angles. Plain float arithmetic: no LAPACK whose last bit varies between builds.
    """
    a = [[1.0, -math.cos(phi), -math.sin(phi)] for phi in pam_angles]
    cofactor = [[a[(j + 1) % 3][(k + 1) % 3] * a[(j + 2) % 3][(k + 2) % 3]
                 - a[(j + 1) % 3][(k + 2) % 3] * a[(j + 2) % 3][(k + 1) % 3]
                 for k in range(3)] for j in range(3)]
    determinant = sum(a[0][k] * cofactor[0][k] for k in range(3))
    return [[cofactor[j][k] / determinant for j in range(3)] for k in range(3)]


def bending_vector(dl, r, pam_angles):
    """(dh, bx, by) from the three PAM length changes dl; linear, hence smooth everywhere.

    Inverse of shape_matrix; for PAMs 120 deg apart it gives dh = mean(dl) (Seed Eq. 6.3)
    and theta = |b| = 2 sqrt(l1^2+l2^2+l3^2-l1 l2-l1 l3-l2 l3)/(3 r) (Seed Eq. 6.4).
    shape_matrix(r) = shape_matrix(1) diag(1, r, r), so the bending rows are those of the
    unit inverse divided by r: r may be a CasADi symbol (a tunable FMU parameter).
    """
    inverse = _unit_shape_inverse(pam_angles)
    dh, bx, by = (sum(inverse[k][j] * dl[j] for j in range(PAMS_PER_SECTION)) for k in range(3))
    return dh, bx / r, by / r


def section_shape(dl, r: float, pam_angles):
    """(h_change, theta, phi) of a section from its PAM length changes (Seed Eqs. 6.3-6.6).

    theta >= 0 and phi = atan2(by, bx) in (-pi, pi], 0 for the straight section; these are
    for reports: theta is not differentiable at 0, so models use bending_vector instead.
    """
    dh, bx, by = bending_vector(dl, r, pam_angles)
    if is_symbolic(dh, bx, by):
        return dh, ca.sqrt(bx * bx + by * by), ca.atan2(by, bx)
    return dh, np.hypot(bx, by), np.arctan2(by, bx)


def pam_length_changes(h_change, theta, phi, r: float, pam_angles):
    """PAM length changes dl_j = dh - r theta cos(phi_j - phi), the inverse of section_shape.

    Seed Eq. 5.23 with the sign fixed (DESIGN slip 5): a contracted PAM is on the inside.
    """
    angles = np.asarray(pam_angles, dtype=float)
    return [h_change - r * theta * cos(angles[j] - phi) for j in range(PAMS_PER_SECTION)]


def arc_position(h, bx, by, s=1.0):
    """Point at arc parameter s in [0, 1] of a section of length h and bending vector b.

    p = [h bx s^2 f2, h by s^2 f2, h s f1] with f evaluated at (theta s)^2: Seed Eq. 6.10
    (= Eq. 6.1 for theta != 0), smooth at theta = 0.
    """
    x = (bx * bx + by * by) * s * s
    f2 = cc_series(x, 2)
    return _stack([h * bx * s * s * f2, h * by * s * s * f2, h * s * cc_series(x, 1)],
                  is_symbolic(h, bx, by, s))


def arc_rotation(bx, by, s=1.0):
    """Rotation of the arc frame at s: exp of the rotation vector s (-by, bx, 0).

    Equal to Rz(phi) Ry(theta s) Rz(-phi), Seed Eqs. 6.2/6.11, written as
    I + f1 [w]x + f2 [w]x^2 so it is smooth at theta = 0.
    """
    wx, wy = -by * s, bx * s
    x = wx * wx + wy * wy
    f1, f2 = cc_series(x, 1), cc_series(x, 2)
    return _stack([[1.0 - f2 * wy * wy, f2 * wx * wy, f1 * wy],
                   [f2 * wx * wy, 1.0 - f2 * wx * wx, -f1 * wx],
                   [-f1 * wy, f1 * wx, 1.0 - f2 * x]], is_symbolic(bx, by, s))


def arc_centroid(h, bx, by):
    """Centre of gravity beta = int_0^1 p(s) ds of a uniform section (Seed Eqs. 5.17, 6.12).

    beta = [h bx f3, h by f3, h f2] at theta^2: int_0^1 s^2 f2((theta s)^2) ds = f3 and
    int_0^1 s f1((theta s)^2) ds = f2.
    """
    x = bx * bx + by * by
    f3 = cc_series(x, 3)
    return _stack([h * bx * f3, h * by * f3, h * cc_series(x, 2)], is_symbolic(h, bx, by))


def cc_position(h, theta, phi, s=1.0):
    """Arc point from (h, theta, phi) (Seed Eq. 6.1), via arc_position (smooth at 0)."""
    return arc_position(h, theta * cos(phi), theta * sin(phi), s)


def cc_rotation(theta, phi, s=1.0):
    """Arc frame rotation from (theta, phi) (Seed Eq. 6.2), via arc_rotation."""
    return arc_rotation(theta * cos(phi), theta * sin(phi), s)


class SectionPose(NamedTuple):
    """World-frame points of one section and its divider (Seed Eqs. 6.15-6.21)."""

    base: object            # start of the bending section (end of the previous divider)
    base_rotation: object   # frame at the base
    centroid: object        # p_beta_i, centre of gravity of the bending section
    bend_end: object        # end of the bending section (start of the divider)
    rotation: object        # frame of the divider (= frame at the end of the section)
    divider_centre: object  # p_M_i, centre of gravity of the divider
    end: object             # p_i, end of the divider = base of the next section
    h: object               # section length h_i
    bending: tuple          # (bx, by)


def chain(description, q) -> list:
    """Poses of all sections for generalized coordinates q (3 N PAM length changes).

    Section i starts where divider i-1 ends, in its frame; the divider is rigid and
    straight along the local z axis (Seed Eqs. 6.15-6.21 for any N).
    """
    symbolic = is_symbolic(q)
    if not symbolic:
        q = np.asarray(q, dtype=float).reshape(-1)
    origin = ca.DM.zeros(3, 1) if symbolic else np.zeros(3)
    frame = ca.DM.eye(3) if symbolic else np.eye(3)
    poses = []
    for i, section in enumerate(description.sections):
        dl = [q[PAMS_PER_SECTION * i + j] for j in range(PAMS_PER_SECTION)]
        dh, bx, by = bending_vector(dl, section.radius, section.pam_angles)
        h = section.rest_length + dh
        local_rotation = arc_rotation(bx, by)
        bend_end_local = arc_position(h, bx, by)
        rotation = matmul(frame, local_rotation)
        bend_end = origin + matmul(frame, bend_end_local)
        axis = rotation[:, 2]
        poses.append(SectionPose(
            base=origin, base_rotation=frame,
            centroid=origin + matmul(frame, arc_centroid(h, bx, by)),
            bend_end=bend_end, rotation=rotation,
            divider_centre=bend_end + section.divider_centre_offset * axis,
            end=bend_end + section.divider_length * axis,
            h=h, bending=(bx, by)))
        origin, frame = poses[-1].end, rotation
    return poses


def pam_length_limits(description) -> tuple:
    """(shortest, longest) PAM length in m for every PAM in q order: where its model holds.

    pamarm.pam.geometry.length_limits of each section's PAM preset: between these lengths
    the bladder neither fills the braid nor closes its bore. A PAM length h_i0 + q_ij
    outside them has no force and no pose (the braid cannot be that long or that short).
    """
    from ..pam.geometry import length_limits
    from ..pam.presets import load_preset

    limits = [length_limits(load_preset(section.pam_preset)) for section in description.sections]
    shortest = np.repeat([low for low, _ in limits], PAMS_PER_SECTION)
    longest = np.repeat([high for _, high in limits], PAMS_PER_SECTION)
    return shortest, longest


def payload_position(description, poses):
    """Where the payload hangs: the last divider's centre (seed Sec. 5.4) or the tip."""
    last = poses[-1]
    return last.divider_centre if description.payload_at == "divider_centre" else last.end
