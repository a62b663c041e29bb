"""The nonlinear MPC by real-time iterations (pamarm.controllers.mpc) and its scenario block:
stage Jacobians and the condensed tip sensitivities against finite differences of the
nonlinear prediction, the payload estimate against forward statics, the box QP against
qpOASES, bad block options, and closed-loop tracking with a payload step in the full FMU
co-simulation of scenarios/mpc_track.toml (its SSP refusal: tests/test_ssp_blocks.py)."""

from pathlib import Path

import casadi as ca
import numpy as np
import pytest

from pamarm.arm.build import ArmBuild
from pamarm.arm.statics import forward_statics
from pamarm.controllers.box_qp import solve_box_qp
from pamarm.controllers.mpc import MpcSettings, Prediction, RtiMpc, move_blocks
from pamarm.controllers.targets import CircleTarget
from pamarm.errors import InputError, PamarmError
from pamarm.pam.force_balance import DEADBAND_WIDTH
from pamarm.plant import ActuatedArm
from pamarm.scenarios import load_scenario
from pamarm.scenarios.plant import scenario_plant
from pamarm.scenarios.runner import run_scenario
from pamarm.units import P_ATM

SCENARIO = Path(__file__).resolve().parents[1] / "scenarios" / "mpc_track.toml"
FLOOR = ActuatedArm.from_build(ArmBuild()).pressure_floor
PRESSURES = FLOOR + np.array([40e3, 10e3, 0.0, 0.0, 30e3, 5e3, 20e3, 0.0, 45e3])
"""Gauge pressures of the test pose: above each PAM's dead band (its pressure_floor)."""


@pytest.fixture(scope="module")
def plant():
    return ActuatedArm.from_build(ArmBuild(n_sections=3, damping=50.0))


@pytest.fixture(scope="module")
def pose(plant):
    """A static pose at PRESSURES (gauge) with a 30 g payload."""
    return forward_statics(plant.model, PRESSURES, 0.03)


def _small(plant, model):
    """An MPC of a 4-sample horizon, 2 moves, its Functions in CasADi's interpreter."""
    settings = MpcSettings(horizon=4, moves=2, model=model)
    return RtiMpc(plant, CircleTarget((0.0, 0.0, 0.84), 0.05, 4.0), settings, compiled=False)


@pytest.mark.parametrize("model", ["inertial", "quasi_static"])
def test_stage_jacobians_match_finite_differences(plant, pose, model):
    prediction = Prediction(plant, MpcSettings(horizon=1, moves=1, model=model, substeps=1),
                            compiled=False)
    rng = np.random.default_rng(3)
    n = plant.n
    args = [pose.q + 1e-4 * rng.standard_normal(n), pose.q, 0.01 * rng.standard_normal(n),
            PRESSURES + 5e3, 0.03]
    R, R_next, R_q, R_v, R_P, tip, J_tip = prediction.stages(*[np.reshape(a, (-1, 1)) if
                                                               np.ndim(a) else a for a in args])
    for index, (analytic, scale) in enumerate([(R_next, 1e-7), (R_q, 1e-7), (R_v, 1e-6),
                                               (R_P, 1.0)]):
        numeric = np.zeros((n, n))
        for j in range(n):
            plus, minus = [np.array(a, dtype=float) for a in args[:4]], [np.array(a, dtype=float) for a in args[:4]]
            plus[index][j] += scale
            minus[index][j] -= scale
            numeric[:, j] = (prediction.stages(*[a[:, None] for a in plus], 0.03)[0]
                             - prediction.stages(*[a[:, None] for a in minus], 0.03)[0]).ravel() / (2 * scale)
        expected = np.diag(R_P.ravel()) if index == 3 else analytic
        assert np.allclose(expected, numeric, rtol=1e-5, atol=1e-6 * np.abs(numeric).max()), index
    numeric_tip = np.column_stack([
        (np.asarray(plant.model.tip_position(args[0] + 1e-7 * e)) -
         np.asarray(plant.model.tip_position(args[0] - 1e-7 * e))).ravel() / 2e-7 for e in np.eye(n)])
    assert np.allclose(J_tip, numeric_tip, rtol=1e-6, atol=1e-9)
    if model == "quasi_static":
        assert not np.any(R_q) and not np.any(R_v)      # the statics do not see the past


@pytest.mark.parametrize("model", ["inertial", "quasi_static"])
def test_compiled_stages_equal_casadi(plant, pose, model):
    """The generated C called on numpy buffers (pamarm.native.NativeFunction, column-major)
    gives what CasADi's interpreter gives, for the default horizon the scenario uses."""
    settings = MpcSettings(model=model)
    N, n = settings.stages, plant.n
    rng = np.random.default_rng(5)
    args = [pose.q[:, None] + 1e-4 * rng.standard_normal((n, N)), np.tile(pose.q[:, None], N),
            0.01 * rng.standard_normal((n, N)), PRESSURES[:, None] + 1e3 * rng.random((n, N)), 0.03]
    compiled = Prediction(plant, settings).stages(*args)
    interpreted = Prediction(plant, settings, compiled=False).stages(*args)
    for a, b in zip(compiled, interpreted):
        assert a.shape == b.shape and np.allclose(a, b, rtol=1e-12, atol=1e-12 * np.abs(b).max())
    maxima = [float(np.abs(a).max()) for a in compiled if np.any(a)]
    assert len(set(maxima)) == len(maxima)               # each output its own buffer


def _rollout(mpc, q0, v0, P0, payload, references, iterations=8):
    """The exact nonlinear prediction of mpc.u: Newton on every stage constraint (the
    condensing's offsets at zero moves are the Newton step of the stacked constraints)."""
    mpc.q = np.tile(q0, (mpc.settings.stages, 1))
    for _ in range(iterations):
        condensed = mpc.condense(q0, v0, P0, payload, references)
        mpc.q = mpc.q + condensed.q_offsets
    condensed = mpc.condense(q0, v0, P0, payload, references)
    assert np.max(np.abs(condensed.residual)) < 1e-8      # the prediction is converged
    return condensed


@pytest.mark.parametrize("model", ["inertial", "quasi_static"])
def test_condensed_tip_sensitivities_match_finite_differences(plant, pose, model):
    mpc = _small(plant, model)
    N, n = mpc.settings.stages, plant.n
    q0, v0 = pose.q, np.zeros(n)
    P0 = PRESSURES
    references = mpc.target.positions(mpc.settings.step * np.arange(1, N + 1))
    base = np.tile(PRESSURES + 20e3, (N, 1))
    mpc.u = base.copy()
    condensed = _rollout(mpc, q0, v0, P0, 0.03, references)
    gains = condensed.tip_gains.reshape(3 * N, -1)
    moves = mpc.blocking.shape[1]
    numeric = np.zeros_like(gains)
    h = 1e-3                                            # in PRESSURE_UNIT: 100 Pa
    for j in range(moves):
        tips = []
        for sign in (1.0, -1.0):
            mpc.u = base + sign * h * 1e5 * mpc.blocking[:, j].reshape(N, n)
            tips.append(_rollout(mpc, q0, v0, P0, 0.03, references).tip_errors.ravel())
        numeric[:, j] = (tips[0] - tips[1]) / (2 * h)
    assert np.abs(gains).max() > 1e-4                   # the set points move the tip
    assert np.allclose(gains, numeric, rtol=1e-4, atol=1e-6 * np.abs(numeric).max())


def test_payload_estimate_recovers_a_static_payload(plant, pose):
    """At rest the residual of Seed Eq. 6.24 vanishes only at the true payload (forward
    statics solved with 30 g): the estimate's least-squares solution finds it."""
    mpc = _small(plant, "inertial")
    r0, g_m = mpc.prediction.payload_residual(pose.q, np.zeros(plant.n), np.zeros(plant.n), PRESSURES)
    assert -g_m @ r0 / (g_m @ g_m) == pytest.approx(0.03, rel=1e-6)
    assert np.max(np.abs(r0 + 0.03 * g_m)) < 1e-6


def test_box_qp_matches_qpoases_and_kkt():
    rng = np.random.default_rng(7)
    size = 40
    A = rng.standard_normal((size, size))
    H = A @ A.T + 0.1 * np.eye(size)
    g = 3.0 * rng.standard_normal(size)
    lower, upper = -rng.uniform(0.0, 0.5, size), rng.uniform(0.0, 0.5, size)
    result = solve_box_qp(H, g, lower, upper)
    qp = ca.conic("box", "qpoases", {"h": ca.Sparsity.dense(size, size), "a": ca.Sparsity(0, size)},
                  {"printLevel": "none"})
    reference = np.asarray(qp(h=H, g=g, lbx=lower, ubx=upper)["x"]).ravel()
    assert result.converged
    assert np.allclose(result.x, reference, atol=1e-8)
    gradient = H @ result.x + g
    free = (result.x > lower) & (result.x < upper)
    assert 0 < free.sum() < size                       # both free and bound variables
    assert np.max(np.abs(gradient[free])) < 1e-8
    assert np.all(gradient[result.x <= lower] >= -1e-8) and np.all(gradient[result.x >= upper] <= 1e-8)


def test_a_sample_holds_its_set_points_over_its_prediction_stages(plant, pose):
    """substeps = 2: the horizon has two backward-Euler stages per sample; the set points
    change only at sample boundaries, and the applied one is the first sample's."""
    mpc = RtiMpc(plant, CircleTarget((0.0, 0.0, 0.84), 0.05, 4.0), MpcSettings(substeps=2))
    x = np.concatenate([pose.q, np.zeros(plant.n), PRESSURES + P_ATM, np.zeros(plant.n)])
    command = mpc.solve(0.0, x)
    assert mpc.u.shape == (2 * mpc.settings.horizon, plant.n) and mpc.settings.step == 0.01
    assert np.array_equal(mpc.u[0::2], mpc.u[1::2]) and np.array_equal(command, mpc.u[0])
    assert np.any(mpc.u[0] != mpc.u[2])
    assert np.all(mpc.block_starts % 2 == 0)


def test_the_one_sample_prediction_rests_at_rest_and_converges_to_the_plant(plant):
    """RtiMpc.predict (the delay compensation's): a static pose with its own pressures held
    stays put (to 1e-12 m); after a 20 kPa set-point step its pressures are the exact loop's
    and its backward-Euler stages approach CVODES on the set-point ODE at first order (the
    error over 20 ms: 4.9 % of the motion with 2 stages, 1.5 % with 8)."""
    pose = forward_statics(plant.model, PRESSURES, plant.payload)
    x = np.concatenate([pose.q, np.zeros(plant.n), PRESSURES + P_ATM, np.zeros(plant.n)])
    layout, stepped = plant.setpoint_layout, PRESSURES + 20e3
    exact = plant.simulate(x[:layout.size], [stepped + P_ATM], 0.02, controls="setpoint")[-1]
    moved = np.max(np.abs(exact[layout.q] - pose.q))
    errors = {}
    for substeps in (2, 8):
        settings = MpcSettings(horizon=4, moves=2, substeps=substeps)
        mpc = RtiMpc(plant, CircleTarget((0.0, 0.0, 0.84), 0.05, 4.0), settings, compiled=False)
        assert np.allclose(mpc.predict(x, PRESSURES, plant.payload), x, rtol=0.0, atol=1e-12)
        ahead = mpc.predict(x, stepped, plant.payload)
        assert np.allclose(ahead[layout.p], exact[layout.p], rtol=1e-12, atol=1e-6)
        assert np.array_equal(ahead[plant.layout.s], x[plant.layout.s])
        errors[substeps] = np.max(np.abs(ahead[layout.q] - exact[layout.q])) / moved
    assert moved > 1e-4 and errors[2] < 0.1
    assert errors[2] / errors[8] > 2.5


def test_the_compensated_delay_predicts_from_the_measurement_at_its_payload(tmp_path):
    """mpc_track with delay = 20 ms and compensate_delay: the first sample holds the
    measured pressures, the MPC solves for the second sample from the state predicted
    under them, and the run holds the circle where the uncompensated delay loses it
    (measured: 0.03 mm over 0.5-1 s); compensation without a delay is refused."""
    scenario = load_scenario(SCENARIO).override({
        "master.stop_time": "1s", "blocks.mpc.delay": "20ms", "blocks.mpc.compensate_delay": True})
    reports = []
    frame = run_scenario(scenario, tmp_path / "on", plots=False, echo=lambda text: None,
                         report=reports.append)[0][1].frame
    t = frame["time"].to_numpy()
    tip = frame[[f"arm.tip_position[{k}]" for k in (1, 2, 3)]].to_numpy()
    error = np.linalg.norm(tip - CircleTarget((0.0, 0.0, 0.84), 0.05, 4.0).positions(t), axis=1)
    assert np.allclose(frame.loc[t < 0.02 - 1e-9, "mpc.p_set[1]"], 187.8e3, rtol=0.0, atol=1e-6)
    assert error[(t >= 0.5 - 1e-9)].max() < 0.5e-3
    timing = reports[0]["blocks"]["mpc"]["solve_time"]
    assert 0.0 < timing["prediction_cpu_median_s"] <= timing["prediction_cpu_p99_s"]
    with pytest.raises(PamarmError, match="blocks.mpc.compensate_delay"):
        run_scenario(load_scenario(SCENARIO).override({"blocks.mpc.compensate_delay": True}),
                     tmp_path / "off", plots=False, echo=lambda text: None)


def test_the_set_point_floor_is_the_top_of_each_pams_dead_band(plant, pose):
    """pressure_min None (the default): each PAM's pressure_floor, the top of its dead band's
    smooth corner, P_DB + DEADBAND_WIDTH (186.8 + 1 kPa for the preset, pamarm.pam.studies.
    ch3_deadband; per section as build parameters), 0 without a dead band; below it a set
    point moves the arm only through the bladder law. A given pressure_min wins for all."""
    target = CircleTarget((0.0, 0.0, 0.84), 0.05, 4.0)
    preset = plant.model.pams[0].deadband_pressure
    assert preset == pytest.approx(186.8e3, abs=100.0)
    assert np.array_equal(RtiMpc(plant, target).pressure_min,
                          np.full(plant.n, preset + DEADBAND_WIDTH))
    bands = {1: 0.0, 2: 120e3, 3: preset}
    banded = ActuatedArm.from_build(ArmBuild(parameters={
        f"section[{i}].pam.deadband_pressure": value for i, value in bands.items()}))
    mpc = RtiMpc(banded, target)
    expected = np.repeat([0.0, 120e3 + DEADBAND_WIDTH, preset + DEADBAND_WIDTH], 3)
    assert np.array_equal(mpc.pressure_min, expected)
    x = np.concatenate([pose.q, np.zeros(plant.n), PRESSURES + P_ATM, np.zeros(plant.n)])
    assert np.all(mpc.solve(0.0, x) >= expected)
    given = RtiMpc(banded, target, MpcSettings(pressure_min=0.0))
    assert np.array_equal(given.pressure_min, np.zeros(plant.n))


def test_a_singular_prediction_is_an_error_not_nan_set_points(plant):
    """At q = 0 with vented chambers (where the arm and chamber FMUs start without start
    values) the seed's slack PAMs sit at their free length and the stack is not engaged: the
    static balance has no stiffness, so the quasi-static prediction cannot be solved; the
    MPC says so instead of sending NaN set points (the inertial model, whose stage Jacobian
    holds M / h^2, solves it)."""
    n = plant.n
    x = np.concatenate([np.zeros(2 * n), np.full(n, P_ATM), np.zeros(n)])
    quasi_static = RtiMpc(plant, CircleTarget((0.0, 0.0, 0.84), 0.05, 4.0),
                          MpcSettings(model="quasi_static"))
    with pytest.raises(PamarmError, match="quasi_static prediction is singular"):
        quasi_static.solve(0.0, x)
    inertial = RtiMpc(plant, CircleTarget((0.0, 0.0, 0.84), 0.05, 4.0))
    assert np.all(np.isfinite(inertial.solve(0.0, x)))


def test_restored_state_repeats_a_sample(plant, pose):
    """save_state / restore_state (iterated coupling): a sample solved again from the saved
    state gives the same set points and records it once."""
    mpc = RtiMpc(plant, CircleTarget((0.0, 0.0, 0.84), 0.05, 4.0))
    x = np.concatenate([pose.q, np.zeros(plant.n), PRESSURES + P_ATM, np.zeros(plant.n)])
    mpc.solve(0.0, x)
    mpc.advance()
    token = mpc.save_state()
    first = mpc.solve(0.02, x)
    mpc.restore_state(token)
    again = mpc.solve(0.02, x)
    assert np.array_equal(first, again) and np.any(first != mpc.solve(0.04, x))
    assert len(mpc.times) == 3 and len(mpc.solve_times) == 3
    assert len(mpc.qp_iterations) == len(mpc.qp_times) and min(mpc.qp_iterations) >= 1
    timing = mpc.report()["solve_time"]
    assert timing["qp_iterations_median"] == np.median(mpc.qp_iterations)
    assert timing["qp_iterations_max"] == max(mpc.qp_iterations)


def test_circle_target_runs_round_its_circle_once_per_period():
    circle = CircleTarget((0.01, -0.02, 0.84), 0.05, 4.0, phase=0.3)
    times = np.linspace(0.0, 8.0, 33)
    positions = circle.positions(times)
    assert np.allclose(np.linalg.norm(positions[:, :2] - [0.01, -0.02], axis=1), 0.05)
    assert np.allclose(positions[:, 2], 0.84)
    assert np.allclose(circle.positions(times + 4.0), positions)
    assert np.allclose(circle.position(1.0), [0.01 + 0.05 * np.cos(np.pi / 2 + 0.3),
                                              -0.02 + 0.05 * np.sin(np.pi / 2 + 0.3), 0.84])
    assert np.allclose(CircleTarget((0, 0, 0.8), 0.0, 1.0).positions([0.0, 0.3]), [[0, 0, 0.8]] * 2)


def test_move_blocks_start_short_and_cover_the_horizon():
    assert move_blocks(15, 5) == [0, 1, 2, 5, 10]
    assert move_blocks(4, 4) == [0, 1, 2, 3]
    assert move_blocks(10, 1) == [0]


@pytest.mark.parametrize("key, value, expected", [
    ("horizon", 0, "blocks.mpc.horizon"),
    ("moves", 40, "blocks.mpc.moves"),
    ("substeps", 0, "blocks.mpc.substeps"),
    ("model", "koopman", "blocks.mpc.model"),
    ("qp_solver", "simplex", "blocks.mpc.qp_solver"),
    ("sample_time", "15.5ms", "blocks.mpc.sample_time"),
    ("tip_scale", "1kg", "blocks.mpc.tip_scale"),
    ("pressure_max", "700kPa", "blocks.mpc.pressure_max"),
    ("step_limit", "0kPa", "blocks.mpc.step_limit"),
    ("target", {"centre": [0, 0, 0.84], "radius": "5cm"}, "blocks.mpc.target"),
    ("target", {"centre": [0, 0], "radius": "5cm", "period": "4s"}, "blocks.mpc.target.centre"),
    ("target", {"centre": [0, 0, 0.84], "radius": "-5cm", "period": "4s"}, "blocks.mpc.target.radius"),
    ("target", {"centre": [0, 0, 0.84], "radius": "5cm", "period": "4s", "speed": 1},
     "blocks.mpc.target.speed"),
    ("tracking_from", "-1s", "blocks.mpc.tracking_from"),
    ("delay", "10ms", "blocks.mpc.delay"),
])
def test_bad_mpc_options_are_refused_in_one_line(tmp_path, key, value, expected):
    scenario = load_scenario(SCENARIO).override({f"blocks.mpc.{key}": value})
    with pytest.raises(PamarmError) as caught:
        run_scenario(scenario, tmp_path / "out", plots=False, echo=lambda text: None)
    message = str(caught.value)
    assert expected in message and "\n" not in message
    assert not (tmp_path / "out").exists()              # refused before any work


def test_an_unreachable_circle_is_refused_naming_a_point(tmp_path):
    """A circle 1 m out from an arm of 0.87 m: refused before any FMU is built."""
    scenario = load_scenario(SCENARIO).override(
        {"blocks.mpc.target": {"centre": ["100cm", "0cm", "30cm"], "radius": "5cm", "period": "4s"}})
    with pytest.raises(PamarmError) as caught:
        run_scenario(scenario, tmp_path / "out", plots=False, echo=lambda text: None)
    message = str(caught.value)
    assert "blocks.mpc.target" in message and "at t=0 s its point [1.05, 0.0, 0.3]" in message
    assert "\n" not in message and not (tmp_path / "out").exists()


def _far_start(plant, step_limit):
    """Tip errors (m) of 60 samples from hanging towards a circle about (400, 0, 600) mm,
    on the set-point model (the ideal pressure loop) integrated by CVODES; None if the
    integration fails."""
    mpc = RtiMpc(plant, CircleTarget((0.4, 0.0, 0.6), 0.05, 4.0), MpcSettings(step_limit=step_limit))
    n, dt = plant.n, mpc.settings.dt
    x, w = ca.SX.sym("x", 3 * n), ca.SX.sym("w", n)
    arm = plant.model.ode(x[:2 * n], ca.vertcat(x[2 * n:] - P_ATM, 0.0))
    ode = ca.vertcat(arm, (w + P_ATM - x[2 * n:]) / mpc.settings.time_constant)
    step = ca.integrator("step", "cvodes", {"x": x, "p": w, "ode": ode}, 0.0, dt,
                         {"abstol": 1e-9, "reltol": 1e-7})
    state = plant.hanging_state()[:3 * n]
    for k in range(60):
        command = mpc.solve(k * dt, np.concatenate([state, np.zeros(n)]))
        mpc.advance()
        try:
            state = np.asarray(step(x0=state, p=command)["xf"]).ravel()
        except RuntimeError:
            return None
    return mpc.errors


def test_the_trust_region_brings_a_far_start_onto_the_circle(plant):
    """525 mm from a reachable circle: with the default 50 kPa step limit the tip is on the
    circle within 1.2 s; without one (621 kPa) the first Gauss-Newton steps saturate the set
    points and swing the arm further (measured on the seed's physics, two prediction stages
    per sample: 26 mm against 8.8 mm after the first 0.2 s, 0.18 against 0.19 mm at the end;
    with one stage per sample the limited run ends in a 3-16 mm limit cycle)."""
    errors = _far_start(plant, 50e3)
    assert errors[0] > 0.5 and max(errors[-10:]) < 1e-3
    unlimited = _far_start(plant, 621e3)
    assert unlimited is None or max(unlimited[10:]) > 1.5 * max(errors[10:])


def test_a_jacobi_master_is_refused(tmp_path):
    """Jacobi re-evaluates no feedthrough (as FMU importers), so the block would never see a
    sample's measurement at its sample: refused before any work."""
    scenario = load_scenario(SCENARIO).override({"master.algorithm": "jacobi"})
    with pytest.raises(PamarmError, match="master.algorithm='jacobi'.*gauss-seidel"):
        run_scenario(scenario, tmp_path / "out", plots=False, echo=lambda text: None)


def test_the_block_stops_a_jacobi_run_instead_of_holding_its_first_set_points():
    from pamarm.cosim.failures import CosimError
    from pamarm.cosim.master import Master
    from pamarm.scenarios.runner import build_system, fmu_paths

    scenario = load_scenario(SCENARIO)
    system = build_system(scenario, fmu_paths(scenario))
    with pytest.raises(CosimError, match="mpc.*Gauss-Seidel"):
        Master(system, 1e-3, "jacobi").run(0.05)


def test_settings_refuse_bad_values_naming_the_field():
    with pytest.raises(InputError, match="pressure_max"):
        MpcSettings(pressure_min=300e3, pressure_max=200e3)
    with pytest.raises(InputError, match="estimate_time"):
        MpcSettings(estimate_time=0.0)


def test_mpc_tracks_the_circle_and_recovers_from_a_payload_step(tmp_path):
    """A short mpc_track: converge from hanging in 1 s, track, a 100 g payload at 1.6 s.
    Bounds with margin over what was measured (the tip within 0.023 mm of the target over
    1.0-1.6 s, 2.9 mm peak after the step, 0.047 mm over 2.3-2.6 s). The run starts where
    the arm's start_at = "hanging" puts it: every chamber at its PAM's floor (187.8 kPa
    gauge, the top of the dead band; from vented chambers the MPC is blind while they fill
    through it), the arm at the hanging pose of those pressures."""
    scenario = load_scenario(SCENARIO).override({
        "master.stop_time": "2.6s", "blocks.load.time": "1.6s", "blocks.mpc.tracking_from": "1s"})
    reports = []
    runs = run_scenario(scenario, tmp_path, plots=False, echo=lambda text: None, report=reports.append)
    frame = runs[0][1].frame
    t = frame["time"].to_numpy()
    tip = frame[[f"arm.tip_position[{k}]" for k in (1, 2, 3)]].to_numpy()
    error = np.linalg.norm(tip - CircleTarget((0.0, 0.0, 0.84), 0.05, 4.0).positions(t), axis=1)

    def worst(start, stop):
        return error[(t >= start - 1e-9) & (t < stop - 1e-9)].max()

    assert worst(0.0, 0.1) > 0.05                       # it starts 58 mm away, hanging
    first = frame.iloc[0]
    assert np.allclose([first[f"chamber{k}.p_gauge"] for k in range(1, 10)], 187.8e3, rtol=0.0, atol=1e-6)
    hanging = scenario_plant(scenario).hanging_state()[:9]
    assert np.allclose([first[f"arm.q[{k}]"] for k in range(1, 10)], hanging, rtol=0.0, atol=1e-12)
    assert worst(1.0, 1.6) < 1e-3
    assert 1e-3 < worst(1.6, 2.0) < 10e-3               # the payload step disturbs it ...
    assert worst(2.3, 2.6) < 1.5e-3                     # ... and it is back
    samples = np.isclose(np.mod(t + 1e-9, 0.02), 0.0, atol=1e-6)
    assert np.allclose(frame["mpc.error"].to_numpy()[samples], error[samples], atol=1e-9)
    report = reports[0]["blocks"]["mpc"]
    assert report["tracking"]["samples"] == 81 and report["tracking"]["from_s"] == 1.0
    assert report["tracking"]["max_m"] == pytest.approx(worst(1.0, 2.61), rel=1e-6)
    assert report["payload_estimate_kg"] == pytest.approx(0.1, rel=0.05)
    timing = report["solve_time"]
    assert timing["samples"] == 131
    assert 0.0 < timing["cpu_median_s"] <= timing["median_s"] * 1.01    # one thread's CPU time
    assert np.all(frame["mpc.p_set[1]"].between(0.0, 621e3))
    assert np.all(frame.filter(like="chamber").filter(like="p_gauge").to_numpy() > -P_ATM)


def test_a_one_sample_delay_applies_each_samples_set_points_one_sample_late(tmp_path):
    """mpc_track with delay = its 20 ms sample: over the first sample the set points are the
    measured chamber pressures (the floor, where the arm starts hanging), over the second
    the first sample's solve of the undelayed run (both runs are the same until then)."""
    short = {"master.stop_time": "0.06s"}
    frames = {}
    for delay in ("0s", "20ms"):
        scenario = load_scenario(SCENARIO).override({**short, "blocks.mpc.delay": delay})
        frames[delay] = run_scenario(scenario, tmp_path / delay, plots=False,
                                     echo=lambda text: None)[0][1].frame
    columns = [f"mpc.p_set[{k}]" for k in range(1, 10)]
    now, late = (frames[d].set_index("time")[columns] for d in ("0s", "20ms"))
    first, second = now.index < 0.02 - 1e-9, (now.index >= 0.02 - 1e-9) & (now.index < 0.04 - 1e-9)
    assert np.allclose(late[first].to_numpy(), 187.8e3, rtol=0.0, atol=1e-6)
    assert np.allclose(late[second].to_numpy(), now[first].to_numpy()[0], rtol=0.0, atol=1e-9)
    assert not np.allclose(now[first].to_numpy()[0], 187.8e3, rtol=0.0, atol=100.0)


def test_a_planned_path_is_linear_between_nodes_and_held_outside():
    from pamarm.controllers.targets import PlannedPath

    path = PlannedPath([0.0, 1.0, 2.0], [[0.0, 0.0, 0.8], [0.1, 0.0, 0.8], [0.1, 0.2, 0.8]])
    assert np.allclose(path.positions([-1.0, 0.5, 1.5, 3.0]),
                       [[0.0, 0.0, 0.8], [0.05, 0.0, 0.8], [0.1, 0.1, 0.8], [0.1, 0.2, 0.8]])
    assert np.allclose(path.position(0.25), [0.025, 0.0, 0.8])
    with pytest.raises(InputError, match="times"):
        PlannedPath([0.0, 0.0], [[0, 0, 0], [0, 0, 0]])
    with pytest.raises(InputError, match="tips"):
        PlannedPath([0.0, 1.0], [[0, 0, 0]])


def test_an_mpc_block_takes_exactly_one_of_a_circle_or_a_plan(tmp_path):
    from pamarm.scenarios.spec import ScenarioError

    text = SCENARIO.read_text().replace('type = "mpc"\n', 'type = "mpc"\nplan = "@optimal"\n', 1)
    both = tmp_path / "both.toml"
    both.write_text(text)
    with pytest.raises(ScenarioError, match="blocks.mpc.*exactly one of 'target'.*'plan'"):
        load_scenario(both)


def test_a_plan_without_tip_columns_is_refused_naming_the_block(tmp_path):
    from pamarm.scenarios.checks import check_blocks

    (tmp_path / "plan.csv").write_text("time,pam[1].p_set\n0,0\n1,1000\n")
    lines = [('plan = "plan.csv"' if line.startswith("target = {") else line)
             for line in SCENARIO.read_text().splitlines()]
    assert 'plan = "plan.csv"' in lines
    planned = tmp_path / "planned.toml"
    planned.write_text("\n".join(lines) + "\n")
    with pytest.raises(PamarmError, match=r"blocks\.mpc\.plan.*tip\.x"):
        check_blocks(load_scenario(planned))
