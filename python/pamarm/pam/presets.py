"""Named PAM parameter sets from the seed's tables (python/pamarm/data/pam_presets.toml).

The names and descriptions come from the TOML alone, so that `pamarm pam presets` and the
parser load no CasADi; PamParameters (which does) is imported when a preset is built.
"""

import functools
import importlib.resources
import math
import tomllib
from typing import TYPE_CHECKING

from ..errors import InputError, PamarmError

if TYPE_CHECKING:   # for the annotations only: imported where a preset is built
    from .parameters import PamParameters

_FIELDS = ("rest_length", "outer_radius", "bladder_thickness", "braid_angle",
           "deadband_pressure", "stress_intercepts", "stress_slopes", "thickness_term",
           "c10", "c01", "source", "notes")


@functools.cache
def _table() -> dict:
    text = importlib.resources.files("pamarm").joinpath("data", "pam_presets.toml").read_text()
    return tomllib.loads(text)


def preset_names() -> list:
    """Names of every preset, in the order of the data file (seed table order)."""
    return list(_table())


def preset_descriptions() -> dict:
    """name -> one line on the preset: rest length, outer diameter, braid angle, seed table."""
    return {name: f"L0 {100 * entry['rest_length']:g} cm, outer diameter "
                  f"{2000 * entry['outer_radius']:.3g} mm, braid "
                  f"{math.degrees(entry['braid_angle']):.4g} deg; {entry['source']}"
            for name, entry in _table().items()}


def parameters_from_dict(name: str, entry: dict) -> "PamParameters":
    """PamParameters from one TOML/JSON table of SI values; unknown keys raise InputError."""
    from .parameters import PamParameters

    unknown = sorted(set(entry) - set(_FIELDS))
    if unknown:
        raise InputError(f"{name}.{unknown[0]}", entry[unknown[0]], f"one of {', '.join(_FIELDS)}")
    values = dict(entry)
    for key in ("stress_intercepts", "stress_slopes"):
        if key in values:
            values[key] = tuple(values[key])
    try:
        return PamParameters(name=name, **values)
    except TypeError as error:
        raise PamarmError(f"preset {name}: {error}") from None


def load_preset(name: str) -> "PamParameters":
    """The named preset as PamParameters (SI); unknown names raise InputError listing all."""
    table = _table()
    if name not in table:
        raise InputError("preset", name, f"one of {', '.join(table)}")
    return parameters_from_dict(name, table[name])
