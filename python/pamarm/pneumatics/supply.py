"""Air supplies: a regulated pressure source, and a compressor charging a tank.

Untethered arms live on a tank or a battery micro-compressor; the seed (Ch. 1, after
Wehner et al.) gives micro-compressors 0.2-0.55 MPa at 1.7-10.7 SLM. The compressor here
has a linear pump characteristic (free flow at ambient back pressure falling to zero at its
stall pressure, the flow limit and the upper pressure limit) and a pressure switch written
as a proportional band between cut-in and cut-out pressure (smooth, so no events).
The tank is isothermal: dp/dt = R T / V (m_dot_compressor - m_dot_demand).
"""

from dataclasses import dataclass

from ..errors import InputError, require_number
from ..units import P_ATM
from ..numeric import clip
from .gas import R_AIR, T_ROOM, mass_flow_from_slm


def compressor_mass_flow(tank_pressure, free_flow, max_pressure, cut_in_pressure,
                         cut_out_pressure, ambient_pressure=P_ATM):
    """Delivered mass flow in kg/s of a pressure-switched compressor (absolute pressures).

    m_dot = m_free * clip((p_max - p) / (p_max - p_amb), 0, 1)
                   * clip((p_out - p) / (p_out - p_in), 0, 1).
    """
    pump = clip((max_pressure - tank_pressure) / (max_pressure - ambient_pressure), 0.0, 1.0)
    switch = clip((cut_out_pressure - tank_pressure) / (cut_out_pressure - cut_in_pressure),
                  0.0, 1.0)
    return free_flow * pump * switch


def tank_pressure_rate(mass_flow_in, mass_flow_out, tank_volume, temperature=T_ROOM):
    """dp/dt = R T / V (m_dot_in - m_dot_out) in Pa/s of an isothermal tank."""
    return R_AIR * temperature / tank_volume * (mass_flow_in - mass_flow_out)


def _validated(instance, name, *bounds, **kw):
    object.__setattr__(instance, name, require_number(name, getattr(instance, name), *bounds, **kw))


@dataclass(frozen=True)
class RegulatedSupply:
    """An ideal pressure regulator holding the absolute supply pressure (Pa) at any flow."""

    pressure: float = P_ATM + 0.55e6

    def __post_init__(self):
        _validated(self, "pressure", 0.0, lower_open=True)


@dataclass(frozen=True)
class CompressorSupply:
    """A compressor with a tank: flow limit, stall pressure and a pressure-switch band.

    free_flow [kg/s at ambient back pressure], max_pressure [stall, absolute Pa],
    cut_in_pressure / cut_out_pressure [absolute Pa; full delivery below cut-in, none above
    cut-out], tank_volume [m^3], temperature [K], ambient_pressure [Pa], initial_pressure
    [tank, absolute Pa]. Requires ambient < cut-in < cut-out <= max.
    """

    free_flow: float
    max_pressure: float
    cut_in_pressure: float
    cut_out_pressure: float
    tank_volume: float
    temperature: float = T_ROOM
    ambient_pressure: float = P_ATM
    initial_pressure: float = P_ATM
    source: str = ""

    def __post_init__(self):
        _validated(self, "free_flow", 0.0)
        _validated(self, "ambient_pressure", 0.0, lower_open=True)
        _validated(self, "max_pressure", self.ambient_pressure, lower_open=True)
        _validated(self, "cut_in_pressure", self.ambient_pressure, self.max_pressure,
                   lower_open=True, upper_open=True)
        _validated(self, "cut_out_pressure", self.cut_in_pressure, self.max_pressure,
                   lower_open=True)
        _validated(self, "tank_volume", 0.0, lower_open=True)
        _validated(self, "temperature", 0.0, lower_open=True)
        _validated(self, "initial_pressure", 0.0, lower_open=True)

    def mass_flow(self, tank_pressure):
        """Delivered compressor mass flow in kg/s at the given tank pressure."""
        return compressor_mass_flow(tank_pressure, self.free_flow, self.max_pressure,
                                    self.cut_in_pressure, self.cut_out_pressure,
                                    self.ambient_pressure)


def micro_compressor(max_pressure_gauge=0.55e6, free_flow_slm=1.7, tank_volume=0.25e-3,
                     band=0.1):
    """A battery micro-compressor in the seed's class (Ch. 1: 0.2-0.55 MPa, 1.7-10.7 SLM).

    max_pressure_gauge is its stall pressure (Pa gauge), free_flow_slm its free air delivery
    (standard litres per minute); the switch cuts out at (1 - band/2) and back in at
    (1 - band) of the stall gauge pressure. Defaults: the high-pressure, low-flow end.
    """
    if not 0.2e6 <= require_number("max_pressure_gauge", max_pressure_gauge) <= 0.55e6:
        raise InputError("max_pressure_gauge", max_pressure_gauge,
                         "0.2-0.55 MPa, the seed's micro-compressor range (Ch. 1)")
    if not 1.7 <= require_number("free_flow_slm", free_flow_slm) <= 10.7:
        raise InputError("free_flow_slm", free_flow_slm,
                         "1.7-10.7 SLM, the seed's micro-compressor range (Ch. 1)")
    band = require_number("band", band, 0.0, 1.0, lower_open=True, upper_open=True)
    return CompressorSupply(
        free_flow=mass_flow_from_slm(free_flow_slm),
        max_pressure=P_ATM + max_pressure_gauge,
        cut_in_pressure=P_ATM + (1.0 - band) * max_pressure_gauge,
        cut_out_pressure=P_ATM + (1.0 - 0.5 * band) * max_pressure_gauge,
        tank_volume=tank_volume,
        source=f"micro-compressor, seed Ch. 1 range: {max_pressure_gauge / 1e6:g} MPa, "
               f"{free_flow_slm:g} SLM")
