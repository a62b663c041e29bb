"""Named PAM parameter sets: the seed's tables (python/pamarm/data/pam_presets.toml) and the
user's saved presets (pamarm.resources.preset_dir(): one NAME.toml or NAME.json file each,
written by `pamarm pam fit ... --save-preset NAME` or by hand).

A preset entry holds the PamParameters fields in SI (numbers, or strings with units:
'67deg', '5mm', '1305kPa'), or the parameters in the form `pamarm pam fit` prints
(braid_angle_deg, outer_radius_m, E1I_Pa, E1S, ...: the unit in the key), or a whole
`pamarm pam fit --json` document (its parameters and thickness_term are the preset).
The names and descriptions come from the files alone, so that `pamarm pam presets` and
the parser load no CasADi; PamParameters (which does) is imported when a preset is built.
"""

import functools
import importlib.resources
import json
import math
import re
import tomllib
from pathlib import Path
from typing import TYPE_CHECKING

from ..errors import InputError, PamarmError
from ..resources import preset_dir
from ..units import parse_quantity

if TYPE_CHECKING:   # for the annotations only: imported where a preset is built
    from .parameters import PamParameters

_FIELDS = ("rest_length", "outer_radius", "bladder_thickness", "braid_angle",
           "deadband_pressure", "stress_intercepts", "stress_slopes", "thickness_term",
           "c10", "c01", "source", "notes")

_DIMENSIONS = {"rest_length": "length", "outer_radius": "length", "bladder_thickness": "length",
               "braid_angle": "angle", "deadband_pressure": "pressure", "c10": "stress",
               "c01": "stress", "stress_intercepts": "stress", "stress_slopes": "dimensionless"}
"""Dimension of each numeric field, for values written with units."""

_FIT_UNITS = {"deg": math.pi / 180.0, "m": 1.0, "Pa": 1.0}
"""Unit suffixes of the fit's parameter names (braid_angle_deg, E1I_Pa) -> factor to SI."""

_FIT_TERM = re.compile(r"^E([1-5])(I_Pa|S)$")
"""A bladder-law term as the fit names it: E3I_Pa (intercept, Pa) or E3S (slope, Pa/Pa)."""

_FIT_DOCUMENT = ("model", "structure", "fitted", "parameters", "thickness_term", "errors",
                 "status", "seconds", "grid_points", "saved_preset")
"""Keys of a `pamarm pam fit --json` document (pamarm.pam.identification.Identification, and
saved_preset with --save-preset)."""

SAVED_SUFFIXES = (".toml", ".json")
"""File types of a saved preset in preset_dir()."""

_NAME = re.compile(r"^[A-Za-z][A-Za-z0-9_]*$")
"""A preset name: a letter, then letters, digits and _ (a TOML key and a file name)."""


@functools.cache
def _table() -> dict:
    text = importlib.resources.files("pamarm").joinpath("data", "pam_presets.toml").read_text()
    return tomllib.loads(text)


def saved_preset_files() -> dict:
    """name -> file of every preset saved in preset_dir() (none if the folder is missing)."""
    folder = preset_dir()
    if not folder.is_dir():
        return {}
    return {path.stem: path for path in sorted(folder.iterdir())
            if path.suffix in SAVED_SUFFIXES and path.is_file()}


def _read_saved(name: str, path: Path) -> dict:
    """The entry of a saved preset file, InputError naming the file if it cannot be read."""
    try:
        text = path.read_text()
        return json.loads(text) if path.suffix == ".json" else tomllib.loads(text)
    except OSError as error:
        raise InputError(f"preset {name}", str(path), f"a readable file ({error.strerror})") from None
    except (ValueError, tomllib.TOMLDecodeError) as error:
        raise InputError(f"preset {name}", str(path), f"a valid {path.suffix[1:].upper()} "
                         f"preset ({error})") from None


def _entries() -> dict:
    """Every preset's raw entry: the shipped table, then the saved presets."""
    entries = dict(_table())
    for name, path in saved_preset_files().items():
        if name not in entries:
            entries[name] = _read_saved(name, path)
    return entries


def preset_names() -> list:
    """Names of every preset: the shipped ones in the data file's order (seed table order),
    then the saved ones."""
    return list(_entries())


def preset_descriptions() -> dict:
    """name -> one line on the preset: rest length, outer diameter, braid angle, source."""
    lines = {}
    for name, entry in _entries().items():
        si = preset_fields(name, entry)
        lines[name] = (f"L0 {100 * si['rest_length']:g} cm, outer diameter "
                       f"{2000 * si['outer_radius']:.3g} mm, braid "
                       f"{math.degrees(si['braid_angle']):.4g} deg; {si.get('source', '')}")
    return lines


def _si(name: str, key: str, value):
    """One field's value in SI: a number, or a string with a unit of the field's dimension."""
    dimension = _DIMENSIONS.get(key)
    if dimension is None:
        return value
    if key in ("stress_intercepts", "stress_slopes"):
        if not isinstance(value, (list, tuple)):
            raise InputError(f"{name}.{key}", value, "a list of 5 numbers (powers 1..5)")
        return tuple(parse_quantity(v, dimension, f"{name}.{key}[{i}]") for i, v in enumerate(value))
    return parse_quantity(value, dimension, f"{name}.{key}")


def _from_fit_form(name: str, parameters: dict) -> dict:
    """PamParameters fields from the fit's parameter names (the unit in the key)."""
    if not isinstance(parameters, dict):
        raise InputError(f"{name}.parameters", parameters, "a table of the fit's parameters")
    fields = {}
    terms = {"stress_intercepts": [0.0] * 5, "stress_slopes": [0.0] * 5}
    for key, value in parameters.items():
        term = _FIT_TERM.match(key)
        if term:
            side = "stress_intercepts" if term[2] == "I_Pa" else "stress_slopes"
            terms[side][int(term[1]) - 1] = parse_quantity(value, "dimensionless", f"{name}.{key}")
            continue
        field, _, unit = key.rpartition("_")
        if unit not in _FIT_UNITS or field not in _DIMENSIONS:
            raise InputError(f"{name}.{key}", value, "a parameter of the fit (braid_angle_deg, "
                             "outer_radius_m, bladder_thickness_m, deadband_pressure_Pa, "
                             "rest_length_m, E<i>I_Pa, E<i>S, c10_Pa, c01_Pa)")
        fields[field] = _FIT_UNITS[unit] * parse_quantity(value, "dimensionless", f"{name}.{key}")
    if any(terms["stress_intercepts"]) or any(terms["stress_slopes"]):
        fields.update({side: tuple(values) for side, values in terms.items()})
    return fields


def preset_fields(name: str, entry: dict) -> dict:
    """The PamParameters fields (SI) of one preset entry in any of the accepted forms
    (module docstring); unknown keys raise InputError naming the key."""
    if not isinstance(entry, dict):
        raise InputError(name, entry, "a table of PAM parameters")
    if "parameters" in entry and "model" in entry:   # a `pamarm pam fit --json` document
        unknown = sorted(set(entry) - set(_FIT_DOCUMENT))
        if unknown:
            raise InputError(f"{name}.{unknown[0]}", entry[unknown[0]],
                             f"one of the fit's keys {', '.join(_FIT_DOCUMENT)}")
        fields = _from_fit_form(name, entry["parameters"])
        if "thickness_term" in entry:
            fields["thickness_term"] = entry["thickness_term"]
        fields["source"] = f"fit of {entry.get('structure', entry['model'])} ({entry['model']})"
        return fields
    fields = {}
    fit_form = {}
    for key, value in entry.items():
        if key in _FIELDS:
            fields[key] = _si(name, key, value)
        elif _FIT_TERM.match(key) or key.rpartition("_")[2] in _FIT_UNITS:
            fit_form[key] = value
        else:
            raise InputError(f"{name}.{key}", value, f"one of {', '.join(_FIELDS)}, or a "
                             "parameter of the fit (braid_angle_deg, E1I_Pa, ...)")
    for key, value in _from_fit_form(name, fit_form).items():
        if key in fields:
            raise InputError(f"{name}.{key}", value, "one value: the field is given twice")
        fields[key] = value
    return fields


def parameters_from_dict(name: str, entry: dict) -> "PamParameters":
    """PamParameters from one preset entry (TOML/JSON table, module docstring for the forms);
    unknown keys and bad values raise InputError naming them."""
    from .parameters import PamParameters

    values = preset_fields(name, entry)
    try:
        return PamParameters(name=name, **values)
    except TypeError as error:
        raise PamarmError(f"preset {name}: {error}") from None


def load_preset(name: str) -> "PamParameters":
    """The named preset as PamParameters (SI): a shipped one, else a saved one of
    preset_dir(); unknown names raise InputError listing all."""
    table = _table()
    if name in table:
        return parameters_from_dict(name, table[name])
    saved = saved_preset_files()
    if name in saved:
        return parameters_from_dict(name, _read_saved(name, saved[name]))
    raise InputError("preset", name, f"one of {', '.join([*table, *saved])} (saved presets: "
                     f"{preset_dir()})")


def _toml_value(value) -> str:
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, (list, tuple)):
        return "[" + ", ".join(_toml_value(v) for v in value) + "]"
    if isinstance(value, str):
        return json.dumps(value)
    return repr(float(value))


def require_preset_name(name: str) -> str:
    """name if a preset may be saved under it (letters, digits and _, starting with a letter;
    not a shipped preset), else InputError naming --save-preset."""
    if not isinstance(name, str) or not _NAME.match(name):
        raise InputError("--save-preset", name, "a name of letters, digits and _, starting "
                         "with a letter")
    if name in _table():
        raise InputError("--save-preset", name, "a name that is not a shipped preset "
                         f"({', '.join(_table())})")
    return name


def save_preset(name: str, parameters: "PamParameters", source: str = "", notes: str = "") -> Path:
    """Write parameters as the saved preset `name` (preset_dir()/name.toml, SI fields);
    return the file. A shipped preset's name is refused; a saved one is replaced."""
    require_preset_name(name)
    values = {field: getattr(parameters, field) for field in _FIELDS}
    values["source"], values["notes"] = source or parameters.source, notes or parameters.notes
    folder = preset_dir()
    folder.mkdir(parents=True, exist_ok=True)
    for suffix in SAVED_SUFFIXES:   # one file per name
        (folder / f"{name}{suffix}").unlink(missing_ok=True)
    path = folder / f"{name}.toml"
    text = "".join(f"{field} = {_toml_value(value)}\n" for field, value in values.items())
    path.write_text(f"# PAM preset {name}, written by pamarm (SI: m, Pa, rad, Pa/Pa)\n{text}")
    parameters_from_dict(name, tomllib.loads(path.read_text()))   # it loads back
    return path
