"""Master algorithms, graph checks, blocks and recorder on systems of Python blocks.

The test doubles are Python blocks with exact discretizations (first-order lag, double
integrator), so every error seen here is the coupling error of the master algorithm,
checked against the matrix exponential of the monolithic linear system.
"""

import casadi as ca
import numpy as np
import pandas as pd
import pytest
from scipy.linalg import expm

from pamarm.cosim import (Constant, CosimError, FunctionBlock, GraphError, Master, Pid, Ramp, StateFeedback,
                          Step, Sum, System, Table, read_results, summary, write_results)
from pamarm.cosim.element import Element
from pamarm.errors import InputError


class Lag(Element):
    """x' = (u - x) / tau integrated exactly with u held over the step; y = x."""

    def __init__(self, name, tau, x0=0.0, unit=None):
        super().__init__(name, ["u"], ["x"], [unit], [unit])
        self.tau, self.x0 = tau, x0

    def initialize(self, start_time, stop_time):
        self.x = self.x0

    def step(self, time, step_size):
        self.x = self.u[0] + (self.x - self.u[0]) * np.exp(-step_size / self.tau)

    def update_outputs(self, time):
        self.y[0] = self.x

    def save_state(self):
        return self.x

    def restore_state(self, token):
        self.x = token


class DoubleIntegrator(Element):
    """position'' = force, exact with the force held; outputs position and velocity."""

    def __init__(self, name):
        super().__init__(name, ["force"], ["position", "velocity"])

    def initialize(self, start_time, stop_time):
        self.state = np.array([1.0, 0.0])

    def step(self, time, h):
        p, v = self.state
        self.state = np.array([p + v * h + 0.5 * h * h * self.u[0], v + h * self.u[0]])

    def update_outputs(self, time):
        self.y[:] = self.state


class FailsAt(Element):
    """Raises in step() from a given time on (a failing unit)."""

    def __init__(self, name, time):
        super().__init__(name, [], ["y"])
        self.time = time

    def step(self, time, h):
        if time >= self.time - 1e-12:
            raise RuntimeError("solver diverged")


def loop_system(tau_a=0.2, tau_b=0.3):
    """r = 1 -> sum(r - x_b) -> lag A -> lag B -> back to the sum (feedthrough only in the sum)."""
    system = System("loop")
    system.add(Constant("r", {"value": 1.0}))
    system.add(Sum("err", ["r", "fb"], weights=[1.0, -1.0]))
    system.add(Lag("a", tau_a))
    system.add(Lag("b", tau_b))
    system.connect("r.value", "err.r")
    system.connect("err.y", "a.u")
    system.connect("a.x", "b.u")
    system.connect("b.x", "err.fb")
    return system


def loop_exact(times, tau_a=0.2, tau_b=0.3):
    """Monolithic solution of x_a' = (1 - x_b - x_a)/tau_a, x_b' = (x_a - x_b)/tau_b from 0."""
    A = np.array([[-1 / tau_a, -1 / tau_a, 1 / tau_a], [1 / tau_b, -1 / tau_b, 0.0], [0, 0, 0]])
    return np.array([(expm(A * t) @ [0.0, 0.0, 1.0])[:2] for t in times])


def loop_error(step, algorithm, iterate=False, order=None):
    result = Master(loop_system(), step, algorithm, iterate=iterate, order=order).run(2.0)
    frame = result.frame
    exact = loop_exact(frame["time"].to_numpy())
    return np.max(np.abs(frame[["a.x", "b.x"]].to_numpy() - exact)), result


def test_coupling_error_shrinks_with_the_step_and_gauss_seidel_beats_jacobi():
    steps = [0.02, 0.01, 0.005]
    jacobi = [loop_error(h, "jacobi")[0] for h in steps]
    seidel = [loop_error(h, "gauss-seidel", order=["r", "err", "a", "b"])[0] for h in steps]
    for errors in (jacobi, seidel):
        assert errors[0] > 1.7 * errors[1] > 1.7 * 1.7 * errors[2]  # first order in h
    assert all(s <= j for s, j in zip(seidel, jacobi))
    assert jacobi[-1] < 0.02


def test_iterated_coupling_converges_and_is_second_order():
    errors, passes = [], []
    for h in (0.02, 0.01):
        error, result = loop_error(h, "jacobi", iterate=True)
        errors.append(error)
        passes.append(result.stats["iterations"] / result.stats["steps"])
    assert errors[0] > 3.0 * errors[1]  # trapezoidal coupling: error ~ h^2
    assert errors[1] < 0.1 * loop_error(0.01, "jacobi")[0]
    assert all(2 <= p < 20 for p in passes)


def test_iterated_coupling_reports_divergence():
    system = System()
    system.add(Constant("r", {"value": 1.0}))
    system.add(Sum("err", ["r", "fb"], weights=[1.0, -30.0]))
    system.add(Lag("a", 1e-3))
    system.add(Lag("b", 1e-3))
    system.connect("r.value", "err.r")
    system.connect("err.y", "a.u")
    system.connect("a.x", "b.u")
    system.connect("b.x", "err.fb")
    with pytest.raises(CosimError, match="did not converge"):
        Master(system, 0.01, "jacobi", iterate=True, max_iterations=8).run(0.1)


def test_units_are_converted_between_same_dimension_and_refused_otherwise():
    system = System()
    system.add(Constant("p_set", {"p": 414.0}, units={"p": "kPa"}))
    system.add(Lag("chamber", 1e-3, unit="Pa"))
    system.connect("p_set.p", "chamber.u")
    frame = Master(system, 0.01).run(0.1).frame
    assert frame["chamber.x"].iloc[-1] == pytest.approx(414e3, rel=1e-9)
    assert frame.attrs["units"]["chamber.x"] == "Pa"

    wrong = System()
    wrong.add(Constant("L", {"length": 0.27}, units={"length": "m"}))
    wrong.add(Lag("chamber", 1e-3, unit="Pa"))
    wrong.connect("L.length", "chamber.u")
    with pytest.raises(GraphError, match=r"L.length -> chamber.u: unit m has a different dimension from Pa"):
        Master(wrong, 0.01).run(0.1)


def test_missing_names_and_double_drivers_are_refused_with_hints():
    system = loop_system()
    system.connect("a.xx", "b.u")
    with pytest.raises(GraphError, match=r"unit 'a' has no output 'xx' \(did you mean x\?\)"):
        system.compile()
    system = loop_system()
    system.connect("r.value", "b.u")
    with pytest.raises(GraphError, match="already driven by a.x"):
        system.compile()
    system = loop_system()
    system.connect("c.x", "b.u")
    with pytest.raises(GraphError, match="no unit 'c'"):
        system.compile()
    system = loop_system()
    system.connect("b.u", "a.u")
    with pytest.raises(GraphError, match="'u' is an input"):
        system.compile()


def test_feedthrough_cycle_needs_a_loop_breaker():
    system = System()
    system.add(Sum("s1", ["a"]))
    system.add(Sum("s2", ["b"], weights=[0.5]))
    system.connect("s1.y", "s2.b")
    system.connect("s2.y", "s1.a")
    with pytest.raises(GraphError, match=r"loop without a loop breaker: s\d\.\w -> .* -> s\d\.\w"):
        system.compile()
    system = System()
    system.add(Sum("s1", ["a"]))
    system.add(Sum("s2", ["b"], weights=[0.5]))
    system.connect("s1.y", "s2.b")
    system.connect("s2.y", "s1.a", loop_breaker=True)
    assert system.compile().feedthrough_order == [0, 1]


def _feedthrough_chain():
    system = System()
    system.add(Sum("last", ["x"], weights=[2.0]))
    system.add(Sum("first", ["x"], weights=[3.0]))
    system.add(Ramp("src", 0.0, 1.0, 0.0, 1.0))
    system.connect("src.y", "first.x")
    system.connect("first.y", "last.x")
    return system


def test_feedthrough_chain_is_settled_in_dependency_order():
    """Gauss-Seidel re-evaluates the feedthrough units after its sweep, in dependency order
    (last is added first): last.y = 2 first.y = 6 src.y at every communication point."""
    frame = Master(_feedthrough_chain(), 0.1, "gauss-seidel").run(1.0).frame
    np.testing.assert_allclose(frame["last.y"], 6.0 * frame["time"], atol=1e-12)


def test_jacobi_feedthrough_units_publish_the_law_of_the_inputs_they_stepped_with():
    """Jacobi as an FMU importer runs it (set inputs, step, get outputs): each feedthrough unit
    publishes at t + h its law of the signals of t, so the chain src -> first -> last is two
    steps late: last.y(t) = 6 src.y(t - 2 h). The start is settled (initial outputs)."""
    frame = Master(_feedthrough_chain(), 0.1, "jacobi").run(1.0).frame
    expected = 6.0 * np.maximum(frame["time"] - 0.2, 0.0)
    expected[0] = 0.0
    np.testing.assert_allclose(frame["last.y"], expected, atol=1e-12)


def test_failing_unit_stops_the_run_and_keeps_the_results(tmp_path):
    system = loop_system()
    system.add(FailsAt("bad", 0.5))
    with pytest.raises(CosimError) as caught:
        Master(system, 0.1).run(2.0)
    error = caught.value
    assert "unit 'bad': step failed at t=0.5 s" in str(error) and "solver diverged" in str(error)
    frame = error.result.frame
    assert frame["time"].iloc[-1] == pytest.approx(0.5)
    assert frame.attrs["complete"] is False
    csv, parquet = write_results(frame, tmp_path / "run")
    again = read_results(csv)
    assert again.attrs["complete"] is False and "solver diverged" in again.attrs["error"]
    assert again.attrs["units"]["a.x"] is None
    np.testing.assert_allclose(again["b.x"], frame["b.x"], rtol=1e-9)
    assert read_results(parquet).attrs["complete"] is False


def test_multirate_unit_holds_its_outputs_between_its_steps():
    system = System()
    system.add(Ramp("ramp", 0.0, 1.0, 0.0, 1.0))
    system.add(Lag("slow", 1e-4)).step_multiple = 5
    system.add(Lag("fast", 1e-4))
    system.connect("ramp.y", "slow.u")
    system.connect("ramp.y", "fast.u")  # fan-out
    frame = Master(system, 0.01, "jacobi").run(0.5).frame
    slow = frame["slow.x"].to_numpy()
    # steps of 0.05 s with the ramp sampled at their start, published at their end
    np.testing.assert_allclose(slow[10:15], 0.05, atol=1e-9)
    np.testing.assert_allclose(slow[15:20], 0.10, atol=1e-9)
    np.testing.assert_allclose(frame["fast.x"].to_numpy()[1:], frame["time"].to_numpy()[:-1], atol=1e-9)


def test_sources_step_ramp_table_and_csv_playback(tmp_path):
    assert_outputs = []
    system = System()
    system.add(Step("step", 0.3, 1.0, 2.0))
    system.add(Ramp("ramp", 0.2, 0.4, 0.0, 4.0))
    system.add(Table("linear", [0.0, 1.0], [0.0, 10.0]))
    system.add(Table("hold", [0.0, 0.5], [[1.0, -1.0], [2.0, -2.0]], outputs=["a", "b"], interpolation="hold"))
    path = tmp_path / "traj.csv"
    pd.DataFrame({"time": [0.0, 0.4, 1.0], "cmd": [0.0, 1.0, 1.0]}).to_csv(path, index=False)
    system.add(Table.from_csv("csv", path, units=["1"]))
    frame = Master(system, 0.1).run(1.0).frame.set_index("time")
    t = frame.index.to_numpy()
    np.testing.assert_allclose(frame["step.y"], np.where(t >= 0.3 - 1e-12, 2.0, 1.0))
    np.testing.assert_allclose(frame["ramp.y"], np.clip((t - 0.2) / 0.4, 0, 1) * 4.0, atol=1e-12)
    np.testing.assert_allclose(frame["linear.y"], 10 * t, atol=1e-12)
    np.testing.assert_allclose(frame["hold.b"], np.where(t >= 0.5 - 1e-12, -2.0, -1.0))
    np.testing.assert_allclose(frame["csv.cmd"], np.interp(t, [0, 0.4, 1], [0, 1, 1]), atol=1e-12)
    assert frame.attrs["units"]["csv.cmd"] == "1"
    assert not assert_outputs
    with pytest.raises(InputError, match="non-decreasing"):
        Table("bad", [0.0, 1.0, 0.5], [0, 1, 2])
    with pytest.raises(InputError, match="columns"):
        Table.from_dataframe("bad", pd.DataFrame({"time": [0.0], "a": [1.0]}), columns=["b"])


def test_pid_removes_the_steady_state_error_of_a_lag():
    system = System()
    system.add(Constant("setpoint", {"value": 2.0}))
    system.add(Pid("pid", kp=2.0, ki=8.0, filter_time=0.01))
    system.add(Lag("plant", 0.2))
    system.connect("setpoint.value", "pid.setpoint")
    system.connect("plant.x", "pid.measurement")
    system.connect("pid.command", "plant.u")
    frame = Master(system, 0.005, "gauss-seidel", order=["setpoint", "plant", "pid"]).run(5.0).frame
    assert frame["plant.x"].iloc[-1] == pytest.approx(2.0, abs=1e-3)
    proportional_only = System()
    proportional_only.add(Constant("setpoint", {"value": 2.0}))
    proportional_only.add(Pid("pid", kp=2.0))
    proportional_only.add(Lag("plant", 0.2))
    proportional_only.connect("setpoint.value", "pid.setpoint")
    proportional_only.connect("plant.x", "pid.measurement")
    proportional_only.connect("pid.command", "plant.u")
    final = Master(proportional_only, 0.005).run(5.0).frame["plant.x"].iloc[-1]
    assert final == pytest.approx(2.0 * 2.0 / 3.0, rel=1e-3)  # kp / (1 + kp) of the setpoint


def test_lqr_state_feedback_from_python_control_stabilizes_a_double_integrator():
    import control

    A, B = np.array([[0.0, 1.0], [0.0, 0.0]]), np.array([[0.0], [1.0]])
    Q, R = np.diag([10.0, 1.0]), np.array([[1.0]])
    system = System()
    system.add(DoubleIntegrator("plant"))
    feedback = system.add(StateFeedback.lqr("lqr", A, B, Q, R, ["p", "v"], ["force"]))
    np.testing.assert_allclose(feedback.gain, control.lqr(A, B, Q, R)[0])
    system.connect("plant.position", "lqr.p")
    system.connect("plant.velocity", "lqr.v")
    system.connect("lqr.force", "plant.force")
    frame = Master(system, 0.001, "gauss-seidel").run(8.0).frame
    assert abs(frame["plant.position"].iloc[-1]) < 1e-3
    closed = A - B @ feedback.gain
    expected = expm(closed * 2.0) @ [1.0, 0.0]
    row = frame.set_index("time").loc[2.0]
    assert row["plant.position"] == pytest.approx(expected[0], abs=5e-3)


def test_recorder_selection_summary_and_parquet_units(tmp_path):
    result = Master(loop_system(), 0.01).run(1.0, output_interval=0.1, signals=["a.*", "b.x"])
    frame = result.frame
    assert list(frame.columns) == ["time", "a.x", "b.x"] and len(frame) == 11
    assert result.stats["steps"] == 100 and result.stats["real_time_factor"] > 0
    table = summary(frame)
    assert table.loc["b.x", "max"] == pytest.approx(frame["b.x"].max())
    assert table.loc["a.x", "initial"] == 0.0
    _, parquet = write_results(frame, tmp_path / "sel")
    assert read_results(parquet).attrs["units"] == frame.attrs["units"]
    with pytest.raises(InputError, match="outputs.signals"):
        Master(loop_system(), 0.01).run(0.1, signals=["nothing.*"])


def test_master_settings_are_validated():
    with pytest.raises(InputError, match="master.algorithm"):
        Master(loop_system(), 0.01, "euler")
    with pytest.raises(InputError, match="master.stop_time"):
        Master(loop_system(), 0.3).run(1.0)
    with pytest.raises(InputError, match="master.order='c'.*matching one of"):
        Master(loop_system(), 0.01, order=["a", "c"]).run(0.1)
    with pytest.raises(InputError, match="master.order.*at most once"):
        Master(loop_system(), 0.01, order=["a", "*"]).run(0.1)
    with pytest.raises(InputError, match="master.input_derivatives='yes'"):
        Master(loop_system(), 0.01, input_derivatives="yes")
    with pytest.raises(InputError, match="master.input_derivatives='arm'.*matching one of"):
        Master(loop_system(), 0.01, input_derivatives=["arm"]).run(0.1)


def test_gauss_seidel_order_patterns_put_unlisted_units_first():
    """order=['b', 'a'] leaves r and err first; it equals the explicit full order."""
    partial = Master(loop_system(), 0.01, order=["b", "a"]).run(1.0).frame
    full = Master(loop_system(), 0.01, order=["r", "err", "b", "a"]).run(1.0).frame
    pattern = Master(loop_system(), 0.01, order=["r", "e*", "b", "a"]).run(1.0).frame
    other = Master(loop_system(), 0.01, order=["r", "err", "a", "b"]).run(1.0).frame
    assert np.array_equal(partial["b.x"], full["b.x"]) and np.array_equal(pattern["b.x"], full["b.x"])
    assert not np.array_equal(other["b.x"], full["b.x"])


def test_compiled_table_and_sum_match_the_python_blocks_at_every_step():
    """Tables (linear with a jump, hold) and a weighted sum run in C; each recorded row must
    equal the Python block's own update_outputs at that time."""
    times = [0.0, 0.25, 0.5, 0.5, 0.8, 1.0]
    values = [[0.0, 1.0], [2.0, -1.0], [3.0, 0.5], [-4.0, 0.5], [1.0, 2.0], [1.0, 7.0]]
    system = System()
    system.add(Table("linear", times, values, outputs=["a", "b"]))
    system.add(Table("hold", times, values, outputs=["a", "b"], interpolation="hold"))
    system.add(Sum("sum", ["x", "y"], weights=[2.0, -0.5]))
    system.connect("linear.a", "sum.x")
    system.connect("hold.b", "sum.y")
    frame = Master(system, 0.01, "gauss-seidel").run(1.2).frame   # the sum settled at each point
    reference = {"linear": Table("linear", times, values, outputs=["a", "b"]),
                 "hold": Table("hold", times, values, outputs=["a", "b"], interpolation="hold")}
    for row in frame.to_dict("records"):
        for table in reference.values():
            table.update_outputs(row["time"])
        linear_now, hold_now = reference["linear"].y, reference["hold"].y
        np.testing.assert_allclose([row["linear.a"], row["linear.b"]], linear_now, atol=1e-12)
        np.testing.assert_allclose([row["hold.a"], row["hold.b"]], hold_now, atol=1e-12)
        np.testing.assert_allclose(row["sum.y"], 2.0 * linear_now[0] - 0.5 * hold_now[1], atol=1e-12)
    assert frame.shape == (121, 6)


def test_function_block_runs_its_generated_code_and_declares_feedthrough_from_sparsity():
    """A CasADi law evaluated in C by the loop equals the Function called from Python; an
    output that does not touch an input has no feedthrough from it."""
    u = ca.SX.sym("u", 2)
    law = ca.Function("law", [u], [ca.vertcat(ca.sin(u[0]) * u[1], ca.exp(-u[0]))])
    system = System()
    system.add(Table("source", [0.0, 1.0], [[0.0, 2.0], [1.5, -3.0]], outputs=["a", "b"]))
    block = system.add(FunctionBlock("law", law, ["x", "y"], ["f", "g"]))
    system.connect("source.a", "law.x")
    system.connect("source.b", "law.y")
    frame = Master(system, 0.05).run(1.0).frame
    a, b = 1.5 * frame["time"], 2.0 - 5.0 * frame["time"]
    np.testing.assert_allclose(frame["law.f"], np.sin(a) * b, atol=1e-14)
    np.testing.assert_allclose(frame["law.g"], np.exp(-a), atol=1e-14)
    assert block.feedthrough == [{0, 1}, {0}]
    with pytest.raises(InputError, match="law.function"):
        FunctionBlock("law", law, ["x"], ["f", "g"])
