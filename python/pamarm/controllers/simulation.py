"""Closed-loop simulation of the nonlinear actuated arm under a discrete controller.

A plain sampled-data loop: at each sample the controller reads a measurement of the state
and the reference, its command is held over dt (zero-order hold) while CVODES integrates
ActuatedArm.ode with the payload mass as an input (PayloadPlant), so a payload may change
mid-run.
"""

import numpy as np
import pandas as pd

from ..errors import InputError, require_positive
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
