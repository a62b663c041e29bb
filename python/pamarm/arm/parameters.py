"""The arm's physical numbers by name: how a value for `section[2].rest_length`,
`section[1].damping[3]` or `section[3].pam.E3I` reaches the description, the PAM parameters
and the damping an ArmModel is built from.

The names are those of the arm FMU's parameters (pamarm.components.arm_parameters, 1-based
sections and PAMs): `section[i].<SectionDescription field>`, `section[i].damping[j]` (PAM j
of section i, N s/m) and `section[i].pam.<PamParameters field>` with the bladder-law terms
as `E<k>I` (Pa) and `E<k>S` (Pa/Pa) of strain power k (Seed Eq. 2.12). A value is a number
in SI, a string with a unit ('26cm'), or a CasADi symbol (the FMU's tunable parameters).
"""

from __future__ import annotations

import re

from ..errors import InputError
from ..numeric import is_symbolic
from ..pam.parameters import N_POWERS
from ..units import to_si
from .description import PAMS_PER_SECTION

_NAME = re.compile(r"^section\[(\d+)\]\.(?:damping\[(\d+)\]|pam\.(\w+)|(\w+))$")

_SECTION_FIELDS = ("rest_length", "radius", "mass", "divider_mass", "divider_length",
                   "divider_centre_offset", "divider_radius", "ossicle_limit_angle",
                   "ossicle_stiffness", "ossicle_transition", "ossicle_stack_stiffness",
                   "ossicle_stack_transition", "ossicle_stack_gap", "pam_confinement")
"""Numeric fields of SectionDescription a value may replace (the structure - PAM angles,
ossicles, preset - is no parameter)."""

_PAM_FIELDS = ("rest_length", "outer_radius", "bladder_thickness", "braid_angle",
               "deadband_pressure", "c10", "c01")

_TERM = re.compile(r"^E([1-5])([IS])$")


def parameter_target(name: str, n_sections: int, field: str = "parameters") -> tuple:
    """(kind, index, attribute) of a parameter name: ("section", i, field), ("damping", k, ""),
    ("pam", i, field) or ("pam", i, "stress_intercepts[j]"); 0-based i, k, j. Unknown names
    and sections outside 1..n_sections raise InputError naming `field.name`."""
    match = _NAME.match(name) if isinstance(name, str) else None
    if match is None:
        raise InputError(f"{field}.{name}", name, "section[i].<field>, section[i].damping[j] "
                         "or section[i].pam.<field>")
    section, pam_index, pam_field, section_field = match.groups()
    i = int(section) - 1
    if not 0 <= i < n_sections:
        raise InputError(f"{field}.{name}", name, f"a section in 1..{n_sections}")
    if pam_index is not None:
        j = int(pam_index) - 1
        if not 0 <= j < PAMS_PER_SECTION:
            raise InputError(f"{field}.{name}", name, f"a PAM in 1..{PAMS_PER_SECTION}")
        return "damping", PAMS_PER_SECTION * i + j, ""
    if section_field is not None:
        if section_field not in _SECTION_FIELDS:
            raise InputError(f"{field}.{name}", name, f"a section field of {', '.join(_SECTION_FIELDS)}")
        return "section", i, section_field
    term = _TERM.match(pam_field)
    if term:
        side = "stress_intercepts" if term[2] == "I" else "stress_slopes"
        return "pam", i, f"{side}[{int(term[1]) - 1}]"
    if pam_field not in _PAM_FIELDS:
        raise InputError(f"{field}.{name}", name, f"a PAM field of {', '.join(_PAM_FIELDS)} or "
                         f"E1I..E{N_POWERS}I, E1S..E{N_POWERS}S")
    return "pam", i, pam_field


def with_values(description, pams: list, damping: list, values: dict, field: str = "parameters"):
    """(description, pams, damping) with the named values in place of their numbers; values
    with units are converted, numbers are validated by the description and the PAM
    parameters (InputError naming the field)."""
    sections = [dict() for _ in description.sections]
    pam_changes = [dict() for _ in description.sections]
    terms = [{"stress_intercepts": list(p.stress_intercepts),
              "stress_slopes": list(p.stress_slopes)} for p in pams]
    damping = list(damping)
    for name, value in values.items():
        kind, index, attribute = parameter_target(name, description.n_sections, field)
        if not is_symbolic(value):
            value = to_si(value, f"{field}.{name}")
            if isinstance(value, str) or isinstance(value, bool) or not isinstance(value, (int, float)):
                raise InputError(f"{field}.{name}", value, "a number (SI) or a quantity with a unit")
            value = float(value)
        if kind == "damping":
            damping[index] = value
        elif kind == "section":
            sections[index][attribute] = value
        elif attribute.endswith("]"):
            side, j = attribute[:-1].split("[")
            terms[index][side][int(j)] = value
        else:
            pam_changes[index][attribute] = value
    changed_sections, changed_pams = [], []
    for i, (section, pam) in enumerate(zip(description.sections, pams)):
        prefix = f"{field}.section[{i + 1}]"
        try:
            changed_sections.append(section.replace(**sections[i]))
        except InputError as error:
            raise InputError(f"{prefix}.{error.field.rpartition('.')[2]}", error.value,
                             error.expected) from None
        try:
            changed_pams.append(pam.replace(**pam_changes[i], **{
                side: tuple(v) for side, v in terms[i].items()}))
        except InputError as error:
            raise InputError(f"{prefix}.pam.{error.field}", error.value, error.expected) from None
    return description.replace(sections=tuple(changed_sections)), changed_pams, damping
