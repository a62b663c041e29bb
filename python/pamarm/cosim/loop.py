"""The master's stepping loop in C (loop.c): ctypes mirrors of its structures and one wrapper.

Master builds a CompiledLoop after initialization. Co-Simulation FMUs run through the C
function pointers of the libraries fmpy loaded, so a step costs the FMUs' own work and no
Python call; Constant, Table and Sum blocks run in C; every other unit (Python blocks, Model
Exchange FMUs integrated by CVode) is called back into Python, with the same semantics.
"""

import ctypes
from functools import lru_cache
from pathlib import Path

import numpy as np

from ..native import shared_library
from .blocks import Constant, Sum, Table
from .slaves import FmuSlave

UNIT_FMI2, UNIT_FMI3, UNIT_CONSTANT, UNIT_TABLE, UNIT_SUM, UNIT_PYTHON = range(6)
CALLS = ("push_inputs", "step", "update_outputs")
STATUS_TERMINATE, STATUS_PYTHON = -1, -2
PYTHON_CALL = ctypes.CFUNCTYPE(ctypes.c_int, ctypes.c_int, ctypes.c_int, ctypes.c_double, ctypes.c_double)

_double_p = ctypes.POINTER(ctypes.c_double)
_long_p = ctypes.POINTER(ctypes.c_long)
_int_p = ctypes.POINTER(ctypes.c_int)
_uint_p = ctypes.POINTER(ctypes.c_uint)


class _Unit(ctypes.Structure):
    _fields_ = [("kind", ctypes.c_int), ("step_multiple", ctypes.c_int),
                ("n_inputs", ctypes.c_int), ("u", _double_p), ("n_connected", ctypes.c_int),
                ("positions", _long_p), ("sources", _long_p), ("scale", _double_p), ("offset", _double_p),
                ("converts", ctypes.c_int), ("n_outputs", ctypes.c_int), ("y", _double_p),
                ("component", ctypes.c_void_p), ("set_real", ctypes.c_void_p), ("get_real", ctypes.c_void_p),
                ("do_step", ctypes.c_void_p), ("vr_in", _uint_p), ("vr_out", _uint_p),
                ("n_times", ctypes.c_int), ("times", _double_p), ("values", _double_p), ("hold", ctypes.c_int),
                ("weights", _double_p)]


class _Failure(ctypes.Structure):
    _fields_ = [("unit", ctypes.c_int), ("call", ctypes.c_int), ("status", ctypes.c_int), ("time", ctypes.c_double)]


class _Loop(ctypes.Structure):
    _fields_ = [("n_units", ctypes.c_int), ("units", ctypes.POINTER(_Unit)), ("n_order", ctypes.c_int),
                ("order", _int_p), ("n_feedthrough", ctypes.c_int), ("feedthrough_order", _int_p),
                ("jacobi", ctypes.c_int), ("multirate", ctypes.c_int), ("start_time", ctypes.c_double),
                ("step_size", ctypes.c_double), ("signals", _double_p), ("fresh", _int_p), ("python", PYTHON_CALL),
                ("n_selected", ctypes.c_int), ("selected", _long_p), ("rows", _double_p),
                ("capacity", ctypes.c_long), ("count", ctypes.c_long), ("every", ctypes.c_long),
                ("n_steps", ctypes.c_long), ("failure", _Failure)]


@lru_cache(maxsize=1)
def _library():
    source = Path(__file__).with_name("loop.c").read_text()
    library = ctypes.CDLL(str(shared_library("pamarm_loop", source, "cosim",
                                             ("-O2", "-std=gnu11", "-Wall", "-Wextra", "-Werror"))))
    loop_p = ctypes.POINTER(_Loop)
    library.loop_pass.argtypes = [loop_p, ctypes.c_long, _double_p, _int_p]
    library.loop_propagate.argtypes = [loop_p, ctypes.c_long, ctypes.c_int]
    library.loop_run.argtypes = [loop_p, ctypes.c_long, ctypes.c_long, _long_p]
    for function in (library.loop_pass, library.loop_propagate, library.loop_run):
        function.restype = ctypes.c_int
    return library


def _pointer(array, kind):
    return array.ctypes.data_as(ctypes.POINTER(kind)) if array is not None and array.size else None


class CompiledLoop:
    """The stepping loop of one run over a compiled Wiring (see Master for the semantics).

    order: unit indices in sweep order; recorder: the run's Recorder (rows written in place).
    """

    def __init__(self, wiring, order, jacobi: bool, start_time: float, step_size: float,
                 recorder, n_steps: int, every: int):
        self.elements = wiring.elements
        self.recorder = recorder
        self._keep = []
        units = (_Unit * len(self.elements))()
        for unit, element, plan in zip(units, self.elements, wiring.plans):
            self._describe(unit, element, plan)
        self._units = units
        self._order = np.asarray(order, dtype=np.intc)
        self._feedthrough = np.asarray(wiring.feedthrough_order, dtype=np.intc)
        self._fresh = np.zeros(len(self.elements), dtype=np.intc)
        self._selected = np.asarray(recorder.selection, dtype=np.int_)
        self._signals = wiring.signals
        self._callback = PYTHON_CALL(self._python_call)
        self.pending = None
        self.failed_call = None
        self.steps_done = 0
        loop = _Loop(n_units=len(self.elements), units=units, n_order=len(self._order),
                     order=_pointer(self._order, ctypes.c_int), n_feedthrough=len(self._feedthrough),
                     feedthrough_order=_pointer(self._feedthrough, ctypes.c_int), jacobi=int(jacobi),
                     multirate=int(any(e.step_multiple > 1 for e in self.elements)),
                     start_time=start_time, step_size=step_size,
                     signals=_pointer(self._signals, ctypes.c_double), fresh=_pointer(self._fresh, ctypes.c_int),
                     python=self._callback, n_selected=len(self._selected),
                     selected=_pointer(self._selected, ctypes.c_long), every=every, n_steps=n_steps)
        self._loop = loop
        self._library = _library()

    def _array(self, values, dtype):
        array = np.ascontiguousarray(values, dtype=dtype)
        self._keep.append(array)
        return array

    def _describe(self, unit, element, plan):
        """Fill one _Unit from an element and its input plan."""
        unit.step_multiple = element.step_multiple
        unit.n_inputs, unit.n_outputs = len(element.inputs), len(element.outputs)
        unit.u = _pointer(element.u, ctypes.c_double)
        unit.y = _pointer(element.y, ctypes.c_double)
        unit.n_connected = plan.positions.size
        unit.positions = _pointer(self._array(plan.positions, np.int_), ctypes.c_long)
        unit.sources = _pointer(self._array(plan.sources, np.int_), ctypes.c_long)
        unit.scale = _pointer(self._array(plan.scale, np.float64), ctypes.c_double)
        unit.offset = _pointer(self._array(plan.offset, np.float64), ctypes.c_double)
        unit.converts = int(plan.converts)
        calls = element.native_calls() if isinstance(element, FmuSlave) else None
        kind = type(element)
        if calls is not None:
            unit.kind = UNIT_FMI2 if element.fmi_major == 2 else UNIT_FMI3
            (unit.component, unit.set_real, unit.get_real, unit.do_step, vr_in, vr_out) = calls
            unit.vr_in = ctypes.cast(vr_in, _uint_p)
            unit.vr_out = ctypes.cast(vr_out, _uint_p)
        elif kind is Constant:
            unit.kind = UNIT_CONSTANT
            unit.values = _pointer(self._array(element._values, np.float64), ctypes.c_double)
        elif kind is Table:
            unit.kind = UNIT_TABLE
            unit.n_times = element.times.size
            unit.times = _pointer(self._array(element.times, np.float64), ctypes.c_double)
            unit.values = _pointer(self._array(element.values, np.float64), ctypes.c_double)
            unit.hold = int(element.interpolation == "hold")
        elif kind is Sum:
            unit.kind = UNIT_SUM
            unit.weights = _pointer(self._array(element.weights, np.float64), ctypes.c_double)
        else:
            unit.kind = UNIT_PYTHON

    def _python_call(self, index, call, time, step_size):
        """Callback of loop.c for a unit it cannot run itself; an exception waits in `pending`."""
        element = self.elements[index]
        try:
            if call == 0:
                element.push_inputs(time)
            elif call == 1:
                element.step(time, step_size)
            else:
                element.update_outputs(time)
        except BaseException as error:  # re-raised by _raise_failure once C has returned
            self.pending = error
            return 1
        return 0

    def _raise_failure(self):
        """Raise the error of the call that stopped the loop, as the unit itself words it."""
        failure = self._loop.failure
        element = self.elements[failure.unit]
        what = CALLS[failure.call]
        self.failed_call = (element, what, failure.time)
        if failure.status == STATUS_PYTHON:
            error, self.pending = self.pending, None
            raise error
        element.call_failed(what, failure.time, None if failure.status == STATUS_TERMINATE else failure.status,
                            self._loop.step_size * element.step_multiple)

    def run(self, first: int, last: int) -> None:
        """Steps first .. last - 1: sweep, feedthrough pass, output rows into the recorder."""
        recorder = self.recorder
        needed = recorder.count + (last - first) + 1
        if recorder.rows.shape[0] < needed:
            recorder.rows = np.concatenate([recorder.rows, np.empty((needed, recorder.rows.shape[1]))])
        loop = self._loop
        loop.rows = _pointer(recorder.rows, ctypes.c_double)
        loop.capacity = recorder.rows.shape[0]
        loop.count = recorder.count
        done = ctypes.c_long()
        status = self._library.loop_run(ctypes.byref(loop), first, last, ctypes.byref(done))
        recorder.count = loop.count
        self.steps_done = done.value
        if status:
            self._raise_failure()

    def sweep(self, n: int, source: np.ndarray) -> None:
        """One sweep of step n reading the inputs from `source` (no feedthrough marks)."""
        if self._library.loop_pass(ctypes.byref(self._loop), n, _pointer(source, ctypes.c_double), None):
            self._raise_failure()

    def propagate(self, n: int) -> None:
        """The feedthrough pass after step n, without marking inputs as pushed."""
        if self._library.loop_propagate(ctypes.byref(self._loop), n, 0):
            self._raise_failure()
