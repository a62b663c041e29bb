"""The actuated arm as one CasADi system: arm dynamics, PAM chambers, valves and supply.

Each PAM k has a chamber (absolute pressure p_k, volume from its braid geometry, Seed
Eqs. 3.6-3.10) filled and vented by its own 5/3-way proportional valve (spool s_k,
command u_k) from one regulated supply. States x = [q; qd; p; s] (4 n, parts named by
StateLayout), inputs u = valve commands (n), parameter: payload mass. The arm part follows
pamarm.arm.dynamics (M q'' + C q' + G = -F(L, p - P_ATM) - D q'), the air part
pamarm.pneumatics.

Two forms of the same equations: `ode(x, u, payload)` (explicit, for integration) and
`implicit(x, a, u, payload)` (the arm's accelerations a as unknowns, M(q) a - rhs = 0, so
that an optimizer never differentiates M^-1), plus the pressure set-point variant where a
first-order pressure loop replaces valve and spool (`setpoint_ode`).
"""

from dataclasses import dataclass, field
from functools import cached_property

import casadi as ca
import numpy as np

from .arm.build import ArmBuild
from .arm.description import PAMS_PER_SECTION
from .arm.dynamics import ArmModel
from .arm.statics import P_MAX_GAUGE, PressureRamp, dead_band_tops, forward_statics
from .errors import InputError, require_positive
from .pneumatics.chamber import ChamberParameters
from .pneumatics.valve import ValveParameters, mpye_class_valve, proportional_valve_flows, spool_rate
from .units import P_ATM

DEFAULT_SUPPLY_GAUGE = 600.0e3
"""Regulated supply (gauge Pa): just under the seed's 621 kPa test limit."""

STATE_UNITS = {"q": "m", "qd": "m/s", "p": "Pa", "s": "1"}
"""Unit of each part of the actuated arm's state."""


@dataclass(frozen=True)
class StateLayout:
    """Where each part of the actuated arm's state vector sits, so that code takes x[layout.p]
    instead of counting offsets (x[2 * n:3 * n]).

    x = [q; qd; p; s], n entries each (one per PAM): length changes q (m), their rates qd
    (m/s), absolute chamber pressures p (Pa), valve spools s (1). The set-point variant
    (spool=False) has no valves: x = [q; qd; p], a prefix of the full state.
    """

    n: int
    spool: bool = True

    @property
    def q(self) -> slice:
        return slice(0, self.n)

    @property
    def qd(self) -> slice:
        return slice(self.n, 2 * self.n)

    @property
    def p(self) -> slice:
        return slice(2 * self.n, 3 * self.n)

    @property
    def s(self) -> slice:
        """The spools; AttributeError in the set-point layout, which has none."""
        if not self.spool:
            raise AttributeError("the set-point state [q; qd; p] has no valve spools")
        return slice(3 * self.n, 4 * self.n)

    @property
    def arm(self) -> slice:
        """[q; qd]: the ArmModel's own state (the arm FMU's continuous states)."""
        return slice(0, 2 * self.n)

    @property
    def parts(self) -> dict:
        """{"q": slice, "qd": ..., "p": ..., "s": ...} in state order ("s" only with spools)."""
        names = ("q", "qd", "p", "s") if self.spool else ("q", "qd", "p")
        return {name: getattr(self, name) for name in names}

    @property
    def size(self) -> int:
        return len(self.parts) * self.n

    def names(self) -> list:
        """Signal names of the state entries, 1-based per PAM: q[1].. qd[1].. p[1].. s[1]..
        (as the co-simulation's model-based blocks name their measurements)."""
        return [f"{part}[{k + 1}]" for part in self.parts for k in range(self.n)]

    def units(self) -> list:
        """The unit of each state entry (STATE_UNITS), in the order of names()."""
        return [STATE_UNITS[part] for part in self.parts for _ in range(self.n)]


@dataclass
class ActuatedArm:
    """An ArmModel driven through one valve and chamber per PAM from a regulated supply.

    supply_pressure is absolute (Pa); tubing_volume (m^3) is added to every chamber;
    pressure_time_constant (s) is the closed pressure loop of the set-point variant.
    """

    model: ArmModel
    valve: ValveParameters = field(default_factory=mpye_class_valve)
    supply_pressure: float = P_ATM + DEFAULT_SUPPLY_GAUGE
    polytropic_exponent: float = 1.0
    tubing_volume: float = 0.0
    pressure_time_constant: float = 0.05

    def __post_init__(self):
        if not isinstance(self.model, ArmModel):
            raise InputError("model", type(self.model).__name__, "an ArmModel")
        if not isinstance(self.valve, ValveParameters):
            raise InputError("valve", type(self.valve).__name__, "ValveParameters")
        require_positive("supply_pressure", self.supply_pressure)
        require_positive("pressure_time_constant", self.pressure_time_constant)
        self.n = self.model.n_q
        self.chambers = [ChamberParameters(pam=self.model.pams[k // PAMS_PER_SECTION],
                                           polytropic_exponent=self.polytropic_exponent,
                                           tubing_volume=self.tubing_volume)
                         for k in range(self.n)]
        self.rest_lengths = np.array([s.rest_length for s in self.model.description.sections
                                      for _ in range(PAMS_PER_SECTION)])

    @classmethod
    def from_build(cls, build: ArmBuild, **options) -> "ActuatedArm":
        """The actuated arm of an arm build description (the arm FMU's build keys): the one
        plant factory of the optimizer, the co-simulation's model-based blocks and the sweeps.
        options: valve, supply_pressure (absolute Pa), tubing_volume, ..."""
        if not isinstance(build, ArmBuild):
            raise InputError("build", type(build).__name__, "an ArmBuild")
        return cls(build.model(), **options)

    # --- symbols and shared expressions --------------------------------------------------

    @cached_property
    def _symbols(self):
        n = self.n
        return (ca.SX.sym("q", n), ca.SX.sym("qd", n), ca.SX.sym("p", n), ca.SX.sym("s", n),
                ca.SX.sym("u", n), ca.SX.sym("a", n))

    @property
    def layout(self) -> StateLayout:
        """The state of `ode`, `implicit` and `simulate` (valve commands): x = [q; qd; p; s]."""
        return StateLayout(self.n)

    @property
    def setpoint_layout(self) -> StateLayout:
        """The state of the set-point variant (`setpoint_ode`, `setpoint_implicit`): x = [q; qd; p]."""
        return StateLayout(self.n, spool=False)

    @property
    def payload(self) -> float:
        return self.model.description.payload_mass

    def _lagrange_residual(self, q, qd, a, p):
        """ArmModel.residual at absolute chamber pressures p: M a + C qd + G + F(L, p - P_ATM)
        + D qd (Seed Eq. 6.24), zero on motions."""
        return self.model.residual(ca.vertcat(q, qd), ca.vertcat(p - P_ATM, self.payload), a)

    def _air_terms(self, q, qd, p, s):
        """Chamber pressure rates dp/dt and the supply mass flow drawn (kg/s)."""
        rates, drawn = [], 0.0
        for k, chamber in enumerate(self.chambers):
            length = self.rest_lengths[k] + q[k]
            inflow, outflow = proportional_valve_flows(
                s[k], self.supply_pressure, p[k], self.valve.exhaust_pressure,
                **self.valve.flow_arguments())
            rates.append(chamber.pressure_rate(p[k], inflow - outflow, length, qd[k]))
            drawn = drawn + inflow
        return ca.vertcat(*rates), drawn

    # --- public Functions ----------------------------------------------------------------

    @cached_property
    def ode(self) -> ca.Function:
        """xdot = f(x, u) with x = [q; qd; p; s], explicit in the accelerations."""
        q, qd, p, s, u, _ = self._symbols
        arm = self.model.ode(ca.vertcat(q, qd), ca.vertcat(p - P_ATM, self.payload))
        pressure_rate, _ = self._air_terms(q, qd, p, s)
        xdot = ca.vertcat(arm, pressure_rate, spool_rate(s, u, self.valve.time_constant))
        return ca.Function("actuated_arm_ode", [ca.vertcat(q, qd, p, s), u], [xdot],
                           ["x", "u"], ["xdot"], {"cse": True})

    @cached_property
    def implicit(self) -> ca.Function:
        """(xdot, residual, supply flow) at (x, a, u): xdot uses a for q'', and the
        Euler-Lagrange residual must vanish (the dynamics without M^-1)."""
        q, qd, p, s, u, a = self._symbols
        pressure_rate, drawn = self._air_terms(q, qd, p, s)
        xdot = ca.vertcat(qd, a, pressure_rate, spool_rate(s, u, self.valve.time_constant))
        return ca.Function("actuated_arm_implicit", [ca.vertcat(q, qd, p, s), a, u],
                           [xdot, self._lagrange_residual(q, qd, a, p), drawn],
                           ["x", "a", "u"], ["xdot", "residual", "supply_flow"], {"cse": True})

    @cached_property
    def setpoint_implicit(self) -> ca.Function:
        """The set-point variant: x = [q; qd; p], u = pressure set points (absolute Pa),
        dp/dt = (u - p) / tau; outputs as `implicit` (supply flow from the ideal gas law)."""
        q, qd, p, _, u, a = self._symbols
        pressure_rate = (u - p) / self.pressure_time_constant
        drawn = 0.0
        for k, chamber in enumerate(self.chambers):
            length = self.rest_lengths[k] + q[k]
            volume = chamber.volume(length)
            mass_rate = (pressure_rate[k] * volume + p[k] * chamber.volume_rate(length, qd[k])) \
                / (chamber.polytropic_exponent * 287.05 * chamber.temperature)
            drawn = drawn + ca.fmax(mass_rate, 0.0)
        xdot = ca.vertcat(qd, a, pressure_rate)
        return ca.Function("setpoint_implicit", [ca.vertcat(q, qd, p), a, u],
                           [xdot, self._lagrange_residual(q, qd, a, p), drawn],
                           ["x", "a", "u"], ["xdot", "residual", "supply_flow"], {"cse": True})

    @cached_property
    def setpoint_ode(self) -> ca.Function:
        """xdot = f(x, u) of the set-point variant: x = [q; qd; p], u = pressure set points
        (absolute Pa), dp/dt = (u - p) / tau; explicit in the accelerations."""
        q, qd, p, _, u, _ = self._symbols
        arm = self.model.ode(ca.vertcat(q, qd), ca.vertcat(p - P_ATM, self.payload))
        xdot = ca.vertcat(arm, (u - p) / self.pressure_time_constant)
        return ca.Function("setpoint_ode", [ca.vertcat(q, qd, p), u], [xdot], ["x", "u"],
                           ["xdot"], {"cse": True})

    def hanging_state(self, payload: float | None = None) -> np.ndarray:
        """x at the hanging equilibrium at rest, valves closed, every chamber at its
        pressure_floor (pre-charged to its PAM's dead band; zero gauge without one), carrying
        `payload` (kg; default the plant's own, `payload`)."""
        floor = self.pressure_floor
        mass = self.payload if payload is None else payload
        q = forward_statics(self.model, floor, mass).q if np.any(floor > 0.0) \
            else PressureRamp(self.model, mass).q
        return np.concatenate([q, np.zeros(self.n), P_ATM + floor, np.zeros(self.n)])

    @property
    def pressure_limit(self) -> float:
        """The highest gauge pressure (Pa) a plan may ask of the chambers: the seed's 621 kPa
        or the supply's gauge pressure, whichever is lower."""
        return min(P_MAX_GAUGE, self.supply_pressure - P_ATM)

    @property
    def pressure_floor(self) -> np.ndarray:
        """The lowest gauge pressure (n,) a plan or the MPC holds each chamber at: the top of
        its PAM's dead band, P_DB plus the smooth corner's width (Seed Eq. 2.3,
        pamarm.pam.force_balance.corrected_pressure), 0 for a PAM without one. Below it the
        pressure term is zero, so a set point there moves the arm only through the bladder
        law's pressure slope and no gradient sees it; chambers held there respond at once,
        as a PAM at its bias pressure does."""
        return dead_band_tops(self.model)

    def step_integrator(self, dt, rtol=1e-10, atol=1e-12, controls="valve") -> ca.Function:
        """CVODES (BDF) over one step dt with the command held: step(x0=x, p=u)["xf"], u
        valve commands, or absolute pressure set points with controls="setpoint"."""
        if controls not in ("valve", "setpoint"):
            raise InputError("controls", controls, "'valve' or 'setpoint'")
        ode = self.ode if controls == "valve" else self.setpoint_ode
        x = ca.SX.sym("x", ode.size1_in(0))
        u = ca.SX.sym("u", self.n)
        return ca.integrator("actuated_arm_step", "cvodes", {"x": x, "p": u, "ode": ode(x, u)},
                             0.0, dt, {"abstol": atol, "reltol": rtol, "max_num_steps": 100000})

    def simulate(self, x0, commands, dt, rtol=1e-10, atol=1e-12, controls="valve"):
        """Integrate the explicit ODE with CVODES (BDF), commands held over each dt step.

        commands: (steps, n) valve commands, or absolute pressure set points with
        controls="setpoint" (x = [q; qd; p]). Returns the states at the step ends (steps+1).
        """
        commands = np.atleast_2d(np.asarray(commands, dtype=float))
        step = self.step_integrator(dt, rtol, atol, controls)
        states = [np.asarray(x0, dtype=float)]
        for command in commands:
            states.append(np.asarray(step(x0=states[-1], p=command)["xf"]).ravel())
        return np.array(states)
