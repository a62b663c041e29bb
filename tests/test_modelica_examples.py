"""PAMArm examples simulated through pymoca agree with the same systems of CasADi components.

The Modelica example is translated by pymoca and its ODE integrated with CVODES; the
reference system is built from the project's CasADi components (the FMUs' equations)
or is pamarm.plant.ActuatedArm, integrated the same way. Trajectories agree to a
relative 1e-6 of their range. The three-section arm through valves takes about 25 s to
simulate through pymoca, so its test compares the ODE right-hand sides at random states
and the one-section variant is simulated.
"""

import casadi as ca
import numpy as np

from pamarm.arm.description import default_arm
from pamarm.arm.dynamics import SEED_PHYSICS, ArmModel
from pamarm.modelica import generate, translate
from pamarm.plant import ActuatedArm
from pamarm.pam.actuator import actuator_force
from pamarm.pam.geometry import internal_volume
from pamarm.pneumatics.gas import R_AIR, T_ROOM
from pamarm.units import P_ATM

from modelica_references import PAM_ISOMETRIC_STATES, pam_isometric_rhs

TRAJECTORY_TOLERANCE = 1e-6


def _integrate(rhs, x0, times):
    """CVODES trajectory of x' = rhs(x) on the time grid (tight tolerances)."""
    x = ca.MX.sym("x", len(x0))
    integrator = ca.integrator("i", "cvodes", {"x": x, "ode": rhs(x)}, times[0], times[1:],
                               {"abstol": 1e-10, "reltol": 1e-9, "max_num_steps": 100000})
    out = np.array(integrator(x0=x0)["xf"]).T
    return np.vstack([np.asarray(x0, dtype=float), out])


def _modelica_trajectory(model_name, times):
    model = translate(model_name)
    return model, model.simulate(times)


def _close(a, b):
    scale = np.max(np.abs(b)) - np.min(b) + 1e-300
    return float(np.max(np.abs(a - b)) / scale)


def test_pam_isometric_example_matches_casadi_components():
    times = np.linspace(0.0, 0.3, 61)
    model, traj = _modelica_trajectory("PAMArm.Examples.PAMIsometric", times)
    rhs, pam, L = pam_isometric_rhs()
    reference = _integrate(rhs, [0.0, P_ATM, 0.0, 0.0], times)
    order = [model.states.index(n) for n in PAM_ISOMETRIC_STATES]
    assert _close(traj[:, order], reference) < TRAJECTORY_TOLERANCE
    assert reference[-1, 1] > P_ATM + 0.5e6
    # mass conservation in both: delivered by the supply = gained by the chamber
    assert abs(reference[-1, 2] - reference[-1, 3]) < 1e-9 * reference[-1, 3]
    force_modelica = [model.variable("pam.F", x, [], model.parameter_values) for x in traj[-3:]]
    force_casadi = [actuator_force(pam, L, x[1] - P_ATM) for x in reference[-3:]]
    assert np.allclose(force_modelica, force_casadi, rtol=TRAJECTORY_TOLERANCE)


def test_section_bending_example_matches_arm_model():
    times = np.linspace(0.0, 0.2, 41)
    model, traj = _modelica_trajectory("PAMArm.Examples.SectionBending", times)
    arm = generate.mirrored_arm(1)
    u = np.array([3e5, 0.0, 0.0, 0.1])
    reference = _integrate(lambda x: arm.ode(x, u), np.zeros(6), times)
    order = [model.states.index(f"section.q{i}") for i in (1, 2, 3)] + \
        [model.states.index(f"section.qd{i}") for i in (1, 2, 3)]
    assert _close(traj[:, order], reference) < TRAJECTORY_TOLERANCE
    assert np.mean(reference[:, 0] - reference[:, 1]) < 0.0  # the pressurized PAM shortens


def _actuated_arm(n_sections):
    """pamarm.plant.ActuatedArm of the arm-through-valves example, its commands and the
    Modelica names of its states x = [q; qd; p; spool]."""
    description = default_arm(n_sections).replace(payload_mass=generate.EXAMPLE_LOAD)
    plant = ActuatedArm(ArmModel(description, **SEED_PHYSICS),
                        supply_pressure=generate.EXAMPLE_SUPPLY)
    n = plant.n
    commands = np.array([generate.example_command(k) for k in range(n)])
    names = ([f"arm.q{k + 1}" for k in range(n)] + [f"arm.qd{k + 1}" for k in range(n)]
             + [f"chamber{k + 1}.pressure" for k in range(n)]
             + [f"valve{k + 1}.spool" for k in range(n)])
    return plant, commands, names


def _stays_vented(pressure) -> bool:
    """An exhausting PAM's absolute pressure over the run stays about atmospheric: on average
    within 5 kPa, at every point within 30 kPa. The undamped section's swing pumps it (its
    length changes faster than the half-open exhaust vents it): measured -21 to +29 kPa gauge,
    0.2 kPa below on average (-29 to +28 kPa, 2.1 kPa below, without the PAMs' dead band)."""
    gauge = np.asarray(pressure) - P_ATM
    return bool(abs(np.mean(gauge)) < 5e3 and np.max(np.abs(gauge)) < 3e4)


def test_section_arm_through_valves_matches_actuated_arm():
    dt = 0.005
    steps = int(round(generate.EXAMPLE_STOP_TIME / dt))
    times = dt * np.arange(steps + 1)
    model, traj = _modelica_trajectory("PAMArm.Examples.SectionArmThroughValves", times)
    plant, commands, names = _actuated_arm(1)
    order = [model.states.index(n) for n in names]
    reference = plant.simulate(model.start[order], np.tile(commands, (steps, 1)), dt,
                               rtol=1e-9, atol=1e-10)
    n, layout = plant.n, plant.layout
    for group in layout.parts.values():
        assert _close(traj[:, order][:, group], reference[:, group]) < TRAJECTORY_TOLERANCE
    pressures, lengths = reference[:, layout.p], reference[:, layout.q]
    # the commanded valve fills its PAM towards the supply, the exhausting one stays vented
    assert pressures[-1, 0] > P_ATM + 0.9 * (generate.EXAMPLE_SUPPLY - P_ATM)
    assert _stays_vented(pressures[:, 2])
    # mass balance of each isothermal chamber: gained mass = p V / (R T) - p0 V0 / (R T)
    pam = plant.model.pams[0]
    for k in range(n):
        gained = traj[:, model.states.index(f"chamber{k + 1}.gained_mass")]
        volume = internal_volume(pam, pam.rest_length + lengths[:, k])
        held = pressures[:, k] * volume / (R_AIR * T_ROOM)
        assert np.allclose(gained, held - held[0], rtol=0, atol=1e-6 * np.max(np.abs(held)))
    assert traj[-1, model.states.index("supply.delivered_mass")] > 0


def test_three_section_arm_through_valves_equals_actuated_arm_ode():
    model = translate("PAMArm.Examples.ThreeSectionArmThroughValves")
    plant, commands, names = _actuated_arm(3)
    n, layout = plant.n, plant.layout
    order = [model.states.index(n) for n in names]
    rng = np.random.default_rng(5)
    samples = 20
    x = np.tile(model.start, (samples, 1))
    x[:, order] = np.hstack([rng.uniform(-0.025, 0.01, (samples, n)),
                             rng.uniform(-0.2, 0.2, (samples, n)),
                             rng.uniform(1e5, 7e5, (samples, n)),
                             rng.uniform(-1.0, 1.0, (samples, n))])
    modelica = np.array(model.derivatives.map(samples)(x.T, np.zeros((0, samples)),
                                                       model.parameter_values)).T[:, order]
    reference = np.array(plant.ode.map(samples)(x[:, order].T, commands)).T
    residual = np.abs(modelica - reference) / (np.abs(reference)
                                               + 1e-12 * np.abs(reference).max(axis=0))
    print("worst relative residual per block (q', q'', p', s'):",
          [f"{residual[:, part].max():.1e}" for part in layout.parts.values()])
    assert residual[:, layout.q].max() < 1e-12
    assert residual[:, layout.qd].max() < 1e-7  # M^-1 amplifies rounding, as for the arm
    assert residual[:, layout.p].max() < 1e-9 and residual[:, layout.s].max() < 1e-9
    assert model.states.index("supply.delivered_mass") >= 0 and len(model.states) == 4 * n + n + 1
