"""The generated Modelica arm equals pamarm.arm.dynamics.ArmModel.ode; the committed files
have the meaning of what the generator writes now, whatever the dependency versions."""

import re

import casadi as ca
import numpy as np
import pytest

from pamarm.arm import kinematics
from pamarm.arm.description import default_arm
from pamarm.arm.dynamics import SEED_PHYSICS, ArmModel
from pamarm.modelica import generate, translate
from pamarm.modelica.equivalence import Reference, compare

TOLERANCE = 1e-9
ACCELERATION_TOLERANCE = 1e-7
"""q'' = M^-1 (...) amplifies the 1e-16 rounding of the terms by the condition of M."""


def _ode_reference(n_sections):
    """generate.mirrored_arm(n).ode as a Reference with x = [q; qd], u = [P; payload]."""
    arm = generate.mirrored_arm(n_sections)
    n_q = arm.n_q
    x, u, p = ca.SX.sym("x", 2 * n_q), ca.SX.sym("u", n_q + 1), ca.SX(0, 1)
    derivatives = ca.Function("ode", [x, u, p], [arm.ode(x, u)])
    states = [f"q{i + 1}" for i in range(n_q)] + [f"qd{i + 1}" for i in range(n_q)]
    inputs = [f"P{i + 1}" for i in range(n_q)] + ["payload"]
    upper, bias, gravity = generate.arm_terms(arm)(x[:n_q], x[n_q:], u[n_q])
    outputs = [name for group in generate.output_names(n_q) for name in group]
    terms = ca.Function("terms", [x, u, p], [ca.vertcat(upper, bias, gravity)])
    ranges = {**{f"q{i + 1}": (-0.025, 0.01) for i in range(n_q)},
              **{f"qd{i + 1}": (-0.2, 0.2) for i in range(n_q)},
              **{f"P{i + 1}": (0.0, 5e5) for i in range(n_q)}, "payload": (0.0, 0.3)}
    return Reference(states, inputs, [], outputs, derivatives, terms), ranges


@pytest.mark.parametrize("n_sections, model, samples", [
    (1, "PAMArm.Components.SectionArm", 100), (3, "PAMArm.Components.ThreeSectionArm", 30)])
def test_generated_arm_equals_casadi_ode(n_sections, model, samples):
    reference, ranges = _ode_reference(n_sections)
    translated = translate(model)
    assert translated.n_loop == 3 * n_sections
    report = compare(reference, translated, ranges=ranges, samples=samples)
    print(report)
    terms = {k: v for k, v in report.residuals.items() if not k.startswith("der(")}
    assert len(terms) == len(reference.outputs) and max(terms.values()) < TOLERANCE
    assert report.worst < ACCELERATION_TOLERANCE
    assert report.names["q1"] == "arm.q1"
    assert report.names["M_1_1"] == "arm.dynamics.M_1_1"


def test_generated_files_are_up_to_date():
    assert generate.stale_files() == []


def _random_inputs(n_q, samples, seed):
    """Inputs of a generated dynamics model at random states: name -> samples."""
    rng = np.random.default_rng(seed)
    inputs = {f"q{i + 1}": rng.uniform(-0.025, 0.01, samples) for i in range(n_q)}
    inputs.update({f"qd{i + 1}": rng.uniform(-0.2, 0.2, samples) for i in range(n_q)})
    inputs["payload"] = rng.uniform(0.0, 0.3, samples)
    return inputs


@pytest.mark.parametrize("n_sections", [1, 3])
def test_evaluated_dynamics_text_equals_casadi(n_sections):
    """The evaluator behind same_meaning reads the written equations as CasADi computes them."""
    arm = generate.mirrored_arm(n_sections)
    terms = generate.arm_terms(arm)
    samples = 200
    inputs = _random_inputs(arm.n_q, samples, seed=5)
    evaluated = generate.evaluate_dynamics(generate.dynamics_source(n_sections, terms), inputs)
    q = np.array([inputs[f"q{i + 1}"] for i in range(arm.n_q)])
    qd = np.array([inputs[f"qd{i + 1}"] for i in range(arm.n_q)])
    expected = terms.map(samples)(q, qd, inputs["payload"][None, :])
    for names, values in zip(generate.output_names(arm.n_q), expected):
        for name, row in zip(names, np.array(values)):
            np.testing.assert_allclose(evaluated[name], row, rtol=1e-12,
                                       atol=1e-12 * np.max(np.abs(row)), err_msg=name)


def test_dynamics_in_another_operation_order_have_the_same_meaning():
    written = generate.dynamics_source(3)
    arm = generate.mirrored_arm(3)
    reordered = generate.dynamics_source(3, generate.arm_terms(arm, cse=False))
    assert len(reordered.splitlines()) > 1.5 * len(written.splitlines())
    assert generate.same_meaning(written, reordered)
    assert generate.same_meaning(reordered, written)


def test_another_rounding_of_the_constants_has_the_same_meaning(monkeypatch):
    """One bit of the shape inverse (pamarm.arm.kinematics._unit_shape_inverse: the 1/3 of a
    section's mean length change), as another math library may round it: the generation
    then has other constants and another order of operations, and the same meaning."""
    written = generate.dynamics_source(3)
    inverse = kinematics._unit_shape_inverse

    def other_rounding(angles):
        result = inverse(angles)
        result[0][2] = float(np.nextafter(result[0][2], -np.inf))
        return result

    monkeypatch.setattr(kinematics, "_unit_shape_inverse", other_rounding)
    rounded = generate.dynamics_source(3)
    assert "(0.3333333333333333)*(q6)" in rounded and "(0.3333333333333333)*(q6)" not in written
    assert _without_numbers(rounded) != _without_numbers(written)
    assert generate.same_meaning(written, rounded)


def _without_numbers(text):
    """The text with every number literal replaced by one letter: its operations only."""
    return re.sub(r"(?<![\w.])\d[\w.+-]*", "c", text)


def test_regeneration_writes_only_files_of_another_meaning(tmp_path, monkeypatch, capsys):
    text = generate.arm_source(1)
    same, stale = tmp_path / "Same.mo", tmp_path / "Stale.mo"
    missing = tmp_path / "new" / "Missing.mo"
    same.write_text(text.replace(" = 0.27 ", f" = {float(np.nextafter(0.27, 1.0))!r} ", 1))
    stale.write_text(text.replace("ForceBalancePAM", "GaylordPAM"))
    kept = same.read_text()
    monkeypatch.setattr(generate, "generated_files", lambda: {same: text, stale: text,
                                                              missing: text})
    assert generate.main([]) == 0
    assert same.read_text() == kept != text
    assert stale.read_text() == text and missing.read_text() == text
    assert capsys.readouterr().out.split() == [str(stale), str(missing)]


def _heavier_sections(description):
    return description.replace(sections=tuple(s.replace(mass=s.mass * (1 + 1e-6))
                                              for s in description.sections))


def _stronger_gravity(description):
    return description.replace(gravity=tuple(g * (1 + 1e-6) for g in description.gravity))


@pytest.mark.parametrize("change", [_heavier_sections, _stronger_gravity])
def test_dynamics_of_a_changed_arm_differ(change):
    written = generate.dynamics_source(3)
    changed = generate.dynamics_source(
        3, generate.arm_terms(ArmModel(change(default_arm(3)), **SEED_PHYSICS)))
    assert not generate.same_meaning(written, changed)


def test_dynamics_with_other_declarations_differ():
    written = generate.dynamics_source(1)
    assert not generate.same_meaning(written, written.replace('unit="m/s"', 'unit="mm/s"'))
    assert not generate.same_meaning(written.replace("\nprotected\n", "\n"), written)


@pytest.mark.parametrize("old, new, same", [
    ('h0_1(unit="m") = 0.27 ', f'h0_1(unit="m") = {float(np.nextafter(0.27, 1.0))!r} ', True),
    ('h0_1(unit="m") = 0.27 ', f'h0_1(unit="m") = {0.27 * (1 + 1e-6)!r} ', False),
    ('D1(unit="N.s/m") = 0.0 ', 'D1(unit="N.s/m") = 50.0 ', False),
    ("PAMArm.PAM.ForceBalancePAM pam1(", "PAMArm.PAM.GaylordPAM pam1(", False),
    ("  der(q1) = qd1;\n", "", False)])
def test_other_generated_files_compare_tokens_and_numbers(old, new, same):
    written = generate.arm_source(1)
    assert old in written
    assert generate.same_meaning(written, written.replace(old, new)) is same


def test_generated_files_are_marked():
    for path in generate.generated_files():
        assert "GENERATED by python/pamarm/modelica/generate.py" in path.read_text()


def test_public_terms_equal_mass_matrix_and_coriolis():
    """mass_matrix_payload and bias (the generator's inputs) agree with M(q) and C(q, qd) qd."""
    arm = generate.mirrored_arm(2)
    rng = np.random.default_rng(3)
    payload = arm.description.payload_mass
    for _ in range(5):
        q, qd = rng.uniform(-0.02, 0.01, arm.n_q), rng.uniform(-0.2, 0.2, arm.n_q)
        mass = np.array(arm.mass_matrix_payload(q, payload))
        assert np.allclose(mass, np.array(arm.mass_matrix(q)), rtol=1e-12, atol=0)
        bias = np.array(arm.bias(q, qd, payload)).ravel()
        assert np.allclose(bias, np.array(arm.coriolis(q, qd)) @ qd, rtol=1e-9, atol=1e-12)
    heavier = np.array(arm.mass_matrix_payload(q, payload + 0.5))
    assert np.all(np.linalg.eigvalsh(heavier - mass) >= -1e-12)
    assert np.max(np.abs(heavier - mass)) > 1e-3
