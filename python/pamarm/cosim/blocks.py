"""Python blocks in the co-simulation graph: constants, signal sources, controllers, playback.

Sources (Constant, Step, Ramp, Table and its CSV / DataFrame forms) have no inputs.
Controllers (Pid, StateFeedback) read measurements and write commands; their direct
feedthrough is declared so the master can order them and detect algebraic loops.
FunctionBlock wraps a stateless CasADi law y = f(u), run by the compiled loop in C.
pandas is imported where a table is read, so that a run reaches its first step without it.
"""

from __future__ import annotations

from pathlib import Path
from typing import TYPE_CHECKING

import casadi as ca
import numpy as np

from ..errors import InputError, require_finite
from .element import Element

if TYPE_CHECKING:   # for the annotations only: imported where a table is read
    import pandas as pd


class Constant(Element):
    """Outputs fixed values: Constant('p_set', {'p': 500e3}, units={'p': 'Pa'})."""

    def __init__(self, name: str, values: dict, units: dict | None = None):
        units = units or {}
        super().__init__(name, outputs=list(values), output_units=[units.get(k) for k in values])
        self.y[:] = [require_finite(f"{name}.{k}", v) for k, v in values.items()]
        self._values = self.y.copy()

    def update_outputs(self, time):
        self.y[:] = self._values


class Step(Element):
    """One output that jumps from `initial` to `final` at `time` (held before, final after)."""

    def __init__(self, name: str, time: float, initial: float, final: float, unit: str | None = None,
                 output: str = "y"):
        super().__init__(name, outputs=[output], output_units=[unit])
        self.time, self.initial, self.final = float(time), float(initial), float(final)

    def update_outputs(self, time):
        self.y[0] = self.final if time >= self.time else self.initial


class Ramp(Element):
    """One output that moves linearly from `initial` to `final` over [start_time, start_time + duration]."""

    def __init__(self, name: str, start_time: float, duration: float, initial: float, final: float,
                 unit: str | None = None, output: str = "y"):
        super().__init__(name, outputs=[output], output_units=[unit])
        if duration < 0:
            raise InputError(f"{name}.duration", duration, "a number >= 0")
        self.start_time, self.duration = float(start_time), float(duration)
        self.initial, self.final = float(initial), float(final)

    def update_outputs(self, time):
        if time <= self.start_time:
            self.y[0] = self.initial
        elif self.duration == 0.0 or time >= self.start_time + self.duration:
            self.y[0] = self.final
        else:
            fraction = (time - self.start_time) / self.duration
            self.y[0] = self.initial + fraction * (self.final - self.initial)


class Table(Element):
    """Outputs interpolated in a time table; 'linear' or 'hold' (zero-order hold); held past the ends.

    times: increasing (n,), values: (n, m) for m outputs named `outputs`.
    """

    def __init__(self, name: str, times, values, outputs=("y",), units=None, interpolation="linear"):
        try:
            times = np.asarray(times, dtype=float)
        except (TypeError, ValueError):
            raise InputError(f"{name}.times", times, "a list of times in s") from None
        try:
            values = np.asarray(values, dtype=float)
        except (TypeError, ValueError):
            raise InputError(f"{name}.values", values, "rows of numbers, all of one length") from None
        if values.ndim == 1:
            values = values[:, None]
        outputs = list(outputs)
        if times.ndim != 1 or times.size == 0 or not np.all(np.isfinite(times)):
            raise InputError(f"{name}.times", times.tolist(), "a non-empty list of finite times")
        if np.any(np.diff(times) < 0):
            raise InputError(f"{name}.times", times.tolist(), "non-decreasing times")
        if values.shape != (times.size, len(outputs)):
            raise InputError(f"{name}.values", list(values.shape),
                             f"{times.size} rows of {len(outputs)} values (one per output)")
        if not np.all(np.isfinite(values)):
            raise InputError(f"{name}.values", "NaN or inf", "finite values")
        if interpolation not in ("linear", "hold"):
            raise InputError(f"{name}.interpolation", interpolation, "'linear' or 'hold'")
        if isinstance(units, str) or units is None:
            units = [units] * len(outputs)
        super().__init__(name, outputs=outputs, output_units=units)
        self.times, self.values, self.interpolation = times, values, interpolation

    @classmethod
    def from_dataframe(cls, name: str, frame: pd.DataFrame, columns=None, time_column="time",
                       units=None, interpolation="hold"):
        """Play back columns of a trajectory (e.g. from the optimizer) against its time column."""
        if time_column not in frame.columns:
            raise InputError(f"{name}.time_column", time_column, f"one of {list(frame.columns)}")
        columns = list(columns) if columns is not None else [c for c in frame.columns if c != time_column]
        missing = [c for c in columns if c not in frame.columns]
        if missing:
            raise InputError(f"{name}.columns", missing, f"columns of the trajectory {list(frame.columns)}")
        if units is None:
            units = [frame.attrs.get("units", {}).get(c) for c in columns]
        return cls(name, frame[time_column].to_numpy(float), frame[columns].to_numpy(float),
                   outputs=columns, units=units, interpolation=interpolation)

    @classmethod
    def from_csv(cls, name: str, path, columns=None, time_column="time", units=None,
                 interpolation="linear"):
        """Read a CSV (comment lines start with '#') and play it back like from_dataframe."""
        path = Path(path)
        if not path.is_file():
            raise InputError(f"{name}.file", str(path), "an existing CSV file")
        import pandas as pd

        frame = pd.read_csv(path, comment="#")
        return cls.from_dataframe(name, frame, columns, time_column, units, interpolation)

    def update_outputs(self, time):
        times = self.times
        if time <= times[0]:
            self.y[:] = self.values[0]
        elif time >= times[-1]:
            self.y[:] = self.values[-1]
        else:
            k = int(np.searchsorted(times, time, side="right")) - 1
            if self.interpolation == "hold" or times[k + 1] == times[k]:
                self.y[:] = self.values[k]
            else:
                w = (time - times[k]) / (times[k + 1] - times[k])
                self.y[:] = (1.0 - w) * self.values[k] + w * self.values[k + 1]


class Sum(Element):
    """Weighted sum of its inputs, e.g. the mass flows all valves draw from one supply."""

    def __init__(self, name: str, inputs, weights=None, unit: str | None = None, output: str = "y"):
        inputs = list(inputs)
        weights = np.ones(len(inputs)) if weights is None else np.asarray(weights, dtype=float)
        if weights.shape != (len(inputs),):
            raise InputError(f"{name}.weights", weights.tolist(), f"{len(inputs)} numbers")
        super().__init__(name, inputs=inputs, outputs=[output], input_units=[unit] * len(inputs),
                         output_units=[unit], feedthrough=[set(range(len(inputs)))])
        self.weights = weights

    def update_outputs(self, time):
        self.y[0] = self.weights @ self.u


class Pid(Element):
    """PID controller, parallel form u = kp e + ki int(e) + kd de/dt, e = setpoint - measurement.

    The derivative acts on a first-order filter with time constant `filter_time`, which
    starts on the first error it sees (no derivative kick at the start); the output is
    clamped to [output_min, output_max] and the integrator stops while clamped (anti-windup).
    The integral advances in step() with the error held over the step. The output is a pure
    function of the state (integral, filtered error, started) and the inputs, so that the
    block's FMU (pamarm.scenarios.block_fmus) computes the same numbers.
    """

    def __init__(self, name: str, kp: float, ki: float = 0.0, kd: float = 0.0, filter_time: float = 0.01,
                 output_min: float = -np.inf, output_max: float = np.inf, unit_in=None, unit_out=None,
                 bias: float = 0.0):
        direct = kp != 0.0 or kd != 0.0
        super().__init__(name, inputs=["setpoint", "measurement"], outputs=["command"],
                         input_units=[unit_in, unit_in], output_units=[unit_out],
                         feedthrough=[{0, 1} if direct else set()])
        if filter_time <= 0:
            raise InputError(f"{name}.filter_time", filter_time, "a positive number")
        self.kp, self.ki, self.kd, self.filter_time = float(kp), float(ki), float(kd), float(filter_time)
        self.output_min, self.output_max, self.bias = float(output_min), float(output_max), float(bias)
        self.state = np.zeros(3)
        """integral of the error, filtered error, 1 once the filter has started"""

    def initialize(self, start_time, stop_time):
        self.state[:] = 0.0

    def _command(self):
        error = self.u[0] - self.u[1]
        filtered = self.state[1] if self.state[2] else error
        derivative = (error - filtered) / self.filter_time
        raw = self.bias + self.kp * error + self.ki * self.state[0] + self.kd * derivative
        return raw, min(max(raw, self.output_min), self.output_max), filtered

    def step(self, time, step_size):
        error = self.u[0] - self.u[1]
        raw, clamped, filtered = self._command()
        if raw == clamped or (raw > clamped) != (error > 0):
            self.state[0] += step_size * error
        alpha = step_size / (self.filter_time + step_size)
        self.state[1] = filtered + alpha * (error - filtered)
        self.state[2] = 1.0

    def update_outputs(self, time):
        self.y[0] = self._command()[1]

    def save_state(self):
        return self.state.copy()

    def restore_state(self, token):
        self.state[:] = token


class StateFeedback(Element):
    """Static state feedback u = u_ref - K (x - x_ref), e.g. with K from control.lqr."""

    def __init__(self, name: str, gain, states, commands, x_ref=None, u_ref=None,
                 state_units=None, command_units=None):
        gain = np.atleast_2d(np.asarray(gain, dtype=float))
        if gain.shape != (len(commands), len(states)):
            raise InputError(f"{name}.gain", list(gain.shape), f"a {len(commands)} x {len(states)} matrix")
        direct = [set(np.flatnonzero(row).tolist()) for row in gain]
        super().__init__(name, inputs=states, outputs=commands, input_units=state_units,
                         output_units=command_units, feedthrough=direct)
        self.gain = gain
        self.x_ref = np.zeros(len(states)) if x_ref is None else np.asarray(x_ref, dtype=float)
        self.u_ref = np.zeros(len(commands)) if u_ref is None else np.asarray(u_ref, dtype=float)

    @classmethod
    def lqr(cls, name: str, A, B, Q, R, states, commands, **kwargs):
        """Design K with python-control's lqr for x' = A x + B u and the weights Q, R."""
        import control

        gain, _, _ = control.lqr(np.asarray(A, float), np.asarray(B, float), np.asarray(Q, float),
                                 np.asarray(R, float))
        return cls(name, gain, states, commands, **kwargs)

    def update_outputs(self, time):
        self.y[:] = self.u_ref - self.gain @ (self.u - self.x_ref)


class FunctionBlock(Element):
    """Outputs y = f(u) of a CasADi Function of one input vector (the inputs, in order) and one
    output vector: a stateless law (a controller's command, a conversion) that the compiled
    loop evaluates through its generated C code, with no Python call per step.

    The direct feedthrough follows the Function's sparsity (output k depends on the inputs its
    Jacobian row touches).
    """

    def __init__(self, name: str, function: ca.Function, inputs, outputs, input_units=None, output_units=None):
        inputs, outputs = list(inputs), list(outputs)
        if (function.n_in(), function.n_out()) != (1, 1) \
                or function.size_in(0) != (len(inputs), 1) or function.size_out(0) != (len(outputs), 1):
            raise InputError(f"{name}.function", function.name(),
                             f"a CasADi Function of one {len(inputs)}-vector to one {len(outputs)}-vector")
        pattern = function.sparsity_jac(0, 0)
        rows, columns = pattern.get_triplet()
        direct = [set() for _ in outputs]
        for row, column in zip(rows, columns):
            direct[row].add(column)
        super().__init__(name, inputs=inputs, outputs=outputs, input_units=input_units,
                         output_units=output_units, feedthrough=direct)
        self.function = function

    def update_outputs(self, time):
        self.y[:] = np.asarray(self.function(self.u)).ravel()
