"""ISO 6358 flow through pneumatic restrictions and a 5/3-way proportional valve.

An orifice of sonic conductance C (m^3/(s Pa)) and critical pressure ratio b passes the mass
flow (ISO 6358-1:2013, Eq. 1 and 2; exponent m = 0.5 is the 1989 edition's ellipse)

    m_dot = C rho0 p_up sqrt(T0 / T_up) phi(r),    r = p_down / p_up,
    phi(r) = 1                                  for r <= b         (choked),
    phi(r) = (1 - ((r - b) / (1 - b))^2)^m      for b < r <= r_lam (subsonic),
    phi(r) = a (1 - r) + c (1 - r)^2            for r_lam < r <= 1 (laminar),

with rho0 = 1.185 kg/m^3 and T0 = 293.15 K. The subsonic ellipse has an infinite slope at
r = 1, which would make the Jacobian of a chamber at rest infinite; the laminar quadratic
replaces it on (r_lam, 1] with value and slope matched at r_lam, so phi is C^1 on [0, 1]
and d m_dot / d p stays finite at r = 1. Reverse flow follows by symmetry:
m_dot(p1, p2) = -m_dot(p2, p1), which is C^1 across p1 = p2 as well.
"""

from dataclasses import dataclass

from ..units import P_ATM
from ..errors import require_number
from ..numeric import clip, fmax, power, sqrt, where
from .gas import RHO_ANR, T_ANR, T_ROOM


def laminar_coefficients(critical_ratio, laminar_ratio, subsonic_exponent=0.5):
    """Coefficients (a, c) of phi = a s + c s^2, s = 1 - r, on the laminar region.

    Chosen so that value and slope meet the subsonic branch at r = laminar_ratio: with
    s_l = 1 - r_lam, phi_l = phi(r_lam) and D = -dphi/dr(r_lam),
    a = 2 phi_l / s_l - D and c = (D s_l - phi_l) / s_l^2 (both finite, a > 0 for m < 2).
    """
    b, m = critical_ratio, subsonic_exponent
    s_l = 1.0 - laminar_ratio
    x_l = (laminar_ratio - b) / (1.0 - b)
    phi_l = power(1.0 - x_l * x_l, m)
    slope = 2.0 * m * x_l / (1.0 - b) * power(1.0 - x_l * x_l, m - 1.0)
    a = 2.0 * phi_l / s_l - slope
    c = (slope * s_l - phi_l) / (s_l * s_l)
    return a, c


def flow_function(pressure_ratio, critical_ratio, subsonic_exponent=0.5, laminar_ratio=0.995):
    """Normalized ISO 6358 flow phi(r) in [0, 1] for r = p_down / p_up >= 0.

    Choked (phi = 1) for r <= b, the ISO 6358 ellipse up to laminar_ratio, the C^1
    laminar quadratic of laminar_coefficients() from there to phi(1) = 0, and 0 for r > 1.
    No clamp is active at r = 1, so automatic differentiation there gives the one-sided
    laminar slope (CasADi splits the derivative of fmin/fmax at a tie).
    """
    b, m, r_lam = critical_ratio, subsonic_exponent, laminar_ratio
    r = pressure_ratio
    x = clip((r - b) / (1.0 - b), 0.0, 1.0)
    subsonic = power(1.0 - x * x, m)
    a, c = laminar_coefficients(b, r_lam, m)
    s = 1.0 - r
    laminar = where(r <= 1.0, a * s + c * s * s, 0.0)
    return where(r <= b, 1.0, where(r <= r_lam, subsonic, laminar))


def forward_mass_flow(p_up, p_down, conductance, critical_ratio, temperature=T_ROOM,
                      subsonic_exponent=0.5, laminar_ratio=0.995):
    """ISO 6358 mass flow in kg/s from p_up to p_down (absolute Pa); 0 when p_down >= p_up.

    m_dot = C rho0 p_up sqrt(T0 / T_up) phi(p_down / p_up) (ISO 6358-1:2013, Eq. 1-2).
    """
    p_up_safe = fmax(p_up, 1e-9)
    ratio = p_down / p_up_safe
    phi = flow_function(ratio, critical_ratio, subsonic_exponent, laminar_ratio)
    return conductance * RHO_ANR * p_up_safe * sqrt(T_ANR / temperature) * phi


def orifice_mass_flow(p1, p2, conductance, critical_ratio, temperature=T_ROOM,
                      subsonic_exponent=0.5, laminar_ratio=0.995):
    """Signed ISO 6358 mass flow in kg/s from port 1 to port 2 (absolute Pa).

    Reverse flow by symmetry, m_dot(p1, p2) = -m_dot(p2, p1); one gas temperature for both
    directions (the model is isothermal in the valve).
    """
    args = (conductance, critical_ratio, temperature, subsonic_exponent, laminar_ratio)
    forward = forward_mass_flow(p1, p2, *args)
    backward = forward_mass_flow(p2, p1, *args)
    return where(p1 >= p2, forward, -backward)


def spool_rate(spool, command, time_constant):
    """First-order spool dynamics ds/dt = (clip(u, -1, 1) - s) / tau.

    s and u are normalized: +1 opens supply -> chamber fully, -1 chamber -> exhaust fully,
    0 is the closed centre (for an MPYE-class valve u = (U - 5 V) / 5 V).
    """
    return (clip(command, -1.0, 1.0) - spool) / time_constant


def proportional_valve_flows(spool, p_supply, p_chamber, p_exhaust, conductance,
                             critical_ratio, temperature=T_ROOM, subsonic_exponent=0.5,
                             laminar_ratio=0.995):
    """Mass flows (supply -> chamber, chamber -> exhaust) in kg/s of a 5/3-way valve.

    The spool opens the supply edge with conductance C max(s, 0) and the exhaust edge with
    C max(-s, 0) (linear opening, zero lap, closed centre; s clamped to [-1, 1]). The net
    flow into the chamber is the first minus the second.
    """
    s = clip(spool, -1.0, 1.0)
    shape = (temperature, subsonic_exponent, laminar_ratio)
    inflow = orifice_mass_flow(p_supply, p_chamber, conductance * fmax(s, 0.0),
                               critical_ratio, *shape)
    outflow = orifice_mass_flow(p_chamber, p_exhaust, conductance * fmax(-s, 0.0),
                                critical_ratio, *shape)
    return inflow, outflow


@dataclass(frozen=True)
class ValveParameters:
    """A 5/3-way proportional valve: ISO 6358 flow per edge and first-order spool.

    sonic_conductance [C, m^3/(s Pa)] of one fully open edge, critical_ratio [b, 0..1),
    subsonic_exponent [m of ISO 6358-1:2013, 0.5 = ellipse], laminar_ratio [r_lam in (b, 1):
    pressure ratio above which the laminar quadratic applies], time_constant [tau, s] of the
    spool, temperature [K] of the gas, exhaust_pressure [absolute Pa].
    Construction validates and raises InputError naming the field and value.
    """

    sonic_conductance: float
    critical_ratio: float
    subsonic_exponent: float = 0.5
    laminar_ratio: float = 0.995
    time_constant: float = 1.5e-3
    temperature: float = T_ROOM
    exhaust_pressure: float = P_ATM
    source: str = ""

    def __post_init__(self):
        def check(name, *bounds, **kw):
            object.__setattr__(self, name, require_number(name, getattr(self, name),
                                                          *bounds, **kw))

        check("sonic_conductance", 0.0)
        check("critical_ratio", 0.0, 1.0, upper_open=True)
        check("subsonic_exponent", 0.0, 2.0, lower_open=True, upper_open=True)
        check("laminar_ratio", self.critical_ratio, 1.0, lower_open=True, upper_open=True)
        check("time_constant", 0.0, lower_open=True)
        check("temperature", 0.0, lower_open=True)
        check("exhaust_pressure", 0.0, lower_open=True)

    def flow_arguments(self) -> dict:
        """Keyword arguments of proportional_valve_flows() / orifice_mass_flow()."""
        return {"conductance": self.sonic_conductance, "critical_ratio": self.critical_ratio,
                "temperature": self.temperature, "subsonic_exponent": self.subsonic_exponent,
                "laminar_ratio": self.laminar_ratio}


def mpye_class_valve() -> ValveParameters:
    """A small 5/3-way proportional valve of the Festo MPYE class (M5 ports).

    C = 4.0e-9 m^3/(s Pa) from the data-sheet class value of 100 l/min standard nominal
    flow (6 -> 5 bar gauge, r = 0.857) with b = 0.3: q_n = C p1 phi(r), phi = 0.605;
    tau = 1.5 ms, a first-order fit of the few-millisecond switching time of the class.
    See docs/pneumatics.md.
    """
    return ValveParameters(sonic_conductance=4.0e-9, critical_ratio=0.3, time_constant=1.5e-3,
                           source="Festo MPYE-5-M5 class: 100 l/min nominal flow, b = 0.3 "
                                  "assumed (docs/pneumatics.md)")
