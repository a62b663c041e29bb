"""Units: the one place that knows them, so that every number inside pamarm is SI.

Everything inside pamarm is SI (Pa, m, N, kg, s, rad); units appear only at the edges:
- quantities written by people ('414kPa', '60psi', '27cm', a bare number is SI):
  `parse_quantity` (by physical dimension), `quantity` (to a named unit), `to_si`;
- results shown to people: `to_unit`;
- FMU variables and connections: `parse_unit` turns a unit string ('kPa', 'kg/s', 'm3',
  'N.m', 'rad/s2') into SI exponents and a factor, `unit_from_definitions` lets an FMU's
  UnitDefinitions win, and `conversion` gives the linear map between two units, refused
  when their dimensions differ so that no value crosses a connection silently wrong.
Unit strings are case-sensitive as in SI ('mPa' is milli, 'MPa' is mega); for a quantity of
a known dimension the common units also match case-insensitively ('414kpa').
"""

import math
import re
from dataclasses import dataclass

from .errors import InputError

P_ATM = 101325.0
"""Standard atmosphere in Pa: absolute = gauge + P_ATM (FMU and Modelica ports)."""

G_STANDARD = 9.80665
"""Standard gravity in m/s^2."""

BASE_NAMES = ("kg", "m", "s", "A", "K", "mol", "cd", "rad")
"""SI base units in the order of FMI's BaseUnit element."""


@dataclass(frozen=True)
class SiUnit:
    """A unit as SI dimension exponents (in BASE_NAMES order) with value_SI = factor * value + offset."""

    exponents: tuple
    factor: float = 1.0
    offset: float = 0.0

    def __mul__(self, other):
        return SiUnit(tuple(a + b for a, b in zip(self.exponents, other.exponents)),
                      self.factor * other.factor)

    def __pow__(self, power):
        return SiUnit(tuple(a * power for a in self.exponents), self.factor ** power)


def _dim(**exponents) -> tuple:
    return tuple(exponents.get(name, 0) for name in BASE_NAMES)


_PRESSURE = _dim(kg=1, m=-1, s=-2)
_FORCE = _dim(kg=1, m=1, s=-2)
_SYMBOLS = {
    "1": SiUnit(_dim()), "%": SiUnit(_dim(), 0.01),
    "kg": SiUnit(_dim(kg=1)), "g": SiUnit(_dim(kg=1), 1e-3), "lb": SiUnit(_dim(kg=1), 0.45359237),
    "m": SiUnit(_dim(m=1)), "in": SiUnit(_dim(m=1), 0.0254), "ft": SiUnit(_dim(m=1), 0.3048),
    "s": SiUnit(_dim(s=1)), "min": SiUnit(_dim(s=1), 60.0), "h": SiUnit(_dim(s=1), 3600.0),
    "A": SiUnit(_dim(A=1)), "mol": SiUnit(_dim(mol=1)), "cd": SiUnit(_dim(cd=1)),
    "K": SiUnit(_dim(K=1)), "degC": SiUnit(_dim(K=1), 1.0, 273.15),
    "rad": SiUnit(_dim(rad=1)), "deg": SiUnit(_dim(rad=1), math.pi / 180.0),
    "N": SiUnit(_FORCE), "lbf": SiUnit(_FORCE, 4.4482216152605),
    "Pa": SiUnit(_PRESSURE), "bar": SiUnit(_PRESSURE, 1e5),
    "psi": SiUnit(_PRESSURE, 6894.757293168361), "atm": SiUnit(_PRESSURE, P_ATM),
    "J": SiUnit(_dim(kg=1, m=2, s=-2)), "W": SiUnit(_dim(kg=1, m=2, s=-3)),
    "l": SiUnit(_dim(m=3), 1e-3), "L": SiUnit(_dim(m=3), 1e-3),
}
_PREFIXES = {"G": 1e9, "M": 1e6, "k": 1e3, "h": 1e2, "c": 1e-2, "m": 1e-3, "u": 1e-6, "n": 1e-9}
_PREFIXABLE = {"g", "m", "s", "N", "Pa", "J", "W", "bar", "l", "L", "A", "mol"}
_FACTOR = re.compile(r"^([A-Za-z%]+|1)(?:\^?([-+]?\d+))?$")

DIMENSIONS = {
    "pressure": ("Pa", ("Pa", "kPa", "MPa", "bar", "mbar", "psi", "atm")),
    "stress": ("Pa", ("Pa", "kPa", "MPa", "GPa")),
    "length": ("m", ("m", "cm", "mm", "um", "in", "ft")),
    "mass": ("kg", ("kg", "g", "mg", "lb")),
    "force": ("N", ("N", "kN", "mN", "lbf")),
    "angle": ("rad", ("rad", "deg")),
    "time": ("s", ("s", "ms", "min", "h")),
    "volume": ("m3", ("m3", "l", "ml", "cm3")),
    "dimensionless": ("1", ("%",)),
}
"""Physical dimension -> (its SI unit, the common units a person writes for it)."""

_QUANTITY = re.compile(r"^\s*([-+]?(?:\d+\.?\d*|\.\d+)(?:[eE][-+]?\d+)?)\s*(\S*)\s*$")
"""A number and an optional unit: '414kPa', ' 0.552 MPa ', '-3e-2m', '0.27'."""


def _symbol(token: str) -> SiUnit:
    match = _FACTOR.match(token)
    if match is None:
        raise KeyError(token)
    name, power = match.group(1), int(match.group(2) or 1)
    if name in _SYMBOLS:
        base = _SYMBOLS[name]
    elif name[0] in _PREFIXES and name[1:] in _PREFIXABLE:
        base = SiUnit(_SYMBOLS[name[1:]].exponents, _SYMBOLS[name[1:]].factor * _PREFIXES[name[0]])
    else:
        raise KeyError(token)
    if base.offset != 0.0 and power != 1:
        raise KeyError(token)
    return base if power == 1 else base ** power


def parse_unit(text: str) -> SiUnit:
    """Parse a unit string such as 'kPa', 'kg/s', 'm3', 'N.m', 'rad/s2' to an SiUnit.

    Raises KeyError for a unit this parser does not know (the caller names the variable).
    """
    text = text.strip()
    if text in _SYMBOLS:
        return _SYMBOLS[text]
    numerator, *denominators = [part.strip("()") for part in text.split("/")]
    unit = SiUnit(_dim())
    for token in filter(None, re.split(r"[.*]", numerator)):
        if token == "1":
            continue
        unit = unit * _symbol(token)
    for denominator in denominators:
        for token in filter(None, re.split(r"[.*]", denominator)):
            unit = unit * (_symbol(token) ** -1)
    return unit


def unit_from_definitions(name: str, definitions) -> SiUnit:
    """Resolve a unit name with fmpy UnitDefinitions (list of fmpy Unit) first, then the parser."""
    for definition in definitions or ():
        if definition.name == name and definition.baseUnit is not None:
            base = definition.baseUnit
            return SiUnit(tuple(getattr(base, b) for b in BASE_NAMES), base.factor, base.offset)
    return parse_unit(name)


def conversion(source: str | None, target: str | None, source_definitions=(), target_definitions=()):
    """Return (scale, offset) with value_target = scale * value_source + offset.

    A missing unit means dimensionless, as FMI's unit "1" does: None, "" and "1" connect to
    each other and to any other dimensionless unit ("%" converts). Equal unit names give
    (1, 0). Raises ValueError with the reason when the units cannot be converted (different
    dimensions, unknown unit).
    """
    source, target = source or "1", target or "1"
    if source == target:
        return 1.0, 0.0
    try:
        a = unit_from_definitions(source, source_definitions)
        b = unit_from_definitions(target, target_definitions)
    except KeyError as error:
        raise ValueError(f"unknown unit {error.args[0]!r} (from {source!r} -> {target!r})") from None
    if a.exponents != b.exponents:
        raise ValueError(f"unit {_shown(source)} has a different dimension from {_shown(target)}")
    return a.factor / b.factor, (a.offset - b.offset) / b.factor


def _shown(unit: str) -> str:
    return "1 (dimensionless)" if unit == "1" else unit


def _split_quantity(value, field: str, expected: str):
    """(number, unit string or '') of a number or a string like '414kPa'; InputError otherwise."""
    if isinstance(value, bool) or not isinstance(value, (int, float, str)):
        raise InputError(field, value, expected)
    if isinstance(value, str):
        match = _QUANTITY.match(value)
        if match is None:
            raise InputError(field, value, expected)
        number, unit = float(match.group(1)), match.group(2)
    else:
        number, unit = float(value), ""
    if not math.isfinite(number):
        raise InputError(field, value, "a finite number")
    return number, unit


def quantity(value, unit: str | None, field: str) -> float:
    """Convert a number (already in `unit`) or a string like '414kPa' to a value in `unit`.

    Used where the target unit is a string, e.g. an FMU variable's unit.
    Raises InputError naming the field for a malformed string, NaN or a unit of another dimension.
    """
    number, given = _split_quantity(value, field, f"a number with an optional unit convertible to {unit or '1'}")
    if not given:
        return number
    try:
        scale, offset = conversion(given, unit)
    except ValueError as error:
        raise InputError(field, value, f"a quantity convertible to {unit or '1'} ({error})") from None
    return scale * number + offset


def _unit_of_dimension(text: str, dimension: str) -> SiUnit | None:
    """The unit `text` of the dimension: as SI spells it, else a common unit in any case; None if neither."""
    si_unit, common = DIMENSIONS[dimension]
    try:
        unit = parse_unit(text)
        if unit.exponents == parse_unit(si_unit).exponents:
            return unit
    except KeyError:
        pass
    for name in common:
        if name.lower() == text.lower():
            return parse_unit(name)
    return None


def parse_quantity(text, dimension: str, field: str = "value") -> float:
    """Convert a number or a string with a unit of the given dimension (a key of DIMENSIONS) to SI.

    parse_quantity('60psi', 'pressure') -> 413685.4; parse_quantity(0.27, 'length') -> 0.27.
    Raises InputError naming the field for an unknown unit, a malformed string or NaN.
    """
    if dimension not in DIMENSIONS:
        raise InputError("dimension", dimension, f"one of {sorted(DIMENSIONS)}")
    common = ", ".join(DIMENSIONS[dimension][1])
    number, given = _split_quantity(text, field, f"a number with an optional {dimension} unit ({common})")
    if not given:
        return number
    unit = _unit_of_dimension(given, dimension)
    if unit is None:
        raise InputError(field, text, f"a {dimension} unit of {common}")
    return unit.factor * number + unit.offset


def to_si(value, field: str):
    """A number (taken as SI) or a string like '653kPa' or '27cm' converted to SI; other values pass.

    For keywords whose dimension is not known here (an FMU's build keywords): the unit says it.
    """
    if not isinstance(value, str):
        return value
    match = _QUANTITY.match(value)
    if match is None or not match.group(2):
        return value
    try:
        unit = parse_unit(match.group(2))
    except KeyError:
        raise InputError(field, value, "a quantity with a known unit (kPa, psi, cm, g, deg, ...)") from None
    return unit.factor * float(match.group(1)) + unit.offset


def to_unit(value_si: float, unit: str, dimension: str) -> float:
    """Convert an SI value to the given unit of the dimension (for reports and plots)."""
    converted = _unit_of_dimension(unit, dimension)
    if converted is None:
        raise InputError("unit", unit, f"a {dimension} unit of {', '.join(DIMENSIONS[dimension][1])}")
    return (value_si - converted.offset) / converted.factor
