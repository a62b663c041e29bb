"""Arm FMUs: validation, fmpy ME/CS, ecos and libcosim against the CasADi reference (inputs
held and changing between steps), directional derivatives, FMU state rewind, independent
instances."""

import casadi as ca
import numpy as np
import pytest
from fmpy import simulate_fmu
from fmpy.validation import validate_fmu

from pamarm.components import create_component
from pamarm.fmu import build_fmu
from pamarm.fmu.check import OpenFmu
from pamarm.fmu.importers import run_importer
from pamarm.pam.presets import load_preset
from pamarm.units import P_ATM

STOP, STEP = 2.0, 0.01
TOLERANCE = 1e-9
"""FMU solver tolerance in these tests; the CasADi reference runs CVODES at rtol 1e-10."""
REQUIRED = 1e-6
"""Required agreement: max |x_fmu - x_ref| / max |x_ref| per state over 2 s."""
DEADBAND = load_preset("small_contractile_1cm").deadband_pressure
"""Dead band of the arm's PAMs (Pa): below it a PAM's pressure gives no force."""
GAUGE = (DEADBAND + 150e3, DEADBAND + 50e3, DEADBAND + 50e3)
"""Gauge pressures of the three PAMs of every section in these tests: 150 and 50 kPa above
the dead band, so that every section bends (in the dead band the arm barely moves)."""


def _pressures(component) -> dict:
    """Absolute start pressures p[k] of the arm's PAMs: GAUGE in every section."""
    pams = [v.name for v in component.inputs if v.name.startswith("p[")]
    return {name: P_ATM + GAUGE[k % 3] for k, name in enumerate(pams)}


def _inputs(component) -> np.ndarray:
    """The component's start inputs with the PAM pressures of _pressures."""
    pressures = _pressures(component)
    return np.array([pressures.get(v.name, v.start) for v in component.inputs])


@pytest.fixture(scope="module")
def arm():
    component = create_component("arm")
    t = np.linspace(0.0, STOP, int(round(STOP / STEP)) + 1)
    x, y = component.simulate(t, u=_inputs(component), rtol=1e-10, atol=1e-12)
    return {"component": component, "t": t, "x": x, "y": y, "start": _pressures(component),
            2: build_fmu("arm", 2), 3: build_fmu("arm", 3)}


def _relative_error(result, component, x_ref):
    names = [v.name for v in component.states]
    x = np.column_stack([np.asarray(result[n])[-len(x_ref):] for n in names])
    scale = np.maximum(np.max(np.abs(x_ref), axis=0), 1e-12)
    return float(np.max(np.max(np.abs(x - x_ref), axis=0) / scale))


@pytest.mark.parametrize("version", [2, 3])
def test_arm_fmu_is_valid(arm, version):
    assert validate_fmu(str(arm[version])) == []


@pytest.mark.parametrize("version", [2, 3])
def test_arm_cosimulation_matches_the_reference(arm, version):
    component = arm["component"]
    result = simulate_fmu(str(arm[version]), fmi_type="CoSimulation", stop_time=STOP,
                          output_interval=STEP,
                          start_values={"solver_tolerance": TOLERANCE, **arm["start"]},
                          output=[v.name for v in component.states])
    assert _relative_error(result, component, arm["x"]) < REQUIRED


def test_arm_cosimulation_error_follows_the_solver_tolerance(arm):
    """The embedded solver's steps and orders follow solver_tolerance (fmu/src/solver_ndf.c):
    at every tolerance the global error over 2 s stays within a few tens of it and shrinks
    with it."""
    component = arm["component"]
    errors = []
    for tolerance in (1e-3, 1e-4, 1e-6):
        result = simulate_fmu(str(arm[2]), fmi_type="CoSimulation", stop_time=STOP,
                              output_interval=STEP,
                              start_values={"solver_tolerance": tolerance, **arm["start"]},
                              output=[v.name for v in component.states])
        errors.append(_relative_error(result, component, arm["x"]))
        assert errors[-1] < 50 * tolerance
    assert errors[0] > errors[1] > errors[2]


@pytest.mark.parametrize("version", [2, 3])
def test_arm_model_exchange_matches_the_reference(arm, version):
    component = arm["component"]
    result = simulate_fmu(str(arm[version]), fmi_type="ModelExchange", stop_time=STOP,
                          output_interval=STEP, step_size=1e-3, relative_tolerance=1e-9,
                          start_values=arm["start"], output=[v.name for v in component.states])
    assert _relative_error(result, component, arm["x"]) < REQUIRED


@pytest.mark.parametrize("importer", ["ecospy", "libcosimpy"])
def test_arm_in_independent_importers_matches_the_reference(arm, importer):
    component = arm["component"]
    names = [v.name for v in component.states]
    result = run_importer(importer, arm[2], STOP, STEP,
                          {"solver_tolerance": TOLERANCE, **arm["start"]}, names)
    np.testing.assert_allclose(result["time"], arm["t"][1:], atol=1e-9)
    assert _relative_error(result, component, arm["x"][1:]) < REQUIRED


@pytest.mark.parametrize("version", [2, 3])
def test_directional_derivatives_equal_the_casadi_jacobian(arm, version):
    component = arm["component"]
    x0 = arm["x"][37]                      # a bent, moving state
    _, _, p0 = component.start_vectors()
    u0 = _inputs(component)
    u0 = u0 + np.linspace(0.0, 2e4, component.n_u) * (np.arange(component.n_u) < component.n_u - 1)
    instance = OpenFmu(arm[version], interface="ModelExchange")
    try:
        instance.initialize(start_values={**{v.name: xv for v, xv in zip(component.states, x0)},
                                          **{v.name: uv for v, uv in zip(component.inputs, u0)}})
        xs, us = ca.SX.sym("x", component.n_x), ca.SX.sym("u", component.n_u)
        unknowns = ca.vertcat(component.derivatives(xs, us, p0), component.outputs_fn(xs, us, p0))
        jacobian = np.array(ca.Function("J", [xs, us], [ca.jacobian(unknowns, ca.vertcat(xs, us))])(x0, u0))
        unknown_names = [f"der({v.name})" for v in component.states] + [v.name for v in component.outputs]
        known_names = [v.name for v in component.states] + [v.name for v in component.inputs]
        unknown_vrs = [instance.vr[n] for n in unknown_names]
        known_vrs = [instance.vr[n] for n in known_names]
        rng = np.random.default_rng(4)
        for _ in range(3):
            seed = rng.normal(size=len(known_vrs))
            if version == 2:
                sens = instance.fmu.getDirectionalDerivative(unknown_vrs, known_vrs, list(seed))
            else:
                sens = instance.fmu.getDirectionalDerivative(unknown_vrs, known_vrs, list(seed),
                                                             len(unknown_vrs))
            expected = jacobian @ seed
            np.testing.assert_allclose(sens, expected, rtol=1e-10,
                                       atol=1e-10 * np.max(np.abs(expected)))
        if version == 3:
            weights = rng.normal(size=len(unknown_vrs))
            adjoint = instance.fmu.getAdjointDerivative(unknown_vrs, known_vrs, list(weights),
                                                        len(known_vrs))
            np.testing.assert_allclose(adjoint, jacobian.T @ weights, rtol=1e-9,
                                       atol=1e-10 * np.max(np.abs(jacobian.T @ weights)))
    finally:
        instance.free()


def _run(instance, t0, n, names):
    rows = []
    t = t0
    for _ in range(n):
        instance.fmu.doStep(t, STEP)
        t += STEP
        rows.append(instance.get(*names))
    return np.array(rows)


@pytest.mark.parametrize("version", [2, 3])
def test_fmu_state_rewinds_exactly(arm, version):
    names = [v.name for v in arm["component"].states]
    instance = OpenFmu(arm[version])
    try:
        instance.initialize(stop_time=STOP, start_values=arm["start"])
        _run(instance, 0.0, 20, names)
        state = instance.fmu.getFMUState() if version == 3 else instance.fmu.getFMUstate()
        first = _run(instance, 0.2, 20, names)
        if version == 2:
            serialized = instance.fmu.serializeFMUstate(state)
            restored = instance.fmu.deSerializeFMUstate(serialized)
            instance.fmu.setFMUstate(restored)
        else:
            serialized = instance.fmu.serializeFMUState(state)
            restored = instance.fmu.deserializeFMUState(serialized)
            instance.fmu.setFMUState(restored)
        again = _run(instance, 0.2, 20, names)
        assert np.array_equal(first, again)
    finally:
        instance.free()


def test_two_instances_step_independently_and_identically(arm):
    names = [v.name for v in arm["component"].states]
    a, b, solo = (OpenFmu(arm[2], instance_name=n) for n in ("a", "b", "solo"))
    try:
        for instance in (a, b, solo):
            instance.initialize(stop_time=STOP, start_values=arm["start"])
        b.set("p[1]", arm["start"]["p[1]"] + 1e5)
        rows_a, rows_b, rows_solo = [], [], []
        for k in range(30):
            t = k * STEP
            a.fmu.doStep(t, STEP)
            b.fmu.doStep(t, STEP)
            rows_a.append(a.get(*names))
            rows_b.append(b.get(*names))
        for k in range(30):
            solo.fmu.doStep(k * STEP, STEP)
            rows_solo.append(solo.get(*names))
        assert np.array_equal(np.array(rows_a), np.array(rows_solo))
        assert not np.allclose(np.array(rows_a), np.array(rows_b))
    finally:
        for instance in (a, b, solo):
            instance.free()


def test_arm_section_matches_the_reference():
    component = create_component("arm_section")
    t = np.linspace(0.0, 1.0, 101)
    x, _ = component.simulate(t, u=_inputs(component), rtol=1e-10, atol=1e-12)
    path = build_fmu("arm_section", 2)
    assert validate_fmu(str(path)) == []
    for fmi_type in ("CoSimulation", "ModelExchange"):
        result = simulate_fmu(str(path), fmi_type=fmi_type, stop_time=1.0, output_interval=0.01,
                              step_size=1e-3, relative_tolerance=1e-10,
                              start_values={"solver_tolerance": TOLERANCE, **_pressures(component)},
                              output=[v.name for v in component.states])
        assert _relative_error(result, component, x) < REQUIRED


def _piecewise_reference(component, pressures, steps):
    """CVODES reference with the inputs held over each step: pressures(k) -> u of step k."""
    x = component.start_vectors()[0]
    rows = []
    for k in range(steps):
        x = component.simulate([k * STEP, (k + 1) * STEP], x, pressures(k), rtol=1e-10,
                               atol=1e-12)[0][-1]
        rows.append(x)
    return np.array(rows)


@pytest.mark.parametrize("changes", ["once", "every step"])
def test_cosimulation_with_changing_pressures_matches_the_reference(arm, changes):
    """After an input change the solver takes that communication step with the one-step
    extrapolation and restarts its multistep history (fmu/src/solver_extrapolation.c, solver.c): both paths and the
    switch between them must keep the 1e-6 agreement."""
    component = arm["component"]
    u0 = _inputs(component)
    steps = 60

    def pressures(k):
        u = u0.copy()
        if changes == "once":
            u[:3] += 1e5 if k >= 20 else 0.0
        else:
            u[:-1] += 5e4 * np.sin(0.3 * k + np.arange(component.n_u - 1))
        return u

    x_ref = _piecewise_reference(component, pressures, steps)
    names = [v.name for v in component.states]
    instance = OpenFmu(arm[2])
    try:
        instance.initialize(start_values={"solver_tolerance": TOLERANCE})
        rows = []
        for k in range(steps):
            for v, value in zip(component.inputs, pressures(k)):
                instance.set(v.name, value)
            instance.fmu.doStep(k * STEP, STEP)
            rows.append(instance.get(*names))
    finally:
        instance.free()
    error = np.max(np.abs(np.array(rows) - x_ref), axis=0) / np.max(np.abs(x_ref), axis=0)
    assert np.max(error) < REQUIRED
