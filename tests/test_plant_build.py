"""One build description (ArmBuild) behind the arm FMU and the optimizer's plant: both carry
the same equations."""

import ctypes

import numpy as np
import pytest

from pamarm.arm.build import ArmBuild
from pamarm.arm.dynamics import SEED_PHYSICS, ArmModel
from pamarm.components.base import create_component
from pamarm.errors import InputError
from pamarm.fmu import build_fmu
from pamarm.fmu.check import OpenFmu
from pamarm.plant import ActuatedArm
from pamarm.units import P_ATM

BUILD = ArmBuild(n_sections=3, damping=10.0)
"""Not the default damping, so that a plant built from defaults would differ."""


def test_arm_build_validates_and_names_the_key():
    with pytest.raises(InputError, match=r"build\.damping=-1\.0: expected a number >= 0"):
        ArmBuild.from_keywords({"damping": -1.0})
    with pytest.raises(InputError, match=r"components\.arm\.build\.nosuch=3"):
        ArmBuild.from_keywords({"nosuch": 3}, "components.arm.build")
    with pytest.raises(InputError, match="n_sections"):
        ArmBuild(n_sections=0)
    with pytest.raises(InputError, match=r"build\.slack='yes': expected true or false"):
        ArmBuild.from_keywords({"slack": "yes"})
    with pytest.raises(InputError, match=r"build\.contact=1: expected true or false"):
        ArmBuild.from_keywords({"contact": 1})
    assert ArmBuild.from_keywords(BUILD.keywords()) == BUILD


def test_the_plant_and_the_component_are_built_from_the_build():
    plant = ActuatedArm.from_build(BUILD)
    assert np.all(plant.model.damping == 10.0)
    component = create_component("arm", **BUILD.keywords())
    assert "damping 10.0" in component.description
    bare = ActuatedArm.from_build(ArmBuild(n_sections=1, ossicles=False))
    assert not any(s.ossicles for s in bare.model.description.sections)


def test_the_arm_fmu_has_the_equations_of_the_optimizers_plant():
    """der([q; qd]) of the arm FMU (Model Exchange, fmpy) equals the plant's arm ODE at random
    states, pressures and payloads to 1e-12, and the plant's Euler-Lagrange residual (the
    optimizer's constraint, Seed Eq. 6.24) vanishes at the FMU's accelerations (at the
    plant's payload)."""
    plant = ActuatedArm.from_build(BUILD)
    n = plant.n
    instance = OpenFmu(build_fmu("arm", 2, **BUILD.keywords()), interface="ModelExchange")
    rng = np.random.default_rng(14)
    try:
        instance.initialize()
        instance.fmu.enterContinuousTimeMode()
        pressure_refs = [instance.vr[f"p[{k + 1}]"] for k in range(n)]
        for sample in range(20):
            q, qd = rng.uniform(-0.02, 0.005, n), rng.uniform(-0.2, 0.2, n)
            gauge = rng.uniform(0.0, 5e5, n)
            payload = rng.uniform(0.0, 0.3) if sample % 2 else plant.payload
            instance.fmu.setReal(pressure_refs, list(gauge + P_ATM))
            instance.fmu.setReal([instance.vr["payload_mass"]], [payload])
            state = np.concatenate([q, qd])
            instance.fmu.setContinuousStates((ctypes.c_double * (2 * n))(*state), 2 * n)
            derivatives = (ctypes.c_double * (2 * n))()
            instance.fmu.getDerivatives(derivatives, 2 * n)
            fmu = np.array(derivatives)
            expected = np.array(plant.model.ode(state, np.concatenate([gauge, [payload]]))).ravel()
            np.testing.assert_allclose(fmu, expected, rtol=1e-12, atol=1e-12 * np.max(np.abs(expected)))
            if sample % 2:
                continue   # the plant's residual holds its description's payload
            x = np.concatenate([q, qd, gauge + P_ATM, np.zeros(n)])
            residual = np.array(plant.implicit(x, fmu[plant.layout.qd], np.zeros(n))[1]).ravel()
            forces = np.array(plant.model.pam_forces(q, gauge)).ravel()
            assert np.max(np.abs(residual)) < 1e-10 * max(1.0, np.max(np.abs(forces)))
    finally:
        instance.free()


def test_the_build_carries_the_seed_physics_by_default():
    """ArmBuild's defaults are SEED_PHYSICS: the arm FMU's idle PAM pulls nothing when it is
    shorter than its free length (a slack braid: 0 N; the extrapolated law pushes), and a
    section shortened past its ossicle stack is pushed back by the stack."""
    build = ArmBuild()
    assert build.physics() == SEED_PHYSICS
    pushing = ArmBuild(slack=False, contact=False)
    n = build.model().n_q
    q = np.full(n, -0.01)    # every PAM 10 mm shorter than its rest length: the stack engaged
    gauge = np.zeros(n)
    slack = np.array(build.model().pam_forces(q, gauge)).ravel()
    pushed = np.array(pushing.model().pam_forces(q, gauge)).ravel()
    assert np.all(np.abs(slack) < 1e-9) and np.all(pushed < -1.0)
    stack = np.array(build.model().gravity(q, 0.0) - pushing.model().gravity(q, 0.0)).ravel()
    assert np.all(stack < -1.0)   # dV/dq of the stack: it lengthens the shortened PAMs
    instance = OpenFmu(build_fmu("arm", 2), interface="CoSimulation")
    try:
        instance.initialize(start_values={**{f"q[{k + 1}]": q[k] for k in range(n)},
                                          **{f"p[{k + 1}]": P_ATM for k in range(n)}})
        tension = instance.get(*[f"F[{k + 1}]" for k in range(n)])
    finally:
        instance.free()
    np.testing.assert_allclose(tension, slack, rtol=0, atol=1e-9)


def test_without_slack_and_contact_the_build_is_the_pushing_pam_model():
    """slack = false, contact = false builds the model ArmBuild built before the seed's
    physics were its defaults (buckling tubes only), to 1e-12 at random states."""
    rng = np.random.default_rng(16)
    for build in (ArmBuild(slack=False, contact=False, damping=20.0),
                  ArmBuild(n_sections=2, ossicles=False, slack=False, contact=False)):
        model = build.model()
        before = ArmModel(build.description(), kinetic=build.kinetic, damping=build.damping,
                          buckling=True)
        assert not before.slack and not before.contact
        n = model.n_q
        for _ in range(10):
            x = np.concatenate([rng.uniform(-0.02, 0.01, n), rng.uniform(-0.2, 0.2, n)])
            u = np.concatenate([rng.uniform(0.0, 6e5, n), [rng.uniform(0.0, 0.3)]])
            expected = np.array(before.ode(x, u)).ravel()
            np.testing.assert_allclose(np.array(model.ode(x, u)).ravel(), expected, rtol=1e-12,
                                       atol=1e-12 * np.max(np.abs(expected)))
