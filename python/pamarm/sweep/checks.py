"""Checks shared by the tables of a sweep file (pamarm.sweep.spec, pamarm.sweep.plots):
unknown keys, output names against what the points give, the unit of a result column."""

import fnmatch

from ..errors import InputError


def check_keys(key: str, table, allowed: set) -> None:
    """Refuse a key of `table` that is not in `allowed`, naming it (a typo is never ignored)."""
    if not isinstance(table, dict):
        raise InputError(key, table, "a table")
    for name, value in table.items():
        if name not in allowed:
            raise InputError(f"{key}.{name}", value, f"one of the keys {sorted(allowed)}")


def check_outputs(key: str, names, units: dict, task_name: str) -> list:
    """Output names as a list, each one an output the points give, else InputError naming the
    key and the name. `units` maps the columns (in.<input>, and the outputs as names or glob
    patterns such as 'final.valve.*') to their units."""
    names = names if isinstance(names, list) else [names]
    outputs = sorted(n for n in units if not n.startswith("in."))
    for name in names:
        if not isinstance(name, str) or not any(fnmatch.fnmatchcase(name, o) for o in outputs):
            raise InputError(key, name, f"an output of task {task_name!r}: {outputs}")
    return names


def column_unit(units: dict, column: str) -> str | None:
    """The SI unit of a result column: its own entry, else that of the first output pattern
    it matches; None when it has none."""
    if column in units:
        return units[column]
    return next((unit for pattern, unit in units.items() if fnmatch.fnmatchcase(column, pattern)),
                None)
