"""Microseconds per doStep of the PAM and the three-section arm FMUs.

Three ways to run the same model: the FMU through fmpy's raw ctypes calls, the C floor
(the FMU's doStep called from a C loop, and the generated model function alone), and the
model as a CasADi Function called from Python. Prints a table, the real-time factor of
the arm's default scenario (2 s of simulated time, communication step 10 ms) and of a run
with 1 ms communication steps and pressures changing every step at solver_tolerance 1e-3 to
1e-7, the C doStep of the pneumatic FMUs at 1 ms with inputs held and changing, and with the
changing inputs handed over with input derivatives (fmi2SetRealInputDerivatives, du the
backward difference) against without: time and error against CVODES (docs/fmu.md).
Run: .venv/bin/python benchmarks/bench_fmu.py
"""

import json
import subprocess
import tempfile
import time
import zipfile
from pathlib import Path

import casadi as ca
import numpy as np
from fmpy import read_model_description

from pamarm.components import create_component
from pamarm.fmu import build_fmu
from pamarm.fmu.build import BIG_SOURCE, VECTORIZE
from pamarm.fmu.check import OpenFmu
from pamarm.fmu.codegen import UNIT_SCALES

C_LOOP = r"""
#include <stdio.h>
#include <stdlib.h>
#include <math.h>
#include <time.h>
#include "model.h"
#include "fmi2Functions.h"
static void logger(fmi2ComponentEnvironment e, fmi2String n, fmi2Status s, fmi2String c,
                   fmi2String m, ...) { (void)e; (void)n; (void)s; (void)c; fprintf(stderr, "%s\n", m); }
static double now(void) { struct timespec t; clock_gettime(CLOCK_MONOTONIC, &t); return t.tv_sec + 1e-9 * t.tv_nsec; }
int main(int argc, char **argv)
{
    double h = atof(argv[1]), stop = atof(argv[2]);
    int repeats = atoi(argv[3]), varying = atoi(argv[4]), derivatives = atoi(argv[5]);
    const ModelInfo *info = &pamarm_model_info;
    fmi2CallbackFunctions callbacks = {logger, calloc, free, NULL, NULL};
    double best = 1e300;
    for (int r = 0; r < repeats; r++) {
        fmi2Component c = fmi2Instantiate("b", fmi2CoSimulation, pamarm_model_info.token, "",
                                          &callbacks, fmi2False, fmi2False);
        if (argc > 6) {   /* solver_tolerance, the last value reference */
            fmi2ValueReference vr = VR_TOL(info);
            double tolerance = atof(argv[6]);
            fmi2SetReal(c, &vr, 1, &tolerance);
        }
        fmi2SetupExperiment(c, fmi2False, 0.0, 0.0, fmi2False, 0.0);
        fmi2EnterInitializationMode(c);
        fmi2ExitInitializationMode(c);
        int n = (int)(stop / h + 0.5);
        double previous[512];
        const fmi2Integer first_order[512] = {[0 ... 511] = 1};
        double t0 = now();
        for (int k = 0; k < n; k++) {
            /* changing inputs at 0.5 Hz: varying 1 swings every input but the last (the arm's
             * payload) by 1 bar, varying 2 every input by 5 percent of its start value */
            for (int j = 0; varying && j < info->nu - (varying == 1); j++) {
                fmi2ValueReference vr = VR_U(info) + (unsigned)j;
                double swing = sin(3.141592653589793 * k * h + j);
                double v = varying == 1 ? info->u_start[j] + 1e5 * swing
                         : info->u_start[j] * (1.0 + 0.05 * swing) + (info->u_start[j] == 0.0) * 0.05 * swing;
                fmi2SetReal(c, &vr, 1, &v);
                /* derivatives 1: du as the master sets it, the backward difference */
                double slope = k ? (v - previous[j]) / h : 0.0;
                previous[j] = v;
                if (derivatives) fmi2SetRealInputDerivatives(c, &vr, 1, first_order, &slope);
            }
            if (fmi2DoStep(c, k * h, h, fmi2True) != fmi2OK) return 1;
        }
        double elapsed = (now() - t0) / n;
        if (elapsed < best) best = elapsed;
        fmi2FreeInstance(c);
    }
    /* the generated model alone: one derivative (or output) evaluation */
    double *w = calloc((size_t)info->sz_w + 1, sizeof(double));
    int *iw = calloc((size_t)info->sz_iw + 1, sizeof(int));
    const double *arg[8] = {info->x_start, info->u_start, info->p_start};
    double out[512];
    double *res[8] = {out};
    ModelFunction f = info->nx ? info->ode : info->out;
    int m = 20000;
    double t0 = now();
    for (int k = 0; k < m; k++) f(arg, res, iw, w, 0);
    double eval = (now() - t0) / m;
    printf("{\"do_step\": %.6g, \"model_eval\": %.6g}\n", best * 1e6, eval * 1e6);
    free(w); free(iw);
    return 0;
}
"""


SCRATCH = Path(tempfile.mkdtemp(prefix="bench_fmu_"))
_LOOPS: dict = {}


def c_loop(path: Path) -> Path:
    """The C loop linked with the FMU's sources, compiled as the FMU build does (-O1 for
    generated files above BIG_SOURCE, VECTORIZE for the hand-written layer); compiled once
    per FMU."""
    if path not in _LOOPS:
        folder = SCRATCH / f"loop{len(_LOOPS)}"
        with zipfile.ZipFile(path) as archive:
            archive.extractall(folder)
        sources = folder / "sources"
        (folder / "loop.c").write_text(C_LOOP)
        objects = []
        for source in [folder / "loop.c", *sorted(sources.glob("*.c"))]:
            level = "-O1" if source.stat().st_size > BIG_SOURCE else "-O2"
            layer = [] if source.name.startswith("model_") else VECTORIZE   # not generated
            objects.append(source.with_suffix(".o"))
            subprocess.run(["gcc", level, *layer, "-std=gnu11", "-I", str(sources), "-c",
                            str(source), "-o", str(objects[-1])], check=True)
        _LOOPS[path] = folder / "loop"
        subprocess.run(["gcc", *map(str, objects), "-o", str(_LOOPS[path]), "-lm"], check=True)
    return _LOOPS[path]


def c_floor(path: Path, step: float, stop: float, varying: int = 0,
            tolerance: float | None = None, derivatives: bool = False) -> dict:
    """Microseconds per doStep from C (inputs held, or changing every step: varying 1 the
    arm's pressures by 1 bar, varying 2 every input by 5 %, both as 0.5 Hz sines; with
    derivatives their backward differences set by fmi2SetRealInputDerivatives) and per
    generated-model evaluation; tolerance sets solver_tolerance (default: the FMU's)."""
    extra = [] if tolerance is None else [repr(tolerance)]
    output = subprocess.run([str(c_loop(path)), str(step), str(stop), "3", str(int(varying)),
                             str(int(derivatives)), *extra],
                            check=True, capture_output=True, text=True).stdout
    return json.loads(output)


def fmpy_raw(path: Path, step: float, stop: float, repeats: int = 3,
             tolerance: float | None = None) -> float:
    """Microseconds per doStep through fmpy's ctypes function fmi2DoStep."""
    best = float("inf")
    for _ in range(repeats):
        instance = OpenFmu(path)
        instance.initialize(start_values={"solver_tolerance": tolerance} if tolerance else None)
        do_step, component = instance.fmu.fmi2DoStep, instance.fmu.component
        n = int(round(stop / step))
        started = time.perf_counter()
        for k in range(n):
            do_step(component, k * step, step, 1)
        best = min(best, (time.perf_counter() - started) / n)
        instance.free()
    return best * 1e6


def sine_inputs(component, step: float, stop: float, varying: int):
    """The C loop's changing inputs at the communication points (varying 1 or 2, see
    c_floor) and their backward differences, the du a master sets."""
    _, u0, _ = component.start_vectors()
    k = np.arange(int(round(stop / step)))[:, None]
    swing = np.sin(np.pi * k * step + np.arange(component.n_u))
    if varying == 1:
        u = np.where(np.arange(component.n_u) < component.n_u - 1, u0 + 1e5 * swing, u0)
    else:
        u = u0 * (1.0 + 0.05 * swing) + (u0 == 0.0) * 0.05 * swing
    return u, np.vstack([np.zeros(component.n_u), np.diff(u, axis=0) / step])


def ramp_references(component, u, du, step: float) -> dict:
    """CVODES (rtol 1e-11) with the inputs held over each step and with the ramps."""
    t = np.arange(len(u) + 1) * step
    return {derivatives: component.simulate_ramps(t, u, du if derivatives else 0.0 * du,
                                                  rtol=1e-11, atol=1e-13)
            for derivatives in (False, True)}


def ramp_error(path: Path, component, u, du, step: float, tolerance: float,
               derivatives: bool, reference: np.ndarray) -> float:
    """Max over time and states of |x - x_CVODES| / max |x_CVODES| (floored at the unit's
    nominal size) for the FMU driven through fmpy by the inputs u, with their derivatives du
    set or not."""
    names = [v.name for v in component.states]
    instance = OpenFmu(path)
    instance.initialize(start_values={"solver_tolerance": tolerance})
    vrs = [instance.vr[v.name] for v in component.inputs]
    rows = [instance.get(*names)]
    for k in range(len(u)):
        instance.fmu.setReal(vrs, list(u[k]))
        if derivatives:
            instance.fmu.setRealInputDerivatives(vrs, [1] * len(vrs), list(du[k]))
        instance.fmu.doStep(k * step, step)
        rows.append(instance.get(*names))
    instance.free()
    floor = np.array([UNIT_SCALES.get(v.unit, 1.0) for v in component.states])
    scale = np.maximum(np.max(np.abs(reference), axis=0), floor)
    return float(np.max(np.abs(np.array(rows) - reference) / scale))


def casadi_python(component, step: float, stop: float) -> dict:
    """Microseconds per call of the model Function and per CVODES step from Python."""
    x0, u0, p0 = component.start_vectors()
    function = component.derivatives if component.n_x else component.outputs_fn
    calls = 2000
    started = time.perf_counter()
    for _ in range(calls):
        function(x0, u0, p0)
    result = {"function_call": (time.perf_counter() - started) / calls * 1e6}
    if component.n_x:
        x = ca.MX.sym("x", component.n_x)
        integrator = ca.integrator("step", "cvodes",
                                   {"x": x, "ode": component.derivatives(x, u0, p0)},
                                   0.0, step, {"abstol": 1e-8, "reltol": 1e-6})
        n = int(round(stop / step))
        state = x0
        started = time.perf_counter()
        for _ in range(n):
            state = integrator(x0=state)["xf"]
        result["cvodes_step"] = (time.perf_counter() - started) / n * 1e6
    return result


def main():
    rows = []
    for name, keywords, step, stop in (("pam_actuator", {"model": "gaylord"}, 1e-3, 1.0),
                                       ("arm", {}, 1e-2, 2.0)):
        path = build_fmu(name, 2, **keywords)
        component = create_component(name, **keywords)
        tolerance = float(read_model_description(str(path)).defaultExperiment.tolerance)
        floor = c_floor(path, step, stop)
        raw = fmpy_raw(path, step, stop)
        python = casadi_python(component, step, stop)
        rows.append((name, step, floor, raw, python, stop, tolerance))
    print(f"{'FMU':14s} {'comm step':>9s} {'C doStep':>10s} {'C model':>9s} {'fmpy raw':>10s} "
          f"{'CasADi fn':>10s} {'CVODES/py':>10s}   (microseconds)")
    for name, step, floor, raw, python, stop, tolerance in rows:
        cvodes = python.get("cvodes_step", float("nan"))
        print(f"{name:14s} {step:9.0e} {floor['do_step']:10.2f} {floor['model_eval']:9.2f} "
              f"{raw:10.2f} {python['function_call']:10.2f} {cvodes:10.1f}")
    name, step, floor, raw, python, stop, tolerance = rows[-1]
    n = stop / step
    print(f"arm default scenario ({stop} s, tolerance {tolerance:g}): "
          f"{stop / (raw * 1e-6 * n):.0f}x real time through fmpy raw calls, "
          f"{stop / (floor['do_step'] * 1e-6 * n):.0f}x from C")
    path = build_fmu("arm", 2)
    print("arm by solver_tolerance: us per doStep from C / through fmpy raw calls (real-time factor)")
    for value in (1e-3, 1e-4, 1e-5, 1e-6, 1e-7):
        held = c_floor(path, step, stop, tolerance=value)["do_step"]
        raw = fmpy_raw(path, step, stop, tolerance=value)
        changing = c_floor(path, 1e-3, 3.0, varying=1, tolerance=value)["do_step"]
        print(f"  {value:5.0e}: default scenario {held:5.1f} / {raw:5.1f} us "
              f"({stop / (held * 1e-6 * n):4.0f}x / {stop / (raw * 1e-6 * n):4.0f}x); "
              f"1 ms steps, pressures changing every step (3 s): {changing:5.1f} us from C "
              f"({1e-3 / (changing * 1e-6):.0f}x)")
    print("pneumatic FMUs, 1 ms communication steps (3 s), C doStep:")
    for name in ("proportional_valve", "pam_chamber", "regulated_supply"):
        path = build_fmu(name, 2)
        held = c_floor(path, 1e-3, 3.0)["do_step"]
        changing = c_floor(path, 1e-3, 3.0, varying=2)["do_step"]
        ramped = c_floor(path, 1e-3, 3.0, varying=2, derivatives=True)["do_step"]
        print(f"  {name:20s} inputs held {held:.2f} us, inputs changing every step {changing:.2f} us, "
              f"with input derivatives {ramped:.2f} us")
    print("input derivatives (1 ms steps, du the backward difference), C doStep us without / with, "
          "error against CVODES (1 s) without / with:")
    for name, varying, values in (("arm", 1, (1e-3, 1e-4, 1e-5, 1e-6)),
                                  ("proportional_valve", 2, (1e-6,)), ("pam_chamber", 2, (1e-6,)),
                                  ("regulated_supply", 2, (1e-6,))):
        path, component = build_fmu(name, 2), create_component(name)
        u, du = sine_inputs(component, 1e-3, 1.0, varying)
        references = ramp_references(component, u, du, 1e-3)
        for value in values:
            plain = c_floor(path, 1e-3, 3.0, varying=varying, tolerance=value)["do_step"]
            ramped = c_floor(path, 1e-3, 3.0, varying=varying, tolerance=value, derivatives=True)["do_step"]
            errors = [ramp_error(path, component, u, du, 1e-3, value, d, references[d])
                      for d in (False, True)]
            print(f"  {name:20s} {value:5.0e}: {plain:6.2f} / {ramped:6.2f} us, "
                  f"error {errors[0]:.1e} / {errors[1]:.1e}")


if __name__ == "__main__":
    main()
