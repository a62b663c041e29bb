"""PAMArm Modelica components translated by pymoca equal the project's CasADi models.

Each model is compared at random states, inputs and parameters; the largest relative
residual must stay below 1e-9 (see pamarm.modelica.equivalence for the definition).
"""

import casadi as ca
import numpy as np
import pytest

from pamarm.components.pam_actuator import pam_actuator
from pamarm.components.pneumatics import (chamber_component, compressor_supply_component,
                                          proportional_valve_component,
                                          regulated_supply_component)
from pamarm.modelica import translate
from pamarm.modelica.equivalence import Reference, compare, pam_modifiers
from pamarm.pam.actuator import actuator_force, actuator_volume
from pamarm.pam.geometry import braid_length
from pamarm.pam.parameters import PamParameters
from pamarm.pam.presets import load_preset
from pamarm.pneumatics.chamber import ChamberParameters
from pamarm.units import P_ATM

TOLERANCE = 1e-9
SAMPLES = 300
PAM = load_preset("small_contractile_1cm")


def _report(reference, model_name, **options):
    report = compare(reference, translate(model_name), samples=SAMPLES, **options)
    print(report)
    return report


def test_valve_equals_casadi_component_in_all_flow_regimes():
    ranges = {"spool": (-1.2, 1.2), "u": (-1.5, 1.5), "p_supply": (0.9e5, 7e5),
              "p_chamber": (0.9e5, 7e5), "b": (0.05, 0.6), "r_lam": (0.97, 0.999),
              "C": (1e-9, 1e-8), "m": (0.4, 0.7), "T": (270.0, 320.0)}
    report = _report(proportional_valve_component(), "PAMArm.Components.ProportionalValve",
                     ranges=ranges)
    assert report.worst < TOLERANCE
    assert report.names["C"] == "valve.C" and report.names["spool"] == "valve.spool"


@pytest.mark.parametrize("preset, where", [("small_contractile_1cm", "inside"),
                                           ("large_extensile_2p5cm", "inside"),
                                           ("small_contractile_1cm", "everywhere")])
def test_chamber_equals_casadi_component(preset, where):
    """Inside the law's range, and from 0.05 L0 to past the braid length B (the volume's
    continuation, pamarm.pam.actuator.actuator_volume)."""
    pam = load_preset(preset)
    lengths = (0.9 * pam.rest_length, 1.02 * pam.rest_length) if where == "inside" \
        else (0.05 * pam.rest_length, 1.3 * braid_length(pam))
    ranges = {"pressure": (1e5, 7e5), "gained_mass": (0.0, 1e-3), "m_flow": (-1e-3, 1e-3),
              "L": lengths, "L_dot": (-0.1, 0.1), "n": (1.0, 1.4), "V_tubing": (0.0, 1e-6),
              "V_dead": (0.0, 1e-6), "T": (270.0, 320.0)}
    report = _report(chamber_component(ChamberParameters(pam=pam)),
                     "PAMArm.Components.PamChamber", ranges=ranges,
                     fixed=pam_modifiers(pam, "chamber."))
    assert report.worst < TOLERANCE


def test_rigid_chamber_equals_casadi_component():
    chamber = ChamberParameters(pam=None, tubing_volume=2e-6, dead_volume=1e-6)
    ranges = {"pressure": (1e5, 7e5), "m_flow": (-1e-3, 1e-3), "L": (0.1, 0.3),
              "V_tubing": (1e-7, 1e-5), "V_dead": (1e-7, 1e-5)}
    report = _report(chamber_component(chamber), "PAMArm.Components.PamChamber",
                     ranges=ranges, fixed={"chamber.rigid": 1.0})
    assert report.worst < TOLERANCE


def test_supplies_equal_casadi_components():
    regulated = _report(regulated_supply_component(), "PAMArm.Components.RegulatedSupply",
                        ranges={"m_flow": (-1e-3, 1e-3), "p_set": (2e5, 8e5)})
    compressor = _report(compressor_supply_component(), "PAMArm.Components.CompressorSupply",
                         ranges={"tank_pressure": (1e5, 7e5), "m_flow": (0.0, 1e-4),
                                 "V_tank": (1e-4, 1e-3), "free_flow": (1e-5, 1e-4)})
    assert regulated.worst < TOLERANCE and compressor.worst < TOLERANCE


def _pam_reference(model, thickness_term=False):
    """PAM actuator force and volume of pamarm.pam as Functions of (L, p) and the PAM parameters."""
    names = ["L0", "R0", "t0", "theta0", "P_DB", *[f"E{i}I" for i in range(1, 6)],
             *[f"E{i}S" for i in range(1, 6)], "c10", "c01"]
    p = ca.SX.sym("p", len(names))
    sym = dict(zip(names, ca.vertsplit(p)))
    pam = PamParameters(
        name="symbolic", rest_length=sym["L0"], outer_radius=sym["R0"],
        bladder_thickness=sym["t0"], braid_angle=sym["theta0"], deadband_pressure=sym["P_DB"],
        stress_intercepts=tuple(sym[f"E{i}I"] for i in range(1, 6)),
        stress_slopes=tuple(sym[f"E{i}S"] for i in range(1, 6)),
        thickness_term=thickness_term, c10=sym["c10"], c01=sym["c01"])
    u = ca.SX.sym("u", 2)
    L, p_abs = u[0], u[1]
    y = ca.vertcat(actuator_force(pam, L, p_abs - P_ATM, model), actuator_volume(pam, L))
    x = ca.SX(0, 1)
    start = {n: v for n, v in pam_modifiers(PAM).items() if n in names}
    start.update(L=0.95 * PAM.rest_length, p=P_ATM + 3e5)
    return Reference([], ["L", "p"], [f"pam.{n}" for n in names], ["F", "V"],
                     ca.Function("none", [x, u, p], [ca.SX(0, 1)]),
                     ca.Function("pam", [x, u, p], [y]),
                     {**{f"pam.{n}": v for n, v in start.items() if n in names},
                      "L": start["L"], "p": start["p"]})


PAM_RANGES = {"L": (0.02, 0.35),   # past both bore limits and the braid length (0.293 m)
               "p": (P_ATM, P_ATM + 6.2e5),
              "pam.L0": (0.265, 0.275), "pam.R0": (0.0048, 0.0052),
              "pam.t0": (0.0006, 0.001), "pam.theta0": (1.12, 1.2),
              "pam.P_DB": (0.0, 8e4), "pam.c10": (1e5, 3e5), "pam.c01": (5e4, 2e5),
              **{f"pam.E{i}I": (0.0, 2e6) for i in range(1, 6)},
              **{f"pam.E{i}S": (0.0, 2.0) for i in range(1, 6)}}


@pytest.mark.parametrize("model, modelica, thickness_term", [
    ("gaylord", "PamGaylord", False),
    ("force_balance", "PamForceBalance", False),
    ("force_balance", "PamForceBalance", True),
    ("mooney_rivlin", "PamMooneyRivlin", False)])
def test_pam_force_models_equal_pamarm_pam(model, modelica, thickness_term):
    reference = _pam_reference(model, thickness_term)
    translated = translate(f"PAMArm.Components.{modelica}")
    own = [n for n in reference.parameters if n in translated.parameters]
    reference = Reference([], reference.inputs, own, reference.outputs, reference.derivatives,
                          _restrict(reference, own), reference.start)
    report = compare(reference, translated, samples=SAMPLES, ranges=PAM_RANGES,
                     fixed={"pam.thickness_term": float(thickness_term)})
    print(report)
    assert report.worst < TOLERANCE
    assert np.isfinite(report.worst)


def _restrict(reference, parameters):
    """The reference output Function with the parameters not in `parameters` at start."""
    x, u = ca.SX(0, 1), ca.SX.sym("u", len(reference.inputs))
    p = ca.SX.sym("p", len(parameters))
    full = [p[parameters.index(n)] if n in parameters else reference.start[n]
            for n in reference.parameters]
    return ca.Function("pam_own", [x, u, p], [reference.outputs_fn(x, u, ca.vertcat(*full))])


def test_comparison_detects_a_different_force_law():
    """The check is not vacuous: Gaylord's law against the force-balance reference fails."""
    reference = _pam_reference("force_balance")
    translated = translate("PAMArm.Components.PamGaylord")
    own = [n for n in reference.parameters if n in translated.parameters]
    reference = Reference([], reference.inputs, own, reference.outputs, reference.derivatives,
                          _restrict(reference, own), reference.start)
    report = compare(reference, translated, samples=50, ranges=PAM_RANGES)
    assert report.residuals["F"] > 1e-3
    assert report.residuals["V"] < TOLERANCE


ACTUATOR_NAMES = {"rest_length": "pam.L0", "outer_radius": "pam.R0", "bladder_thickness": "pam.t0",
                  "braid_angle": "pam.theta0", "deadband_pressure": "pam.P_DB", "c10": "pam.c10",
                  "c01": "pam.c01", "p_atm": "pam.p_atm",
                  **{f"stress_intercept[{i}]": f"pam.E{i}I" for i in range(1, 6)},
                  **{f"stress_slope[{i}]": f"pam.E{i}S" for i in range(1, 6)}}
"""pam_actuator (FMU) parameter -> Modelica parameter of PAMArm.Components.Pam*."""


@pytest.mark.parametrize("model, modelica", [
    ("gaylord", "PamGaylord"), ("force_balance", "PamForceBalance"),
    ("mooney_rivlin", "PamMooneyRivlin")])
def test_pam_interfaces_equal_pam_actuator_component(model, modelica):
    """The Modelica PAM interfaces say what the pam_actuator FMU component says: F, V,
    theta and contraction at random lengths, pressures and PAM parameters."""
    component = pam_actuator(preset="small_contractile_1cm", model=model)
    ranges = {name: PAM_RANGES[target] for name, target in ACTUATOR_NAMES.items()
              if target in PAM_RANGES}
    ranges.update(L=PAM_RANGES["L"], p=PAM_RANGES["p"], p_atm=(0.9e5, 1.05e5))
    report = compare(component, translate(f"PAMArm.Components.{modelica}"), samples=SAMPLES,
                     ranges=ranges, names=ACTUATOR_NAMES,
                     fixed={"pam.thickness_term": float(PAM.thickness_term)})
    print(report)
    assert set(report.residuals) == {"F", "V", "theta", "contraction"}
    assert report.worst < TOLERANCE
