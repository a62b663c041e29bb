"""Equilibria of the actuated arm and its linearization into a python-control StateSpace.

An equilibrium holds a static pose (pamarm.arm.statics: Seed Eqs. 5.21-5.22, 6.24 at rest)
with its chamber pressures; with closed-centre valves the chambers are closed at spool 0,
so x0 = [q0; 0; P0 + P_ATM; 0], u0 = 0 is a rest point of ActuatedArm.ode. A and B come from
CasADi AD of that ODE. At the closed centre the valve flow is not differentiable in the
spool (filling edge for s > 0, venting edge for s < 0); CasADi splits the derivative of
fmax at the tie, which gives the mean of the two edge gains, as central differences do.

The payload enters as a disturbance input: the plant's ODE with its arm part re-evaluated
at another payload mass (ArmModel.ode takes the payload in u).
"""

from dataclasses import dataclass
from functools import cached_property

import casadi as ca
import control
import numpy as np

from ..arm.description import PAMS_PER_SECTION
from ..arm.statics import StaticSolution, forward_statics, inverse_statics
from ..errors import InputError, require_nonnegative
from ..plant import ActuatedArm
from ..units import P_ATM


def pam_labels(n_q: int) -> list:
    """'11', '12', ... '33': section index then PAM index, 1-based, one per coordinate."""
    return [f"{k // PAMS_PER_SECTION + 1}{k % PAMS_PER_SECTION + 1}" for k in range(n_q)]


class PayloadPlant:
    """ActuatedArm.ode with the payload mass as an input: f(x, u, payload) -> xdot.

    The arm rows are those of ArmModel.ode (payload inertia and weight from its input);
    the chamber and spool rows do not depend on the payload.
    """

    def __init__(self, plant: ActuatedArm):
        if not isinstance(plant, ActuatedArm):
            raise InputError("plant", type(plant).__name__, "an ActuatedArm")
        self.plant = plant
        self.n, self.layout = plant.n, plant.layout

    @cached_property
    def ode(self) -> ca.Function:
        """xdot = f(x, u, payload) (x = [q; qd; p; s], u valve commands, payload kg)."""
        layout = self.layout
        x, u, mass = ca.SX.sym("x", layout.size), ca.SX.sym("u", self.n), ca.SX.sym("payload")
        arm_state = x[layout.arm]
        gauge = x[layout.p] - P_ATM
        model = self.plant.model
        correction = model.ode(arm_state, ca.vertcat(gauge, mass)) \
            - model.ode(arm_state, ca.vertcat(gauge, self.plant.payload))
        xdot = self.plant.ode(x, u)
        xdot[layout.arm] += correction
        return ca.Function("actuated_arm_payload_ode", [x, u, mass], [xdot],
                           ["x", "u", "payload"], ["xdot"], {"cse": True})

    @cached_property
    def jacobians(self) -> ca.Function:
        """(A, B, B_payload) = d xdot / d (x, u, payload) by CasADi AD."""
        x, u, mass = ca.SX.sym("x", self.layout.size), ca.SX.sym("u", self.n), ca.SX.sym("payload")
        xdot = self.ode(x, u, mass)
        return ca.Function("actuated_arm_jacobians", [x, u, mass],
                           [ca.jacobian(xdot, x), ca.jacobian(xdot, u),
                            ca.jacobian(xdot, mass)],
                           ["x", "u", "payload"], ["A", "B", "B_payload"])

    def integrator(self, dt: float, rtol: float = 1e-6, atol: float = 1e-8):
        """CVODES over one step dt with (u, payload) held: call with x0 and p=[u; payload]."""
        n = self.n
        x, w = ca.SX.sym("x", self.layout.size), ca.SX.sym("w", n + 1)
        return ca.integrator("actuated_arm_payload_step", "cvodes",
                             {"x": x, "p": w, "ode": self.ode(x, w[:n], w[n])}, 0.0, dt,
                             {"abstol": atol, "reltol": rtol, "max_num_steps": 100000})


@dataclass
class Equilibrium:
    """A rest point of the actuated arm: state x (4 n), commands u (n), payload (kg).

    statics is the StaticSolution it came from (pose, gauge pressures, stability); tip (m).
    """

    x: np.ndarray
    u: np.ndarray
    payload: float
    statics: StaticSolution

    @property
    def tip(self) -> np.ndarray:
        return self.statics.tip


def equilibrium(plant: ActuatedArm, *, tip=None, pressures=None, payload=None) -> Equilibrium:
    """The equilibrium holding a tip position (inverse_statics, minimum pressure between the
    plant's pressure_floor and pressure_limit) or given gauge pressures (forward_statics),
    valves at their closed centre (spool 0, command 0).

    payload (kg) defaults to the plant's description payload.
    """
    payload = plant.payload if payload is None else require_nonnegative("payload", payload)
    if (tip is None) == (pressures is None):
        raise InputError("target", {"tip": tip, "pressures": pressures},
                         "either a tip position (m) or gauge pressures (Pa)")
    if tip is not None:
        statics = inverse_statics(plant.model, tip=tip, payload=payload,
                                  pressure_max=plant.pressure_limit,
                                  pressure_min=plant.pressure_floor)
    else:
        statics = forward_statics(plant.model, pressures, payload)
    n = plant.n
    x = np.concatenate([statics.q, np.zeros(n), statics.pressures + P_ATM, np.zeros(n)])
    return Equilibrium(x=x, u=np.zeros(n), payload=payload, statics=statics)


def state_names(n_q: int) -> list:
    """q11.., qd11.., p11.., s11..: length changes, rates, absolute pressures, spools."""
    labels = pam_labels(n_q)
    return [f"{kind}{label}" for kind in ("q", "qd", "p", "s") for label in labels]


def linearize(plant: ActuatedArm, point: Equilibrium, *, payload_input: bool = True,
              pressure_outputs: bool = True) -> control.StateSpace:
    """Linear model dx' = A dx + B du (+ B_w dpayload) about an equilibrium.

    States as state_names(); inputs u11.. (valve commands) and, with payload_input,
    'payload' (kg); outputs tip_x, tip_y, tip_z (m, Jacobian of ArmModel.tip_position)
    and, with pressure_outputs, p11.. (absolute Pa). Deviations from the equilibrium.
    """
    if not isinstance(point, Equilibrium):
        raise InputError("point", type(point).__name__, "an Equilibrium")
    payload_plant = PayloadPlant(plant)
    A, B, Bw = (np.asarray(m) for m in payload_plant.jacobians(point.x, point.u, point.payload))
    n, layout = plant.n, plant.layout
    q = ca.SX.sym("q", n)
    tip_jacobian = ca.Function("tip_jacobian", [q], [ca.jacobian(plant.model.tip_position(q), q)])
    C_tip = np.zeros((3, layout.size))
    C_tip[:, layout.q] = np.asarray(tip_jacobian(point.x[layout.q]))
    rows, outputs = [C_tip], ["tip_x", "tip_y", "tip_z"]
    labels = pam_labels(n)
    if pressure_outputs:
        C_pressure = np.zeros((n, layout.size))
        C_pressure[:, layout.p] = np.eye(n)
        rows.append(C_pressure)
        outputs += [f"p{label}" for label in labels]
    C = np.vstack(rows)
    inputs = [f"u{label}" for label in labels]
    if payload_input:
        B = np.hstack([B, Bw])
        inputs.append("payload")
    D = np.zeros((C.shape[0], B.shape[1]))
    return control.ss(A, B, C, D, states=state_names(n), inputs=inputs, outputs=outputs,
                      name="actuated_arm_linear")
