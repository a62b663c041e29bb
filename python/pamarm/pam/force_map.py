"""Reader for measured PAM force maps (force against length or contraction at several pressures).

The file format is an interface (docs/pam_identification.md): `# key=value` header lines
carry what the data sheet gives (rest_length_m, inner_diameter_m, ...), other `#` lines are
comments, then one CSV table whose column names carry their unit after the last underscore
(pressure_kPa, length_mm, force_N, contraction or contraction_percent) and an optional
direction column (loading/unloading). Pressures are gauge unless the header says
`pressure_reference=absolute`. Every malformed entry raises one InputError naming the file,
the line, the column and the value.

The package ships one measured map, the Festo DMSP-20-300 (Martens and Boblan, Actuators
2017, Appendix A1): `festo_force_map_path()` finds it wherever pamarm is installed.
"""

import csv
import math
import re
from dataclasses import dataclass, field, replace
from importlib import resources
from pathlib import Path

import numpy as np

from ..errors import InputError, PamarmError
from ..units import P_ATM, parse_quantity

_HEADER_LINE = re.compile(r"^#\s*([A-Za-z_][A-Za-z0-9_]*)\s*=\s*(.*?)\s*$")

HEADER_QUANTITIES = {
    "rest_length": "length",
    "inner_diameter": "length",
    "outer_diameter": "length",
    "bladder_thickness": "length",
    "braid_angle": "angle",
    "deadband_pressure": "pressure",
}
"""Header keys read as quantities (`<key>_<unit>=value`, or `<key>=value with unit`)."""

_COLUMN_DIMENSIONS = {
    "pressure": "pressure",
    "length": "length",
    "force": "force",
    "contraction": "dimensionless",
}
_UNIT_ALIASES = {"percent": "%", "pct": "%", "1": ""}
DIRECTIONS = ("loading", "unloading")
OPPOSITE_FORCE_TOLERANCE = 0.01
"""Forces of the map's minority sign up to this fraction of its largest force pass as the
noise of a slack muscle's load cell; larger ones are refused (a PAM only pulls or pushes)."""
FESTO_FORCE_MAP = "festo_dmsp20_300_force_map.csv"
"""File name, in pamarm's package data, of the measured Festo DMSP-20-300 force map."""


@dataclass(frozen=True)
class ForceMap:
    """A measured force map in SI: one row per sample, gauge pressure in Pa, length in m, N.

    `direction` holds "loading"/"unloading" per row, or None when the file has no such column.
    `rest_length` is the L0 the contraction refers to (header value or an override).
    """

    source: str
    rest_length: float
    pressure: np.ndarray
    length: np.ndarray
    force: np.ndarray
    direction: np.ndarray | None = None
    inner_diameter: float | None = None
    outer_diameter: float | None = None
    bladder_thickness: float | None = None
    braid_angle: float | None = None
    deadband_pressure: float | None = None
    metadata: dict = field(default_factory=dict)

    @property
    def contraction(self) -> np.ndarray:
        """Contraction ratio 1 - L/L0 of every sample (negative for extension)."""
        return 1.0 - self.length / self.rest_length

    @property
    def pressures(self) -> np.ndarray:
        """The distinct test pressures (Pa gauge), ascending."""
        return np.unique(self.pressure)

    @property
    def max_force(self) -> float:
        """The largest measured force magnitude (N), the scale of the RMS error in percent."""
        return float(np.max(np.abs(self.force)))

    def averaged(self) -> "ForceMap":
        """Loading and unloading averaged into F_AVG at each pressure (the seed's F_AVG, Eq. 2.14).

        Where a pressure has both directions, each branch is interpolated onto the lengths of
        both within their common range and the two are averaged; rows without a direction pass
        through. Duplicate (pressure, length) samples are averaged too.
        """
        rows_p, rows_l, rows_f = [], [], []
        for pressure in self.pressures:
            at = self.pressure == pressure
            if self.direction is None or len(set(self.direction[at])) < 2:
                lengths, forces = _mean_by_length(self.length[at], self.force[at])
            else:
                lengths, forces = _average_branches(
                    *(_mean_by_length(self.length[at & (self.direction == d)],
                                      self.force[at & (self.direction == d)]) for d in DIRECTIONS))
            rows_p.append(np.full(len(lengths), pressure))
            rows_l.append(lengths)
            rows_f.append(forces)
        return replace(self, pressure=np.concatenate(rows_p), length=np.concatenate(rows_l),
                       force=np.concatenate(rows_f), direction=None)

    def to_frame(self):
        """The samples as a pandas DataFrame with SI columns."""
        import pandas as pd

        frame = pd.DataFrame({"pressure_Pa": self.pressure, "length_m": self.length,
                              "contraction": self.contraction, "force_N": self.force})
        if self.direction is not None:
            frame["direction"] = self.direction
        return frame


def festo_force_map_path() -> Path:
    """Path of the shipped Festo DMSP-20-300 force map (`# key=value` header, then the CSV table).

    The tests, docs and benchmarks read this file; found through importlib.resources so that
    it works from a checkout and from an installed wheel alike (pamarm installs as files).
    """
    return Path(resources.files("pamarm").joinpath("data", FESTO_FORCE_MAP))


def _mean_by_length(lengths, forces):
    """Average samples that share a length; return lengths ascending and their mean forces."""
    unique, inverse = np.unique(lengths, return_inverse=True)
    sums = np.bincount(inverse, weights=forces, minlength=len(unique))
    counts = np.bincount(inverse, minlength=len(unique))
    return unique, sums / counts


def _average_branches(loading, unloading):
    """Average a loading and an unloading curve on the lengths of both in their common range."""
    low = max(loading[0][0], unloading[0][0])
    high = min(loading[0][-1], unloading[0][-1])
    grid = np.unique(np.concatenate([loading[0], unloading[0]]))
    grid = grid[(grid >= low) & (grid <= high)]
    if len(grid) == 0:
        grid = np.unique(np.concatenate([loading[0], unloading[0]]))
    mean = 0.5 * (np.interp(grid, *loading) + np.interp(grid, *unloading))
    return grid, mean


def _split_column(name: str):
    """'pressure_kPa' -> ('pressure', 'kpa'); 'contraction' -> ('contraction', '')."""
    base, _, unit = name.strip().partition("_")
    return base.lower(), _UNIT_ALIASES.get(unit.lower(), unit.lower())


def _header_quantity(key: str, text: str, where: str):
    """Read a header `key=value` as (name, SI value) when the key is a known quantity."""
    for name, dimension in HEADER_QUANTITIES.items():
        if key == name:
            return name, parse_quantity(text, dimension, where)
        if key.startswith(name + "_"):
            unit = key[len(name) + 1:]
            try:
                value = float(text)
            except ValueError:
                raise InputError(where, text, f"a number in {unit}") from None
            return name, parse_quantity(f"{value!r}{unit}", dimension, where)
    return None, None


def read_force_map(path, *, rest_length=None, inner_diameter=None, outer_diameter=None,
                   bladder_thickness=None, braid_angle=None) -> ForceMap:
    """Read a force-map CSV into a ForceMap; keyword values (SI) override the file's header.

    Raises InputError naming file, line, column and value for a malformed entry, a NaN,
    a negative length or pressure, or a contraction that contradicts length and rest length.
    """
    path = Path(path)
    if path.is_dir():
        raise InputError("force map", str(path), "a CSV file (this is a folder)")
    try:
        text = path.read_text(encoding="utf-8")
    except UnicodeDecodeError:
        raise PamarmError(f"{path}: not a text file") from None
    header, metadata, table_lines = {}, {}, []
    for number, line in enumerate(text.splitlines(), start=1):
        stripped = line.strip()
        if not stripped:
            continue
        if stripped.startswith("#"):
            match = _HEADER_LINE.match(stripped)
            if match:
                key, value = match.group(1), match.group(2)
                name, quantity = _header_quantity(key.lower(), value, f"{path}:{number}:{key}")
                if name is None:
                    metadata[key] = value
                else:
                    header[name] = quantity
            continue
        table_lines.append((number, line))
    if not table_lines:
        raise PamarmError(f"{path}: no table (expected a header row such as "
                          "pressure_kPa,length_mm,force_N)")
    columns = _read_columns(path, table_lines)
    absolute = metadata.get("pressure_reference", "gauge").lower() == "absolute"
    overrides = {"rest_length": rest_length, "inner_diameter": inner_diameter,
                 "outer_diameter": outer_diameter, "bladder_thickness": bladder_thickness,
                 "braid_angle": braid_angle}
    for key, value in overrides.items():
        if value is not None:
            header[key] = float(value)
    pressure = columns["pressure"] - (P_ATM if absolute else 0.0)
    lengths, l0 = _lengths(path, columns, header.get("rest_length"),
                           explicit_rest_length=rest_length is not None)
    for key in ("rest_length", "inner_diameter", "outer_diameter", "bladder_thickness"):
        value = l0 if key == "rest_length" else header.get(key)
        if value is not None and not value > 0:
            raise InputError(f"{path}:{key}", value, "a positive length")
    return ForceMap(source=str(path), rest_length=l0, pressure=pressure, length=lengths,
                    force=columns["force"], direction=columns.get("direction"),
                    inner_diameter=header.get("inner_diameter"),
                    outer_diameter=header.get("outer_diameter"),
                    bladder_thickness=header.get("bladder_thickness"),
                    braid_angle=header.get("braid_angle"),
                    deadband_pressure=header.get("deadband_pressure"), metadata=metadata)


def _read_columns(path, table_lines):
    """Parse the CSV table into SI arrays keyed pressure/length/contraction/force/direction."""
    numbers = [number for number, _ in table_lines]
    rows = list(csv.reader(line for _, line in table_lines))
    names = [name.strip() for name in rows[0]]
    parsed = {}
    for index, name in enumerate(names):
        base, unit = _split_column(name)
        if base == "direction":
            parsed["direction"] = (index, name, None, None)
            continue
        dimension = _COLUMN_DIMENSIONS.get(base)
        if dimension is None:
            raise InputError(f"{path}:{numbers[0]}:column {index + 1}", name,
                             "a column named pressure_<unit>, length_<unit>, contraction, "
                             "force_<unit> or direction")
        if base in parsed:
            raise InputError(f"{path}:{numbers[0]}:column {index + 1}", name,
                             f"one {base} column only")
        scale = parse_quantity(f"1{unit}", dimension, f"{path}:{numbers[0]}:{name}")
        parsed[base] = (index, name, scale, dimension)
    missing = [base for base in ("pressure", "force") if base not in parsed]
    if "length" not in parsed and "contraction" not in parsed:
        missing.append("length or contraction")
    if missing:
        raise PamarmError(f"{path}:{numbers[0]}: missing column(s) {', '.join(missing)} "
                          f"(found {', '.join(names)})")
    if len(rows) < 2:
        raise PamarmError(f"{path}: the table has a header row but no data")
    columns = {base: [] for base in parsed}
    for number, row in zip(numbers[1:], rows[1:]):
        if len(row) != len(names):
            raise InputError(f"{path}:{number}", ",".join(row),
                             f"{len(names)} comma-separated fields ({', '.join(names)})")
        for base, (index, name, scale, _) in parsed.items():
            cell = row[index].strip()
            if base == "direction":
                if cell.lower() not in DIRECTIONS:
                    raise InputError(f"{path}:{number}:{name}", cell, "loading or unloading")
                columns[base].append(cell.lower())
                continue
            try:
                value = float(cell)
            except ValueError:
                raise InputError(f"{path}:{number}:{name}", cell, "a number") from None
            if not math.isfinite(value):
                raise InputError(f"{path}:{number}:{name}", cell, "a finite number")
            if base in ("pressure", "length") and value < 0:
                raise InputError(f"{path}:{number}:{name}", cell, f"a {base} >= 0")
            if base == "contraction" and value * scale >= 1.0:
                raise InputError(f"{path}:{number}:{name}", cell, "a contraction below 1")
            columns[base].append(value * scale)
    result = {base: np.array(values) for base, values in columns.items()}
    result["_lines"] = np.array(numbers[1:])
    result["_names"] = {base: entry[1] for base, entry in parsed.items()}
    _check_force_sign(path, result, parsed["force"][2])
    return result


def _check_force_sign(path, columns, scale):
    """Refuse a map whose forces disagree in sign, naming the first row of the other sign.

    A contractile PAM pulls (tension >= 0) and an extensile one pushes (<= 0), so one map
    holds one sign; the sign of the sum says which PAM it is (as the identification reads
    it), and forces of the other sign beyond OPPOSITE_FORCE_TOLERANCE of the largest are errors.
    """
    force = columns["force"]
    sign = 1.0 if np.sum(force) >= 0.0 else -1.0
    limit = OPPOSITE_FORCE_TOLERANCE * np.max(np.abs(force))
    wrong = np.flatnonzero(sign * force < -limit)
    if len(wrong):
        i = wrong[0]
        expected = ("a tension >= 0 (the map is of a contractile PAM, which pulls)" if sign > 0
                    else "a force <= 0 (the map is of an extensile PAM, which pushes)")
        raise InputError(f"{path}:{columns['_lines'][i]}:{columns['_names']['force']}",
                         float(force[i] / scale), expected)


def _lengths(path, columns, header_rest_length, explicit_rest_length):
    """Lengths (m) and the rest length, from a length column, a contraction column or both."""
    names = columns["_names"]
    if "length" in columns:
        lengths = columns["length"]
        if header_rest_length is None:
            raise PamarmError(f"{path}: no rest length (add '# rest_length_m=...' or pass "
                              "--rest-length); contraction needs L0")
        if "contraction" in columns and not explicit_rest_length:
            derived = 1.0 - lengths / header_rest_length
            bad = np.flatnonzero(np.abs(derived - columns["contraction"]) > 1e-3)
            if len(bad):
                i = bad[0]
                raise InputError(f"{path}:{columns['_lines'][i]}:{names['contraction']}",
                                 float(columns["contraction"][i]),
                                 f"1 - length/rest_length = {derived[i]:.6f}")
        return lengths, header_rest_length
    if header_rest_length is None:
        raise PamarmError(f"{path}: contraction given without a rest length (add "
                          "'# rest_length_m=...' or pass --rest-length)")
    return header_rest_length * (1.0 - columns["contraction"]), header_rest_length
