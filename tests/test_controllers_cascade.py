"""Cascade control on the seed's three-section arm: flow-inversion pressure loops inside, tip
LQR on pressure set points outside; linear margins and the nonlinear payload step."""

import numpy as np
import pandas as pd
import pytest

from pamarm.arm.description import default_arm
from pamarm.arm.dynamics import ArmModel
from pamarm.arm.statics import forward_statics
from pamarm.controllers import (Feedforward, PressureInversion, TrackingCascade, cascade_loop,
                                cascade_report, closed_loop, design_cascade, equilibrium,
                                linearize)
from pamarm.errors import InputError
from pamarm.pam.presets import load_preset
from pamarm.plant import ActuatedArm
from pamarm.units import P_ATM

DT = 1e-3
DAMPING = 2.0
"""N s/m per PAM: viscous braid and bladder friction, a few N s/m (docs/controllers.md)."""

DEADBAND = load_preset("small_contractile_1cm").deadband_pressure
"""The arm PAM's dead band (gauge Pa, Seed Eq. 2.3): below it a PAM gives no pressure force."""

NOMINAL = [DEADBAND + p for p in [200e3, 100e3, 100e3] + [100e3] * 6]
"""Gauge pressures of the target pose, the dead band plus an effective pressure on every PAM:
proximal section bent, tip 0.41 m out, 0.64 m down."""


@pytest.fixture(scope="module")
def arm3():
    plant = ActuatedArm(ArmModel(default_arm(3), damping=DAMPING))
    point = equilibrium(plant, pressures=NOMINAL)
    linear = linearize(plant, point)
    return plant, point, linear, design_cascade(linear, point, DT)


def _pressures(run, n):
    return run[[f"p{k // 3 + 1}{k % 3 + 1}" for k in range(n)]].to_numpy()


def test_inner_loops_follow_first_order_response_on_both_edges(arm3):
    plant, point, _, _ = arm3
    n, T = plant.n, 0.01
    step = np.zeros(n)
    step[[0, 3, 6]] = 10e3                  # filling edge
    step[[1, 4, 7]] = -10e3                 # venting edge (3-4x less flow at full opening)
    # (steps small enough that neither edge saturates: 10 kPa / T is below both edge rates)
    p0 = point.x[plant.layout.p]
    reference = p0 + step
    run = closed_loop(plant, PressureInversion(plant, DT, T), point.x, np.tile(reference, (60, 1)),
                      point.payload, DT)
    pressures = _pressures(run, n)
    time = run.index.to_numpy()
    # independent: the ideal loop p' = (p_set - p) / T, delayed by the spool lag and half a sample
    delay = plant.valve.time_constant + 0.5 * DT
    ideal = p0 + step * (1.0 - np.exp(-np.clip(time - delay, 0, None) / T))[:, None]
    moved = [0, 3, 6, 1, 4, 7]
    assert np.max(np.abs(pressures[:, moved] - ideal[:, moved])) < 0.15 * 10e3
    # settled within 1 % of the step beyond what the arm's swing does to the chambers that
    # were not stepped (their volumes move too: about 200-300 Pa at this operating point)
    unmoved = [2, 5, 8]
    swing = np.max(np.abs(pressures[-1, unmoved] - reference[unmoved]))
    assert np.max(np.abs(pressures[-1, moved] - reference[moved])) < 0.01 * 10e3 + swing
    # filling and venting responses are mirror images: the edge gains are divided out (up
    # to 5 % of the step beyond the swing's share, as above)
    rise = pressures[:, 0] - p0[0]
    fall = p0[1] - pressures[:, 1]
    assert np.max(np.abs(rise - fall)) < 0.05 * 10e3 + swing


def test_linear_cascade_is_stable_with_margins(arm3):
    plant, point, linear, design = arm3
    report = cascade_report(design, payload_mass=0.02)
    assert report["max_pole_radius"] < 1.0
    for margins in (report["valve_margins"], report["setpoint_margins"]):
        assert (margins["upper_gain_margin"] > 2.0).all()
        assert (margins["lower_gain_margin"] < 0.5).all()
        assert (margins["phase_margin_deg"] > 30.0).all()
    assert report["payload_final"] < 1e-6 * report["payload_peak"]   # integral action
    # the linear inner law is exact: each closed inner loop passes set points at unit DC gain
    loop = cascade_loop(linear, design.time_constant, DT)
    layout = plant.layout
    rows = slice(0, layout.size)                                # without the tip integral
    A, B = loop.A_inner[rows, rows], loop.B_set[rows]
    dc = np.linalg.solve(np.eye(layout.size) - A, B)[layout.p]
    assert np.allclose(dc, np.eye(layout.n), atol=1e-9)


def test_cascade_holds_tip_within_2mm_after_payload_step(arm3):
    plant, point, _, design = arm3
    n = plant.n
    steps, jump, mass = 600, 50, 0.02
    payloads = np.where(np.arange(steps) < jump, 0.0, mass)
    run = closed_loop(plant, design.controller(plant), point.x, point.tip, payloads, DT)
    tip = run[["tip_x", "tip_y", "tip_z"]].to_numpy()
    error = np.linalg.norm(tip - point.tip, axis=1)
    assert np.max(error[:jump]) < 1e-9
    assert np.max(error[jump:]) < 2e-3
    assert error[-1] < 0.1 * np.max(error)
    # no drift in the co-contraction directions: the pressures settle
    pressures = _pressures(run, n)
    assert np.max(np.abs(pressures[-1] - pressures[-101])) < 0.5e3
    # independent check: the final pressures hold the payload near the target in the statics
    held = forward_statics(plant.model, np.clip(pressures[-1] - P_ATM, 0, None), mass)
    assert np.linalg.norm(held.tip - point.tip) < 2e-3
    # the linear loop predicts the peak
    report = cascade_report(design, payload_mass=mass)
    assert np.max(error) == pytest.approx(report["payload_peak"], rel=0.5)


def test_on_the_curled_pose_a_small_payload_step_follows_the_linear_loop():
    """The strongly curled pose (the dead band plus 200/100/100 kPa in every section) where a
    20 g step makes the nonlinear cascade diverge: a 0.2 g step peaks where the linear loop
    predicts (its peak scales with the mass), so the divergence is the large signal leaving
    the linear region (the arm sags centimetres per 20 g there), not a wrong linear model."""
    plant = ActuatedArm(ArmModel(default_arm(3), damping=DAMPING))
    point = equilibrium(plant, pressures=[DEADBAND + p for p in [200e3, 100e3, 100e3] * 3])
    design = design_cascade(linearize(plant, point), point, DT)
    steps, jump, mass = 300, 50, 2e-4
    run = closed_loop(plant, design.controller(plant), point.x, point.tip,
                      np.where(np.arange(steps) < jump, 0.0, mass), DT)
    error = np.linalg.norm(run[["tip_x", "tip_y", "tip_z"]].to_numpy() - point.tip, axis=1)
    assert np.max(error) == pytest.approx(cascade_report(design, payload_mass=mass)["payload_peak"],
                                          rel=0.05)


def test_the_payload_enters_smoothly_and_its_inertia_halves_a_20g_first_response():
    """On the curled pose: the payload derivative of the ODE has no kink at zero (one-sided
    differences on either side equal AD), and the nonlinear acceleration of a payload step m
    is the linear one times M / (M + m), one effective tip mass M for every m (the payload's
    own inertia): about half at 20 g, where the linearization's payload column overstates
    the first response by two."""
    import casadi as ca

    from pamarm.controllers.linearize import PayloadPlant

    plant = ActuatedArm(ArmModel(default_arm(3), damping=DAMPING))
    point = equilibrium(plant, pressures=[DEADBAND + p for p in [200e3, 100e3, 100e3] * 3])
    ode, rows, u = PayloadPlant(plant).ode, plant.layout.qd, np.zeros(plant.n)
    mass = ca.SX.sym("m")
    slope = np.array(ca.Function("slope", [mass], [ca.jacobian(ode(point.x, u, mass), mass)])(0.0))
    slope = slope.ravel()[rows]

    def response(m):
        return (np.array(ode(point.x, u, m)) - np.array(ode(point.x, u, 0.0))).ravel()[rows]

    h = 1e-6
    assert np.allclose(response(h) / h, slope, rtol=1e-3)
    assert np.allclose(-response(-h) / h, slope, rtol=1e-3)
    ratio = {m: np.linalg.norm(response(m)) / np.linalg.norm(m * slope) for m in (0.002, 0.02)}
    tip_mass = 0.002 * ratio[0.002] / (1.0 - ratio[0.002])
    assert ratio[0.02] == pytest.approx(tip_mass / (tip_mass + 0.02), rel=0.01)
    assert 0.4 < ratio[0.02] < 0.6


def test_bad_inputs_name_the_field(arm3):
    plant, point, linear, design = arm3
    inner = PressureInversion(plant, DT)
    with pytest.raises(InputError, match="reference"):
        inner.command(point.x, [2e5] * 3)
    with pytest.raises(InputError, match="time_constant"):
        design_cascade(linear, point, DT, time_constant=-1.0)
    with pytest.raises(InputError, match="point"):
        design_cascade(linear, "nowhere", DT)
    controller = design.controller(plant)
    with pytest.raises(InputError, match="measurement"):
        controller.step(np.full(point.x.size, np.nan), point.tip)


def _quasi_static_plan(plant, start, end, duration, nodes=13):
    """A smooth pressure move and its static poses in the OptimalTrajectory.to_frame() layout."""
    time = np.linspace(0.0, duration, nodes)
    shape = 3 * (time / duration) ** 2 - 2 * (time / duration) ** 3
    gauge = np.asarray(start) + np.outer(shape, np.asarray(end) - np.asarray(start))
    poses = [forward_statics(plant.model, P) for P in gauge]
    columns = {"time": time}
    for k in range(plant.n):
        columns[f"pam[{k + 1}].p_gauge"] = gauge[:, k]
        columns[f"q[{k + 1}]"] = [pose.q[k] for pose in poses]
    for a, axis in enumerate("xyz"):
        columns[f"tip.{axis}"] = [pose.tip[a] for pose in poses]
    return pd.DataFrame(columns)


def test_feedforward_plan_with_feedback_tracks_through_a_payload_step(arm3):
    plant, point, _, design = arm3
    n = plant.n
    end = np.array(NOMINAL) + np.array([-4e3, 4e3, 0.0] + [0.0] * 6)     # a 30 mm move
    frame = _quasi_static_plan(plant, NOMINAL, end, 0.2)
    plan = Feedforward.from_frame(frame, n)
    assert np.allclose(plan.at(0.1)["p"] - P_ATM, frame.iloc[6][[f"pam[{k + 1}].p_gauge"
                                                                  for k in range(n)]])
    final_tip = frame[["tip.x", "tip.y", "tip.z"]].to_numpy()[-1]
    steps, jump, mass = 450, 250, 0.02
    payloads = np.where(np.arange(steps) < jump, 0.0, mass)
    tracking = TrackingCascade(design.controller(plant), plan)
    run = closed_loop(plant, tracking, point.x, final_tip, payloads, DT)
    tip = run[["tip_x", "tip_y", "tip_z"]].to_numpy()
    planned = np.array([plan.at(t)["tip"] for t in run.index])
    error = np.linalg.norm(tip - planned, axis=1)
    # follows the moving plan (quasi-static, so not dynamically consistent) and settles on it
    assert np.max(error[:jump]) < 5e-3 and error[jump - 1] < 0.5e-3
    assert np.max(error[jump:]) < 2e-3                  # and holds its end under the payload
    assert error[-1] < 0.5e-3
    # the feedforward alone (inner loops on the planned pressures, no outer loop) leaves the
    # lightly damped arm swinging about the plan and sags under the payload
    alone = closed_loop(plant, _PlanOnly(PressureInversion(plant, DT, design.time_constant), plan),
                        point.x, np.tile(np.zeros(3), (steps, 1)), payloads, DT)
    alone_error = np.linalg.norm(alone[["tip_x", "tip_y", "tip_z"]].to_numpy() - planned, axis=1)
    assert np.max(alone_error[jump:]) > 3 * np.max(error[jump:])


class _PlanOnly:
    """The planned pressures and rates through the inversion, no outer loop (test helper)."""

    def __init__(self, inner, plan):
        self.inner, self.plan, self.time = inner, plan, 0.0

    def step(self, measurement, reference):
        at = self.plan.at(self.time)
        self.time += self.inner.dt
        return self.inner.command(measurement, np.concatenate([at["p"], at["p_rate"]]))


def test_feedforward_rejects_malformed_frames():
    with pytest.raises(InputError, match="trajectory.columns"):
        Feedforward.from_frame(pd.DataFrame({"time": [0.0, 1.0], "pam[1].p_gauge": [0, 1]}), 3)
    with pytest.raises(InputError, match="time"):
        Feedforward([0.0, 0.0], [[1e5] * 3, [1e5] * 3])
    with pytest.raises(InputError, match="trajectory"):
        Feedforward.from_frame({"time": [0.0]}, 3)
