"""One entry point to every PAM force model: force(p, L, P_gauge, model).

Models: "gaylord" (Seed Eq. 1.1), "force_balance" (Seed Eq. 2.4 or 3.2/5.1, chosen by
p.thickness_term), "mooney_rivlin" (Seed Eq. 4.26). L and P_gauge may be floats, numpy
arrays or CasADi SX/MX; the result is the tension in N (positive pulls, extensile PAMs
give negative force).
"""

import casadi as ca
import numpy as np

from ..errors import InputError
from ..numeric import is_symbolic
from .force_balance import force_balance_force
from .gaylord import gaylord_force
from .mooney_rivlin import mooney_rivlin_force
from .parameters import PamParameters

MODELS = ("gaylord", "force_balance", "mooney_rivlin")
"""Names accepted by force()."""

_IMPLEMENTATIONS = {
    "gaylord": gaylord_force,
    "force_balance": force_balance_force,
    "mooney_rivlin": mooney_rivlin_force,
}


def check_model(model: str) -> str:
    """Return model if it is a known model name, else raise InputError listing them."""
    if model not in _IMPLEMENTATIONS:
        raise InputError("model", model, f"one of {', '.join(MODELS)}")
    return model


def _check_numeric(field: str, value, positive: bool):
    """Validate numeric (non-CasADi) input at the edge; return it as float or float array."""
    array = np.asarray(value, dtype=float) if not is_symbolic(value) else None
    if array is None:
        return value
    bad = ~np.isfinite(array) | ((array <= 0.0) if positive else False)
    if np.any(bad):
        offending = array[bad].flat[0] if array.ndim else float(array)
        raise InputError(field, float(offending),
                         "a finite length > 0 in m" if positive else "a finite gauge pressure in Pa")
    return float(array) if array.ndim == 0 else array


def force(p: PamParameters, L, P_gauge, model: str = "force_balance", **options):
    """PAM tension (N) at length L (m) and gauge pressure P_gauge (Pa) for the named model.

    Numeric L must be finite and > 0, numeric P_gauge finite (InputError otherwise);
    CasADi symbols pass unchecked. options go to the model (deadband_width, nodes).
    """
    if not isinstance(p, PamParameters):
        raise InputError("p", type(p).__name__, "PamParameters (see pamarm.pam.presets.load_preset)")
    check_model(model)
    L = _check_numeric("L", L, positive=True)
    P_gauge = _check_numeric("P_gauge", P_gauge, positive=False)
    result = force_law(p, L, P_gauge, model, **options)
    if isinstance(result, np.ndarray) and result.ndim == 0:
        return float(result)
    return result


def force_law(p: PamParameters, L, P_gauge, model: str, **options):
    """The named law's tension without input checks (inside expressions; model known)."""
    return _IMPLEMENTATIONS[model](p, L, P_gauge, **options)


def force_function(p: PamParameters, model: str = "force_balance", **options) -> ca.Function:
    """CasADi Function F(L, P_gauge) -> tension for the PAM p (SX graph; map() it for batches)."""
    L, P = ca.SX.sym("L"), ca.SX.sym("P_gauge")
    expression = _IMPLEMENTATIONS[check_model(model)](p, L, P, **options)
    return ca.Function(f"pam_force_{model}", [L, P], [expression], ["L", "P_gauge"], ["F"])
