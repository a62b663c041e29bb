"""One definition per exported component: variables with units and CasADi Functions.

Simulation, optimization, FMU export and the Modelica equivalence tests all read the same
Component. Structural choices (preset, force model, number of sections) are factory
keywords; everything numeric that may change after the build is a parameter.
"""

from __future__ import annotations

import inspect
import math
from dataclasses import dataclass, field

import casadi as ca
import numpy as np

from ..errors import InputError


@dataclass(frozen=True)
class Variable:
    """A named scalar with SI unit, description, start value and optional bounds.

    display_unit is a unit people read (kPa, mm, deg); the FMU declares it with the
    factor and offset from DISPLAY_UNITS.
    """

    name: str
    unit: str
    description: str
    start: float
    min: float | None = None
    max: float | None = None
    display_unit: str | None = None

    def __post_init__(self):
        if not self.name or not all(c.isalnum() or c in "_[].,()" for c in self.name):
            raise InputError("Variable.name", self.name, "letters, digits and _ [ ] . , ( )")
        if not math.isfinite(float(self.start)):
            raise InputError(f"{self.name}.start", self.start, "a finite number")
        if self.display_unit is not None and self.display_unit not in DISPLAY_UNITS:
            raise InputError(f"{self.name}.display_unit", self.display_unit,
                             f"one of {sorted(DISPLAY_UNITS)}")
        if self.display_unit is not None and DISPLAY_UNITS[self.display_unit][0] != self.unit:
            raise InputError(f"{self.name}.display_unit", self.display_unit,
                             f"a display unit of {self.unit!r}")


DISPLAY_UNITS = {
    # display unit: (base unit, factor, offset) with display = factor * base + offset
    "kPa": ("Pa", 1e-3, 0.0),
    "bar": ("Pa", 1e-5, 0.0),
    "mm": ("m", 1e3, 0.0),
    "cm": ("m", 1e2, 0.0),
    "deg": ("rad", 180.0 / math.pi, 0.0),
    "g": ("kg", 1e3, 0.0),
    "mm/s": ("m/s", 1e3, 0.0),
    "deg/s": ("rad/s", 180.0 / math.pi, 0.0),
    "cm3": ("m3", 1e6, 0.0),
    "l": ("m3", 1e3, 0.0),
    "degC": ("K", 1.0, -273.15),
}
"""Display units the FMUs declare, with their base SI unit, factor and offset."""


@dataclass(frozen=True)
class Component:
    """An exported model: x' = derivatives(x, u, p), y = outputs_fn(x, u, p).

    checks lists (message, Function (x, u, p) -> scalar) whose value must be >= 0; the
    FMU refuses inputs that violate one with an error status and the message.
    A component without states has states = [] and derivatives with an empty output.
    residual (optional, mechanical models x = [q; v] with x' = [v; a]): Function
    (x, u, p, a) -> r, zero at the a of derivatives, dr/da invertible (the mass matrix);
    the FMU's implicit solver iterates on it instead of derivatives.
    """

    name: str
    description: str
    parameters: list
    inputs: list
    outputs: list
    states: list
    derivatives: ca.Function
    outputs_fn: ca.Function
    checks: list = field(default_factory=list)
    documentation: str = ""
    default_experiment: tuple = (0.0, 1.0, 1e-3)
    """(start time, stop time, communication step size) of the default scenario."""
    residual: ca.Function | None = None
    tolerance: float = 1e-6
    """Default relative tolerance of the FMU's co-simulation solver (solver_tolerance's start
    value and the DefaultExperiment tolerance)."""
    sample: float = 0.0
    """0 for a continuous model (x' = derivatives). > 0: a discrete-time model (a controller
    advanced once per communication step) sampled every `sample` seconds: `derivatives` is
    then its update x_next = f(x, u, p), the states are discrete, and the FMU is
    Co-Simulation only, taking one update per doStep of exactly that length."""
    states_are_outputs: bool = False
    """Whether the FMU declares the states as outputs too (causality output instead of local),
    so that importers let a system connect them: the arm's PAM length rates qd[k] drive the
    chambers' L_dot. Components whose states have output copies (a chamber's p) leave it off."""

    def __post_init__(self):
        names = [v.name for v in self.all_variables()]
        duplicates = sorted({n for n in names if names.count(n) > 1})
        if duplicates:
            raise InputError(f"{self.name}.variables", duplicates, "unique names")
        sizes = (len(self.states), len(self.inputs), len(self.parameters))
        for label, function, n_out in (("derivatives", self.derivatives, len(self.states)),
                                       ("outputs_fn", self.outputs_fn, len(self.outputs))):
            if function.n_in() != 3:
                raise InputError(f"{self.name}.{label}", function.name(), "a Function (x, u, p)")
            got = tuple(function.size1_in(i) * function.size2_in(i) for i in range(3))
            if got != sizes:
                raise InputError(f"{self.name}.{label}.inputs", got, f"sizes {sizes}")
            if function.numel_out(0) != n_out:
                raise InputError(f"{self.name}.{label}.output", function.numel_out(0),
                                 f"{n_out} values")
        for message, function in self.checks:
            if function.n_in() != 3 or function.numel_out(0) != 1:
                raise InputError(f"{self.name}.checks", message, "a scalar Function (x, u, p)")
        if not (math.isfinite(self.sample) and self.sample >= 0.0):
            raise InputError(f"{self.name}.sample", self.sample, "a sample time >= 0 s (0: continuous)")
        if self.sample > 0.0 and self.residual is not None:
            raise InputError(f"{self.name}.residual", self.residual.name(),
                             "no residual in a discrete-time model (sample > 0)")
        if not 0.0 < self.tolerance < 1.0:
            raise InputError(f"{self.name}.tolerance", self.tolerance, "a number in (0, 1)")
        if self.residual is not None:
            half = len(self.states) // 2
            got = tuple(self.residual.numel_in(i) for i in range(self.residual.n_in()))
            if len(self.states) % 2 or got != sizes + (half,) or self.residual.numel_out(0) != half:
                raise InputError(f"{self.name}.residual", self.residual.name(),
                                 f"a Function (x, u, p, a) of sizes {sizes + (half,)} -> {half} values")

    @property
    def n_x(self) -> int:
        return len(self.states)

    @property
    def n_u(self) -> int:
        return len(self.inputs)

    @property
    def n_y(self) -> int:
        return len(self.outputs)

    @property
    def n_p(self) -> int:
        return len(self.parameters)

    def all_variables(self):
        """States, inputs, outputs and parameters in this order."""
        return [*self.states, *self.inputs, *self.outputs, *self.parameters]

    def start_vectors(self):
        """(x0, u0, p0) as numpy arrays of the start values."""
        return tuple(np.array([v.start for v in group], dtype=float)
                     for group in (self.states, self.inputs, self.parameters))

    def check_values(self, x, u, p) -> list:
        """Messages of the checks that fail at (x, u, p); empty when all hold."""
        return [message for message, function in self.checks
                if not float(function(x, u, p)) >= 0.0]

    def simulate(self, t_grid, x0=None, u=None, p=None, rtol=1e-10, atol=1e-12):
        """CasADi reference integration (CVODES) of the states with inputs held constant.

        Returns (x, y): arrays of shape (len(t_grid), n_x) and (len(t_grid), n_y).
        """
        x0d, u0d, p0d = self.start_vectors()
        x0 = x0d if x0 is None else np.asarray(x0, dtype=float)
        u = u0d if u is None else np.asarray(u, dtype=float)
        p = p0d if p is None else np.asarray(p, dtype=float)
        t_grid = np.asarray(t_grid, dtype=float)
        if self.n_x:
            xs = ca.MX.sym("x", self.n_x)
            up = ca.MX.sym("up", self.n_u + self.n_p)
            ode = {"x": xs, "p": up, "ode": self.derivatives(xs, up[:self.n_u], up[self.n_u:])}
            integrator = ca.integrator("reference", "cvodes", ode, t_grid[0], t_grid[1:],
                                       {"abstol": atol, "reltol": rtol})
            result = integrator(x0=x0, p=np.concatenate([u, p]))
            x = np.vstack([x0, np.array(result["xf"]).T])
        else:
            x = np.zeros((len(t_grid), 0))
        y = np.array([np.array(self.outputs_fn(xi, u, p)).ravel() for xi in x])
        return x, y

    def simulate_ramps(self, t_grid, u, du, x0=None, p=None, rtol=1e-10, atol=1e-12):
        """CVODES reference with inputs linear within each interval of t_grid, as an FMI 2
        importer hands them over with fmi2SetRealInputDerivatives: u(t) = u[k] + du[k] (t -
        t_grid[k]) on [t_grid[k], t_grid[k + 1]] (u, du: one row per interval).

        Returns the states at t_grid, shape (len(t_grid), n_x).
        """
        x0d, _, p0d = self.start_vectors()
        x = x0d if x0 is None else np.asarray(x0, dtype=float)
        p = p0d if p is None else np.asarray(p, dtype=float)
        t_grid = np.asarray(t_grid, dtype=float)
        # each interval on s in [0, 1]: dx/ds = h f(x, u + du h s, p), s a state with s' = 1
        xs = ca.MX.sym("x", self.n_x + 1)
        args = ca.MX.sym("args", 2 * self.n_u + self.n_p + 1)
        u0, slope = args[:self.n_u], args[self.n_u:2 * self.n_u]
        pars, h = args[2 * self.n_u:-1], args[-1]
        rate = self.derivatives(xs[:-1], u0 + slope * h * xs[-1], pars)
        integrator = ca.integrator("ramps", "cvodes",
                                   {"x": xs, "p": args, "ode": ca.vertcat(h * rate, 1.0)},
                                   0.0, 1.0, {"abstol": atol, "reltol": rtol})
        rows = [x]
        for k in range(len(t_grid) - 1):
            h = t_grid[k + 1] - t_grid[k]
            result = integrator(x0=np.append(rows[-1], 0.0),
                                p=np.concatenate([u[k], du[k], p, [h]]))
            rows.append(np.array(result["xf"]).ravel()[:-1])
        return np.array(rows)


COMPONENT_MODULES = ["pam_actuator", "arm", "pneumatics"]
"""Modules of this package that register component factories; missing ones are skipped."""

COUNT_KEYWORDS = frozenset({"n_sections"})
"""Factory keywords that count things and must be integers. Every other number a factory
takes is a float: pamarm.fmu.build turns an int given for one (`--param pressure=653325`)
into a float, so that it names the same FMU as the float that a unit conversion gives
('653.325kPa'). Known here, without importing the factories, so a cache hit stays cheap."""

_FACTORIES: dict = {}


def register(name: str):
    """Decorator: register a factory under a component name for component_registry()."""
    def decorator(factory):
        _FACTORIES[name] = factory
        return factory
    return decorator


def component_registry() -> dict:
    """Component name -> factory(**keywords) -> Component, for every exported component."""
    import importlib
    for module in COMPONENT_MODULES:
        try:
            importlib.import_module(f"{__package__}.{module}")
        except ModuleNotFoundError as error:
            if error.name != f"{__package__}.{module}":
                raise
    return dict(_FACTORIES)


def create_component(name: str, **params) -> Component:
    """Build the named component; unknown names and unknown keywords raise InputError listing
    the known ones (factories taking **keywords check theirs themselves)."""
    registry = component_registry()
    if name not in registry:
        raise InputError("component", name, f"one of {sorted(registry)}")
    factory = registry[name]
    signature = inspect.signature(factory).parameters.values()
    if all(p.kind != p.VAR_KEYWORD for p in signature):
        known = sorted(p.name for p in signature)
        for key, value in params.items():
            if key not in known:
                raise InputError(key, value, f"a build keyword of {name}: one of {known}"
                                 if known else f"no value: {name} takes no build keywords")
    return factory(**params)
