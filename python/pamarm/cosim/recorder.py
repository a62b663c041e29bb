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

import numpy as np

from ..errors import InputError


def select_signals(names, patterns):
    """Indices of the signal names matching any glob pattern ('chamber*.p'); None selects all."""
    if not patterns:
        return list(range(len(names)))
    chosen = []
    for pattern in patterns:
        hits = [i for i, n in enumerate(names) if fnmatch.fnmatchcase(n, pattern)]
        if not hits:
            raise InputError("outputs.signals", pattern, f"a name or pattern matching one of {names[:12]}"
                                                         + (" ..." if len(names) > 12 else ""))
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
    """Write frame as <stem>.csv and/or <stem>.parquet with its metadata; returns the paths."""
    stem = Path(path_stem)
    stem.parent.mkdir(parents=True, exist_ok=True)
    written = []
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
