"""FMU slaves over fmpy's low-level API: FMI 2.0 and 3.0, Co-Simulation and Model Exchange.

Co-Simulation FMUs are stepped with fmi2DoStep / fmi3DoStep; Model Exchange FMUs are
integrated by the master with CVode (fmpy's SUNDIALS wrapper), inputs held over the step.
The per-step path calls the C functions directly with preallocated value-reference arrays
and ctypes buffers (outputs are written straight into the master's signal vector), so the
cost per step stays near the raw call cost. Every status above Warning raises a CosimError
naming the unit, the call (and the variables) and the simulation time, with the FMU's last
log message.
"""

import ctypes
import difflib
import shutil
import tempfile
from collections import deque
from pathlib import Path

import numpy as np
from fmpy import calloc, extract, free, read_model_description
from fmpy import fmi2, fmi3

from ..errors import InputError, require_bool, require_integer
from .element import Element
from .failures import CosimError
from ..units import quantity

_STATUS = {0: "OK", 1: "Warning", 2: "Discard", 3: "Error", 4: "Fatal", 5: "Pending"}
_REAL_TYPES = ("Real", "Float64")


class _InputsHeld:
    """The input object fmpy's CVodeSolver expects: inputs are already set, nothing to apply."""

    def apply(self, time, continuous=True, discrete=False, after_event=False):
        return None


def variable_unit(variable) -> str | None:
    if variable.unit:
        return variable.unit
    declared = variable.declaredType
    return declared.unit if declared is not None and declared.unit else None


def _start(variable) -> float:
    """The declared start value of a Real variable (0 without one)."""
    return float(variable.start) if variable.start not in (None, "") else 0.0


class _Extractions:
    """One extracted copy of each FMU file per process, shared by its instances (FMI allows
    many instances of one binary) and removed when the last instance terminates."""

    def __init__(self):
        self._copies = {}

    def acquire(self, path: Path) -> str:
        key = (str(path.resolve()), path.stat().st_mtime_ns)
        if key not in self._copies:
            directory = tempfile.mkdtemp(prefix=f"pamarm_{path.stem}_")
            extract(str(path), directory)
            self._copies[key] = [directory, 0]
        self._copies[key][1] += 1
        return self._copies[key][0]

    def release(self, directory: str) -> None:
        for key, entry in list(self._copies.items()):
            if entry[0] == directory:
                entry[1] -= 1
                if entry[1] == 0:
                    del self._copies[key]
                    shutil.rmtree(directory, ignore_errors=True)
                return


_EXTRACTIONS = _Extractions()


class FmuSlave(Element):
    """One FMU instance in the graph.

    path: the .fmu file; fmi_type: 'CoSimulation' or 'ModelExchange' (default: CoSimulation
    if the FMU offers it); start_values: {variable: value or '414kPa'} set before
    initialization (converted to the variable's unit); observe: extra variables (states,
    locals) read as outputs every step; relative_tolerance and max_solver_step for CVode (ME).
    """

    strict_units = True

    def __init__(self, name: str, path, *, fmi_type: str | None = None, start_values=None,
                 observe=(), step_multiple: int = 1, relative_tolerance: float = 1e-6,
                 max_solver_step: float = float("inf")):
        self.path = Path(path)
        if not self.path.is_file():
            raise InputError(f"{name}.fmu", str(path), "an existing .fmu file")
        md = read_model_description(str(self.path))
        self.model_description = md
        self.fmi_major = int(md.fmiVersion.split(".")[0])
        if self.fmi_major not in (2, 3):
            raise InputError(f"{name}.fmu", str(path), "an FMI 2.0 or 3.0 FMU")
        offered = [k for k, v in (("CoSimulation", md.coSimulation), ("ModelExchange", md.modelExchange)) if v]
        self.fmi_type = fmi_type or offered[0]
        if self.fmi_type not in offered:
            raise InputError(f"{name}.fmi_type", fmi_type, f"one of {offered} (offered by {self.path.name})")
        self.variables = {v.name: v for v in md.modelVariables}
        real_in = [v for v in md.modelVariables if v.causality == "input" and v.type in _REAL_TYPES]
        real_out = [v for v in md.modelVariables if v.causality == "output" and v.type in _REAL_TYPES]
        extra = []
        for var in observe:
            if var not in self.variables:
                raise InputError(f"{name}.observe", var, self._suggest(var, self.variables))
            if self.variables[var].type not in _REAL_TYPES:
                raise InputError(f"{name}.observe", var, "a Real (Float64) variable")
            if self.variables[var] not in real_out:
                extra.append(self.variables[var])
        outputs = real_out + extra
        index_in = {v.name: i for i, v in enumerate(real_in)}
        dependencies = {u.variable.name: u.dependencies for u in md.outputs}
        feedthrough = []
        for v in outputs:
            deps = dependencies.get(v.name, [])
            if deps is None:
                feedthrough.append(set(range(len(real_in))))
            else:
                feedthrough.append({index_in[d.name] for d in deps if d.name in index_in})
        super().__init__(name, [v.name for v in real_in], [v.name for v in outputs],
                         [variable_unit(v) for v in real_in], [variable_unit(v) for v in outputs],
                         feedthrough, step_multiple)
        self.unit_definitions = md.unitDefinitions
        interface = md.coSimulation if self.fmi_type == "CoSimulation" else md.modelExchange
        self.can_save_state = bool(interface.canGetAndSetFMUstate)
        self.can_interpolate_inputs = self.fmi_major == 2 and self.fmi_type == "CoSimulation" \
            and bool(interface.canInterpolateInputs)
        self.continuous_outputs = [v.variability in (None, "continuous") for v in outputs]
        self.start_values = self.convert_start_values(start_values or {})
        self.relative_tolerance = float(relative_tolerance)
        self.max_solver_step = float(max_solver_step)
        self.log = deque(maxlen=20)
        self._vr_in = (ctypes.c_uint * len(real_in))(*[v.valueReference for v in real_in])
        self._vr_out = (ctypes.c_uint * len(outputs))(*[v.valueReference for v in outputs])
        self._u_c = (ctypes.c_double * len(real_in))()
        self.u = np.ctypeslib.as_array(self._u_c) if real_in else np.zeros(0)
        self.u[:] = [_start(v) for v in real_in]
        self._y_c = (ctypes.c_double * len(outputs))()
        self._fmu = None
        self._unzip_dir = None
        self._saved = None
        self._solver = None
        self._failed = False

    @staticmethod
    def _suggest(name, known):
        close = difflib.get_close_matches(name, list(known), n=3)
        return "a variable of the FMU" + (f" (did you mean {', '.join(close)}?)" if close else "")

    def convert_start_values(self, values):
        """Start values converted to the variables' units and types; InputError names a bad one."""
        converted = {}
        for key, value in values.items():
            field = f"{self.name}.start.{key}"
            variable = self.variables.get(key)
            if variable is None:
                raise InputError(field, value, self._suggest(key, self.variables))
            if variable.type in _REAL_TYPES:
                converted[key] = quantity(value, variable_unit(variable), field)
            elif variable.type == "Boolean":
                converted[key] = require_bool(field, value)
            elif variable.type == "String":
                converted[key] = str(value)
            else:
                converted[key] = require_integer(field, value)
        return converted

    # -- the element interface ------------------------------------------------------

    def bind_outputs(self, view):
        view[:] = self.y
        self.y = view
        self._y_c = (ctypes.c_double * len(self.outputs)).from_address(view.ctypes.data) if len(view) else self._y_c

    def _fail(self, what, time, status=None):
        self._failed = True
        detail = f"status {_STATUS.get(status, status)}" if status is not None else ""
        if self.log:
            detail += (": " if detail else "") + self.log[-1]
        raise CosimError(self.name, what, time, detail)

    def _logger2(self, env, instance, status, category, message):
        self.log.append((message or b"").decode("utf-8", "replace"))

    def _logger3(self, env, status, category, message):
        self.log.append((message or b"").decode("utf-8", "replace"))

    def _instantiate(self):
        md = self.model_description
        self._unzip_dir = _EXTRACTIONS.acquire(self.path)
        cs = self.fmi_type == "CoSimulation"
        interface = md.coSimulation if cs else md.modelExchange
        common = dict(guid=md.guid, unzipDirectory=self._unzip_dir,
                      modelIdentifier=interface.modelIdentifier, instanceName=self.name)
        if self.fmi_major == 2:
            self._fmu = (fmi2.FMU2Slave if cs else fmi2.FMU2Model)(**common)
            self._callbacks = fmi2.fmi2CallbackFunctions()
            self._callbacks.logger = fmi2.fmi2CallbackLoggerTYPE(self._logger2)
            self._callbacks.allocateMemory = fmi2.fmi2CallbackAllocateMemoryTYPE(calloc)
            self._callbacks.freeMemory = fmi2.fmi2CallbackFreeMemoryTYPE(free)
            self._fmu.instantiate(callbacks=self._callbacks, loggingOn=False)
            functions = self._fmu._functions
            self._set = functions["fmi2SetReal"]
            self._get = functions["fmi2GetReal"]
            self._do_step = functions.get("fmi2DoStep")
            self._set_name, self._get_name, self._step_name = "fmi2SetReal", "fmi2GetReal", "fmi2DoStep"
        else:
            if cs:
                self._fmu = fmi3.FMU3Slave(**common)
                self._fmu.instantiate(logMessage=self._logger3)
            else:
                self._fmu = fmi3.FMU3Model(**common)
                self._fmu.instantiate(logMessage=self._logger3)
            functions = self._fmu._functions
            self._set = functions["fmi3SetFloat64"]
            self._get = functions["fmi3GetFloat64"]
            self._do_step = functions.get("fmi3DoStep")
            self._set_name, self._get_name, self._step_name = "fmi3SetFloat64", "fmi3GetFloat64", "fmi3DoStep"
            self._event = ctypes.c_bool()
            self._terminate = ctypes.c_bool()
            self._early = ctypes.c_bool()
            self._last = ctypes.c_double()
            self._step_refs = (ctypes.byref(self._event), ctypes.byref(self._terminate),
                               ctypes.byref(self._early), ctypes.byref(self._last))
        self._component = self._fmu.component
        nu, ny = len(self.inputs), len(self.outputs)
        self._set_args = (self._component, self._vr_in, nu, self._u_c) + ((nu,) if self.fmi_major == 3 else ())
        self._get_args = (self._component, self._vr_out, ny, self._y_c) + ((ny,) if self.fmi_major == 3 else ())

    def _apply_start_values(self):
        by_type = {}
        for key, value in self.start_values.items():
            variable = self.variables[key]
            kind = "Real" if variable.type in _REAL_TYPES else variable.type
            kind = "Integer" if kind in ("Enumeration", "Int32") else kind
            by_type.setdefault(kind, ([], []))
            by_type[kind][0].append(variable.valueReference)
            by_type[kind][1].append(value)
        setters = {2: {"Real": "setReal", "Integer": "setInteger", "Boolean": "setBoolean", "String": "setString"},
                   3: {"Real": "setFloat64", "Integer": "setInt32", "Boolean": "setBoolean", "String": "setString"}}
        for kind, (vrs, values) in by_type.items():
            getattr(self._fmu, setters[self.fmi_major][kind])(vrs, values)

    def initialize(self, start_time, stop_time):
        for i, name in enumerate(self.inputs):
            if name in self.start_values:
                self.u[i] = self.start_values[name]
        what = "instantiate"
        try:
            self._instantiate()
            what = "setting start values"
            if self.fmi_major == 2:
                self._fmu.setupExperiment(startTime=start_time, stopTime=stop_time)
                self._apply_start_values()
                what = "fmi2EnterInitializationMode"
                self._fmu.enterInitializationMode()
                what = "fmi2ExitInitializationMode"
                self._fmu.exitInitializationMode()
            else:
                self._apply_start_values()
                what = "fmi3EnterInitializationMode"
                self._fmu.enterInitializationMode(startTime=start_time, stopTime=stop_time)
                what = "fmi3ExitInitializationMode"
                self._fmu.exitInitializationMode()
            if self.fmi_type == "ModelExchange":
                what = "event iteration after initialization"
                self._start_model_exchange(start_time)
        except CosimError:
            raise
        except Exception as error:
            self._fail(f"{what} ({error})", start_time)

    def _start_model_exchange(self, start_time):
        from fmpy.sundials import CVodeSolver

        md = self.model_description
        fmu = self._fmu
        self._event_iteration()
        nx, nz = md.numberOfContinuousStates, md.numberOfEventIndicators
        get_dx = fmu.getDerivatives if self.fmi_major == 2 else fmu.getContinuousStateDerivatives
        self._solver = CVodeSolver(
            nx=nx, nz=nz, get_x=fmu.getContinuousStates, set_x=fmu.setContinuousStates,
            get_dx=get_dx, get_z=fmu.getEventIndicators,
            get_nominals=fmu.getNominalsOfContinuousStates, set_time=fmu.setTime,
            input=_InputsHeld(), startTime=start_time, maxStep=self.max_solver_step,
            relativeTolerance=self.relative_tolerance, maxNumSteps=100000)
        self._solver_fresh = True
        self._u_last = np.full(len(self.inputs), np.nan)

    def _event_iteration(self):
        """Run the discrete-state update loop, then enter continuous-time mode."""
        fmu = self._fmu
        self._next_event = float("inf")
        update = fmu.newDiscreteStates if self.fmi_major == 2 else fmu.updateDiscreteStates
        while True:
            need, terminate, _, _, defined, next_time = update()
            if terminate:
                raise RuntimeError("the FMU requested termination")
            if not need:
                break
        if defined:
            self._next_event = next_time
        fmu.enterContinuousTimeMode()

    def native_calls(self):
        """(component, SetReal, GetReal, DoStep, input and output value-reference arrays) as
        addresses for the compiled loop, or None for a Model Exchange FMU (stepped in Python)."""
        if self._solver is not None:
            return None
        address = [ctypes.cast(f, ctypes.c_void_p).value for f in (self._set, self._get, self._do_step)]
        component = getattr(self._component, "value", self._component)  # c_void_p or int
        return (component, *address, self._vr_in, self._vr_out)

    def input_derivatives_call(self):
        """Address of fmi2SetRealInputDerivatives for the compiled loop, or None if the FMU
        cannot interpolate its inputs."""
        if not self.can_interpolate_inputs or self._solver is not None:
            return None
        return ctypes.cast(self._fmu._functions["fmi2SetRealInputDerivatives"], ctypes.c_void_p).value

    def call_failed(self, call, time, status, step_size=0.0):
        """Raise the CosimError of a failed push_inputs / step / update_outputs call (status None:
        an FMI 3 FMU asked to terminate)."""
        if call == "push_inputs":
            bad = [f"{n}={v:g}" for n, v in zip(self.inputs, self.u) if not np.isfinite(v)]
            self._fail(f"{self._set_name}({', '.join(bad or self.inputs)})", time, status)
        if call == "step":
            if status is None:
                self._fail(f"{self._step_name} (the FMU requested termination)", time)
            self._fail(f"{self._step_name}(h={step_size:g})", time, status)
        self._fail(f"{self._get_name}({', '.join(self.outputs)})", time, status)

    def push_inputs(self, time):
        if len(self.inputs):
            status = self._set(*self._set_args)
            if status > 1:
                self.call_failed("push_inputs", time, status)

    def step(self, time, step_size):
        if self._solver is not None:
            self._integrate(time, step_size)
            return
        if self.fmi_major == 2:
            status = self._do_step(self._component, time, step_size, 1)
        else:
            status = self._do_step(self._component, time, step_size, True, *self._step_refs)
            if status <= 1 and self._terminate.value:
                self.call_failed("step", time, None)
        if status > 1:
            self.call_failed("step", time, status, step_size)

    def _integrate(self, time, step_size):
        """Integrate a Model Exchange FMU over one communication step with CVode."""
        fmu, solver = self._fmu, self._solver
        end = time + step_size
        try:
            if self._solver_fresh or not np.array_equal(self.u, self._u_last):
                solver.reset(time)
                self._u_last[:] = self.u
                self._solver_fresh = False
            t = time
            while t < end - 1e-12 * max(1.0, abs(end)):
                target = min(end, self._next_event)
                state_event, _, t = solver.step(t, target)
                fmu.setTime(t)
                step_event, terminate = fmu.completedIntegratorStep()
                if terminate:
                    raise RuntimeError("the FMU requested termination")
                if state_event or step_event or t >= self._next_event:
                    fmu.enterEventMode()
                    self._event_iteration()
                    solver.reset(t)
        except Exception as error:
            self._fail(f"Model Exchange integration ({error})", time)

    def update_outputs(self, time):
        if len(self.outputs):
            status = self._get(*self._get_args)
            if status > 1:
                self.call_failed("update_outputs", time, status)

    def save_state(self):
        if self._saved is None:
            self._saved = self._fmu.getFMUstate() if self.fmi_major == 2 else self._fmu.getFMUState()
        elif self.fmi_major == 2:
            self._fmu.fmi2GetFMUstate(self._component, ctypes.byref(self._saved))
        else:
            self._fmu.fmi3GetFMUState(self._component, ctypes.byref(self._saved))
        return self._saved

    def restore_state(self, token):
        if self.fmi_major == 2:
            self._fmu.setFMUstate(token)
        else:
            self._fmu.setFMUState(token)
        self._solver_fresh = True

    def terminate(self):
        if self._fmu is not None:
            try:
                if self._saved is not None:
                    (self._fmu.freeFMUstate if self.fmi_major == 2 else self._fmu.freeFMUState)(self._saved)
                self._fmu.terminate()
            except Exception:
                if not self._failed:
                    raise
            finally:
                self._fmu.freeInstance()
                self._fmu = None
                self._solver = None
        if self._unzip_dir:
            _EXTRACTIONS.release(self._unzip_dir)
            self._unzip_dir = None
