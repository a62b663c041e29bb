"""Per-PAM pressure loop by inversion of the valve flow: a first-order pressure response on
both spool edges.

The chamber obeys dp/dt = n R T / V m_dot - n p / V dV/dt (pamarm.pneumatics.chamber), and
the 5/3-way valve passes m_dot = s m_fill(p) for s > 0 and s m_vent(p) for s < 0, with
m_fill = ISO 6358 flow supply -> chamber and m_vent = chamber -> exhaust at full opening
(pamarm.pneumatics.valve: the conductance is C max(+-s, 0)). For a wanted pressure rate v
the law takes the mass flow m_d = V / (n R T) (v + n p / V dV/dt) and divides by the edge
flow of its sign, s = m_d / m_fill(p) or m_d / m_vent(p). The valve's flow is linear in s on
each edge, so up to the spool lag (tau = 1.5 ms) and saturation the chamber follows
dp/dt = v on both edges: with v = (p_set - p) / T + v_ff the pressure obeys the first-order
loop of ActuatedArm.setpoint_implicit, whatever the 3-4x ratio of filling to venting gain.
"""

from functools import cached_property

import casadi as ca
import numpy as np

from ..errors import InputError, require_bool, require_positive
from ..pneumatics.gas import R_AIR
from ..pneumatics.valve import orifice_mass_flow, proportional_valve_flows
from ..plant import ActuatedArm
from ..units import P_ATM
from .discrete import COMMAND_LIMIT, _vector

MIN_EDGE_FLOW = 1e-9
"""kg/s: floor of the full-opening edge flow in the division (a chamber at supply or exhaust
pressure has none; the command then saturates)."""


class PressureInversion:
    """Valve commands that make each chamber pressure follow p_set with time constant T.

    measurement: the plant state x = [q; qd; p; s] (4 n; q and qd give the chamber volume and
    its rate, p the pressures); reference: pressure set points (n; absolute, or gauge with
    gauge=True), optionally followed by wanted pressure rates v_ff (n, Pa/s, feedforward of
    a planned trajectory). Stateless (advance does nothing); commands clipped to +-1.
    """

    def __init__(self, plant: ActuatedArm, dt: float, time_constant: float = 0.01,
                 limit: float = COMMAND_LIMIT, gauge: bool = False):
        if not isinstance(plant, ActuatedArm):
            raise InputError("plant", type(plant).__name__, "an ActuatedArm")
        self.plant = plant
        self.n, self.layout = plant.n, plant.layout
        self.dt = require_positive("dt", dt)
        self.time_constant = require_positive("time_constant", time_constant)
        self.limit = require_positive("limit", limit)
        require_bool("gauge", gauge)
        self.reference_offset = P_ATM if gauge else 0.0

    @cached_property
    def law(self) -> ca.Function:
        """(x, p_set, v_ff) -> valve commands, unclipped (CasADi, one call per sample)."""
        plant, n, layout = self.plant, self.n, self.layout
        x, p_set, v_ff = ca.SX.sym("x", layout.size), ca.SX.sym("p_set", n), ca.SX.sym("v_ff", n)
        q, qd, p = x[layout.q], x[layout.qd], x[layout.p]
        flow = plant.valve.flow_arguments()
        commands = []
        for k, chamber in enumerate(plant.chambers):
            length = plant.rest_lengths[k] + q[k]
            volume = chamber.volume(length)
            n_poly = chamber.polytropic_exponent
            rate = (p_set[k] - p[k]) / self.time_constant + v_ff[k]
            wanted = volume / (n_poly * R_AIR * chamber.temperature) * (
                rate + n_poly * p[k] / volume * chamber.volume_rate(length, qd[k]))
            fill = orifice_mass_flow(plant.supply_pressure, p[k], **flow)
            vent = orifice_mass_flow(p[k], plant.valve.exhaust_pressure, **flow)
            commands.append(ca.if_else(wanted >= 0.0, wanted / ca.fmax(fill, MIN_EDGE_FLOW),
                                       wanted / ca.fmax(vent, MIN_EDGE_FLOW)))
        return ca.Function("pressure_inversion", [x, p_set, v_ff], [ca.vertcat(*commands)],
                           ["x", "p_set", "v_ff"], ["u"])

    @cached_property
    def command_function(self) -> ca.Function:
        """[x; p_set] -> clipped valve commands, p_set on the controller's basis (gauge with
        gauge=True) and no rate feedforward: command() as one Function of one vector, for a
        co-simulation FunctionBlock."""
        n, size = self.n, self.layout.size
        inputs = ca.SX.sym("x_p_set", size + n)
        commands = self.law(inputs[:size], inputs[size:] + self.reference_offset, ca.DM.zeros(n))
        return ca.Function("pressure_loop", [inputs], [ca.fmin(ca.fmax(commands, -self.limit), self.limit)],
                           ["x_p_set"], ["u"])

    @cached_property
    def valve_flow(self) -> ca.Function:
        """x -> net mass flow into each chamber (kg/s) at the state's spools and pressures."""
        plant, layout = self.plant, self.layout
        x = ca.SX.sym("x", layout.size)
        s, p = x[layout.s], x[layout.p]
        flows = []
        for k in range(self.n):
            inflow, outflow = proportional_valve_flows(
                s[k], plant.supply_pressure, p[k], plant.valve.exhaust_pressure,
                **plant.valve.flow_arguments())
            flows.append(inflow - outflow)
        return ca.Function("valve_flow", [x], [ca.vertcat(*flows)], ["x"], ["m_dot"])

    def mean_edge_flow(self, pressures) -> np.ndarray:
        """Mean of the full-opening filling and venting flows (kg/s) at absolute pressures:
        the valve gain of the linearization at the closed centre (pamarm.controllers.linearize)."""
        fill, vent = self.edge_flows(pressures)
        return 0.5 * (fill + vent)

    def edge_flows(self, pressures):
        """(filling, venting) mass flows (kg/s) of fully open edges at absolute pressures."""
        plant = self.plant
        p = np.asarray(pressures, dtype=float)
        flow = plant.valve.flow_arguments()
        fill = np.asarray(orifice_mass_flow(plant.supply_pressure, p, **flow), dtype=float)
        vent = np.asarray(orifice_mass_flow(p, plant.valve.exhaust_pressure, **flow), dtype=float)
        return fill, vent

    def reset(self):
        """Nothing to reset: the law has no internal state."""

    def commands(self, x, p_set, v_ff=None) -> np.ndarray:
        """Clipped valve commands for state x, set points p_set (absolute Pa), rates v_ff."""
        v_ff = np.zeros(self.n) if v_ff is None else v_ff
        u = np.asarray(self.law(x, p_set, v_ff)).ravel()
        return np.clip(u, -self.limit, self.limit)

    def command(self, measurement, reference) -> np.ndarray:
        """Valve commands for the state `measurement` and set points (+ rates) `reference`."""
        x = _vector("measurement", measurement, self.layout.size)
        reference = np.ravel(np.asarray(reference, dtype=float))
        if reference.size not in (self.n, 2 * self.n):
            raise InputError("reference", reference.tolist(),
                             f"{self.n} set points (Pa) or {2 * self.n} set points and rates")
        reference = _vector("reference", reference, reference.size)
        v_ff = reference[self.n:] if reference.size == 2 * self.n else None
        return self.commands(x, reference[:self.n] + self.reference_offset, v_ff)

    def advance(self, measurement, reference):
        """No internal state to move on."""

    def step(self, measurement, reference) -> np.ndarray:
        return self.command(measurement, reference)

    def save_state(self):
        return None

    def restore_state(self, token):
        """Nothing to restore."""
