"""The model-following pressure loop (pamarm.controllers.following): its reference model is
the optimizer's set-point model solved exactly, and bad options are refused naming them.
How well the chambers follow it in the co-simulation: tests/test_reach_cosim.py."""

from pathlib import Path

import numpy as np
import pytest
from scipy.integrate import solve_ivp

from pamarm.arm.build import ArmBuild
from pamarm.controllers import ModelFollowingLoop
from pamarm.controllers.following import reference_pressures
from pamarm.errors import InputError
from pamarm.plant import ActuatedArm
from pamarm.scenarios.blocks import make_block
from pamarm.scenarios.spec import load_scenario
from pamarm.units import P_ATM

SCENARIO = Path(__file__).resolve().parents[1] / "scenarios" / "reach_target.toml"
TAU = 0.05
SET_TIMES = np.array([0.0, 0.04, 0.08, 0.12])
SET_POINTS = P_ATM + np.array([[50e3, 0.0], [200e3, 10e3], [20e3, 300e3], [0.0, 0.0]])


def test_reference_pressures_solve_the_set_point_model():
    """Against an independent integration of p' = (u - p) / tau with u held (RK45, 1e-10)."""
    p0 = np.array([P_ATM + 5e3, P_ATM])
    times = np.linspace(0.0, 0.2, 41)

    def rate(t, p):
        k = np.searchsorted(SET_TIMES, t, side="right") - 1
        return (SET_POINTS[k] - p) / TAU

    exact = np.column_stack([solve_ivp(rate, (0.0, 0.2), p0, t_eval=times, rtol=1e-10, atol=1e-6,
                                       max_step=1e-3).y]).T
    model = reference_pressures(times, SET_TIMES, SET_POINTS, p0, TAU)
    assert np.max(np.abs(model - exact)) < 1.0            # Pa, of 300 kPa steps
    assert np.ptp(model[:, 1]) > 1e5


@pytest.fixture(scope="module")
def plant():
    return ActuatedArm.from_build(ArmBuild())


def test_the_loops_reference_is_the_model_with_the_set_points_held(plant):
    """Advanced sample by sample with the set points of each sample, the loop's reference
    is the exact model from the measured pressures of the first sample, the set points
    held over each sample as a playback block holds them (a jump acts from its sample on)."""
    dt, n = 1e-3, plant.n
    loop = ModelFollowingLoop(plant, dt, TAU)
    x = plant.hanging_state()
    x[plant.layout.p] = P_ATM + 2e3
    rows = np.zeros((SET_POINTS.shape[0], n))
    rows[:, :2] = SET_POINTS - P_ATM
    rows[:, 2:] = 30e3
    rows += P_ATM
    samples = np.arange(1, 161) * dt
    references = []
    for t in samples:
        loop.advance(x, rows[np.searchsorted(SET_TIMES, t + 1e-12, side="right") - 1])
        references.append(loop.reference)
    references = np.array(references)
    model = reference_pressures(samples, SET_TIMES, rows, x[plant.layout.p], TAU)
    assert np.max(np.abs(references - model)) < 1e-3                  # Pa
    late = reference_pressures(samples, SET_TIMES + dt, rows, x[plant.layout.p], TAU)
    assert np.max(np.abs(references - late)) > 1e3                     # a sample late: kPa off


def test_bad_options_are_refused_naming_them():
    scenario = load_scenario(SCENARIO)
    for key, value in (("feedback_time", "-2ms"), ("time_constant", "0s")):
        bad = scenario.override({f"blocks.loop.{key}": value})
        spec = next(b for b in bad.blocks if b.name == "loop")
        with pytest.raises(InputError, match=f"blocks.loop.{key}"):
            make_block(bad, spec)
