"""User-facing errors: one line that names the field, the value and what was expected.

The require_* validators are the one set of input checks: each returns the checked value
or raises InputError naming the field, so every caller refuses bad input with the same words.
"""

import math


class PamarmError(ValueError):
    """An error caused by input from a person or a file; the CLI prints it and exits 2."""


class InputError(PamarmError):
    """A named input (field, key, option) has a value that cannot be used."""

    def __init__(self, field: str, value, expected: str):
        self.field = field
        self.value = value
        self.expected = expected
        super().__init__(f"{field}={value!r}: expected {expected}")


class NoSolutionError(PamarmError):
    """A well-posed request with no solution (no free contraction, unreachable pose)."""


def require_finite(field: str, value) -> float:
    """Return value as float, or raise InputError if it is not a finite number."""
    try:
        number = float(value)
    except (TypeError, ValueError):
        raise InputError(field, value, "a finite number") from None
    if not math.isfinite(number):
        raise InputError(field, value, "a finite number")
    return number


def require_positive(field: str, value) -> float:
    """Return value as float, or raise InputError if it is not finite and > 0."""
    number = require_finite(field, value)
    if number <= 0.0:
        raise InputError(field, value, "a positive number")
    return number


def require_nonnegative(field: str, value) -> float:
    """Return value as float, or raise InputError if it is not finite and >= 0."""
    number = require_finite(field, value)
    if number < 0.0:
        raise InputError(field, value, "a number >= 0")
    return number


def require_number(field: str, value, lower=None, upper=None, *, lower_open=False,
                   upper_open=False) -> float:
    """Return value as a float in the given interval, or raise InputError naming the field.

    NaN, infinities, non-numbers and values outside [lower, upper] (or the open ends) are refused.
    """
    number = require_finite(field, value)
    too_low = lower is not None and (number <= lower if lower_open else number < lower)
    too_high = upper is not None and (number >= upper if upper_open else number > upper)
    if too_low or too_high:
        left = "(" if lower_open else "["
        right = ")" if upper_open else "]"
        low = "-inf" if lower is None else f"{lower:g}"
        high = "inf" if upper is None else f"{upper:g}"
        raise InputError(field, value, f"a number in {left}{low}, {high}{right}")
    return number


def require_integer(field: str, value, minimum: int | None = None, maximum: int | None = None,
                    expected: str | None = None) -> int:
    """Return value if it is an int in [minimum, maximum] (either end optional), else raise InputError.

    Booleans and floats such as 2.0 are refused: a count written as true or 2.5 is a typo.
    `expected` replaces the default wording ("an integer >= 1") when the field needs its own.
    """
    too_low = minimum is not None and isinstance(value, int) and value < minimum
    too_high = maximum is not None and isinstance(value, int) and value > maximum
    if isinstance(value, bool) or not isinstance(value, int) or too_low or too_high:
        raise InputError(field, value, expected or _integer_range(minimum, maximum))
    return value


def _integer_range(minimum, maximum) -> str:
    if minimum is not None and maximum is not None:
        return f"an integer in [{minimum}, {maximum}]"
    if minimum is not None:
        return f"an integer >= {minimum}"
    if maximum is not None:
        return f"an integer <= {maximum}"
    return "an integer"


def require_bool(field: str, value) -> bool:
    """Return value if it is True or False (not 0, 1 or "yes"), else raise InputError."""
    if not isinstance(value, bool):
        raise InputError(field, value, "true or false")
    return value
