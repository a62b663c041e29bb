"""Results of a run: a pandas DataFrame with units in df.attrs, CSV and Parquet files, a summary.

df.attrs holds 'units' ({column: unit}), 'complete' (False when the run stopped early),
'error' (the message that stopped it) and 'stats' (wall time, steps, real-time factor).
CSV files carry the same metadata as leading '# key=value' lines; read_results restores it.
pandas is imported when a frame is made, not when the master is set up.
"""

from __future__ import annotations

import fnmatch
import json
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np

from ..errors import InputError

if TYPE_CHECKING:   # for the annotations only: imported where used
    import pandas as pd


def select_signals(names, patterns, field: str = "outputs.signals"):
    """Indices of the signal names matching any glob pattern ('chamber*.p'); None selects all.
    A pattern that matches nothing raises InputError naming `field`."""
    if not patterns:
        return list(range(len(names)))
    chosen = []
    for pattern in patterns:
        hits = [i for i, n in enumerate(names) if fnmatch.fnmatchcase(n, pattern)]
        if not hits:
            raise InputError(field, pattern, "a name or pattern matching one of "
                             + ", ".join(names[:12]) + (", ..." if len(names) > 12 else ""))
        chosen.extend(i for i in hits if i not in chosen)
    return chosen


class Recorder:
    """Preallocated rows of (time, selected signals), filled by the master at output points."""

    def __init__(self, names, units, selection, capacity: int):
        self.names = [names[i] for i in selection]
        self.units = {names[i]: units[i] for i in selection}
        self.selection = np.asarray(selection, dtype=np.intp)
        self.rows = np.empty((capacity, 1 + len(selection)))
        self.count = 0
        self.complete = True
        self.error = ""

    def reserve(self, rows: int) -> None:
        """Make room for `rows` more rows (the buffer at least doubles when it grows)."""
        needed = self.count + rows
        if needed > self.rows.shape[0]:
            extra = max(needed - self.rows.shape[0], self.rows.shape[0])
            self.rows = np.concatenate([self.rows, np.empty((extra, self.rows.shape[1]))])

    def record(self, time: float, signals: np.ndarray) -> None:
        """Append one row; grows the buffer if the run needs more rows than planned."""
        self.reserve(1)
        row = self.rows[self.count]
        row[0] = time
        np.take(signals, self.selection, out=row[1:])
        self.count += 1

    def frame(self, stats=None) -> pd.DataFrame:
        """The recorded rows as a DataFrame with units, completeness and stats in attrs."""
        import pandas as pd

        frame = pd.DataFrame(self.rows[:self.count], columns=["time"] + self.names)
        frame.attrs["units"] = {"time": "s", **self.units}
        frame.attrs["complete"] = self.complete
        frame.attrs["error"] = self.error
        frame.attrs["stats"] = dict(stats or {})
        return frame


def write_results(frame: pd.DataFrame, path_stem, formats=("csv", "parquet")) -> list:
    """Write frame as <stem>.csv and/or <stem>.parquet with its metadata; returns the paths.

    A frame of a run that stopped early (attrs 'complete' False: a failure or Ctrl-C) also
    gets the marker file incomplete_marker(stem) holding the reason, so that a listing of
    the folder shows it; a complete frame removes a marker left by an earlier run.
    """
    stem = Path(path_stem)
    stem.parent.mkdir(parents=True, exist_ok=True)
    written = []
    marker = incomplete_marker(stem)
    if frame.attrs.get("complete", True) is False:
        marker.write_text(f"{frame.attrs.get('error') or 'stopped early'}\n")
    else:
        marker.unlink(missing_ok=True)
    for kind in formats:
        if kind == "csv":
            path = stem.parent / f"{stem.name}.csv"
            with open(path, "w") as handle:
                for key in ("complete", "error", "units", "stats"):
                    handle.write(f"# {key}={json.dumps(frame.attrs.get(key))}\n")
                frame.to_csv(handle, index=False, float_format="%.10g")
        elif kind == "parquet":
            path = stem.parent / f"{stem.name}.parquet"
            frame.to_parquet(path, index=False)
        else:
            raise InputError("outputs.formats", kind, "'csv' or 'parquet'")
        written.append(path)
    return written


def incomplete_marker(path_stem) -> Path:
    """<stem>.incomplete: the file write_results leaves beside the results of a run that
    stopped early (its text is the reason)."""
    stem = Path(path_stem)
    return stem.parent / f"{stem.name}.incomplete"


def read_results(path) -> pd.DataFrame:
    """Read a result file written by write_results, restoring units and completeness."""
    import pandas as pd

    path = Path(path)
    if path.suffix == ".parquet":
        return pd.read_parquet(path)
    attrs = {}
    with open(path) as handle:
        for line in handle:
            if not line.startswith("# "):
                break
            key, _, value = line[2:].partition("=")
            attrs[key] = json.loads(value)
    frame = pd.read_csv(path, comment="#")
    frame.attrs.update(attrs)
    return frame


def summary(frame: pd.DataFrame) -> pd.DataFrame:
    """One row per signal: unit, initial, final, minimum, maximum."""
    import pandas as pd

    units = frame.attrs.get("units", {})
    columns = [c for c in frame.columns if c != "time"]
    data = frame[columns]
    return pd.DataFrame({
        "unit": [units.get(c) or "" for c in columns],
        "initial": data.iloc[0].to_numpy() if len(data) else np.nan,
        "final": data.iloc[-1].to_numpy() if len(data) else np.nan,
        "min": data.min().to_numpy(),
        "max": data.max().to_numpy(),
    }, index=pd.Index(columns, name="signal"))


DISPLAY_UNITS = {"Pa": "kPa"}
"""Units shown to people in another unit of the same dimension: pressures in kPa, not Pa."""


def shown_unit(unit: str | None) -> tuple:
    """(factor, unit) that show a value recorded in `unit`: Pa as kPa, others as they are."""
    from ..units import conversion

    shown = DISPLAY_UNITS.get(unit or "", unit or "")
    return (conversion(unit, shown)[0] if shown != (unit or "") else 1.0), shown


def format_summary(frame: pd.DataFrame) -> str:
    """Every signal's initial, final, minimum and maximum as aligned text, grouped under a
    header line per unit (pressures in kPa; '1' and no unit as dimensionless), six
    significant digits, no '-0'."""
    table = summary(frame)
    table["unit"] = table["unit"].replace("1", "")
    width = max([len(name) for name in table.index] + [6]) + 2
    lines = [" " * width + "".join(f"{title:>13}" for title in ("initial", "final", "min", "max"))]
    for unit, rows in table.groupby("unit", sort=False):
        factor, shown = shown_unit(unit)
        lines.append(f"[{shown}]" if shown else "[dimensionless]")
        for name, row in rows.iterrows():
            values = (factor * row[key] for key in ("initial", "final", "min", "max"))
            lines.append(f"  {name:<{width - 2}}" + "".join(f"{_number(v):>13}" for v in values))
    return "\n".join(lines)


def _number(value: float) -> str:
    """Six significant digits; a negative zero (-0, -0.0) printed as 0."""
    text = f"{value:.6g}"
    return "0" if text in ("-0", "-0.0") else text
