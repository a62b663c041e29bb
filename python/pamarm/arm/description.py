"""The arm as data: sections of three PAMs, dividers, ossicles, payload, gravity (SI).

The default is the seed's three-section arm (Ch. 5-6) in python/pamarm/data/arm_default.toml.
Dictionaries (TOML) may carry units as strings ('27cm', '5g', '120deg'); the dataclasses
hold SI values and radians. Bad values raise InputError naming the field, e.g.
"sections[1].divider_mass=-0.01: expected a number >= 0".
"""

import math
import tomllib
from dataclasses import asdict, dataclass, field, fields, replace
from importlib import resources

from ..errors import (InputError, require_bool, require_finite, require_integer, require_nonnegative,
                      require_positive)
from ..numeric import is_symbolic
from ..units import G_STANDARD, parse_quantity

PAMS_PER_SECTION = 3
"""PAMs in every bending section: generalized coordinate k = PAMS_PER_SECTION i + j is the
length change of PAM j of section i (0-based), so k // PAMS_PER_SECTION is its section."""

PAYLOAD_PLACES = ("divider_centre", "tip")
"""Where the payload hangs: centre of the last divider (seed Sec. 5.4) or its far end."""

_MIN_PAM_SEPARATION = math.radians(1.0)


@dataclass(frozen=True)
class SectionDescription:
    """One bending section (three PAMs between two plates) and the rigid divider after it.

    rest_length: section length h_i0 at q = 0 (m); the PAM length is h_i0 + q_ij.
    radius: PAM attachment radius r_i (m). pam_angles: phi_ij of PAMs 1..3 on the plate (rad).
    mass: bending section m_i (kg, uniform along s, ossicles included, Sec. 6.2).
    divider_mass M_i (kg), divider_length (m, base of next section = its far end),
    divider_centre_offset (m, from the end of the bending section to the divider's CoG),
    divider_radius (m, for the optional rotational inertia of a solid cylinder).
    ossicles: bending limit present; ossicle_limit_angle (rad, ~45 deg, Sec. 5.2),
    ossicle_stiffness (N m/rad once engaged), ossicle_transition (rad, smoothing width);
    the stack's axial contact (pamarm.arm.ossicles): ossicle_stack_stiffness (N/m once
    engaged), ossicle_stack_transition (m, compliant engagement width), ossicle_stack_gap
    (m, rest length minus stack length: > 0 a stack shorter than the PAMs, < 0 a stack
    that pre-stretches them; the seed gives no number). pam_confinement: the buckling load
    of an unbraced PAM's tube inside its braid in units of the free tube's Euler load
    (pamarm.arm.buckling; calibrated on seed Sec. 5.5).
    """

    rest_length: float = 0.27
    radius: float = 0.016
    pam_angles: tuple = (0.0, 2.0 * math.pi / 3.0, 4.0 * math.pi / 3.0)
    pam_preset: str = "small_contractile_1cm"
    mass: float = 0.005
    divider_mass: float = 0.018
    divider_length: float = 0.02
    divider_centre_offset: float = 0.01
    divider_radius: float = 0.025
    ossicles: bool = True
    ossicle_limit_angle: float = math.pi / 4.0
    ossicle_stiffness: float = 20.0
    ossicle_transition: float = 0.05
    ossicle_stack_stiffness: float = 2.0e4
    ossicle_stack_transition: float = 1.0e-3
    ossicle_stack_gap: float = 0.0
    pam_confinement: float = 14.0

    def __post_init__(self):
        _validate_section({f.name: getattr(self, f.name) for f in fields(self)}, "section")
        object.__setattr__(self, "pam_angles", tuple(float(a) for a in self.pam_angles))

    def replace(self, **changes) -> "SectionDescription":
        """A copy with some fields changed (validated)."""
        return replace(self, **changes)

    @classmethod
    def from_dict(cls, data: dict, field_name: str = "section") -> "SectionDescription":
        """Build from a mapping; numbers may carry units ('27cm', '5g', '120deg')."""
        return cls(**_parse_section(data, field_name))

    def to_dict(self) -> dict:
        """SI values and radians, loadable by from_dict."""
        data = asdict(self)
        data["pam_angles"] = list(self.pam_angles)
        return data


_SECTION_DIMENSIONS = {
    "rest_length": "length", "radius": "length", "mass": "mass",
    "divider_mass": "mass", "divider_length": "length", "divider_centre_offset": "length",
    "divider_radius": "length", "ossicle_limit_angle": "angle",
    "ossicle_stiffness": "dimensionless", "ossicle_transition": "angle",
    "ossicle_stack_stiffness": "dimensionless", "ossicle_stack_transition": "length",
    "ossicle_stack_gap": "length", "pam_confinement": "dimensionless",
}


def _parse_section(data, prefix: str) -> dict:
    """Field values of a section mapping in SI, naming the field of any bad value."""
    if not isinstance(data, dict):
        raise InputError(prefix, data, "a table of section fields")
    known = {f.name for f in fields(SectionDescription)}
    values = {}
    for key, value in data.items():
        name = f"{prefix}.{key}"
        if key not in known:
            raise InputError(name, value, f"a known field ({', '.join(sorted(known))})")
        if key in _SECTION_DIMENSIONS:
            values[key] = parse_quantity(value, _SECTION_DIMENSIONS[key], name)
        elif key == "pam_angles":
            if not isinstance(value, (list, tuple)) or len(value) != PAMS_PER_SECTION:
                raise InputError(name, value, f"a list of {PAMS_PER_SECTION} angles")
            values[key] = tuple(parse_quantity(a, "angle", f"{name}[{j}]")
                                for j, a in enumerate(value))
        elif key == "ossicles":
            values[key] = require_bool(name, value)
        else:
            if not isinstance(value, str) or not value:
                raise InputError(name, value, "a PAM preset name")
            values[key] = value
    _validate_section({**_defaults(), **values}, prefix)
    return values


def _defaults() -> dict:
    """Default field values of SectionDescription."""
    return {f.name: f.default for f in fields(SectionDescription)}


def _validate_section(v: dict, prefix: str) -> None:
    """Raise InputError naming prefix.field for the first bad field of a section. Fields
    holding CasADi symbols (the tunable parameters of the arm FMU, whose ranges the FMU
    checks) are not validated."""
    for name in ("rest_length", "radius", "divider_radius", "ossicle_limit_angle",
                 "ossicle_transition", "ossicle_stack_transition", "pam_confinement"):
        if not is_symbolic(v[name]):
            require_positive(f"{prefix}.{name}", v[name])
    for name in ("mass", "divider_mass", "divider_length", "divider_centre_offset",
                 "ossicle_stiffness", "ossicle_stack_stiffness"):
        if not is_symbolic(v[name]):
            require_nonnegative(f"{prefix}.{name}", v[name])
    if not is_symbolic(v["ossicle_stack_gap"], v["rest_length"]):
        require_finite(f"{prefix}.ossicle_stack_gap", v["ossicle_stack_gap"])
        if v["ossicle_stack_gap"] >= v["rest_length"]:
            raise InputError(f"{prefix}.ossicle_stack_gap", v["ossicle_stack_gap"],
                             f"a gap below the rest length {v['rest_length']} m")
    if not is_symbolic(v["divider_centre_offset"], v["divider_length"]) \
            and v["divider_centre_offset"] > v["divider_length"]:
        raise InputError(f"{prefix}.divider_centre_offset", v["divider_centre_offset"],
                         f"a number <= divider_length ({v['divider_length']})")
    angles = v["pam_angles"]
    if not isinstance(angles, (list, tuple)) or len(angles) != PAMS_PER_SECTION:
        raise InputError(f"{prefix}.pam_angles", angles, f"{PAMS_PER_SECTION} angles in rad")
    angles = [require_finite(f"{prefix}.pam_angles[{j}]", a) for j, a in enumerate(angles)]
    for j in range(PAMS_PER_SECTION):
        for k in range(j + 1, PAMS_PER_SECTION):
            gap = abs(math.remainder(angles[j] - angles[k], 2.0 * math.pi))
            if gap < _MIN_PAM_SEPARATION:
                raise InputError(f"{prefix}.pam_angles", tuple(angles),
                                 "three distinct angles (at least 1 deg apart)")
    if not isinstance(v["ossicles"], bool):
        raise InputError(f"{prefix}.ossicles", v["ossicles"], "true or false")
    if not isinstance(v["pam_preset"], str) or not v["pam_preset"]:
        raise InputError(f"{prefix}.pam_preset", v["pam_preset"], "a PAM preset name")


@dataclass(frozen=True)
class ArmDescription:
    """N >= 1 sections from the base (section 1, proximal) to the tip, plus loads.

    payload_mass (kg) hangs at payload_at ("divider_centre" of the last divider, as the
    seed's weights, or "tip"); gravity is a vector in the base frame (m/s^2; the seed's
    arm hangs, gravity along +z0, Fig. 6.1); pam_model names the force law of every PAM.
    """

    sections: tuple = field(default_factory=lambda: (SectionDescription(),))
    payload_mass: float = 0.0
    payload_at: str = "divider_centre"
    gravity: tuple = (0.0, 0.0, G_STANDARD)
    pam_model: str = "force_balance"
    name: str = "arm"

    def __post_init__(self):
        if not isinstance(self.sections, (list, tuple)) or len(self.sections) < 1:
            raise InputError("sections", self.sections, "at least one section")
        for i, section in enumerate(self.sections):
            if not isinstance(section, SectionDescription):
                raise InputError(f"sections[{i}]", section, "a SectionDescription")
        object.__setattr__(self, "sections", tuple(self.sections))
        require_nonnegative("payload_mass", self.payload_mass)
        if self.payload_at not in PAYLOAD_PLACES:
            raise InputError("payload_at", self.payload_at, f"one of {PAYLOAD_PLACES}")
        if not isinstance(self.gravity, (list, tuple)) or len(self.gravity) != 3:
            raise InputError("gravity", self.gravity, "3 components in m/s^2")
        object.__setattr__(self, "gravity", tuple(
            require_finite(f"gravity[{k}]", g) for k, g in enumerate(self.gravity)))
        if not isinstance(self.pam_model, str) or not self.pam_model:
            raise InputError("pam_model", self.pam_model, "a PAM force model name")

    @property
    def n_sections(self) -> int:
        """Number of sections N."""
        return len(self.sections)

    @property
    def n_q(self) -> int:
        """Number of generalized coordinates, 3 N (one length change per PAM)."""
        return PAMS_PER_SECTION * len(self.sections)

    def replace(self, **changes) -> "ArmDescription":
        """A copy with some fields changed (validated)."""
        return replace(self, **changes)

    @classmethod
    def from_dict(cls, data: dict) -> "ArmDescription":
        """Build from a mapping such as the TOML file; numbers may carry units."""
        if not isinstance(data, dict):
            raise InputError("arm", data, "a table with sections, payload_mass, gravity, ...")
        known = {f.name for f in fields(cls)}
        for key, value in data.items():
            if key not in known:
                raise InputError(key, value, f"a known field ({', '.join(sorted(known))})")
        sections = data.get("sections")
        if not isinstance(sections, (list, tuple)) or len(sections) < 1:
            raise InputError("sections", sections, "a list of at least one section table")
        values = dict(data)
        values["sections"] = tuple(SectionDescription.from_dict(s, f"sections[{i}]")
                                   for i, s in enumerate(sections))
        if "payload_mass" in values:
            values["payload_mass"] = parse_quantity(values["payload_mass"], "mass",
                                                    "payload_mass")
        if "gravity" in values:
            gravity = values["gravity"]
            if not isinstance(gravity, (list, tuple)) or len(gravity) != 3:
                raise InputError("gravity", gravity, "3 components in m/s^2")
            values["gravity"] = tuple(parse_quantity(g, "dimensionless", f"gravity[{k}]")
                                      for k, g in enumerate(gravity))
        return cls(**values)

    def to_dict(self) -> dict:
        """SI values and radians, loadable by from_dict."""
        return {"name": self.name, "payload_mass": self.payload_mass,
                "payload_at": self.payload_at, "gravity": list(self.gravity),
                "pam_model": self.pam_model,
                "sections": [s.to_dict() for s in self.sections]}


def load_arm(path) -> ArmDescription:
    """Read an arm description from a TOML file ([arm] table or top level, [[sections]])."""
    try:
        with open(path, "rb") as handle:
            data = tomllib.load(handle)
    except OSError as error:
        raise InputError("arm file", str(path), f"a readable TOML file ({error.strerror})")
    except tomllib.TOMLDecodeError as error:
        raise InputError("arm file", str(path), f"valid TOML ({error})") from None
    return _arm_from_toml(data)


def _arm_from_toml(data: dict) -> ArmDescription:
    """ArmDescription from parsed TOML: an optional [arm] table plus [[sections]]."""
    merged = dict(data.get("arm", {}))
    merged.update({k: v for k, v in data.items() if k != "arm"})
    return ArmDescription.from_dict(merged)


def with_ossicles(description: ArmDescription, ossicles: bool = True) -> ArmDescription:
    """The same arm with the ossicle structure in every section, or removed (Seed Sec. 5.4)."""
    require_bool("ossicles", ossicles)
    return description.replace(sections=tuple(s.replace(ossicles=ossicles)
                                              for s in description.sections))


def default_arm(n_sections: int = 3) -> ArmDescription:
    """The seed's arm (data/arm_default.toml) with n_sections >= 1 sections.

    Sections beyond the listed ones continue the alternation of the last two (the seed's
    sections 1 and 3 alike, section 2 rotated so that PAM i2 lies on the negative x axis).
    """
    require_integer("n_sections", n_sections, 1)
    text = resources.files("pamarm").joinpath("data/arm_default.toml").read_text()
    arm = _arm_from_toml(tomllib.loads(text))
    listed = arm.sections
    sections = [listed[i] if i < len(listed)
                else listed[len(listed) - 2 + (i - len(listed)) % 2] if len(listed) > 1
                else listed[0] for i in range(n_sections)]
    return arm.replace(sections=tuple(sections))
