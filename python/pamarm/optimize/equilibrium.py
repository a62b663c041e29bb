"""Optimal reaches through equilibria: the plan on the arm's statics plus the chamber dynamics.

Singular perturbation of the full plant (pamarm.plant.ActuatedArm) in both of its fast time
scales, the inertia-damping modes (about 37 us) and the relaxation into the static balance
through the damping (10-30 ms), leaves every point of a reach a static equilibrium,

    G(q) + F(L0 + q, p - P_ATM) = 0        (Seed Eqs. 5.21-5.22, 6.24 at rest),

with the chambers on the plant's set-point loop dp/dt = (u - p) / tau. On this model the
reach separates into three exact solves:

- the end: the target's minimum-pressure equilibrium, min sum P subject to the balance and
  the tip, every chamber at least at its PAM's dead band (pamarm.arm.statics.inverse_statics,
  IPOPT on 18 variables; ActuatedArm.pressure_floor);
- the chambers: a chamber below its dead band is filled to it in the first interval (no
  force: the arm hardly moves), then each pressure follows the minimum-jerk path from its
  start (or its dead band) to its end value (the
  quintic smooth step, which minimizes the integral of the squared third derivative among
  paths at rest in rate and acceleration at both ends; Flash and Hogan 1985), completed one
  interval before the end; the set points are the loop inverted exactly from node to node,
  clipped to the plant's range (0..621 kPa gauge, or the supply's pressure if lower), and
  the node pressures are what the clipped set points give;
- the arm: the equilibrium at each node's pressures (Newton from the secant through the
  previous two nodes; continuation from the previous node reaches the same ones).

The plan has no inertia. Played open loop, the arm's lightly damped swinging modes (1.3-1.6
Hz, damping ratio about 0.07) ring around it; the NMPC (pamarm.controllers.mpc) tracking the
plan's tip path corrects what the reduction leaves (scenarios/reach_tracked.toml,
docs/optimize.md).
"""

import time

import numpy as np

from ..arm.statics import P_MAX_GAUGE, inverse_statics, static_balance
from ..errors import InputError, NoSolutionError, require_integer
from ..plant import ActuatedArm
from ..units import P_ATM
from .ocp import OptimalTrajectory, ReachTarget, smooth_step, tip_reach_start


def minimum_jerk(start, end, fractions):
    """Pressures (len(fractions), n) on the minimum-jerk path from `start` to `end`: the
    quintic smooth step of the fraction of the ramp done (clipped to [0, 1])."""
    blend = smooth_step(np.clip(np.asarray(fractions, dtype=float), 0.0, 1.0))[0]
    return np.asarray(start)[None, :] + blend[:, None] * (np.asarray(end) - np.asarray(start))[None, :]


def loop_setpoints(nodes, decay, pressure_max=P_MAX_GAUGE):
    """Set points (N, n), held over each interval, that take the exact set-point loop
    p_{k+1} = u_k + (p_k - u_k) decay through the node pressures (N + 1, n) (absolute Pa),
    clipped to 0..pressure_max gauge, with the node pressures they give (N + 1, n)."""
    wanted = (nodes[1:] - decay * nodes[:-1]) / (1.0 - decay)
    setpoints = np.clip(wanted, P_ATM, P_ATM + pressure_max)
    reached = [nodes[0]]
    for u in setpoints:
        reached.append(u + (reached[-1] - u) * decay)
    return setpoints, np.array(reached)


class EquilibriumReach:
    """The reach planned through equilibria (module docstring) for one actuated arm.

    intervals: set-point intervals (each set point held over one; the chambers' ramp ends
    one interval before the final time); compiled, progress: accepted for the interface of
    the other formulations (pamarm.optimize.FORMULATIONS); the solve compiles nothing and
    is too short to report progress.
    """

    controls = "setpoint"
    objective = "effort"

    def __init__(self, plant: ActuatedArm, intervals: int = 50, *, compiled: bool = True,
                 progress=None):
        if not isinstance(plant, ActuatedArm):
            raise InputError("plant", type(plant).__name__, "an ActuatedArm")
        self.intervals = require_integer("intervals", intervals, 2)
        self.plant, self.n, self.layout = plant, plant.n, plant.setpoint_layout
        self.balance = static_balance(plant.model).compile()

    def solve(self, target: ReachTarget, x0=None, warm=None) -> OptimalTrajectory:
        """Plan a ReachTarget (tip and duration; no orientation, angles or waypoints) from x0
        (default: hanging at rest, zero gauge pressure; its q and p are used). warm: a
        previous OptimalTrajectory of this arm, whose end equilibrium starts the inverse
        statics. Raises NoSolutionError, with the nearest reachable pose, for an unreachable
        target, and when an equilibrium along the path cannot be found."""
        x0 = tip_reach_start(target, x0, self.plant, "equilibrium")
        plant, layout, N = self.plant, self.layout, self.intervals
        started = time.perf_counter()
        statics = inverse_statics(plant.model, tip=target.tip, payload=plant.payload,
                                  start=None if warm is None else warm.statics,
                                  pressure_max=plant.pressure_limit,
                                  pressure_min=plant.pressure_floor)
        times = np.linspace(0.0, target.duration, N + 1)
        start = np.maximum(x0[layout.p], plant.pressure_floor + P_ATM)
        ramp = minimum_jerk(start, statics.pressures + P_ATM, np.arange(N + 1) / (N - 1))
        ramp[0] = x0[layout.p]
        decay = float(np.exp(-target.duration / N / plant.pressure_time_constant))
        commands, pressures = loop_setpoints(ramp, decay, plant.pressure_limit)
        poses = self._equilibria(x0[layout.q], pressures, statics)
        rates = np.gradient(poses, times, axis=0)
        rates[0], rates[-1] = x0[layout.qd], 0.0       # the plan starts at x0 and ends at rest
        states = np.hstack([poses, rates, pressures])
        tip = np.asarray(plant.model.tip_position.map(N + 1)(poses.T)).T
        return OptimalTrajectory(
            time=times, states=states, commands=commands, tip=tip, target=target,
            controls=self.controls, objective=self.objective, success=True,
            iterations=statics.iterations, solve_seconds=time.perf_counter() - started,
            air_mass=float("nan"), statics=statics)

    def _equilibria(self, q0, pressures, statics):
        """The equilibrium (N + 1, n) at each node's absolute pressures; the last nodes end
        on the inverse statics' when their pressures are the statics' (the ramp's end, not
        clipped). Newton starts from the secant through the previous two nodes, scaled by the
        pressure step (the ramp's chambers move together: about two Newton steps a node
        instead of three), and again from the previous node where that fails."""
        gauge = pressures - P_ATM
        poses = [np.asarray(q0, dtype=float)]
        for k, P in enumerate(gauge[1:], 1):
            if np.max(np.abs(P - statics.pressures)) <= 1e-6:
                poses.append(statics.q)
                continue
            guesses = [poses[-1]]
            if k >= 2:
                previous = gauge[k - 1] - gauge[k - 2]
                scale = np.dot(previous, previous)
                if scale > 0.0:
                    ratio = np.dot(P - gauge[k - 1], previous) / scale
                    guesses.insert(0, poses[-1] + ratio * (poses[-1] - poses[-2]))
            for guess in guesses:
                q, converged, _, residual = self.balance.solve(P, self.plant.payload, guess)
                if converged:
                    break
            else:
                raise NoSolutionError(
                    f"equilibrium reach: no static equilibrium at node {k} of {len(gauge) - 1} "
                    f"(gauge pressures {np.round(P / 1e3, 1).tolist()} kPa; residual "
                    f"{residual:.3g} N): try the collocation formulation")
            poses.append(q)
        return np.array(poses)
