"""Operators that dispatch on floats, numpy arrays and CasADi SX/MX/DM alike.

Every model in pamarm is written once and evaluated numerically (numpy) or symbolically
(CasADi: gradients, IPOPT, FMU code generation). These functions pick the library from the
arguments' types, so no numpy ufunc ever meets a CasADi value. `where` evaluates both
branches in either library: callers keep each branch finite on the other's domain.
"""

import casadi as ca
import numpy as np

_CASADI_TYPES = (ca.SX, ca.MX, ca.DM)


def is_symbolic(*values) -> bool:
    """True if any value is a CasADi SX, MX or DM (then CasADi operators are used)."""
    return any(isinstance(v, _CASADI_TYPES) for v in values)


def _plain(result, *values):
    """A Python float when every argument was a scalar, else the array."""
    if all(np.ndim(v) == 0 for v in values):
        return float(result)
    return result


def _unary(casadi_function, numpy_function):
    def apply(x):
        if is_symbolic(x):
            return casadi_function(x)
        return _plain(numpy_function(x), x)
    apply.__doc__ = f"Elementwise {numpy_function.__name__} of a float, array or CasADi value."
    apply.__name__ = numpy_function.__name__
    return apply


sqrt = _unary(ca.sqrt, np.sqrt)
log = _unary(ca.log, np.log)
log1p = _unary(ca.log1p, np.log1p)
sin = _unary(ca.sin, np.sin)
cos = _unary(ca.cos, np.cos)
tan = _unary(ca.tan, np.tan)
asin = _unary(ca.asin, np.arcsin)
acos = _unary(ca.acos, np.arccos)
tanh = _unary(ca.tanh, np.tanh)
exp = _unary(ca.exp, np.exp)
fabs = _unary(ca.fabs, np.abs)


def where(condition, if_true, if_false):
    """Elementwise choice: ca.if_else for CasADi, np.where otherwise."""
    if is_symbolic(condition, if_true, if_false):
        return ca.if_else(condition, if_true, if_false)
    return _plain(np.where(condition, if_true, if_false), condition, if_true, if_false)


def fmax(a, b):
    """Elementwise maximum."""
    if is_symbolic(a, b):
        return ca.fmax(a, b)
    return _plain(np.fmax(a, b), a, b)


def fmin(a, b):
    """Elementwise minimum."""
    if is_symbolic(a, b):
        return ca.fmin(a, b)
    return _plain(np.fmin(a, b), a, b)


def clip(x, lower, upper):
    """Elementwise clamp of x to [lower, upper]."""
    return fmin(fmax(x, lower), upper)


def smooth_ramp(x, width):
    """max(x, 0) with its corner replaced by a C2 quintic on [0, width].

    0 for x <= 0, x for x >= width, width u^3 (6 - 8u + 3u^2) with u = x / width between:
    value, slope and curvature match at both ends, the ramp is monotone, never above x and
    positive for every x > 0 (so its zero set is exactly x <= 0). Used for the dead band
    (Seed Eq. 2.3), slack PAMs and the law's length range (pamarm.pam.actuator).
    """
    u = x / width
    blend = width * u ** 3 * (6.0 - 8.0 * u + 3.0 * u * u)
    return where(x <= 0.0, 0.0 * x, where(x >= width, x, blend))


def smooth_hinge(x, width):
    """max(x, 0) smoothed with a slope that rises monotonically from 0 to 1 (C2).

    0 for x <= 0, width (u^3 - u^4 / 2) with u = x / width on [0, width], x - width / 2
    above. Unlike smooth_ramp its slope never exceeds 1, so L - smooth_hinge(L - b, w) is a
    monotone clamp of L at b + w / 2 (the actuator's length range, pamarm.pam.actuator).
    """
    u = x / width
    blend = width * u ** 3 * (1.0 - 0.5 * u)
    return where(x <= 0.0, 0.0 * x, where(x >= width, x - 0.5 * width, blend))


def power(x, exponent):
    """Elementwise x**exponent."""
    if is_symbolic(x, exponent):
        return x ** exponent
    return _plain(np.power(x, exponent), x, exponent)


def matmul(a, b):
    """Matrix product of numpy or CasADi values."""
    if is_symbolic(a, b):
        return ca.mtimes(a, b)
    return a @ b
