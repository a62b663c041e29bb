"""Linearization, pressure PID, tip LQR and their discrete forms on the one-section arm."""

import control
import numpy as np
import pytest

from pamarm.arm.description import default_arm
from pamarm.arm.dynamics import ArmModel
from pamarm.arm.statics import forward_statics
from pamarm.controllers import (ControllerBlock, PayloadPlant, PressurePid, TipLqr, closed_loop,
                                design_lqr, equilibrium, linearize, loop_margins, lqr_report,
                                pid_report, pressure_loop_plant, pressure_pid, tune_pressure_pid)
from pamarm.errors import InputError
from pamarm.pam.presets import load_preset
from pamarm.pneumatics.valve import proportional_valve_flows
from pamarm.plant import ActuatedArm
from pamarm.units import P_ATM

DT = 1e-3
DEADBAND = load_preset("small_contractile_1cm").deadband_pressure
"""The arm PAM's dead band (gauge Pa, Seed Eq. 2.3): the operating pressures are above it, the
dead band plus an effective pressure, so that every PAM's pressure moves the arm."""
NOMINAL = [DEADBAND + 200e3, DEADBAND + 100e3, DEADBAND + 100e3]
"""Gauge pressures of the operating point: one PAM bending the section, two holding it."""


@pytest.fixture(scope="module")
def setup():
    """The operating point from its pressures (forward statics); that its tip gives the same
    point (inverse statics) is checked in test_equilibrium_is_a_rest_point_with_closed_valves."""
    plant = ActuatedArm(ArmModel(default_arm(1)))
    point = equilibrium(plant, pressures=NOMINAL)
    linear = linearize(plant, point)
    return plant, point, linear


def _central_jacobian(function, x, h):
    """Central differences column by column, step h[i] for entry i."""
    columns = []
    for i in range(x.size):
        e = np.zeros(x.size)
        e[i] = h[i]
        columns.append((function(x + e) - function(x - e)) / (2.0 * h[i]))
    return np.column_stack(columns)


def _state_steps(n):
    return np.concatenate([np.full(n, 1e-6), np.full(n, 1e-5), np.full(n, 1.0), np.full(n, 1e-6)])


def test_equilibrium_is_a_rest_point_with_closed_valves(setup):
    plant, point, _ = setup
    xdot = np.asarray(plant.ode(point.x, point.u)).ravel()
    layout = plant.layout
    assert np.max(np.abs(xdot[layout.q])) == 0.0                # qd = 0
    assert np.max(np.abs(xdot[layout.qd])) < 1e-6               # accelerations
    assert np.max(np.abs(xdot[layout.p])) == 0.0                # closed chambers
    assert np.max(np.abs(xdot[layout.s])) == 0.0                # spool at rest
    assert np.allclose(point.x[layout.p] - P_ATM, NOMINAL, rtol=1e-6)
    # the tip target's minimum-pressure equilibrium is the same point
    held = equilibrium(plant, tip=point.statics.tip)
    assert np.allclose(held.x[layout.p] - P_ATM, NOMINAL, rtol=1e-6)
    assert np.allclose(held.x[layout.q], point.x[layout.q], rtol=0, atol=1e-9)


def test_tip_equilibrium_keeps_every_chamber_at_or_above_its_floor():
    """On the redundant three-section arm the floorless minimum vents the idle PAMs to 0 kPa,
    inside the dead band, where no set point moves them; the plant's equilibrium holds the
    same tip with every chamber at or above the plant's floor (dead band plus its corner)."""
    plant = ActuatedArm(ArmModel(default_arm(3)))
    floor = np.asarray(plant.pressure_floor)
    pressures = floor.copy()
    pressures[[0, 3, 6]] += 150e3
    tip = forward_statics(plant.model, pressures).tip
    held = equilibrium(plant, tip=tip)
    assert np.all(held.x[plant.layout.p] - P_ATM >= floor - 1e-6)
    assert np.linalg.norm(held.tip - tip) < 1e-6


def test_linearization_matches_central_differences_of_the_ode(setup):
    plant, point, linear = setup
    n, layout = plant.n, plant.layout
    ode = PayloadPlant(plant).ode
    f = lambda x, u, m: np.asarray(ode(x, u, m)).ravel()
    A_fd = _central_jacobian(lambda x: f(x, point.u, point.payload), point.x, _state_steps(n))
    B_fd = _central_jacobian(lambda u: f(point.x, u, point.payload), point.u, np.full(n, 1e-6))
    Bw_fd = _central_jacobian(lambda m: f(point.x, point.u, m[0]), np.array([point.payload]),
                              np.array([1e-6]))
    for analytic, numeric in ((linear.A, A_fd), (linear.B[:, :n], B_fd), (linear.B[:, n:], Bw_fd)):
        scale = np.max(np.abs(numeric), axis=0) + 1e-12
        assert np.max(np.abs(analytic - numeric) / scale) < 1e-5
    tip = lambda q: np.asarray(plant.model.tip_position(q)).ravel()
    C_fd = _central_jacobian(tip, point.x[layout.q], np.full(n, 1e-7))
    assert np.allclose(linear.C[:3, layout.q], C_fd, atol=1e-7)
    assert linear.input_labels[-1] == "payload" and linear.output_labels[:3] == ["tip_x", "tip_y",
                                                                                  "tip_z"]
    assert linear.state_labels[layout.p][0] == "p11"


def test_payload_plant_equals_the_plant_at_its_payload_and_adds_weight(setup):
    plant, point, _ = setup
    ode = PayloadPlant(plant).ode
    x = point.x + 0.01 * np.random.default_rng(1).standard_normal(point.x.size) * np.concatenate(
        [np.full(3, 1e-2), np.full(3, 1e-1), np.full(3, 1e5), np.full(3, 1.0)])
    u = np.array([0.3, -0.2, 0.1])
    assert np.allclose(np.asarray(ode(x, u, plant.payload)), np.asarray(plant.ode(x, u)),
                       rtol=1e-12, atol=1e-9)
    heavy = np.asarray(ode(x, u, 0.05)).ravel()
    layout = plant.layout
    arm = np.asarray(plant.model.ode(x[layout.arm], np.concatenate([x[layout.p] - P_ATM, [0.05]]))).ravel()
    assert np.allclose(heavy[layout.arm], arm, rtol=1e-12, atol=1e-9)
    light = np.asarray(plant.ode(x, u)).ravel()
    for air in (layout.p, layout.s):                            # the payload moves no air
        assert np.allclose(heavy[air], light[air])


def test_pressure_loop_is_integrator_behind_spool_with_mean_edge_gain(setup):
    plant, point, linear = setup
    valve, n = plant.valve, plant.n
    for k in range(n):
        G = pressure_loop_plant(linear, k)
        poles = np.sort(np.real(control.poles(G)))
        assert poles[0] == pytest.approx(-1.0 / valve.time_constant, rel=1e-9)
        assert abs(poles[1]) < 1e-6
        # independent: dp/dt = R T / V * m_dot, mean of filling and venting edge gains
        p = point.x[plant.layout.p][k]
        fill, _ = proportional_valve_flows(1.0, plant.supply_pressure, p, valve.exhaust_pressure,
                                           **valve.flow_arguments())
        _, vent = proportional_valve_flows(-1.0, plant.supply_pressure, p, valve.exhaust_pressure,
                                           **valve.flow_arguments())
        chamber = plant.chambers[k]
        volume = float(chamber.volume(plant.rest_lengths[k] + point.x[plant.layout.q][k]))
        expected = 287.05 * chamber.temperature / volume * 0.5 * (float(fill) + float(vent))
        assert G.A[0, 1] * G.B[1, 0] * valve.time_constant == pytest.approx(expected, rel=2e-3)


def test_pressure_pid_margins_and_step(setup):
    _, _, linear = setup
    gains = tune_pressure_pid(linear, crossover=150.0)
    for k in range(3):
        G = pressure_loop_plant(linear, k)
        ti = 4.0 / 150.0
        C = control.tf([gains.kp[k] * ti, gains.kp[k]], [ti, 0.0])
        assert abs(complex((C * G)(1j * 150.0))) == pytest.approx(1.0, rel=1e-9)
    report = pid_report(linear, gains, DT)
    assert (report["phase_margin_deg"] > 50).all() and (report["gain_margin_db"] > 10).all()
    assert (report["max_pole_radius"] < 1).all() and (report["overshoot_pct"] < 30).all()
    assert np.allclose(report["crossover"], 150.0, rtol=0.1)
    # the Nyquist gain margin equals the exact eigenvalue scan of the discrete loop
    k = 0
    loop = control.series(control.ss(control.tf([gains.kp[k], gains.ki[k] * DT - gains.kp[k]],
                                                [1, -1], DT)),
                          control.c2d(pressure_loop_plant(linear, k), DT, "zoh"))
    A, B, C, D = loop.A, loop.B, loop.C, loop.D
    assert np.allclose(D, 0.0)
    exact = loop_margins(A, B, C, 0)["upper_gain_margin"]
    assert 20 * np.log10(exact) == pytest.approx(report["gain_margin_db"].iloc[0], abs=0.05)


def test_pressure_pid_holds_set_point_on_nonlinear_plant_and_antiwindup_helps(setup):
    plant, point, linear = setup
    n = plant.n
    gains = tune_pressure_pid(linear)
    target = point.x[plant.layout.p] + np.array([150e3, -60e3, 30e3])
    measure = lambda x: x[plant.layout.p]
    run = closed_loop(plant, pressure_pid(gains, DT), point.x, np.tile(target, (200, 1)),
                      point.payload, DT, measure=measure)
    error = run[[f"p1{j}" for j in (1, 2, 3)]].to_numpy() - target
    # the undamped arm swings and pumps the chambers: a few kPa remain, 3 % of the steps
    assert np.max(np.abs(error[-50:])) < 5e3
    assert np.max(np.abs(error[-50:])) < 0.1 * np.max(np.abs(error[:50]))
    # a 2 bar step saturates the valve; back-calculation limits the overshoot (the step ends
    # below the supply, so that the set point is reachable and there is room to overshoot)
    big = point.x[plant.layout.p] + np.array([-150e3, 200e3, 200e3]).clip(-point.statics.pressures)
    assert np.all(big < plant.supply_pressure - 1e5)
    overshoot = []
    for tracking in (None, 1e6):
        controller = PressurePid(gains.kp, gains.ki, gains.kd, DT, n, tracking_time=tracking)
        run = closed_loop(plant, controller, point.x, np.tile(big, (150, 1)), point.payload, DT,
                          measure=measure)
        assert np.nanmax(np.abs(run[["u11", "u12", "u13"]].to_numpy())) == pytest.approx(1.0)
        overshoot.append(np.max(run["p12"].to_numpy() - big[1]))
    assert 0.0 < overshoot[0] < 0.5 * overshoot[1]


def test_lqr_closed_loop_is_stable_with_margins(setup):
    _, point, linear = setup
    design = design_lqr(linear, point, DT)
    report = lqr_report(design)
    assert report["max_pole_radius"] < 1.0
    assert np.all(np.abs(np.linalg.eigvals(design.A - design.B @ design.gain)) < 1.0)
    assert (report["margins"]["upper_gain_margin"] > 2.0).all()
    assert (report["margins"]["phase_margin_deg"] > 40.0).all()
    steps = report["reference_step"]
    assert np.allclose(steps["steady_state"], 1.0, rtol=1e-6)      # integral action
    assert (steps["settling_time"] < 1.0).all()
    assert np.allclose(report["payload_step"]["final_per_kg"], 0.0, atol=1e-9)


def test_lqr_holds_tip_within_2mm_after_payload_step_on_nonlinear_plant(setup):
    plant, point, linear = setup
    design = design_lqr(linear, point, DT)
    steps, jump, mass = 600, 50, 0.02
    payloads = np.where(np.arange(steps) < jump, 0.0, mass)
    run = closed_loop(plant, design.controller(plant), point.x, point.tip, payloads, DT)
    error = np.linalg.norm(run[["tip_x", "tip_y", "tip_z"]].to_numpy() - point.tip, axis=1)
    assert np.max(error[:jump]) < 1e-9                            # at rest before the step
    assert np.max(error[jump:]) < 2e-3
    assert error[-1] < 0.05 * np.max(error)                      # the integral removes the offset
    # the linear closed loop predicts the peak of the nonlinear one
    predicted = np.max(np.abs(lqr_report(design)["payload_step"]["peak_per_kg"])) * mass
    peak = np.max(np.abs(run[["tip_x", "tip_y", "tip_z"]].to_numpy() - point.tip), axis=0).max()
    assert peak == pytest.approx(predicted, rel=0.3)
    # the final pressures hold the payload at the target in the arm's statics
    gauge = run[["p11", "p12", "p13"]].to_numpy()[-1] - P_ATM
    held = forward_statics(plant.model, np.clip(gauge, 0, None), mass)
    assert np.linalg.norm(held.tip - point.tip) < 2e-3


def test_controller_block_separates_output_from_advance(setup):
    plant, point, linear = setup
    controller = design_lqr(linear, point, DT).controller(plant)
    n_x = point.x.size
    block = ControllerBlock("lqr", controller, [f"x{i}" for i in range(n_x)],
                            ["r_x", "r_y", "r_z"], ["u11", "u12", "u13"])
    assert block.feedthrough[0] == set(range(n_x))              # reference acts via the integral
    block.initialize(0.0, 1.0)
    block.u[:] = np.concatenate([point.x, point.tip + [0.0, 0.0, 0.01]])
    block.update_outputs(0.0)
    first = block.y.copy()
    block.update_outputs(0.0)
    assert np.array_equal(first, block.y)
    token = block.save_state()
    block.step(0.0, DT)
    block.update_outputs(DT)
    assert not np.array_equal(first, block.y)                   # the integral moved
    block.restore_state(token)
    block.update_outputs(DT)
    assert np.array_equal(first, block.y)
    with pytest.raises(InputError, match="step_size"):
        block.step(0.0, 2 * DT)


def test_bad_inputs_name_the_field(setup):
    plant, point, linear = setup
    with pytest.raises(InputError, match="target"):
        equilibrium(plant)
    with pytest.raises(InputError, match="payload"):
        equilibrium(plant, pressures=[0, 0, 0], payload=-1.0)
    controller = pressure_pid(tune_pressure_pid(linear), DT)
    with pytest.raises(InputError, match="measurement"):
        controller.step([1e5, np.nan, 1e5], [2e5, 2e5, 2e5])
    with pytest.raises(InputError, match="reference"):
        controller.step([1e5] * 3, [2e5] * 2)
    with pytest.raises(InputError, match="kp"):
        PressurePid([-1.0, 0, 0], 0, 0, DT, 3)
    with pytest.raises(InputError, match="integral_gain"):
        TipLqr(np.zeros((3, 12)), np.zeros((3, 2)), point.x, point.u, DT,
               plant.model.tip_position)
    with pytest.raises(InputError, match="payloads"):
        closed_loop(plant, controller, point.x, [2e5] * 3, [-0.1], DT)
    with pytest.raises(InputError, match="crossover"):
        tune_pressure_pid(linear, crossover=0.0)
