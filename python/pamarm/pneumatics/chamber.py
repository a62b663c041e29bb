"""PAM chamber: pressure dynamics of the gas in a PAM, its tubing and dead volume.

Energy balance of an open polytropic gas volume V at (absolute) pressure p fed with mass
flow m_dot at temperature T:

    dp/dt = n R T / V * m_dot - n p / V * dV/dt,

with n = 1 isothermal (slow, heat exchange with the wall) and n = 1.4 adiabatic (fast).
A closed chamber (m_dot = 0) thus keeps p V^n constant. V is the PAM's internal volume
V_int(L) from its braid geometry (Seed Eqs. 3.6-3.10) plus tubing and dead (fitting)
volumes, and dV/dt = dV_int/dL * dL/dt from the PAM length rate the arm model gives.
V_int is pamarm.pam.actuator.actuator_volume: the seed's between the bore limits (less a
margin), continued positive, C2 and falling outside, so that no length gives NaN.
"""

from dataclasses import dataclass
from functools import lru_cache

import casadi as ca
import numpy as np

from ..errors import InputError, require_number
from ..pam.actuator import actuator_volume
from ..pam.parameters import PamParameters
from ..units import P_ATM
from ..numeric import is_symbolic
from .gas import KAPPA_AIR, R_AIR, T_ROOM


def pressure_rate(pressure, mass_flow, volume, volume_rate, polytropic_exponent=1.0,
                  temperature=T_ROOM):
    """dp/dt = n R T / V m_dot - n p / V dV/dt in Pa/s (absolute pressure p in Pa)."""
    n = polytropic_exponent
    return n * R_AIR * temperature / volume * mass_flow - n * pressure / volume * volume_rate


def gas_mass(pressure, volume, temperature=T_ROOM):
    """Ideal-gas mass m = p V / (R T) in kg (exact for the isothermal chamber)."""
    return pressure * volume / (R_AIR * temperature)


@lru_cache(maxsize=64)
def _volume_functions(pam: PamParameters):
    """CasADi Functions L -> V_int(L) and L -> dV_int/dL for one PAM (AD of Seed Eq. 3.10,
    continued past the bore limits: pamarm.pam.actuator.actuator_volume)."""
    length = ca.SX.sym("L")
    volume = actuator_volume(pam, length)
    return (ca.Function("V_int", [length], [volume]),
            ca.Function("dV_int_dL", [length], [ca.jacobian(volume, length)]))


def _apply(function, argument):
    """Evaluate a scalar CasADi Function elementwise on a float, numpy array or CasADi value."""
    if is_symbolic(argument):
        if argument.numel() == 1:
            return function(argument)
        return ca.reshape(function.map(argument.numel())(ca.vec(argument).T), argument.shape)
    values = np.asarray(argument, dtype=float)
    result = np.array(function.map(values.size)(values.ravel())).reshape(values.shape)
    return float(result) if result.ndim == 0 else result


def pam_volume_slope(pam: PamParameters, length):
    """dV_int/dL in m^2 at PAM length L, by automatic differentiation of Seed Eq. 3.10
    (its continuation outside the law's range included).

    With V_int = L (B^2 - L^2) / (4 pi N^2) - V_B this is (B^2 - 3 L^2) / (4 pi N^2) inside:
    positive below the neutral angle's length B/sqrt(3), negative above.
    """
    return _apply(_volume_functions(pam)[1], length)


def chamber_volume(pam, length, tubing_volume=0.0, dead_volume=0.0):
    """Gas volume in m^3: V_int(L) of the PAM (Seed Eq. 3.10, continued past the bore
    limits) + tubing + dead volume.

    pam=None is a rigid chamber (tubing and dead volume only; the length is ignored).
    """
    rigid = tubing_volume + dead_volume
    if pam is None:
        return rigid + 0.0 * length
    return actuator_volume(pam, length) + rigid


def chamber_volume_rate(pam, length, length_rate):
    """dV/dt = dV_int/dL * dL/dt in m^3/s (0 for a rigid chamber, pam=None)."""
    if pam is None:
        return 0.0 * length_rate
    return pam_volume_slope(pam, length) * length_rate


@dataclass(frozen=True)
class ChamberParameters:
    """A PAM chamber: the PAM (None = rigid volume), polytropic exponent and extra volumes.

    polytropic_exponent [n in [1, 1.4]], temperature [T, K] of the gas (and of the inflow),
    tubing_volume and dead_volume [m^3] added to the PAM's internal volume,
    initial_pressure [absolute Pa]. Construction validates and raises InputError.
    """

    pam: PamParameters | None = None
    polytropic_exponent: float = 1.0
    temperature: float = T_ROOM
    tubing_volume: float = 0.0
    dead_volume: float = 0.0
    initial_pressure: float = P_ATM

    def __post_init__(self):
        def check(name, *bounds, **kw):
            object.__setattr__(self, name, require_number(name, getattr(self, name),
                                                          *bounds, **kw))

        check("polytropic_exponent", 1.0, KAPPA_AIR)
        check("temperature", 0.0, lower_open=True)
        check("tubing_volume", 0.0)
        check("dead_volume", 0.0)
        check("initial_pressure", 0.0, lower_open=True)
        if self.pam is not None and not isinstance(self.pam, PamParameters):
            raise InputError("pam", self.pam, "PamParameters or None (rigid chamber)")
        if self.pam is None and self.tubing_volume + self.dead_volume <= 0.0:
            raise InputError("tubing_volume + dead_volume", self.tubing_volume + self.dead_volume,
                             "a positive volume for a rigid chamber (pam=None)")

    def volume(self, length):
        """Total gas volume V(L) in m^3."""
        return chamber_volume(self.pam, length, self.tubing_volume, self.dead_volume)

    def volume_rate(self, length, length_rate):
        """dV/dt in m^3/s from the PAM length rate."""
        return chamber_volume_rate(self.pam, length, length_rate)

    def pressure_rate(self, pressure, mass_flow, length, length_rate):
        """dp/dt in Pa/s of this chamber at PAM length L and rate dL/dt."""
        return pressure_rate(pressure, mass_flow, self.volume(length),
                             self.volume_rate(length, length_rate),
                             self.polytropic_exponent, self.temperature)


def tube_volume(inner_diameter, length):
    """Volume pi d^2 / 4 * l in m^3 of a tube (for tubing_volume)."""
    d = require_number("inner_diameter", inner_diameter, 0.0)
    ell = require_number("length", length, 0.0)
    return np.pi * d * d / 4.0 * ell
