"""C code of a component: CasADi-generated functions plus the ModelInfo table of model.h.

Generated per component: pamarm_ode (x, u, p) -> x', pamarm_out -> y, pamarm_chk -> checks,
pamarm_fwd (x, u, p, dx, du) -> (dx', dy), the forward derivative that serves the FMI
directional derivatives, and pamarm_jac (x, u, p) -> dx'/dx (dense, column-major), the
co-simulation solver's Jacobian in one call (about 4x cheaper than nx forward sweeps);
for mechanical components with a residual also pamarm_res and pamarm_rjac (its Jacobian).
Everything else is the shared C layer.
"""

from __future__ import annotations

import math
import tempfile
from pathlib import Path

import casadi as ca

from ..components.base import Component

UNIT_SCALES = {"1": 1.0, "m": 1e-2, "m/s": 1e-1, "Pa": 1e5, "kg": 1e-2, "m3": 1e-6, "K": 300.0,
               "rad": 1.0, "rad/s": 1.0, "N": 10.0, "kg/s": 1e-4}
"""Nominal magnitudes of states with a zero start value, by unit (absolute tolerance scale)."""


CODE_FILES = {"model_code.c": ["pamarm_ode", "pamarm_out", "pamarm_chk", "pamarm_fwd",
                               "pamarm_res"],
              "model_jac.c": ["pamarm_jac", "pamarm_rjac"]}
"""Generated C files and their functions (pamarm_res, pamarm_rjac only for components with
a residual): the Jacobians apart, so that their size does not push the derivative code to
-O1 (pamarm.fmu.build.BIG_SOURCE)."""

OPTIONAL_FUNCTIONS = ("pamarm_res", "pamarm_rjac")
"""ModelInfo entries that are NULL when the component has no residual."""


def _symbols(component: Component):
    """(SX or MX, x, u, p): SX symbols where the component's Functions take them (MX
    otherwise, for Functions with MX-only operations)."""
    def symbols(symbol):
        return (symbol, *(symbol.sym(n, k) for n, k in (("x", component.n_x),
                                                         ("u", component.n_u),
                                                         ("p", component.n_p))))
    symbol, x, u, p = symbols(ca.SX)
    try:
        component.derivatives(x, u, p)
        component.outputs_fn(x, u, p)
    except RuntimeError:
        return symbols(ca.MX)
    return symbol, x, u, p


def model_functions(component: Component) -> dict:
    """The generated Functions of a component, by their C name: five, and with a residual
    r(x, u, p, a) (mechanical models) also pamarm_res -> r and pamarm_rjac -> [dr/dx dr/da]
    (m x (nx + m), dense, column-major) for the implicit solver."""
    symbol, x, u, p = _symbols(component)
    dx, du = symbol.sym("dx", component.n_x), symbol.sym("du", component.n_u)
    xdot = ca.vec(component.derivatives(x, u, p))
    y = ca.vec(component.outputs_fn(x, u, p))
    checks = ca.vertcat(*[ca.vec(f(x, u, p)) for _, f in component.checks]) \
        if component.checks else symbol(0, 1)
    unknowns = ca.vertcat(xdot, y)
    sensitivity = ca.jtimes(unknowns, ca.vertcat(x, u), ca.vertcat(dx, du))
    # common subexpressions merged: the arm's outputs take 1317 operations instead of 1955,
    # its Jacobian 86491 instead of 93643
    options = {"cse": True} if symbol is ca.SX else {}
    functions = {
        "pamarm_ode": ca.Function("pamarm_ode", [x, u, p], [ca.densify(xdot)], options),
        "pamarm_out": ca.Function("pamarm_out", [x, u, p], [ca.densify(y)], options),
        "pamarm_chk": ca.Function("pamarm_chk", [x, u, p], [ca.densify(checks)], options),
        "pamarm_fwd": ca.Function("pamarm_fwd", [x, u, p, dx, du],
                                  [ca.densify(sensitivity[:component.n_x]),
                                   ca.densify(sensitivity[component.n_x:])], options),
        "pamarm_jac": ca.Function("pamarm_jac", [x, u, p], [ca.densify(ca.jacobian(xdot, x))],
                                  options),
    }
    if component.residual is not None:
        a = symbol.sym("a", component.n_x // 2)
        r = ca.vec(component.residual(x, u, p, a))
        functions["pamarm_res"] = ca.Function("pamarm_res", [x, u, p, a], [ca.densify(r)], options)
        functions["pamarm_rjac"] = ca.Function(
            "pamarm_rjac", [x, u, p, a], [ca.densify(ca.jacobian(r, ca.vertcat(x, a)))], options)
    return functions


def dependencies(component: Component):
    """Structural dependencies of [x'; y] on [x; u] as a list of index lists per unknown."""
    functions = model_functions(component)
    fwd = functions["pamarm_fwd"]
    x, u, p = (ca.MX.sym(n, fwd.size1_in(i)) for i, n in enumerate("xup"))
    unknowns = ca.vertcat(functions["pamarm_ode"](x, u, p), functions["pamarm_out"](x, u, p))
    sparsity = ca.jacobian_sparsity(unknowns, ca.vertcat(x, u))
    rows, cols = sparsity.get_triplet()
    result = [[] for _ in range(sparsity.size1())]
    for r, c in zip(rows, cols):
        result[r].append(c)
    return [sorted(r) for r in result]


def _c_double(value) -> str:
    if value is None or value == math.inf:
        return "HUGE_VAL"
    if value == -math.inf:
        return "-HUGE_VAL"
    return repr(float(value))


def drives_states(component: Component) -> list[bool]:
    """For each input, whether x' depends on it structurally (the solver ignores changes of the
    others, such as a valve's port pressures, which reach only its flows)."""
    _, x, u, p = _symbols(component)
    dependence = ca.jacobian_sparsity(ca.vec(component.derivatives(x, u, p)), u)
    columns = dependence.get_col()
    return [i in columns for i in range(component.n_u)]


def affine_in_states(component: Component) -> bool:
    """Whether x' = A(u, p) x + b(u, p): dx'/dx does not depend on x (structurally). The
    solver then steps exactly while the inputs are held (the pneumatic capacities and valves)."""
    _, x, u, p = _symbols(component)
    xdot = ca.vec(component.derivatives(x, u, p))
    return component.n_x > 0 and not ca.depends_on(ca.jacobian(xdot, x), x)


def _c_array(name: str, values, kind="double") -> str:
    body = ", ".join(values) if values else ("NULL" if "char" in kind else "0")
    return f"static const {kind} {name}[] = {{{body}}};\n"


def _c_string(text: str) -> str:
    escaped = text.replace("\\", "\\\\").replace('"', '\\"').replace("%", " percent")
    return f'"{escaped}"'


def nominal(variable) -> float:
    """Nominal magnitude: |start| where it is not zero, else the unit's scale."""
    if variable.start != 0.0:
        return abs(float(variable.start))
    return UNIT_SCALES.get(variable.unit, 1.0)


def _message_unit(unit: str) -> str:
    """A unit as the FMU's error messages print it after a value: "" for dimensionless."""
    return "" if unit == "1" else unit


def write_model_sources(component: Component, token: str, directory) -> dict:
    """Write the CODE_FILES (CasADi) and model_data.c (ModelInfo) into directory; the default
    solver_tolerance is the component's (the modelDescription's start value is the same).

    Returns {"files": [...], "instructions": n} with the total instruction count of the
    generated functions (a measure of the code size).
    """
    directory = Path(directory)
    functions = model_functions(component)
    for file, names in CODE_FILES.items():
        with tempfile.TemporaryDirectory() as scratch:
            generator = ca.CodeGenerator(file, {"casadi_int": "int", "with_header": False,
                                                "with_export": False})
            for name in names:
                if name in functions:
                    generator.add(functions[name])
            code = Path(generator.generate(scratch + "/")).read_text()
        (directory / file).write_text(code)
    sizes = [max(getattr(f, m)() for f in functions.values())
             for m in ("sz_arg", "sz_res", "sz_iw", "sz_w")]
    data = ['/* Generated by pamarm.fmu.codegen: the model table of model.h. */\n',
            '#include <math.h>\n#include "model.h"\n\n']
    for name in functions:
        data.append(f"int {name}(const double **arg, double **res, int *iw, double *w, int mem);\n")
    data.append("\n")
    data.append(_c_array("x_start", [_c_double(v.start) for v in component.states]))
    data.append(_c_array("u_start", [_c_double(v.start) for v in component.inputs]))
    data.append(_c_array("p_start", [_c_double(v.start) for v in component.parameters]))
    data.append(_c_array("x_nominal", [_c_double(nominal(v)) for v in component.states]))
    data.append(_c_array("u_drives_x", [str(int(d)) for d in drives_states(component)], "int"))
    data.append(_c_array("u_min", [_c_double(-math.inf if v.min is None else v.min)
                                   for v in component.inputs]))
    data.append(_c_array("u_max", [_c_double(v.max) for v in component.inputs]))
    data.append(_c_array("p_min", [_c_double(-math.inf if v.min is None else v.min)
                                   for v in component.parameters]))
    data.append(_c_array("p_max", [_c_double(v.max) for v in component.parameters]))
    for label, group in (("x", component.states), ("u", component.inputs),
                         ("y", component.outputs), ("p", component.parameters)):
        data.append(_c_array(f"{label}_names", [_c_string(v.name) for v in group],
                             "char *const"))
    for label, group in (("u", component.inputs), ("p", component.parameters)):
        data.append(_c_array(f"{label}_units", [_c_string(_message_unit(v.unit)) for v in group],
                             "char *const"))
    data.append(_c_array("check_messages", [_c_string(m) for m, _ in component.checks],
                         "char *const"))
    data.append(f"""
const ModelInfo pamarm_model_info = {{
    {_c_string(component.name)}, {_c_string(token)},
    {component.n_x}, {component.n_u}, {component.n_y}, {component.n_p}, {len(component.checks)},
    x_start, u_start, p_start, x_nominal, u_drives_x, {int(affine_in_states(component))}, u_min, u_max, p_min, p_max,
    x_names, u_names, y_names, p_names, u_units, p_units, check_messages,
    {_c_double(component.tolerance)},
    pamarm_ode, pamarm_out, pamarm_fwd, pamarm_chk, pamarm_jac,
    {", ".join(n if n in functions else "NULL" for n in OPTIONAL_FUNCTIONS)},
    {sizes[0]}, {sizes[1]}, {sizes[2]}, {sizes[3]},
    {_c_double(component.sample)}
}};
""")
    (directory / "model_data.c").write_text("".join(data))
    return {"files": [*CODE_FILES, "model_data.c"],
            "instructions": sum(f.n_instructions() for f in functions.values())}
