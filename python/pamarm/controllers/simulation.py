"""Closed-loop simulation of the nonlinear actuated arm under a discrete controller.

A plain sampled-data loop: at each sample the controller reads a measurement of the state
and the reference, its command is held over dt (zero-order hold) while CVODES integrates
ActuatedArm.ode with the payload mass as an input (PayloadPlant), so a payload may change
mid-run. track_plan: a planned reach tracked by the NMPC on the set-point model.
"""

import numpy as np
import pandas as pd

from ..errors import InputError, require_positive
from ..units import P_ATM
from .linearize import PayloadPlant, pam_labels, state_names


def closed_loop(plant, controller, x0, references, payloads, dt: float, *,
                measure=None, rtol: float = 1e-6, atol: float = 1e-8) -> pd.DataFrame:
    """Run `controller.step(measure(x), reference)` against the nonlinear plant.

    plant: ActuatedArm; references: (steps, m) or one reference for all steps; payloads:
    (steps,) payload mass per step (kg) or one value; measure: x -> measurement (default
    the whole state). Returns a DataFrame indexed by time (steps + 1 rows): the states,
    tip_x/y/z (m) and the commands u11.. applied over the following step (NaN in the last row).
    """
    dt = require_positive("dt", dt)
    payloads = np.atleast_1d(np.asarray(payloads, dtype=float))
    references = np.atleast_2d(np.asarray(references, dtype=float))
    steps = max(payloads.size, references.shape[0])
    if payloads.size == 1:
        payloads = np.full(steps, payloads[0])
    if references.shape[0] == 1:
        references = np.repeat(references, steps, axis=0)
    if payloads.size != steps or references.shape[0] != steps:
        raise InputError("references/payloads", (references.shape[0], payloads.size),
                         "the same number of steps (or one value)")
    if np.any(payloads < 0.0) or not np.all(np.isfinite(payloads)):
        raise InputError("payloads", payloads.tolist(), "finite masses >= 0 (kg)")
    measure = measure or (lambda x: x)
    step = PayloadPlant(plant).integrator(dt, rtol, atol)
    n = plant.n
    states = [np.asarray(x0, dtype=float)]
    commands = []
    for k in range(steps):
        u = np.asarray(controller.step(measure(states[-1]), references[k]), dtype=float)
        commands.append(u)
        result = step(x0=states[-1], p=np.concatenate([u, [payloads[k]]]))
        states.append(np.asarray(result["xf"]).ravel())
    states = np.array(states)
    tips = np.asarray(plant.model.tip_position.map(steps + 1)(states[:, plant.layout.q].T)).T
    frame = pd.DataFrame(states, columns=state_names(n))
    frame[["tip_x", "tip_y", "tip_z"]] = tips
    frame[[f"u{label}" for label in pam_labels(n)]] = np.vstack([commands,
                                                                 np.full((1, n), np.nan)])
    frame["payload"] = np.append(payloads, payloads[-1])
    frame.index = pd.Index(dt * np.arange(steps + 1), name="time")
    return frame


def track_plan(plant, trajectory, settings=None, hold: float = 1.0, rtol: float = 1e-8,
               atol: float = 1e-10) -> dict:
    """A plan (pamarm.optimize.OptimalTrajectory with set points) tracked by the NMPC on the
    plant's set-point model (ActuatedArm.setpoint_ode: the ideal pressure loop, integrated by
    CVODES over each sample with the MPC's set points held), for the plan's duration and
    `hold` seconds more, from the plan's start. The MPC (RtiMpc, `settings` or MpcSettings
    with the plant's pressure time constant) tracks the plan's tip path (PlannedPath).
    Returns rest (m: the tip at the end against the plan's final tip), path (m: the largest
    distance from the planned tip at the plan's nodes that are samples), the tips (samples
    + 1, 3) at the sample times and the MPC's solve times (s)."""
    from .mpc import MpcSettings, RtiMpc
    from .targets import PlannedPath

    settings = settings or MpcSettings(time_constant=plant.pressure_time_constant)
    path = PlannedPath(trajectory.time, trajectory.tip)
    mpc = RtiMpc(plant, path, settings)
    dt = settings.dt
    step = plant.step_integrator(dt, rtol, atol, controls="setpoint")
    state = np.asarray(trajectory.states[0], dtype=float)
    spool = np.zeros(plant.n)
    samples = int(round((trajectory.time[-1] + hold) / dt))
    times = dt * np.arange(samples + 1)
    tips = [np.asarray(plant.model.tip_position(state[:plant.n])).ravel()]
    for k in range(samples):
        command = mpc.solve(times[k], np.concatenate([state, spool]))
        mpc.advance()
        state = np.asarray(step(x0=state, p=command + P_ATM)["xf"]).ravel()
        tips.append(np.asarray(plant.model.tip_position(state[:plant.n])).ravel())
    tips = np.array(tips)
    at_nodes = [int(round(t / dt)) for t in trajectory.time if abs(t / dt - round(t / dt)) < 1e-9]
    planned = path.positions(times[at_nodes])
    return {"rest": float(np.linalg.norm(tips[-1] - trajectory.tip[-1])),
            "path": float(np.max(np.linalg.norm(tips[at_nodes] - planned, axis=1))),
            "tips": tips, "solve_times": np.array(mpc.solve_times)}
