"""The tunable physical parameters of the arm FMU: what a tool user may change without a rebuild.

Per section i (1-based names): its geometry and masses (rest length h_i0, attachment
radius r_i, bending-section and divider masses, divider length and centre), its ossicle
limit (engagement angle, stiffness, transition width; sections with ossicles only) or the
confinement of its unbraced PAMs' buckling tubes (sections without ossicles), the
viscous damping of each of its PAMs, and the coefficients of its PAM's force law (those
the arm's pam_model uses, from the section's preset: L0, R0, t0, theta0, and the dead band
and the bladder-law terms E_iI, E_iS present in the preset for force_balance, C10 and C01
for mooney_rivlin; Seed Eqs. 2.4-2.12, 3.2, 4.26). The payload stays an input.

`tunable_parameters(build)` lists them with units, defaults (the build's numbers), and
ranges; `symbolic_arm(build, symbols)` is the build's ArmModel with these symbols in place
of the numbers (the structure - sections, PAM angles, which terms exist - stays that of
the build), so that the FMU's generated C reads them from its parameter vector.
`range_checks(tunables, symbols)` are the checks that the FMU's min/max cannot say (a
bound that must not be reached, two parameters compared), in the Component's checks form.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import casadi as ca

from ..arm.build import ArmBuild
from ..arm.description import PAMS_PER_SECTION
from ..arm.dynamics import ArmModel
from ..pam.parameters import N_POWERS
from .base import Variable


@dataclass(frozen=True)
class Tunable:
    """One FMU parameter of the arm (its name says where its value goes:
    pamarm.arm.parameters). open_min / open_max: the bound of the variable must itself be
    refused (a length of 0), checked by range_checks.
    """

    variable: Variable
    open_min: bool = False
    open_max: bool = False


_SECTION_FIELDS = (
    # field, unit, display unit, description, open minimum
    ("rest_length", "m", "mm", "rest length h0 (PAM length at q = 0)", True),
    ("radius", "m", "mm", "PAM attachment radius r", True),
    ("mass", "kg", "g", "bending-section mass (ossicles included)", False),
    ("divider_mass", "kg", "g", "divider mass", False),
    ("divider_length", "m", "mm", "divider length", False),
    ("divider_centre_offset", "m", "mm", "distance from the section end to the divider's "
                                         "centre of gravity", False),
)

_OSSICLE_FIELDS = (
    ("ossicle_limit_angle", "rad", "deg", "bending angle where the ossicles engage", True),
    ("ossicle_stiffness", "N.m/rad", None, "ossicle bending stiffness once engaged", False),
    ("ossicle_transition", "rad", "deg", "width of the ossicles' engagement", True),
)

_STACK_FIELDS = (
    ("ossicle_stack_stiffness", "N/m", None, "axial stiffness of the ossicle stack once "
                                            "engaged", False),
    ("ossicle_stack_transition", "m", "mm", "width of the ossicle stack's engagement", True),
    ("ossicle_stack_gap", "m", "mm", "rest length minus ossicle stack length (< 0: the stack "
                                     "pre-stretches the PAMs)", None),
)
"""Of sections with ossicles in a build with contact (pamarm.arm.ossicles); the seed gives
no number for them (docs/arm_statics.md)."""

_UNBRACED_FIELDS = (
    ("pam_confinement", "1", None, "buckling load of the unbraced PAMs' tubes inside their "
                                   "braids, in Euler loads of the free tube", True),
)
"""Of sections without ossicles in a build with buckling (pamarm.arm.buckling)."""

_PAM_GEOMETRY = (
    ("rest_length", "m", "mm", "PAM rest length L0", True),
    ("outer_radius", "m", "mm", "PAM outer radius R0", True),
    ("bladder_thickness", "m", "mm", "PAM bladder thickness t0", False),
)


def _law_fields(pam, pam_model: str) -> list:
    """(field, name, unit, display, description) of the force-law coefficients pam_model
    reads beyond the geometry: the dead band and the bladder-law terms present in the
    preset (Seed Eqs. 2.3, 2.12), or C10 and C01 (Seed Eq. 4.11)."""
    if pam_model == "force_balance":
        fields = [("deadband_pressure", "deadband_pressure", "Pa", "kPa",
                   "PAM dead-band pressure P_DB")]
        for i in range(N_POWERS):
            if i + 1 in pam.stress_powers:
                fields.append((f"stress_intercepts[{i}]", f"E{i + 1}I", "Pa", "kPa",
                               f"bladder-law intercept E{i + 1}I (strain power {i + 1})"))
                fields.append((f"stress_slopes[{i}]", f"E{i + 1}S", "1", None,
                               f"bladder-law pressure slope E{i + 1}S (strain power {i + 1})"))
        return fields
    if pam_model == "mooney_rivlin":
        return [("c10", "c10", "Pa", "kPa", "Mooney-Rivlin coefficient C10"),
                ("c01", "c01", "Pa", "kPa", "Mooney-Rivlin coefficient C01")]
    return []


def _pam_value(pam, field: str) -> float:
    """The number a PAM field (or one stress term "stress_slopes[j]") holds."""
    if field.endswith("]"):
        name, j = field[:-1].split("[")
        return getattr(pam, name)[int(j)]
    return getattr(pam, field)


def tunable_parameters(build: ArmBuild) -> list:
    """The arm FMU's physical parameters of a build, in their value-reference order."""
    model = build.model()
    tunables = []
    for i, section in enumerate(model.description.sections):
        prefix = f"section[{i + 1}]"
        fields = _SECTION_FIELDS + (
            _OSSICLE_FIELDS + (_STACK_FIELDS if build.contact else ()) if section.ossicles
            else _UNBRACED_FIELDS if build.buckling else ())
        for field, unit, display, text, open_min in fields:
            bounds = {} if open_min is None else {"min": 0.0}   # None: a signed length
            tunables.append(Tunable(
                Variable(f"{prefix}.{field}", unit, f"{text} of section {i + 1}",
                         getattr(section, field), display_unit=display, **bounds),
                open_min=bool(open_min)))
        for j in range(PAMS_PER_SECTION):
            k = PAMS_PER_SECTION * i + j
            tunables.append(Tunable(
                Variable(f"{prefix}.damping[{j + 1}]", "N.s/m",
                         f"viscous damping of PAM {j + 1} of section {i + 1}",
                         float(model.damping[k]), min=0.0)))
        pam = model.pams[i]
        for field, unit, display, text, open_min in _PAM_GEOMETRY:
            tunables.append(Tunable(
                Variable(f"{prefix}.pam.{field}", unit, f"{text} of section {i + 1} "
                         f"(preset {section.pam_preset})", getattr(pam, field), min=0.0,
                         display_unit=display), open_min=open_min))
        tunables.append(Tunable(
            Variable(f"{prefix}.pam.braid_angle", "rad", f"PAM braid angle theta0 of section "
                     f"{i + 1}, from the plane perpendicular to the axis (preset "
                     f"{section.pam_preset})", pam.braid_angle, min=0.0, max=0.5 * math.pi,
                     display_unit="deg"), open_min=True, open_max=True))
        for field, name, unit, display, text in _law_fields(pam, model.description.pam_model):
            bounds = {"min": 0.0} if field == "deadband_pressure" else {}
            tunables.append(Tunable(
                Variable(f"{prefix}.pam.{name}", unit, f"{text} of section {i + 1} (preset "
                         f"{section.pam_preset})", _pam_value(pam, field), display_unit=display,
                         **bounds)))
    return tunables


def symbolic_arm(build: ArmBuild, tunables: list, symbols) -> ArmModel:
    """The build's ArmModel with symbols[n] in place of the number of tunables[n]; its
    Functions take the symbols as their last input (ArmModel parameters)."""
    return build.model(values={t.variable.name: symbols[n] for n, t in enumerate(tunables)},
                       symbols=ca.vertcat(*[symbols[n] for n in range(len(tunables))]))


def range_checks(tunables: list, symbols, x, u, p) -> list:
    """(message, Function (x, u, p) -> margin >= 0) for what the FMU's min/max cannot refuse:
    open bounds (a length of 0, a braid angle of 90 deg), a bladder as thick as the PAM's
    radius, a divider centre beyond the divider and an ossicle stack gap as long as the
    section."""
    by_name = {t.variable.name: symbols[n] for n, t in enumerate(tunables)}
    checks = []
    for n, tunable in enumerate(tunables):
        v, variable = symbols[n], tunable.variable
        unit = "" if variable.unit == "1" else f" {variable.unit}"
        if tunable.open_min:
            checks.append((f"parameter {variable.name} must be above {variable.min:g}{unit}",
                           ca.if_else(v > variable.min, 1.0, -1.0)))
        if tunable.open_max:
            checks.append((f"parameter {variable.name} must be below {variable.max:g}{unit}",
                           ca.if_else(v < variable.max, 1.0, -1.0)))
    for name in by_name:
        if name.endswith(".pam.bladder_thickness"):
            radius = name.replace("bladder_thickness", "outer_radius")
            checks.append((f"parameter {name} must be below {radius}",
                           ca.if_else(by_name[name] < by_name[radius], 1.0, -1.0)))
        if name.endswith(".divider_centre_offset"):
            length = name.replace("divider_centre_offset", "divider_length")
            checks.append((f"parameter {name} must not exceed {length}",
                           by_name[length] - by_name[name]))
        if name.endswith(".ossicle_stack_gap"):
            length = name.replace("ossicle_stack_gap", "rest_length")
            checks.append((f"parameter {name} must be below {length}",
                           ca.if_else(by_name[name] < by_name[length], 1.0, -1.0)))
    return [(message, ca.Function(f"arm_parameter_check_{k}", [x, u, p], [margin]))
            for k, (message, margin) in enumerate(checks)]
