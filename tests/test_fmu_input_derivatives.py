"""FMI 2 input derivatives (fmi2SetRealInputDerivatives, order 1; canInterpolateInputs): an
FMU driven by inputs that ramp within each communication step, du set as a master sets it
(the backward difference of the inputs), matches a CVODES reference with the same ramps;
bad calls return Error with a message; the derivatives are part of the FMU state."""

import numpy as np
import pytest
from fmpy import read_model_description
from fmpy.fmi1 import FMICallException
from fmpy.validation import validate_fmu

from pamarm.components import create_component
from pamarm.fmu import build_fmu
from pamarm.fmu.check import OpenFmu
from pamarm.fmu.codegen import UNIT_SCALES


def _ramps(signal, t):
    """Inputs at the communication points and their backward differences, as the master of
    pamarm.cosim hands them over: du_k = (u_k - u_(k-1)) / h, du_0 = 0."""
    u = np.array([signal(tk) for tk in t[:-1]], dtype=float)
    du = np.vstack([np.zeros(u.shape[1]), np.diff(u, axis=0) / np.diff(t[:-1])[:, None]])
    return u, du


def _drive(path, component, t, u, du, tolerance):
    """The FMU stepped over t with u and du set before every step; states at t."""
    names = [v.name for v in component.states]
    instance = OpenFmu(path)
    try:
        instance.initialize(start_values={"solver_tolerance": tolerance})
        vrs = [instance.vr[v.name] for v in component.inputs]
        rows = [instance.get(*names)]
        for k in range(len(t) - 1):
            instance.fmu.setReal(vrs, list(u[k]))
            instance.fmu.setRealInputDerivatives(vrs, [1] * len(vrs), list(du[k]))
            instance.fmu.doStep(t[k], t[k + 1] - t[k])
            rows.append(instance.get(*names))
    finally:
        instance.free()
    return np.array(rows)


def _error(x, x_ref, floor):
    """Max over time of |x - x_ref| per state over the state's largest magnitude (floored)."""
    scale = np.maximum(np.max(np.abs(x_ref), axis=0), floor)
    return np.max(np.abs(x - x_ref), axis=0) / scale


def test_arm_with_ramped_pressures_matches_the_reference():
    """Pressures swinging by 0.5 bar, 10 ms steps: at solver_tolerance 1e-9 within the 1e-6
    of the arm's other accuracy tests (tests/test_fmu_arm.py)."""
    component = create_component("arm")
    _, u0, _ = component.start_vectors()
    t = np.arange(61) * 0.01
    swing = np.arange(component.n_u - 1)
    u, du = _ramps(lambda tk: np.append(u0[:-1] + 5e4 * np.sin(30.0 * tk + swing), u0[-1]), t)
    assert np.max(np.abs(du)) > 1e6                  # the ramps are steep: Pa/s
    x_ref = component.simulate_ramps(t, u, du)
    x = _drive(build_fmu("arm", 2), component, t, u, du, 1e-9)
    assert np.max(_error(x, x_ref, 1e-12)) < 1e-6
    held = component.simulate_ramps(t, u, np.zeros_like(du))
    assert np.max(_error(held, x_ref, 1e-12)) > 1e-3   # the ramps matter


def test_arm_at_its_default_tolerance_follows_ramped_pressures():
    """1 ms steps of pressures swinging by 1 bar (the co-simulation's case): at the arm's
    default solver_tolerance the NDF keeps its history across the small changes at the
    communication points (solver_change.c, SMALL_MECHANICAL_CHANGE, the kink moved into the
    history to second order); the error stays at the NDF's level, a few tolerances."""
    component = create_component("arm")
    _, u0, _ = component.start_vectors()
    t = np.arange(301) * 1e-3
    swing = np.arange(component.n_u - 1)
    u, du = _ramps(lambda tk: np.append(u0[:-1] + 1e5 * np.sin(np.pi * tk + swing), u0[-1]), t)
    x_ref = component.simulate_ramps(t, u, du, rtol=1e-11, atol=1e-13)
    x = _drive(build_fmu("arm", 2), component, t, u, du, component.tolerance)
    floor = np.array([UNIT_SCALES.get(v.unit, 1.0) for v in component.states])
    assert np.max(_error(x, x_ref, floor)) < 10.0 * component.tolerance


@pytest.mark.parametrize("name", ["pam_chamber", "proportional_valve"])
def test_pneumatics_with_smooth_ramped_inputs_match_the_reference(name):
    """Smooth inputs at 1 ms steps (the co-simulation of issue 6): the jumps at the
    communication points are small, so the multistep history carries over (solver_change.c,
    small_change); at solver_tolerance 1e-10 within the 1e-6 of test_fmu_components."""
    component = create_component(name)
    _, u0, _ = component.start_vectors()
    signals = {"pam_chamber": lambda tk: [1e-4 * (1.0 + np.sin(10.0 * tk)),
                                          0.27 - 0.01 * np.sin(6.0 * tk), -0.06 * np.cos(6.0 * tk)],
               "proportional_valve": lambda tk: [0.5 + 0.4 * np.sin(8.0 * tk), u0[1],
                                                 2e5 + 1e5 * np.sin(5.0 * tk)]}
    t = np.arange(301) * 1e-3
    u, du = _ramps(signals[name], t)
    x_ref = component.simulate_ramps(t, u, du, rtol=1e-11, atol=1e-13)
    x = _drive(build_fmu(name, 2), component, t, u, du, 1e-10)
    floor = np.array([UNIT_SCALES.get(v.unit, 1.0) for v in component.states])
    assert np.max(_error(x, x_ref, floor)) < 1e-6
    held = component.simulate_ramps(t, u, np.zeros_like(du), rtol=1e-11, atol=1e-13)
    assert np.max(_error(held, x_ref, floor)) > 1e-4


def test_model_description_declares_input_interpolation_and_validates():
    path = build_fmu("pam_chamber", 2)
    assert read_model_description(str(path)).coSimulation.canInterpolateInputs
    assert validate_fmu(str(path)) == []


@pytest.mark.parametrize("case", ["order 2", "not an input", "NaN", "after terminate"])
def test_bad_input_derivative_calls_return_error(case):
    component = create_component("pam_chamber")
    instance = OpenFmu(build_fmu("pam_chamber", 2))
    try:
        instance.initialize()
        vr, order, value = instance.vr["m_flow"], 1, 1e-3
        if case == "order 2":
            order = 2
        elif case == "not an input":
            vr = instance.vr[component.states[0].name]
        elif case == "NaN":
            value = float("nan")
        else:
            instance.fmu.terminate()
        with pytest.raises(FMICallException):
            instance.fmu.setRealInputDerivatives([vr], [order], [value])
        expected = {"order 2": "order 2", "not an input": "not an input", "NaN": "not finite",
                    "after terminate": "must not be called in Terminated"}[case]
        assert any(expected in message for _, message in instance.messages), instance.messages
    finally:
        instance.free()


def test_input_derivatives_continue_the_inputs_and_are_part_of_the_fmu_state():
    """After a step of h the input reads u + du h; rewinding the FMU state restores u and du,
    so the repeated steps are bit-identical."""
    instance = OpenFmu(build_fmu("pam_chamber", 2))
    try:
        instance.initialize()
        vr = instance.vr["m_flow"]
        instance.fmu.setReal([vr], [1e-4])
        instance.fmu.setRealInputDerivatives([vr], [1], [2e-3])
        state = instance.fmu.getFMUstate()
        instance.fmu.doStep(0.0, 0.01)
        first = instance.get("m_flow", "pressure")
        instance.fmu.doStep(0.01, 0.01)
        second = instance.get("m_flow", "pressure")
        assert first[0] == pytest.approx(1e-4 + 2e-3 * 0.01, rel=1e-12)
        assert second[0] == pytest.approx(1e-4 + 2e-3 * 0.02, rel=1e-12)
        instance.fmu.setFMUstate(state)
        instance.fmu.doStep(0.0, 0.01)
        instance.fmu.doStep(0.01, 0.01)
        assert instance.get("m_flow", "pressure") == second
        instance.fmu.freeFMUstate(state)
    finally:
        instance.free()
