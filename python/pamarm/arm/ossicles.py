"""The ossicle structure of a section: a bending limit and the axial contact of the stack.

Both are conservative engagement potentials of one shape,

    V(d) = K [d^2 / 2 - (w^2 / 2) ln(1 + d^2 / w^2)],   d = max(x - x_lim, 0) >= 0,

whose force dV/dd = K d^3 / (d^2 + w^2) is zero before contact, grows like K d^3 / w^2
over the compliant transition width w and tends to the stiffness K past it. V is C3 at
the contact, so the generalized force is C2: smooth enough for tight integrators.

* Bending limit (seed Sec. 5.2): the section bends freely to about 45 deg and then the
  structure engages "with some additional motion possible"; x = theta, written in
  theta^2 = bx^2 + by^2 so that the straight pose (theta = 0) is regular.
* Axial contact: the hub-and-spoke stack on the centre line cannot be shortened (seed
  Sec. 5.2: it "provides structure to support the compressive load from the active PAM
  and maintain the desired constant curvature"), so the idle PAMs cannot let the section
  collapse past it: x = h_stack - h with h the section's centre-line length (Seed Eq. 6.3)
  and h_stack = h_i0 - gap. The seed gives neither the stack's axial stiffness nor a gap
  (it names an "initial compression of the PAMs due to the ossicle structure", Sec. 5.5,
  without a number): both are documented inputs of the section (docs/arm_statics.md).
"""

from ..numeric import fmax, log1p, sqrt


def engagement_potential(d, stiffness, transition):
    """Stored energy K [d^2/2 - (w^2/2) ln(1 + d^2/w^2)] of an engagement d >= 0 (J)."""
    w2 = transition * transition
    return stiffness * (0.5 * d * d - 0.5 * w2 * log1p(d * d / w2))


def engagement_force(d, stiffness, transition):
    """dV/dd = K d^3 / (d^2 + w^2) (N or N m), for reports and checks."""
    return stiffness * d ** 3 / (d * d + transition * transition)


def ossicle_engagement(theta_squared, limit_angle: float):
    """d = max(theta - theta_lim, 0) from theta^2, regular at theta = 0 (where it is 0)."""
    floor = 0.25 * limit_angle * limit_angle
    return fmax(sqrt(fmax(theta_squared, floor)) - limit_angle, 0.0)


def ossicle_potential(theta_squared, limit_angle: float, stiffness: float, transition: float):
    """Stored energy (J) of the engaged bending limit of one section (module docstring)."""
    return engagement_potential(ossicle_engagement(theta_squared, limit_angle), stiffness,
                                transition)


def ossicle_moment(theta, limit_angle: float, stiffness: float, transition: float):
    """Restoring moment dV/dtheta (N m) = K d^3 / (d^2 + w^2), for reports and checks."""
    return engagement_force(ossicle_engagement(theta * theta, limit_angle), stiffness,
                            transition)


def stack_potential(h, stack_length: float, stiffness: float, transition: float):
    """Stored energy (J) of the ossicle stack shortened to h < stack_length (module docstring)."""
    return engagement_potential(fmax(stack_length - h, 0.0), stiffness, transition)
