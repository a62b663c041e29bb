"""Units (quantities, unit strings, FMU conversions) and the one-line input validators."""

import math
from types import SimpleNamespace

import pytest

from pamarm.errors import InputError, require_bool, require_integer, require_number, require_positive
from pamarm.units import P_ATM, conversion, parse_quantity, parse_unit, quantity, to_si, to_unit


@pytest.mark.parametrize("text, expected", [
    ("414kPa", 414e3), ("60psi", 60 * 6894.757293168361), ("4.14bar", 4.14e5),
    ("414000", 414e3), (414000, 414e3), (" 0.552 MPa ", 552e3), ("1atm", P_ATM),
])
def test_pressure_units(text, expected):
    assert parse_quantity(text, "pressure") == pytest.approx(expected, rel=1e-12)


@pytest.mark.parametrize("text, expected", [("27cm", 0.27), ("0.27", 0.27), ("270mm", 0.27),
                                            ("1in", 0.0254), ("-3e-2m", -0.03)])
def test_length_units(text, expected):
    assert parse_quantity(text, "length") == pytest.approx(expected, rel=1e-12)


def test_angle_and_mass_units():
    assert parse_quantity("67deg", "angle") == pytest.approx(math.radians(67))
    assert parse_quantity("2268g", "mass") == pytest.approx(2.268)
    assert to_unit(552e3, "kPa", "pressure") == pytest.approx(552.0)


@pytest.mark.parametrize("text", ["414 furlongs", "kPa", "nan", "1e400", "", "4..1bar"])
def test_bad_quantities_name_field_and_value(text):
    with pytest.raises(InputError) as error:
        parse_quantity(text, "pressure", field="--pressure")
    message = str(error.value)
    assert message.startswith("--pressure=") and repr(text) in message
    assert "\n" not in message


def test_require_positive_rejects_nan_and_negative():
    assert require_positive("length", "0.2") == 0.2
    for bad in (float("nan"), -1.0, 0.0, "abc"):
        with pytest.raises(InputError, match="length="):
            require_positive("length", bad)


def test_unit_strings_case_as_si_and_common_units_in_any_case():
    assert parse_quantity("1mPa", "pressure") == pytest.approx(1e-3)  # milli, as SI spells it
    assert parse_quantity("1MPa", "pressure") == pytest.approx(1e6)
    assert parse_quantity("414kpa", "pressure") == pytest.approx(414e3)  # a common unit, any case
    assert parse_quantity("2 MN", "force") == pytest.approx(2e6)
    assert parse_quantity("5cm3", "volume") == pytest.approx(5e-6)
    assert parse_quantity("12%", "dimensionless") == pytest.approx(0.12)
    with pytest.raises(InputError, match="expected a pressure unit"):
        parse_quantity("3kg", "pressure", field="p")


def test_conversion_between_fmu_units():
    assert conversion("kPa", "Pa") == (pytest.approx(1e3), 0.0)
    assert conversion("psi", "bar") == (pytest.approx(6894.757293168361 / 1e5), 0.0)
    scale, offset = conversion("degC", "K")
    assert scale * 20.0 + offset == pytest.approx(293.15)
    assert conversion(None, "1") == (1.0, 0.0) and conversion("%", "") == (pytest.approx(0.01), 0.0)
    assert parse_unit("N.m").exponents == parse_unit("kg.m2/s2").exponents
    with pytest.raises(ValueError, match="different dimension"):
        conversion("kPa", "m")
    with pytest.raises(ValueError, match="unknown unit"):
        conversion("furlong", "m")


def test_unit_definitions_win_over_the_parser():
    base = SimpleNamespace(kg=1, m=-1, s=-2, A=0, K=0, mol=0, cd=0, rad=0, factor=1e3, offset=0.0)
    definitions = [SimpleNamespace(name="kPaG", baseUnit=base)]
    assert conversion("kPaG", "Pa", definitions) == (pytest.approx(1e3), 0.0)


def test_quantity_converts_to_the_named_unit_and_to_si_passes_plain_values():
    assert quantity("414kPa", "bar", "p") == pytest.approx(4.14)
    assert quantity(2.0, "bar", "p") == 2.0
    with pytest.raises(InputError, match="p='1kg': expected a quantity convertible to bar"):
        quantity("1kg", "bar", "p")
    assert to_si("27cm", "x") == pytest.approx(0.27)
    assert to_si("ossicles", "x") == "ossicles" and to_si(3, "x") == 3


def test_integer_bool_and_interval_validators():
    assert require_integer("n", 3, 1) == 3
    for bad, message in ((0, "an integer >= 1"), (True, "an integer >= 1"), (2.0, "an integer >= 1")):
        with pytest.raises(InputError, match=f"n={bad!r}: expected {message}"):
            require_integer("n", bad, 1)
    with pytest.raises(InputError, match=r"expected an integer in \[0, 4\]"):
        require_integer("k", 5, 0, 4)
    assert require_bool("flag", False) is False
    with pytest.raises(InputError, match="flag=1: expected true or false"):
        require_bool("flag", 1)
    assert require_number("tau", 0.5, 0.0, 1.0, lower_open=True) == 0.5
    with pytest.raises(InputError, match=r"expected a number in \(0, 1\]"):
        require_number("tau", 0.0, 0.0, 1.0, lower_open=True)
