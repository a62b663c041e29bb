"""PAM actuator component: length and absolute pressure in, tension and gas volume out.

The force law is structural (one FMU per model: gaylord, force_balance, mooney_rivlin);
the preset's numbers become FMU parameters, so one FMU serves every PAM of that law.
Ports carry absolute pressure; the seed's laws take gauge pressure P = p - p_atm.
"""

from __future__ import annotations

import casadi as ca

from ..pam.geometry import braid_angle
from ..pam.actuator import actuator_force, actuator_volume, clamped_length
from ..pam.models import check_model
from ..pam.parameters import N_POWERS, PamParameters
from ..pam.presets import load_preset
from ..units import P_ATM
from .base import Component, Variable, register

DEFAULT_PRESET = "small_contractile_1cm"


def _parameter_variables(p: PamParameters) -> list:
    """FMU parameters for every numeric field of the preset (SI, with bounds)."""
    variables = [
        Variable("rest_length", "m", "rest length L0", p.rest_length, min=1e-6, display_unit="mm"),
        Variable("outer_radius", "m", "outer radius R0 at rest", p.outer_radius, min=1e-6,
                 display_unit="mm"),
        Variable("bladder_thickness", "m", "bladder thickness t0 at rest", p.bladder_thickness,
                 min=0.0, display_unit="mm"),
        Variable("braid_angle", "rad", "braid angle theta0 from the plane normal to the axis",
                 p.braid_angle, min=1e-3, max=1.57, display_unit="deg"),
        Variable("deadband_pressure", "Pa", "dead-band pressure P_DB (Seed Eq. 2.3)",
                 p.deadband_pressure, min=0.0, display_unit="kPa"),
    ]
    for k in range(N_POWERS):
        variables.append(Variable(f"stress_intercept[{k + 1}]", "Pa",
                                  f"bladder law intercept E_{k + 1}I (Seed Eq. 2.12)",
                                  p.stress_intercepts[k]))
        variables.append(Variable(f"stress_slope[{k + 1}]", "1",
                                  f"bladder law slope E_{k + 1}S (Seed Eq. 2.12)",
                                  p.stress_slopes[k]))
    variables += [Variable("c10", "Pa", "Mooney-Rivlin C10 (Seed Eq. 4.11)", p.c10),
                  Variable("c01", "Pa", "Mooney-Rivlin C01 (Seed Eq. 4.11)", p.c01),
                  Variable("p_atm", "Pa", "ambient pressure", P_ATM, min=0.0, display_unit="kPa")]
    return variables


def _symbolic_parameters(p: PamParameters, symbols: dict) -> PamParameters:
    """The preset with its numeric fields replaced by the parameter symbols."""
    return p.replace(
        rest_length=symbols["rest_length"], outer_radius=symbols["outer_radius"],
        bladder_thickness=symbols["bladder_thickness"], braid_angle=symbols["braid_angle"],
        deadband_pressure=symbols["deadband_pressure"],
        stress_intercepts=tuple(symbols[f"stress_intercept[{k + 1}]"] for k in range(N_POWERS)),
        stress_slopes=tuple(symbols[f"stress_slope[{k + 1}]"] for k in range(N_POWERS)),
        c10=symbols["c10"], c01=symbols["c01"])


@register("pam_actuator")
def pam_actuator(preset: str = DEFAULT_PRESET, model: str = "gaylord") -> Component:
    """PAM actuator: inputs L (m) and p (Pa absolute); outputs F (N, tension), V (m3), theta.

    F from pamarm.pam.actuator.actuator_force: the law (Seed Eq. 1.1 for gaylord, Eq. 2.4/3.2
    force balance, Eq. 4.26 Mooney-Rivlin) with a slack braid (zero force past free
    contraction, C2), defined at every length; V the internal gas volume (Seed Eq. 3.10,
    pamarm.pam.actuator.actuator_volume: continued positive past the bore limits), theta the
    braid angle (Seed Eq. 2.6) at the length the law is evaluated at (clamped outside its
    range). Parameters the chosen law does not use are left out; a length <= 0 is the one
    input refused.
    """
    check_model(model)
    base = load_preset(preset)
    candidates = _parameter_variables(base)
    x = ca.SX.sym("x", 0)
    u = ca.SX.sym("u", 2)
    p_all = ca.SX.sym("p", len(candidates))
    symbols = {v.name: p_all[k] for k, v in enumerate(candidates)}
    pam = _symbolic_parameters(base, symbols)
    length, pressure = u[0], u[1]
    gauge = pressure - symbols["p_atm"]
    outputs = ca.vertcat(actuator_force(pam, length, gauge, model), actuator_volume(pam, length),
                         braid_angle(pam, clamped_length(pam, length)),
                         1.0 - length / symbols["rest_length"])
    used = [k for k in range(len(candidates)) if ca.depends_on(outputs, p_all[k])]
    p = ca.vertcat(*[p_all[k] for k in used])
    parameters = [candidates[k] for k in used]
    unused = [k for k in range(len(candidates)) if k not in used]
    fixed = ca.vertcat(*[p_all[k] for k in unused]) if unused else ca.SX(0, 1)
    values = ca.DM([candidates[k].start for k in unused]) if unused else ca.DM(0, 1)

    def function(name, expression):
        expression = ca.substitute(expression, fixed, values) if unused else expression
        return ca.Function(name, [x, u, p], [expression])

    rest = base.rest_length
    return Component(
        name=f"pam_actuator_{model}",
        description=f"PAM actuator, {model} force law, preset {preset}",
        parameters=parameters,
        inputs=[Variable("L", "m", "PAM length", rest, min=0.0, display_unit="mm"),
                Variable("p", "Pa", "absolute pressure inside the PAM", P_ATM + 300e3,
                         min=0.0, display_unit="kPa")],
        outputs=[Variable("F", "N", "tension (positive pulls; extensile PAMs push)", 0.0),
                 Variable("V", "m3", "internal gas volume (Seed Eq. 3.10; continued past the "
                          "bore limits)", 0.0, display_unit="cm3"),
                 Variable("theta", "rad", "braid angle (Seed Eq. 2.6; at the clamped length "
                          "past the law's range)", 0.0, display_unit="deg"),
                 Variable("contraction", "1", "contraction 1 - L/L0", 0.0)],
        states=[],
        derivatives=function("pam_derivatives", ca.SX(0, 1)),
        outputs_fn=function("pam_outputs", outputs),
        checks=[("PAM length must be > 0",
                 function("length_positive", ca.if_else(length > 0.0, 1.0, -1.0))),
                ("absolute pressure must be >= 0", function("pressure_positive", pressure))],
        documentation=__doc__ + "\n" + (pam_actuator.__doc__ or ""),
        default_experiment=(0.0, 1.0, 1e-2),
    )
