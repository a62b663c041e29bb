"""Translate PAMArm Modelica models with pymoca's casadi backend and evaluate them.

pymoca flattens a model into a DAE residual F(t, x, x', z, u, p) = 0. To compare it
with the project's explicit CasADi components, the residual is solved for x' and the
algebraic variables z: equations that determine one unknown (after the ones already
found) are solved for it, explicitly when the unknown appears affinely; what remains
is an algebraic loop, solved by a linear solve when it is affine in its unknowns (the
arm's M(q) q'' = ...), else by Newton's method from the start values.
The result is a set of CasADi Functions (x, u, p) -> x', y, z named like the model.

Parsing the library (about 1.5 s) and flattening (up to 25 s for the three-section arm)
are the slow parts; both are memoized in the process, keyed by the names, sizes and
modification times of the library's .mo files, so an edited file is parsed again.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import casadi as ca
import numpy as np

from ..errors import InputError
from ..resources import modelica_library
from . import compat

LIBRARY_FOLDER = modelica_library()
"""The folder holding the PAMArm package (modelica/PAMArm in the repository, installed as
the package data pamarm.modelica_library)."""


_PARSED = {}
"""library key -> parsed pymoca tree (pymoca's flattening leaves the tree unchanged)."""

_TRANSLATED = {}
"""(model name, library key) -> TranslatedModel."""


def library_key(folder: Path | str = LIBRARY_FOLDER) -> tuple:
    """(folder, (path, size, mtime) of every .mo file): changes when a file changes."""
    folder = Path(folder).resolve()
    files = []
    for path in sorted(folder.rglob("*.mo")):
        status = path.stat()
        files.append((str(path.relative_to(folder)), status.st_size, status.st_mtime_ns))
    return str(folder), tuple(files)


def _parsed_library(folder: Path):
    """Every .mo file under folder parsed into one pymoca tree, memoized by library_key."""
    from pymoca import parser

    key = library_key(folder)
    if key in _PARSED:
        return _PARSED[key]
    tree = None
    for path in sorted(Path(folder).rglob("*.mo")):
        parsed = parser.parse(path.read_text(encoding="utf-8"))
        if tree is None:
            tree = parsed
        else:
            tree.extend(parsed)
    if tree is None:
        raise InputError("modelica folder", str(folder), "a folder with .mo files")
    _PARSED.clear()
    _PARSED[key] = tree
    return tree


def flat_model(model_name: str, folder: Path | str = LIBRARY_FOLDER):
    """The pymoca casadi Model (flattened DAE) of model_name, e.g. 'PAMArm.PAM.GaylordPAM'."""
    from pymoca.backends.casadi.api import generate_model

    compat.install()
    folder = Path(folder)
    tree = _parsed_library(folder)
    try:
        return generate_model(tree, model_name, {"check_balanced": False})
    except KeyError as error:
        raise InputError("model", model_name, f"a class of the library in {folder}") from error


@dataclass
class TranslatedModel:
    """A Modelica model solved into explicit CasADi Functions of (x, u, p).

    states, inputs, outputs, parameters: flat Modelica names, in the order of the
    Function arguments; parameter_values: the model's default parameter values;
    start: the start values of the states.
    """

    name: str
    states: list
    inputs: list
    outputs: list
    parameters: list
    parameter_values: np.ndarray
    start: np.ndarray
    derivatives: ca.Function
    """(x, u, p) -> x' (the state derivatives in the order of states)."""
    outputs_fn: ca.Function
    """(x, u, p) -> y (the top-level outputs in the order of outputs)."""
    variables_fn: ca.Function
    """(x, u, p) -> every algebraic variable in the order of variable_names."""
    variable_names: list
    residual: ca.Function
    """The raw pymoca residual (t, x, x', z, u, constants, p) -> F."""
    n_loop: int = 0
    """Number of unknowns left to Newton's method (algebraic loops)."""

    def simulate(self, times, x0=None, u=None, p=None, *, rtol=1e-9, atol=1e-10):
        """States at the given times, shape (len(times), len(states)): CVODES (BDF) on
        x' = derivatives(x, u, p) from x0 (default: start), u (default 0) and p (default:
        parameter_values) held constant. The ODE is expanded to SX when it can be."""
        times = np.asarray(times, dtype=float)
        x0 = self.start if x0 is None else np.asarray(x0, dtype=float)
        u = np.zeros(len(self.inputs)) if u is None else np.asarray(u, dtype=float)
        p = self.parameter_values if p is None else np.asarray(p, dtype=float)
        try:
            rhs = self.derivatives.expand()
            x = ca.SX.sym("x", len(self.states))
        except RuntimeError:
            rhs = self.derivatives
            x = ca.MX.sym("x", len(self.states))
        integrator = ca.integrator(f"{self.name.replace('.', '_')}_simulate", "cvodes",
                                   {"x": x, "ode": rhs(x, u, p)}, times[0], times[1:],
                                   {"abstol": atol, "reltol": rtol, "max_num_steps": 100000})
        states = np.array(integrator(x0=x0)["xf"]).T.reshape(len(times) - 1, len(self.states))
        return np.vstack([x0, states])

    def variable(self, name: str, x, u, p) -> float:
        """Value of one named algebraic variable or output at (x, u, p)."""
        if name not in self.variable_names:
            raise InputError("variable", name, f"a variable of {self.name}")
        values = np.array(self.variables_fn(x, u, p)).ravel()
        return float(values[self.variable_names.index(name)])


def _symbol_name(symbol) -> str:
    return symbol.name()


def _value_of(variable):
    """A float from a pymoca attribute that may be a number, an MX constant or NaN."""
    value = variable.value
    if isinstance(value, ca.MX):
        return float(value) if value.is_constant() else value
    if isinstance(value, (int, float, np.floating)):
        return float(value)
    return np.nan


def _start_of(variable) -> float:
    start = variable.start
    if isinstance(start, ca.MX):
        return float(start) if start.is_constant() else 1.0
    try:
        start = float(start)
    except (TypeError, ValueError):
        return 1.0
    return start if np.isfinite(start) and start != 0.0 else 1.0


def _explicit(equation, symbol):
    """expr with symbol == expr if equation == 0 is affine in symbol, else None."""
    if equation.n_dep() == 2 and (equation.is_op(ca.OP_SUB) or equation.is_op(ca.OP_ADD)):
        left, right = equation.dep(0), equation.dep(1)
        sign = 1.0 if equation.is_op(ca.OP_SUB) else -1.0
        if ca.is_equal(left, symbol) and not ca.depends_on(right, symbol):
            return sign * right
        if ca.is_equal(right, symbol) and not ca.depends_on(left, symbol):
            return left if sign > 0 else -left
    slope = ca.jacobian(equation, symbol)
    if ca.depends_on(slope, symbol):
        return None
    offset = ca.substitute(equation, symbol, ca.MX(0.0))
    return -offset / slope


def _parameters(model):
    """Split parameters into free ones (numeric default) and bound ones (expressions)."""
    free, free_values, bound, bound_values = [], [], [], []
    for variable in model.parameters:
        value = _value_of(variable)
        if isinstance(value, ca.MX):
            bound.append(variable.symbol)
            bound_values.append(value)
        else:
            free.append(variable)
            free_values.append(value)
    constants = [c.symbol for c in model.constants]
    constant_values = [ca.MX(_value_of(c)) for c in model.constants]
    symbols, values = bound + constants, bound_values + constant_values
    for _ in range(len(symbols) + 1):
        if not symbols or not ca.depends_on(ca.veccat(*values), ca.veccat(*symbols)):
            break
        values = ca.substitute(values, symbols, values)
    return free, np.array(free_values, dtype=float), symbols, values


def translate(model_name: str, folder: Path | str = LIBRARY_FOLDER) -> TranslatedModel:
    """Translate model_name with pymoca and solve its DAE into explicit Functions.

    Memoized per process while the library files are unchanged (library_key); the
    returned TranslatedModel is shared, treat it as read-only. Raises InputError for an
    unknown model or a structurally singular system.
    """
    key = (model_name, library_key(folder))
    if key not in _TRANSLATED:
        _TRANSLATED[key] = _translate(model_name, folder)
    return _TRANSLATED[key]


def _translate(model_name: str, folder: Path | str) -> TranslatedModel:
    """translate() without the memo."""
    model = flat_model(model_name, folder)
    states = [v.symbol for v in model.states]
    derivatives = [v.symbol for v in model.der_states]
    algebraic = [v.symbol for v in model.alg_states]
    inputs = [v.symbol for v in model.inputs]
    free, free_values, bound, bound_values = _parameters(model)
    equations = [ca.MX(e) for e in model.equations]
    if bound:
        equations = ca.substitute(equations, bound, bound_values)

    unknowns = {_symbol_name(s): s for s in derivatives + algebraic}
    occurs = [{_symbol_name(s) for s in ca.symvar(e)} & unknowns.keys() for e in equations]
    solved, source, order, remaining = {}, {}, [], list(range(len(equations)))
    progress = True
    while progress:
        progress = False
        for index in list(remaining):
            open_names = occurs[index] - solved.keys()
            if not open_names:
                raise InputError(model_name, f"equation {index}",
                                 "a balanced model (this equation determines nothing new)")
            if len(open_names) != 1:
                continue
            (name,) = open_names
            expression = _explicit(equations[index], unknowns[name])
            if expression is None:
                continue
            solved[name] = expression
            source[name] = occurs[index] - {name}
            order.append(name)
            remaining.remove(index)
            progress = True

    loop_names = [n for n in unknowns if n not in solved]
    if len(loop_names) != len(remaining):
        raise InputError(model_name, f"{len(unknowns)} unknowns",
                         f"as many equations (found {len(equations)})")
    known = ca.vertcat(*states, *inputs, *[v.symbol for v in free])
    loop = ca.vertcat(*[unknowns[n] for n in loop_names])
    symbols = [unknowns[n] for n in order]
    value_of = {}
    for name in order:
        deps = sorted(source[name])
        value_of[name] = (ca.substitute([solved[name]], [unknowns[d] for d in deps],
                                        [value_of[d] for d in deps])[0]
                          if deps else solved[name])
    values = [value_of[n] for n in order]
    if loop_names:
        residual = ca.substitute([ca.veccat(*[equations[i] for i in remaining])],
                                 symbols, values)[0]
        slope = ca.jacobian(residual, loop)
        if not ca.depends_on(slope, loop):
            offset = ca.substitute(residual, loop, ca.DM.zeros(loop.shape))
            # symbolic QR keeps the Functions expandable to SX (fast simulation)
            loop_value = -ca.solve(slope, offset, "symbolicqr")
        else:
            solver = ca.rootfinder(f"{model_name.replace('.', '_')}_loop", "newton",
                                   {"x": loop, "p": known, "g": residual},
                                   {"abstol": 1e-12, "max_iter": 50, "error_on_fail": True})
            guess = ca.DM([_start_of(v) for v in model.alg_states + model.der_states
                           if _symbol_name(v.symbol) in loop_names])
            loop_value = solver(guess, known)
        symbols, values = symbols + [loop], values + [loop_value]
    value_of = dict(zip(order, values))
    if loop_names:
        for k, name in enumerate(loop_names):
            value_of[name] = values[-1][k]

    x, u = ca.vertcat(*states), ca.vertcat(*inputs)
    p = ca.vertcat(*[v.symbol for v in free])
    arguments = [x, u, p]
    safe = model_name.replace(".", "_")
    state_names = [_symbol_name(s) for s in states]
    derivative_exprs = [value_of[_symbol_name(d)] for d in derivatives]
    output_names = list(model.outputs)
    output_exprs = []
    for name in output_names:
        if name in value_of:
            output_exprs.append(value_of[name])
        elif name in state_names:
            output_exprs.append(states[state_names.index(name)])
        else:
            output_exprs.append(inputs[[_symbol_name(s) for s in inputs].index(name)])
    algebraic_names = [_symbol_name(s) for s in algebraic]
    time_free = [ca.substitute(e, model.time, ca.MX(0.0)) for e in
                 (derivative_exprs or [ca.MX(0, 1)])]
    return TranslatedModel(
        name=model_name,
        states=state_names,
        inputs=[_symbol_name(s) for s in inputs],
        outputs=output_names,
        parameters=[_symbol_name(v.symbol) for v in free],
        parameter_values=free_values,
        start=_start_values(model.states, bound, bound_values, free, free_values),
        derivatives=ca.Function(f"{safe}_derivatives", arguments, [ca.vertcat(*time_free)],
                                ["x", "u", "p"], ["xdot"]),
        outputs_fn=ca.Function(f"{safe}_outputs", arguments,
                               [ca.vertcat(*output_exprs)], ["x", "u", "p"], ["y"]),
        variables_fn=ca.Function(f"{safe}_variables", arguments,
                                 [ca.vertcat(*[value_of[n] for n in algebraic_names])],
                                 ["x", "u", "p"], ["z"]),
        variable_names=algebraic_names,
        residual=model.dae_residual_function,
        n_loop=len(loop_names),
    )


def _start_values(states, bound, bound_values, free, free_values) -> np.ndarray:
    """Start values of the states, evaluating start expressions at the default parameters."""
    starts = []
    for variable in states:
        start = variable.start
        starts.append(ca.MX(start) if isinstance(start, ca.MX) else ca.MX(float(start)))
    if not starts:
        return np.zeros(0)
    expression = ca.vertcat(*starts)
    if bound:
        expression = ca.substitute([expression], bound, bound_values)[0]
    free_symbols = [v.symbol for v in free]
    evaluate = ca.Function("start", [ca.vertcat(*free_symbols)], [expression])
    return np.array(evaluate(free_values)).ravel()
