"""The discrete controllers of this package as Python blocks of the co-simulation graph
(ControllerBlock; MpcBlock for the MPC, sampled slower than the master step).

The master (pamarm.cosim.master) writes the block's inputs into `u`, calls step(t, h) to
advance and update_outputs(t) to read the outputs; the block maps these onto the
controller's advance(measurement, reference) and command(measurement, reference), so the
output may be re-evaluated any number of times per step, and saves and restores the
controller state for iterated coupling.
"""

from time import thread_time

import numpy as np

from ..cosim.element import Element
from ..errors import InputError
from ..units import P_ATM
from .discrete import PressurePid, TipLqr


def _direct_inputs(controller, n_measurements: int, n_references: int) -> set:
    """Input indices that reach the command without a delay (for the master's ordering)."""
    measurements = set(range(n_measurements))
    references = set(range(n_measurements, n_measurements + n_references))
    if isinstance(controller, TipLqr):
        return measurements                       # the reference acts through the integral
    if isinstance(controller, PressurePid) and not (np.any(controller.kp) or np.any(controller.kd)):
        return set()
    return measurements | references


class ControllerBlock(Element):
    """Inputs: measurements then references (named), outputs: commands; one controller step
    per communication step, which must equal the controller's sample time dt."""

    def __init__(self, name: str, controller, measurements, references, commands,
                 measurement_units=None, reference_units=None, command_units=None):
        if not hasattr(controller, "command") or not hasattr(controller, "advance"):
            raise InputError(f"{name}.controller", type(controller).__name__,
                             "a controller with command() and advance() (PressurePid, TipLqr)")
        measurements, references, commands = list(measurements), list(references), list(commands)
        n_m, n_r = len(measurements), len(references)
        units_in = (list(measurement_units) if measurement_units else [None] * n_m) \
            + (list(reference_units) if reference_units else [None] * n_r)
        direct = _direct_inputs(controller, n_m, n_r)
        super().__init__(name, inputs=measurements + references, outputs=commands,
                         input_units=units_in,
                         output_units=list(command_units) if command_units else ["1"] * len(commands),
                         feedthrough=[set(direct) for _ in commands])
        self.controller = controller
        self.n_measurements = n_m

    def _split(self):
        return self.u[:self.n_measurements], self.u[self.n_measurements:]

    def initialize(self, start_time, stop_time):
        self.controller.reset()

    def update_outputs(self, time):
        self.y[:] = self.controller.command(*self._split())

    def step(self, time, step_size):
        if not np.isclose(step_size, self.controller.dt, rtol=1e-9, atol=0.0):
            raise InputError(f"{self.name}.step_size", step_size,
                             f"the controller's sample time {self.controller.dt} s")
        self.controller.advance(*self._split())

    def save_state(self):
        return self.controller.save_state()

    def restore_state(self, token):
        self.controller.restore_state(token)


class MpcBlock(Element):
    """An RtiMpc as a block sampled every `step_multiple` master steps (its sample time).

    Inputs: the measured q[k], qd[k] (arm) and p[k] (chambers, absolute Pa). Outputs, held
    over each sample: p_set[k] (gauge Pa, for the pressure_loop block), target[1..3] (m, the
    target the MPC tracks at the sample), error (m, the tip's distance from it at the
    sample) and payload_estimate (kg). The outputs of a sample come from the inputs of its
    first push, with direct feedthrough: the set points act at the sample they were
    measured at (the real-time-iteration idealization). delay_samples = 1 simulates the
    solve's time at its bound instead: each sample's set points act one sample later, and
    the first sample holds the measured chamber pressures. compensate (with the delay)
    solves each sample from the state predicted one sample ahead under the set points
    already sent (RtiMpc.predict, at the payload estimated from the measurement), for the
    time those set points will act at; the reported error is then the predicted state's.
    step advances the controller (the shifted warm start).
    """

    def __init__(self, name: str, controller, step_multiple: int, tracking_from: float = 0.0,
                 delay_samples: int = 0, compensate: bool = False):
        layout = controller.plant.setpoint_layout
        n = controller.n
        outputs = [f"p_set[{k}]" for k in range(1, n + 1)] + [f"target[{k}]" for k in (1, 2, 3)] \
            + ["error", "payload_estimate"]
        units = ["Pa"] * n + ["m"] * 3 + ["m", "kg"]
        inputs = layout.names()
        super().__init__(name, inputs=inputs, outputs=outputs, input_units=layout.units(),
                         output_units=units, feedthrough=[set(range(len(inputs))) for _ in outputs],
                         step_multiple=step_multiple)
        if delay_samples not in (0, 1):
            raise InputError(f"{name}.delay_samples", delay_samples, "0 or 1")
        if compensate and not delay_samples:
            raise InputError(f"{name}.compensate", compensate, "a delay to compensate (delay_samples = 1)")
        self.controller = controller
        self.tracking_from = tracking_from
        self.delay_samples = delay_samples
        self.compensate = bool(compensate)
        self._prediction_times = []             # thread CPU time (s) of each prediction
        self._pushed = self._solved = self._delayed = None

    def initialize(self, start_time, stop_time):
        self.controller.reset()
        self._pushed = self._solved = self._delayed = None
        self._prediction_times = []

    def push_inputs(self, time):
        if self._pushed != time:
            self._pushed, self._measurement = time, self.u.copy()

    def update_outputs(self, time):
        if self._pushed != time or self._solved == time:
            return                                # held between samples
        controller = self.controller
        n = controller.n
        x = np.concatenate([self._measurement, np.zeros(n)])    # spools: not used
        if self.delay_samples:
            layout = controller.plant.setpoint_layout
            measured = x[layout.p] - P_ATM
            sent = measured if self._delayed is None else self._delayed
            solve_at, payload = time, None
            if self.compensate:                 # the payload from the measurement, then ahead
                started = thread_time()
                payload = controller.estimate_payload(x[layout.q], x[layout.qd], measured)
                x, solve_at = controller.predict(x, sent, payload), time + controller.settings.dt
                self._prediction_times.append(thread_time() - started)
            self._delayed = controller.solve(solve_at, x, payload)
            set_points = sent
        else:
            set_points = controller.solve(time, x)
        self.y[:n] = set_points
        self.y[n:n + 3] = controller.target.position(time)
        self.y[n + 3] = controller.errors[-1]
        self.y[n + 4] = controller.payload
        self._solved = time

    def step(self, time, step_size):
        if not np.isclose(step_size, self.controller.settings.dt, rtol=1e-9, atol=0.0):
            raise InputError(f"{self.name}.step_size", step_size,
                             f"the MPC's sample time {self.controller.settings.dt} s")
        if self._solved != time:
            raise InputError(f"{self.name}.algorithm", "jacobi",
                             "a Gauss-Seidel master: a sample's set points need its outputs "
                             "re-evaluated from the inputs at the sample (feedthrough)")
        self.controller.advance()

    def save_state(self):
        delayed = None if self._delayed is None else self._delayed.copy()
        return (self.controller.save_state(), self._pushed, self._solved, delayed,
                len(self._prediction_times), self.y.copy())

    def restore_state(self, token):
        state, self._pushed, self._solved, delayed, predictions, outputs = token
        self.controller.restore_state(state)
        self._delayed = None if delayed is None else delayed.copy()
        del self._prediction_times[predictions:]
        self.y[:] = outputs

    def report(self) -> dict:
        """RtiMpc.report from tracking_from (s) on; with compensation also the thread CPU
        time of the one-sample predictions (median, 99th percentile: on top of the solve)."""
        report = self.controller.report(self.tracking_from)
        if self._prediction_times:
            report["solve_time"].update(
                prediction_cpu_median_s=float(np.median(self._prediction_times)),
                prediction_cpu_p99_s=float(np.percentile(self._prediction_times, 99)))
        return report
