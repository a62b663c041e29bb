"""Pneumatic components: supply (regulated or compressor + tank), proportional valve, chamber.

Ports carry absolute pressure (Pa) and mass flow (kg/s). The causality is the usual one of
a pneumatic network: capacities (supply, chamber) output pressure from their states,
restrictions (valve) take pressures and output mass flows, so no algebraic loop arises.
Equations are those of pamarm.pneumatics (docs/pneumatics.md); the builders take the
validated parameter dataclasses, whose values become the parameters' start values.
"""

import dataclasses

import casadi as ca

from ..errors import InputError, require_finite
from ..pam.presets import load_preset
from ..pneumatics.chamber import ChamberParameters, chamber_volume, chamber_volume_rate
from ..pneumatics.chamber import pressure_rate
from ..pneumatics.gas import RHO_NORMAL
from ..pneumatics.supply import (CompressorSupply, RegulatedSupply, compressor_mass_flow,
                                 micro_compressor, tank_pressure_rate)
from ..pneumatics.valve import (ValveParameters, mpye_class_valve, proportional_valve_flows,
                                spool_rate)
from ..units import P_ATM
from .base import Component, Variable, register


def _symbols(variables, label):
    """An SX column of one symbol per Variable, and a name -> symbol dict."""
    vector = ca.SX.sym(label, len(variables))
    return vector, {v.name: vector[i] for i, v in enumerate(variables)}


def _functions(name, states, inputs, parameters, derivatives, outputs):
    """derivatives(x, u, p) and outputs_fn(x, u, p) as CasADi Functions."""
    args = [states, inputs, parameters]
    names = ["x", "u", "p"]
    xdot = ca.vertcat(*derivatives) if derivatives else ca.SX(0, 1)
    return (ca.Function(f"{name}_derivatives", args, [xdot], names, ["xdot"]),
            ca.Function(f"{name}_outputs", args, [ca.vertcat(*outputs)], names, ["y"]))


def _checks(prefix, conditions, states, inputs, parameters):
    """(message, Function (x, u, p) -> g) for each (message, g) pair; g >= 0 must hold.

    The Functions are named <prefix>_check_<k>, unique across components for code generation.
    """
    return [(message, ca.Function(f"{prefix}_check_{k}", [states, inputs, parameters],
                                  [expression], ["x", "u", "p"], ["g"]))
            for k, (message, expression) in enumerate(conditions)]


def _finite(expression):
    """0 for a finite value, -1 for NaN or +-inf: a check that refuses non-finite inputs."""
    return (ca.fabs(expression) < ca.inf) - 1.0


_PRESSURE = dict(unit="Pa", display_unit="kPa")
DEFAULT_SUPPLY_PRESSURE = P_ATM + 0.55e6
"""Absolute pressure (Pa) of a regulated supply built without one (550 kPa gauge)."""
MAX_PORT_PRESSURE = P_ATM + 1.0e6
"""Highest absolute pressure (Pa) at a valve port and of a regulated supply: the 0-10 bar
gauge operating range of the MPYE-class valve modelled (Festo MPYE data sheet). Above it the
ISO 6358 flows would be extrapolated silently (a supply at 1e12 Pa: 3490 kg/s)."""
_MASS = dict(unit="kg", display_unit="g")
_NORMAL_VOLUME = "air drawn as normal volume (DIN 1343: 0 degC, 101325 Pa)"


def regulated_supply_component(supply: RegulatedSupply = RegulatedSupply()) -> Component:
    """An ideal pressure regulator: p = p_set at any flow; integrates the air delivered."""
    parameters = [Variable("p_set", description="regulated absolute pressure",
                           start=supply.pressure, min=P_ATM, max=MAX_PORT_PRESSURE, **_PRESSURE)]
    inputs = [Variable("m_flow", "kg/s", "mass flow drawn from the supply", 0.0)]
    states = [Variable("delivered_mass", description="air mass delivered", start=0.0, **_MASS)]
    outputs = [Variable("p", description="supply absolute pressure", start=supply.pressure,
                        **_PRESSURE),
               Variable("m_delivered", description="air mass delivered", start=0.0, **_MASS),
               Variable("air_normal_volume", "m3", _NORMAL_VOLUME, 0.0, display_unit="l")]
    x, xs = _symbols(states, "x")
    u, us = _symbols(inputs, "u")
    p, ps = _symbols(parameters, "p")
    derivatives, outputs_fn = _functions(
        "regulated_supply", x, u, p, [us["m_flow"]],
        [ps["p_set"], xs["delivered_mass"], xs["delivered_mass"] / RHO_NORMAL])
    checks = _checks("regulated_supply", [("m_flow must be finite", _finite(us["m_flow"])),
                                          ("p_set must be > 0", ps["p_set"])], x, u, p)
    return Component("RegulatedSupply", "Regulated pressure source (absolute pressure port)",
                     parameters, inputs, outputs, states, derivatives, outputs_fn, checks,
                     documentation=regulated_supply_component.__doc__)


def compressor_supply_component(supply: CompressorSupply | None = None) -> Component:
    """A pressure-switched compressor charging an isothermal tank (seed Ch. 1 class)."""
    supply = micro_compressor() if supply is None else supply
    parameters = [
        Variable("free_flow", "kg/s", "compressor delivery at ambient back pressure",
                 supply.free_flow, min=0.0),
        Variable("p_max", description="stall pressure (delivery falls to 0)",
                 start=supply.max_pressure, min=0.0, **_PRESSURE),
        Variable("p_cut_in", description="full delivery below this tank pressure",
                 start=supply.cut_in_pressure, min=0.0, **_PRESSURE),
        Variable("p_cut_out", description="no delivery above this tank pressure",
                 start=supply.cut_out_pressure, min=0.0, **_PRESSURE),
        Variable("V_tank", "m3", "tank volume", supply.tank_volume, min=0.0, display_unit="cm3"),
        Variable("T", "K", "gas temperature (isothermal tank)", supply.temperature, min=0.0),
        Variable("p_ambient", description="ambient pressure at the intake",
                 start=supply.ambient_pressure, min=0.0, **_PRESSURE)]
    inputs = [Variable("m_flow", "kg/s", "mass flow drawn from the tank", 0.0)]
    states = [Variable("tank_pressure", description="tank absolute pressure",
                       start=supply.initial_pressure, min=0.0, **_PRESSURE),
              Variable("compressed_mass", description="air mass drawn in by the compressor",
                       start=0.0, **_MASS),
              Variable("delivered_mass", description="air mass delivered from the tank",
                       start=0.0, **_MASS)]
    outputs = [Variable("p", description="supply (tank) absolute pressure",
                        start=supply.initial_pressure, **_PRESSURE),
               Variable("m_flow_compressor", "kg/s", "compressor delivery",
                        float(supply.mass_flow(supply.initial_pressure))),
               Variable("m_consumed", description="air mass drawn in by the compressor",
                        start=0.0, **_MASS),
               Variable("air_normal_volume", "m3", _NORMAL_VOLUME, 0.0, display_unit="l"),
               Variable("m_delivered", description="air mass delivered", start=0.0, **_MASS)]
    x, xs = _symbols(states, "x")
    u, us = _symbols(inputs, "u")
    p, ps = _symbols(parameters, "p")
    delivery = compressor_mass_flow(xs["tank_pressure"], ps["free_flow"], ps["p_max"],
                                    ps["p_cut_in"], ps["p_cut_out"], ps["p_ambient"])
    derivatives, outputs_fn = _functions(
        "compressor_supply", x, u, p,
        [tank_pressure_rate(delivery, us["m_flow"], ps["V_tank"], ps["T"]), delivery,
         us["m_flow"]],
        [xs["tank_pressure"], delivery, xs["compressed_mass"],
         xs["compressed_mass"] / RHO_NORMAL, xs["delivered_mass"]])
    ordered = ca.fmin(ca.fmin(ps["p_cut_in"] - ps["p_ambient"], ps["p_cut_out"] - ps["p_cut_in"]),
                      ps["p_max"] - ps["p_cut_out"])
    checks = _checks("compressor_supply", [
        ("m_flow must be finite", _finite(us["m_flow"])),
        ("tank pressure must be > 0", xs["tank_pressure"]),
        ("need p_ambient < p_cut_in < p_cut_out <= p_max", ordered)], x, u, p)
    return Component("CompressorSupply", "Compressor with tank: flow limit, stall pressure, "
                     "pressure switch band", parameters, inputs, outputs, states, derivatives,
                     outputs_fn, checks, documentation=compressor_supply_component.__doc__)


def proportional_valve_component(valve: ValveParameters | None = None) -> Component:
    """A 5/3-way proportional valve: ISO 6358 edges supply -> chamber -> exhaust, spool lag."""
    valve = mpye_class_valve() if valve is None else valve
    parameters = [
        Variable("C", "m3/(s.Pa)", "sonic conductance of one fully open edge (ISO 6358)",
                 valve.sonic_conductance, min=0.0),
        Variable("b", "1", "critical pressure ratio (ISO 6358)", valve.critical_ratio,
                 min=0.0, max=1.0),
        Variable("m", "1", "subsonic exponent (ISO 6358-1:2013; 0.5 = ellipse)",
                 valve.subsonic_exponent, min=0.0, max=2.0),
        Variable("r_lam", "1", "pressure ratio where the laminar region starts",
                 valve.laminar_ratio, min=0.0, max=1.0),
        Variable("tau", "s", "spool time constant", valve.time_constant, min=0.0),
        Variable("T", "K", "gas temperature", valve.temperature, min=0.0),
        Variable("p_exhaust", description="exhaust absolute pressure",
                 start=valve.exhaust_pressure, min=0.0, **_PRESSURE)]
    inputs = [Variable("u", "1", "spool command: +1 supply -> chamber, -1 chamber -> exhaust",
                       0.0, min=-1.0, max=1.0),
              Variable("p_supply", description="supply absolute pressure",
                       start=DEFAULT_SUPPLY_PRESSURE, min=0.0, max=MAX_PORT_PRESSURE, **_PRESSURE),
              Variable("p_chamber", description="chamber absolute pressure", start=P_ATM,
                       min=0.0, max=MAX_PORT_PRESSURE, **_PRESSURE)]
    states = [Variable("spool", "1", "normalized spool position", 0.0, min=-1.0, max=1.0)]
    outputs = [Variable("m_flow_supply", "kg/s", "mass flow drawn from the supply port", 0.0),
               Variable("m_flow_chamber", "kg/s", "net mass flow into the chamber port", 0.0),
               Variable("m_flow_exhaust", "kg/s", "mass flow out of the exhaust port", 0.0),
               Variable("spool_position", "1", "normalized spool position", 0.0)]
    x, xs = _symbols(states, "x")
    u, us = _symbols(inputs, "u")
    p, ps = _symbols(parameters, "p")
    inflow, outflow = proportional_valve_flows(
        xs["spool"], us["p_supply"], us["p_chamber"], ps["p_exhaust"], ps["C"], ps["b"],
        ps["T"], ps["m"], ps["r_lam"])
    derivatives, outputs_fn = _functions(
        "proportional_valve", x, u, p, [spool_rate(xs["spool"], us["u"], ps["tau"])],
        [inflow, inflow - outflow, outflow, xs["spool"]])
    ordered = ca.fmin(ca.fmin(ps["b"], ps["r_lam"] - ps["b"] - 1e-12), 1.0 - 1e-12 - ps["r_lam"])
    checks = _checks("proportional_valve", [
        ("u must be finite", _finite(us["u"])),
        ("p_supply must be > 0", us["p_supply"]),
        ("p_chamber must be > 0", us["p_chamber"]),
        ("C must be >= 0", ps["C"]),
        ("tau must be > 0", ps["tau"]),
        ("need 0 <= b < r_lam < 1", ordered)], x, u, p)
    return Component("ProportionalValve", "5/3-way proportional valve, ISO 6358 flow "
                     "(Festo MPYE class by default)", parameters, inputs, outputs, states,
                     derivatives, outputs_fn, checks,
                     documentation=proportional_valve_component.__doc__ + "\n" + valve.source,
                     default_experiment=(0.0, 0.5, 1e-4))


def chamber_component(chamber: ChamberParameters) -> Component:
    """The gas in a PAM (+ tubing + dead volume): polytropic pressure dynamics (Eq. 3.10 V)."""
    pam = chamber.pam
    parameters = [
        Variable("n", "1", "polytropic exponent (1 isothermal .. 1.4 adiabatic)",
                 chamber.polytropic_exponent, min=1.0, max=1.4),
        Variable("T", "K", "gas temperature", chamber.temperature, min=0.0),
        Variable("V_tubing", "m3", "tubing volume", chamber.tubing_volume, min=0.0,
                 display_unit="cm3"),
        Variable("V_dead", "m3", "dead volume of fittings", chamber.dead_volume, min=0.0,
                 display_unit="cm3")]
    rest = 0.0 if pam is None else pam.rest_length
    inputs = [Variable("m_flow", "kg/s", "net mass flow into the chamber", 0.0),
              Variable("L", "m", "PAM length (ignored for a rigid chamber)", rest, min=0.0,
                       display_unit="mm"),
              Variable("L_dot", "m/s", "PAM length rate", 0.0, display_unit="mm/s")]
    states = [Variable("pressure", description="chamber absolute pressure",
                       start=chamber.initial_pressure, min=0.0, **_PRESSURE),
              Variable("gained_mass", description="net air mass gained since the start",
                       start=0.0, **_MASS)]
    outputs = [Variable("p", description="chamber absolute pressure",
                        start=chamber.initial_pressure, **_PRESSURE),
               Variable("p_gauge", description="chamber gauge pressure (PAM force laws)",
                        start=chamber.initial_pressure - P_ATM, **_PRESSURE),
               Variable("V", "m3", "gas volume", float(chamber.volume(rest)),
                        display_unit="cm3"),
               Variable("m_gained", description="net air mass gained", start=0.0, **_MASS)]
    x, xs = _symbols(states, "x")
    u, us = _symbols(inputs, "u")
    p, ps = _symbols(parameters, "p")
    volume = chamber_volume(pam, us["L"], ps["V_tubing"], ps["V_dead"])
    volume_rate = chamber_volume_rate(pam, us["L"], us["L_dot"])
    derivatives, outputs_fn = _functions(
        "chamber", x, u, p,
        [pressure_rate(xs["pressure"], us["m_flow"], volume, volume_rate, ps["n"], ps["T"]),
         us["m_flow"]],
        [xs["pressure"], xs["pressure"] - P_ATM, volume, xs["gained_mass"]])
    conditions = [("m_flow must be finite", _finite(us["m_flow"])),
                  ("L_dot must be finite", _finite(us["L_dot"])),
                  ("chamber pressure must be > 0", xs["pressure"]),
                  ("gas volume must be > 0", volume),
                  ("need 1 <= n <= 1.4", ca.fmin(ps["n"] - 1.0, 1.4 - ps["n"])),
                  ("V_tubing and V_dead must be >= 0", ca.fmin(ps["V_tubing"], ps["V_dead"]))]
    if pam is not None:
        conditions.append(("PAM length L must be > 0", ca.if_else(us["L"] > 0.0, 1.0, -1.0)))
    checks = _checks("chamber", conditions, x, u, p)
    label = "rigid volume" if pam is None else f"PAM {pam.name}"
    return Component("PamChamber", f"Pressure dynamics of a pneumatic chamber ({label})",
                     parameters, inputs, outputs, states, derivatives, outputs_fn, checks,
                     documentation=chamber_component.__doc__,
                     default_experiment=(0.0, 0.5, 1e-4))


@register("regulated_supply")
def _regulated_supply(pressure=DEFAULT_SUPPLY_PRESSURE):
    """Factory: regulated supply at an absolute pressure (Pa) from the atmosphere to
    MAX_PORT_PRESSURE: a supply below the atmosphere is a gauge pressure written as absolute."""
    if not P_ATM <= require_finite("pressure", pressure) <= MAX_PORT_PRESSURE:
        raise InputError("pressure", pressure,
                         f"an absolute supply pressure in [{P_ATM:g}, {MAX_PORT_PRESSURE:g}] Pa "
                         "(from the atmosphere to the valve's 10 bar gauge)")
    return regulated_supply_component(RegulatedSupply(pressure=pressure))


@register("compressor_supply")
def _compressor_supply(max_pressure_gauge=0.55e6, free_flow_slm=1.7, tank_volume=0.25e-3):
    """Factory: micro-compressor with tank in the seed's class (Ch. 1)."""
    return compressor_supply_component(micro_compressor(max_pressure_gauge, free_flow_slm,
                                                        tank_volume))


@register("proportional_valve")
def _proportional_valve(**overrides):
    """Factory: MPYE-class 5/3-way proportional valve; keywords override ValveParameters fields."""
    known = {f.name for f in dataclasses.fields(ValveParameters)}
    unknown = sorted(set(overrides) - known)
    if unknown:
        raise InputError("proportional_valve", unknown[0], f"one of {sorted(known)}")
    return proportional_valve_component(dataclasses.replace(mpye_class_valve(), **overrides))


@register("pam_chamber")
def _pam_chamber(preset="small_contractile_1cm", polytropic_exponent=1.0, tubing_volume=0.0,
                 dead_volume=0.0, initial_pressure=P_ATM):
    """Factory: the chamber of a PAM preset (preset=None: a rigid volume)."""
    pam = None if preset is None else load_preset(preset)
    return chamber_component(ChamberParameters(pam=pam, polytropic_exponent=polytropic_exponent,
                                               tubing_volume=tubing_volume,
                                               dead_volume=dead_volume,
                                               initial_pressure=initial_pressure))
