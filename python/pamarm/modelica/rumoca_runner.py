"""Compile and simulate PAMArm models with rumoca, the second Modelica compiler.

rumoca (a PyPI wheel, the `test` extra) compiles a model of the library into its own
solve program and integrates it with its own solvers; nothing of pymoca or CasADi is
involved, so agreement with the project's references checks the Modelica source itself.

    from pamarm.modelica import rumoca_runner
    run = rumoca_runner.simulate("PAMArm.Examples.PAMIsometric")   # over its experiment
    run["chamber.pressure"]                                       # trajectory on run.times
    valve = rumoca_runner.simulate("PAMArm.Components.ProportionalValve", 0.5,
                                   bindings={"u": "1", "p_supply": "7e5", "p_chamber": "2e5"})

rumoca 0.10.2 reads no experiment annotation (its simulate() runs to t = 1 by default):
experiment() reads StartTime and StopTime from the class's own file. Compilation (1 s for
a one-section model, about 20 s for the three-section arm) is memoized per process, keyed
by translate.library_key, as pymoca's translation is.
"""

from __future__ import annotations

import hashlib
import re
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from ..errors import InputError
from .translate import LIBRARY_FOLDER, library_key

RTOL = 1e-10
"""Relative tolerance of rumoca's integrator in simulate (its default is looser)."""

ATOL = 1e-12
"""Absolute tolerance of rumoca's integrator in simulate."""

SOLVER = "rk-like"
"""rumoca's solver in simulate: its adaptive explicit one ("rk-like") is more accurate at
the same tolerance and faster than its BDF on the library's models (measured, rtol 1e-10,
against CVODES at 1e-12: SectionBending 7e-9 of the range with rk-like, 3e-8 with bdf;
ThreeSectionArmThroughValves 2e-8 in 44 s against 3e-7 in 153 s)."""

_SESSIONS = {}
"""library key -> rumoca.Session: a session parses the library once (about 2 s), later
loads of classes from it take 0.1-0.2 s."""

_COMPILED = {}
"""(model name, library key, source text or None) -> rumoca.Model."""

_EXPERIMENT = re.compile(r"\bexperiment\s*\(([^)]*)\)")
_SETTING = re.compile(r"(\w+)\s*=\s*([-+0-9.eE]+)")
_MODEL_NAME = re.compile(r"^model (\w+)")


def class_file(model_name: str, folder: Path | str = LIBRARY_FOLDER) -> Path:
    """The .mo file of a class of the library: PAMArm.Examples.PAMIsometric ->
    <folder>/PAMArm/Examples/PAMIsometric.mo (one class per file, as the library is)."""
    path = Path(folder).joinpath(*model_name.split(".")).with_suffix(".mo")
    if not path.is_file():
        raise InputError("model", model_name, f"a class of the library in {folder}")
    return path


def experiment(model_name: str, folder: Path | str = LIBRARY_FOLDER):
    """(StartTime, StopTime) of the class's experiment annotation, None without one."""
    match = _EXPERIMENT.search(class_file(model_name, folder).read_text(encoding="utf-8"))
    if match is None:
        return None
    settings = {key: float(value) for key, value in _SETTING.findall(match.group(1))}
    if "StopTime" not in settings:
        return None
    return settings.get("StartTime", 0.0), settings["StopTime"]


INSTANCE = "component"
"""Instance name of the class in the experiment model of experiment_source."""


def experiment_source(model_name: str, bindings: dict, stop_time: float,
                      start_time: float = 0.0) -> str:
    """Modelica text of an experiment for a class with top-level inputs: the class
    instantiated as INSTANCE, each input bound by an equation to a Modelica expression of
    time (bindings: input name -> expression text), StartTime and StopTime annotated.

    rumoca 0.10.2 takes no values for top-level inputs in simulate ("time-varying inputs=
    ... not yet available", constants too), so a component gets its experiment this way.
    """
    # a session holds one definition per class name: the name carries the bindings' digest
    settings = repr((model_name, sorted(bindings.items()), start_time, stop_time))
    name = (model_name.rsplit(".", 1)[-1] + "Experiment_"
            + hashlib.sha1(settings.encode()).hexdigest()[:12])
    lines = [f'model {name} "{model_name} with its inputs bound (pamarm rumoca_runner)"',
             f"  {model_name} {INSTANCE};", "equation"]
    lines += [f"  {INSTANCE}.{key} = {value};" for key, value in bindings.items()]
    lines += [f"  annotation(experiment(StartTime={float(start_time)!r}, "
              f"StopTime={float(stop_time)!r}));", f"end {name};"]
    return "\n".join(lines) + "\n"


def compile_model(model_name: str, folder: Path | str = LIBRARY_FOLDER, source: str | None = None):
    """The rumoca.Model of a class of the library, or of the model named model_name in
    source (a Modelica text using the library, e.g. experiment_source's); memoized per
    process by library_key and source."""
    import rumoca

    folder = Path(folder).resolve()
    key = (model_name, library_key(folder), source)
    if key not in _COMPILED:
        if key[1] not in _SESSIONS:
            _SESSIONS.clear()
            _SESSIONS[key[1]] = rumoca.Session(roots=[str(folder)])
        session = _SESSIONS[key[1]]
        if source is None:
            class_file(model_name, folder)
            model = session.load(str(folder / "PAMArm" / "package.mo"), model=model_name)
        else:
            model = session.loads(source, model=model_name, filename=f"{model_name}.mo")
        if len(_COMPILED) >= 16:  # the three-section models hold about 100 MB each
            _COMPILED.clear()
        _COMPILED[key] = model
    return _COMPILED[key]


@dataclass
class RumocaRun:
    """A rumoca simulation: every variable of the model on the output grid."""

    model: str
    times: np.ndarray
    values: dict
    """Flat variable name -> trajectory (numpy array on times)."""
    states: list
    """The model's state names, in rumoca's order."""
    seconds: float
    """Wall time of rumoca's integration."""

    def __getitem__(self, name: str) -> np.ndarray:
        if name not in self.values:
            raise InputError("variable", name, f"a variable of {self.model}")
        return self.values[name]

    def __contains__(self, name) -> bool:
        return name in self.values

    def table(self, names) -> np.ndarray:
        """Trajectories of names as columns, shape (len(times), len(names))."""
        return np.column_stack([self[name] for name in names])


def simulate(model_name: str, stop_time: float | None = None, *, start_time: float | None = None,
             dt: float | None = None, points: int = 101, rtol: float = RTOL, atol: float = ATOL,
             solver: str = SOLVER, bindings: dict | None = None, params: dict | None = None,
             start: dict | None = None, folder: Path | str = LIBRARY_FOLDER) -> RumocaRun:
    """Simulate a class of the library with rumoca over [start_time, stop_time] (default:
    its experiment annotation) on a uniform grid of step dt (default: points points).

    bindings (input name -> Modelica expression of time, e.g. {"u": "0.5*sin(20*time)"})
    give a component with top-level inputs its experiment (experiment_source); the run's
    names are then the component's own (without the INSTANCE prefix). params and start
    override parameter and start values by flat name. InputError when there is no
    experiment and no stop_time; rumoca's errors (rumoca.RumocaError) pass.
    """
    import rumoca

    interval = experiment(model_name, folder)
    if stop_time is None and interval is None:
        raise InputError("stop_time", None, f"a stop time ({model_name} has no experiment)")
    t0 = start_time if start_time is not None else (interval[0] if interval else 0.0)
    t1 = stop_time if stop_time is not None else interval[1]
    if not t1 > t0:
        raise InputError("stop_time", t1, f"a time after the start time {t0}")
    step = dt if dt is not None else (t1 - t0) / (points - 1)
    prefix = ""
    if bindings:
        source = experiment_source(model_name, bindings, t1, t0)
        prefix = INSTANCE + "."
        model = compile_model(_MODEL_NAME.match(source).group(1), folder, source)
        params = {prefix + k: v for k, v in (params or {}).items()} or None
        start = {prefix + k: v for k, v in (start or {}).items()} or None
    else:
        model = compile_model(model_name, folder)
    config = rumoca.SimConfig(solver=solver, rtol=rtol, atol=atol, dt=step)
    result = model.simulate((t0, t1), config=config, params=params, start=start)

    def own(name):
        return name[len(prefix):] if prefix and name.startswith(prefix) else name

    values = {own(name): np.asarray(result[name], dtype=float) for name in result.names}
    return RumocaRun(model_name, np.asarray(result.time, dtype=float), values,
                     [own(name) for name in model.states.names],
                     float(result.metrics.get("simulate_seconds") or 0.0))
