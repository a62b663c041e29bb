"""Fixed-step master algorithms: Jacobi, Gauss-Seidel, and iterated coupling with state restore.

Per communication step t -> t + h:
- Jacobi: every unit reads the signals of time t, all step in parallel (in principle), then
  all publish their outputs at t + h, computed after their step with the inputs still those
  of t: what an FMU importer's fixed-step master does (libcosim, ecos: set inputs, doStep,
  get outputs), so an exported SSP runs as this master runs it. A unit with direct
  feedthrough (a sum, a controller, a valve's flows) thus publishes at t + h the law of its
  inputs at t: one step of delay per feedthrough unit on a path.
- Gauss-Seidel: units step one after another in `order`; each reads the newest signals, so
  a unit later in the order sees its predecessors at t + h. After the sweep, units with
  direct feedthrough are re-evaluated in dependency order so the signals are consistent at
  the communication point.
- iterate=True: the step is repeated from saved FMU states, each further pass holding the
  inputs at the mean of the signals at t and at t + h of the previous pass (a trapezoidal,
  implicit coupling), until the coupled signals change less than atol + rtol |y|; each pass
  ends with the feedthrough re-evaluation (Jacobi too). A unit with step_multiple k exchanges
data and steps every k communication steps (step k h); its outputs are held in between.
The steps themselves run in C (pamarm.cosim.loop): FMUs are called without Python in between.
"""

import fnmatch
import time as clock

import numpy as np

from ..errors import InputError
from .failures import CosimError
from .graph import System
from .loop import CompiledLoop
from .recorder import Recorder, select_signals

ALGORITHMS = ("jacobi", "gauss-seidel")

INTERRUPT_STEPS = 1000
"""Most steps the compiled loop runs in one call. Ctrl-C reaches Python only between calls
(the C loop does not look at signals), so this bounds how long it waits: 40 ms at the
valve-step scenario's 26 000 steps/s; a call costs microseconds."""


class RunResult:
    """A finished (or stopped) run: the DataFrame, the stats, and the error if it stopped."""

    def __init__(self, frame, stats, error=None):
        self.frame = frame
        self.stats = stats
        self.error = error

    @property
    def complete(self) -> bool:
        return self.error is None


class Master:
    """Run a System with a fixed communication step.

    algorithm: 'jacobi' or 'gauss-seidel'; order: unit names or glob patterns for Gauss-Seidel
    (default: the order the units were added); iterate, rtol, atol, max_iterations: iterated coupling
    (needs units that can save and restore their state); input_derivatives: True (every unit) or
    unit names or patterns whose FMUs, if they can interpolate their inputs, get each input's slope
    over the last step (fmi2SetRealInputDerivatives, inputs from continuous FMU outputs only), so they
    see their inputs extrapolated linearly over the step.
    """

    def __init__(self, system: System, step_size: float, algorithm: str = "gauss-seidel", *,
                 order=None, iterate: bool = False, rtol: float = 1e-6, atol: float = 1e-9,
                 max_iterations: int = 20, input_derivatives=False):
        if algorithm not in ALGORITHMS:
            raise InputError("master.algorithm", algorithm, f"one of {ALGORITHMS}")
        if not step_size > 0:
            raise InputError("master.step", step_size, "a positive step size")
        if max_iterations < 2 and iterate:
            raise InputError("master.max_iterations", max_iterations, "an integer >= 2")
        self.system = system
        self.step_size = float(step_size)
        self.algorithm = algorithm
        self.order = list(order) if order is not None else None
        self.iterate = iterate
        self.rtol, self.atol, self.max_iterations = float(rtol), float(atol), int(max_iterations)
        names_given = isinstance(input_derivatives, (list, tuple)) and all(isinstance(n, str) for n in input_derivatives)
        if not (isinstance(input_derivatives, bool) or names_given):
            raise InputError("master.input_derivatives", input_derivatives, "true, false or a list of unit names")
        self.input_derivatives = input_derivatives if isinstance(input_derivatives, bool) else list(input_derivatives)

    @staticmethod
    def _expand(field, entries, names):
        """Unit names matching the entries (names or glob patterns), each unit once."""
        expanded = []
        for entry in entries:
            hits = [n for n in names if fnmatch.fnmatchcase(n, entry)]
            if not hits:
                raise InputError(field, entry, f"a unit name or pattern matching one of {names}")
            expanded.extend(hits)
        if len(set(expanded)) != len(expanded):
            raise InputError(field, entries, f"each unit at most once: {names}")
        return expanded

    def _derivative_units(self, wiring):
        """Indices of the units that get input derivatives."""
        names = [e.name for e in wiring.elements]
        if isinstance(self.input_derivatives, bool):
            return set(range(len(names))) if self.input_derivatives else set()
        return {names.index(n) for n in self._expand("master.input_derivatives", self.input_derivatives, names)}

    @classmethod
    def ordered_names(cls, names, order) -> list:
        """names in the Gauss-Seidel order `order` (unit names or glob patterns such as
        'chamber*', expanded in the order of `names`; None: names as they are). A unit may
        appear once; units not listed (e.g. the payload constant a scenario adds) go first."""
        names = list(names)
        if order is None:
            return names
        expanded = cls._expand("master.order", order, names)
        return [n for n in names if n not in expanded] + expanded

    def _ordered(self, wiring):
        """Unit indices in the Gauss-Seidel order (ordered_names)."""
        names = [e.name for e in wiring.elements]
        return [names.index(n) for n in self.ordered_names(names, self.order)]

    def run(self, stop_time: float, start_time: float = 0.0, *, output_interval: float | None = None,
            signals=None, progress: bool | None = None) -> RunResult:
        """Simulate from start_time to stop_time; returns a RunResult.

        On a failure the CosimError is raised with `.result` holding the rows recorded up to
        the failure (frame.attrs['complete'] is False); Ctrl-C likewise raises the
        KeyboardInterrupt with `.result` holding the rows recorded before it.
        """
        h = self.step_size
        steps_f = (stop_time - start_time) / h
        n_steps = int(round(steps_f))
        if n_steps < 1 or abs(steps_f - n_steps) > 1e-6 * max(1.0, steps_f):
            raise InputError("master.stop_time", stop_time,
                             f"start_time + a whole number of steps of {h:g} s")
        every = 1 if output_interval is None else max(1, int(round(output_interval / h)))
        wiring = self.system.compile()
        elements, Y = wiring.elements, wiring.signals
        for element in elements:
            if element.step_multiple < 1:
                raise InputError(f"{element.name}.step_multiple", element.step_multiple, "an integer >= 1")
        if self.iterate:
            blocked = [e.name for e in elements if not e.can_save_state]
            if blocked:
                raise InputError("master.iterate", True, f"units that can save their state ({blocked} cannot)")
        recorder = Recorder(wiring.signal_names, wiring.signal_units,
                            select_signals(wiring.signal_names, signals), n_steps // every + 2)
        order = self._ordered(wiring)
        derivative_units = self._derivative_units(wiring)
        bar = None
        if progress or (progress is None and n_steps >= 20000):
            from tqdm import tqdm

            bar = tqdm(total=n_steps, unit="step", leave=False, mininterval=0.5)
        stats = {"steps": 0, "iterations": 0, "step_size": h, "algorithm": self.algorithm,
                 "iterate": self.iterate, "units": len(elements)}
        self._current = (None, "initialize", start_time)
        loop, done = None, 0
        wall = stepping = clock.perf_counter()
        initialized = []
        try:
            for element in elements:
                self._current = (element, "initialize", start_time)
                element.initialize(start_time, stop_time)
                initialized.append(element)
            self._initial_outputs(wiring, start_time)
            recorder.record(start_time, Y)
            self._current = (None, "setting up the compiled loop", start_time)
            loop = CompiledLoop(wiring, order, self.algorithm == "jacobi", start_time, h, recorder,
                                n_steps, every, derivative_units)
            stepping = clock.perf_counter()
            if self.iterate:
                for n in range(n_steps):
                    done = n
                    stats["iterations"] += self._iterated_step(wiring, loop, n, start_time + n * h)
                    if (n + 1) % every == 0 or n + 1 == n_steps:
                        recorder.record(start_time + (n + 1) * h, Y)
                    if bar is not None:
                        bar.update(1)
            else:
                chunk = min(INTERRUPT_STEPS, max(1, n_steps // 200) if bar is not None else n_steps)
                for first in range(0, n_steps, chunk):
                    last = min(n_steps, first + chunk)
                    loop.run(first, last)
                    done = last
                    if bar is not None:
                        bar.update(last - first)
            stats["steps"] = n_steps
        except KeyboardInterrupt as interrupt:
            stats["steps"] = loop.steps_done if loop is not None and not self.iterate else done
            recorder.complete = False
            recorder.error = f"interrupted (Ctrl-C) at t={start_time + stats['steps'] * h:.6g} s"
            stats.update(self._timing(wall, stepping, stats["steps"] * h))
            interrupt.result = RunResult(recorder.frame(stats), stats, recorder.error)
            raise
        except Exception as error:
            element, what, at = (loop.failed_call if loop is not None and loop.failed_call else self._current)
            stats["steps"] = loop.steps_done if loop is not None and not self.iterate else done
            if not isinstance(error, CosimError):
                error = CosimError(element.name if element else "master", what, at, repr(error))
            recorder.complete = False
            recorder.error = str(error)
            stats.update(self._timing(wall, stepping, stats["steps"] * h))
            error.result = RunResult(recorder.frame(stats), stats, error)
            raise error
        finally:
            if bar is not None:
                bar.close()
            for element in initialized:
                element.terminate()
        stats.update(self._timing(wall, stepping, stop_time - start_time))
        return RunResult(recorder.frame(stats), stats)

    @staticmethod
    def _timing(wall_start, stepping_start, simulated):
        """Wall time of the run and of its stepping alone (after instantiation and initialization),
        and the real-time factors of both."""
        end = clock.perf_counter()
        wall, stepping = end - wall_start, end - stepping_start
        return {"wall_time": wall, "setup_time": wall - stepping, "simulated_time": simulated,
                "real_time_factor": simulated / wall if wall > 0 else float("inf"),
                "stepping_real_time_factor": simulated / stepping if stepping > 0 else float("inf")}

    def _initial_outputs(self, wiring, t0):
        """Outputs at the start: every unit once with its connected inputs, then feedthrough."""
        elements, plans, Y = wiring.elements, wiring.plans, wiring.signals
        element, what = None, "update_outputs"
        try:
            for element in elements:
                what = "update_outputs"
                element.update_outputs(t0)
            for i in list(range(len(elements))) + wiring.feedthrough_order:
                element = elements[i]
                what = "push_inputs"
                plans[i].gather(Y, element.u)
                element.push_inputs(t0)
                what = "update_outputs"
                element.update_outputs(t0)
        except Exception:
            self._current = (element, what, t0)
            raise

    def _iterated_step(self, wiring, loop, n, t):
        """Repeat step n (from time t) from saved states until the coupled signals settle;
        returns the passes."""
        elements, Y, coupled = wiring.elements, wiring.signals, wiring.coupled
        tokens = []
        for element in elements:
            self._current = (element, "save_state", t)
            tokens.append(element.save_state())
        previous = Y[coupled].copy()
        start = Y.copy()
        source = start if self.algorithm == "jacobi" else Y
        for iteration in range(1, self.max_iterations + 1):
            loop.sweep(n, source)
            loop.propagate(n)
            current = Y[coupled]
            if iteration > 1 and np.all(np.abs(current - previous) <= self.atol + self.rtol * np.abs(current)):
                return iteration
            if iteration == self.max_iterations:
                break
            previous = current.copy()
            source = 0.5 * (start + Y)
            for element, token in zip(elements, tokens):
                self._current = (element, "restore_state", t)
                element.restore_state(token)
        worst = int(np.argmax(np.abs(current - previous) / (self.atol + self.rtol * np.abs(current))))
        name = wiring.signal_names[coupled[worst]]
        raise CosimError(name.partition(".")[0], f"coupling iteration (signal {name} did not converge "
                         f"in {self.max_iterations} passes)", t)
