"""Run a sweep's points on dask.distributed (or serially) into one Parquet file.

Each point is an independent, deterministic task. Finished points are kept one file per
point beside the output (`<output>.points/`), so a re-run submits only what is missing
and a sweep interrupted by a crash resumes where it stopped.

A finished point is reused only while everything it read is unchanged: its key hashes the
task, its inputs, the bytes of the files its plan lists (a scenario file, the CSV and FMU
files the scenario names) and the package's fingerprint (version, Python sources, data
files, FMU C layer). Editing any of them recomputes the points that read it.

The table holds the inputs as SI floats (set.<key> quantities too) beside the outputs, with
each column's SI unit in its metadata (attrs["units"]). Ctrl-C keeps the finished points in
<output stem>.partial.parquet (SweepInterrupted says how many); a complete run removes it.
"""

import hashlib
import importlib.metadata
import json
import logging
import os
import signal
import threading
import traceback
from pathlib import Path

import pandas as pd

from ..errors import InputError, require_integer, require_number
from .checks import column_unit
from .spec import SweepSpec
from .tasks import TASKS

_PACKAGE_FILES = {".py", ".toml", ".csv", ".c", ".h"}
"""Suffixes of the package's files that can change a result: sources, data, C code."""


def package_fingerprint() -> str:
    """pamarm's version and a hash of its sources and data files (python/pamarm/**, the FMU
    C layer): results computed by another version of the code are not reused. About 10 ms;
    computed once per run."""
    import pamarm

    from ..resources import c_layer

    root = Path(pamarm.__file__).parent
    files = sorted(p for p in root.rglob("*") if p.suffix in _PACKAGE_FILES and p.is_file())
    files += sorted(p for p in (c_layer() / "src").glob("*") if p.suffix in _PACKAGE_FILES)
    digest = hashlib.sha256(importlib.metadata.version("pamarm").encode())
    for path in files:
        digest.update(path.name.encode())
        digest.update(path.read_bytes())
    return digest.hexdigest()


def point_keys(spec: SweepSpec) -> list[str]:
    """The cache key of every point of the sweep, in the order of spec.points: the task, the
    point's full inputs, the bytes of the files it reads and the package fingerprint, hashed.
    Each file is read once per call however many points read it."""
    package = package_fingerprint()
    digests = {}
    keys = []
    for point, plan in zip(spec.points, spec.plans):
        for path in plan.reads:
            if path not in digests:
                digests[path] = hashlib.sha256(path.read_bytes()).hexdigest()
        canonical = json.dumps({"task": spec.task, "inputs": spec.inputs(point), "package": package,
                                "files": {str(p): digests[p] for p in plan.reads}},
                               sort_keys=True, default=str)
        keys.append(hashlib.sha256(canonical.encode()).hexdigest()[:20])
    return keys


def _caused_by_ctrl_c(error: BaseException) -> bool:
    """Whether a KeyboardInterrupt is in the error's chain: Ctrl-C inside a CasADi call comes
    out as a SystemError ("returned a result with an exception set") caused by it."""
    while error is not None:
        if isinstance(error, KeyboardInterrupt):
            return True
        error = error.__cause__ or error.__context__
    return False


OUTPUT_UNITS = "units"
"""Key under which a computation may return {output column: unit} for outputs whose units
only the computation knows (the recorded signals of a co-simulation); not a column."""


def run_point(task_name: str, inputs: dict, shipped: dict | None = None) -> dict:
    """Evaluate one point; a failing task is reported with its error, never raised (but
    Ctrl-C is, also when a library wrapped it in another error).

    `shipped` holds files the client sent to every worker (FMUs), name -> bytes."""
    try:
        outputs = TASKS[task_name].run(inputs, shipped or {})
        return {"status": "ok", "error": "", **outputs}
    except Exception as error:  # a sweep reports failed points and goes on
        if _caused_by_ctrl_c(error):
            raise KeyboardInterrupt from error
        detail = traceback.format_exception_only(type(error), error)[-1].strip()
        return {"status": "failed", "error": detail}


def _points_folder(spec: SweepSpec) -> Path:
    return spec.output.with_name(spec.output.name + ".points")


def _pending(spec: SweepSpec, keys: list[str], reuse: bool):
    """(records of the points finished before under the same key, [(key, inputs)] to run)."""
    folder = _points_folder(spec)
    done, todo = {}, []
    for key, point in zip(keys, spec.points):
        stored = folder / f"{key}.json"
        if reuse and stored.is_file():
            record = json.loads(stored.read_text())
            if record.get("status") == "ok":
                done[key] = record
                continue
        todo.append((key, spec.inputs(point)))
    return done, todo


def _store(spec: SweepSpec, key: str, inputs: dict, result: dict) -> dict:
    """Keep one finished point as <output>.points/<key>.json (written whole, then renamed):
    its inputs as the table holds them (set.<key> quantities in SI) and its result."""
    task = TASKS[spec.task]
    folder = _points_folder(spec)
    folder.mkdir(parents=True, exist_ok=True)
    record = {"point": key, **{f"in.{k}": task.table_value(k, v) for k, v in inputs.items()},
              **result}
    temporary = folder / f".{key}.{os.getpid()}.tmp"
    temporary.write_text(json.dumps(record, default=float))
    temporary.replace(folder / f"{key}.json")
    return record


def partial_path(spec: SweepSpec) -> Path:
    """Where an interrupted sweep leaves the points it finished: <output stem>.partial.parquet."""
    return spec.output.with_name(f"{spec.output.stem}.partial{spec.output.suffix}")


class SweepInterrupted(KeyboardInterrupt):
    """Ctrl-C during a sweep. The points finished so far (`done` of `total`) are in the
    table `partial` (None when none finished); a rerun computes only the others."""

    def __init__(self, done: int, total: int, partial: Path | None):
        super().__init__(f"sweep interrupted: {done} of {total} points done")
        self.done, self.total, self.partial = done, total, partial


def _table(spec: SweepSpec, keys: list[str], records: dict, reused: int,
           path: Path) -> pd.DataFrame:
    """The result table of the finished points, in the order of the points, written to
    `path` with the columns' SI units in attrs["units"] (kept in the Parquet metadata);
    attrs also say how many points came from the cache (`reused`) and how many were computed."""
    rows = [records[k] for k in dict.fromkeys(keys) if k in records]
    reported = {}   # units a computation reports with its outputs (a co-simulation's signals)
    for row in rows:
        reported.update(row.get(OUTPUT_UNITS) or {})
    frame = pd.DataFrame([{k: v for k, v in row.items() if k != OUTPUT_UNITS} for row in rows])
    if spec.collect:
        keep = ["point"] + [c for c in frame.columns if c.startswith("in.")] + ["status", "error"]
        frame = frame[keep + [c for c in spec.collect if c in frame.columns]]
    frame.attrs["sweep"] = spec.name
    frame.attrs["task"] = spec.task
    frame.attrs["units"] = {c: u for c in frame.columns
                            if (u := column_unit(spec.units, c) or reported.get(c))}
    path.parent.mkdir(parents=True, exist_ok=True)
    frame.to_parquet(path, index=False)
    frame.attrs["reused"] = reused
    frame.attrs["computed"] = len(records) - reused
    return frame


def _assemble(spec: SweepSpec, keys: list[str], records: dict, reused: int) -> pd.DataFrame:
    """The complete result table at spec.output (the table of an interrupted run removed)."""
    frame = _table(spec, keys, records, reused, spec.output)
    partial_path(spec).unlink(missing_ok=True)
    return frame


def _interrupted(spec: SweepSpec, keys: list[str], records: dict,
                 reused: int) -> SweepInterrupted:
    """After Ctrl-C: the finished points go to the partial table, which replaces an older
    table at spec.output (that one no longer answers the sweep as it is now)."""
    partial = None
    if records:
        partial = partial_path(spec)
        _table(spec, keys, records, reused, partial)
        spec.output.unlink(missing_ok=True)
    return SweepInterrupted(len(records), len(set(keys)), partial)


class _CtrlC:
    """Notes Ctrl-C while a block runs (then raises KeyboardInterrupt as Python does).

    A library can swallow the KeyboardInterrupt (CasADi turns it into its own exception,
    which the caller may take for a failed solve), so a point that ran while Ctrl-C came is
    not kept: `pressed` says so. Only the main thread receives signals; elsewhere, and when
    SIGINT is ignored, `pressed` stays False."""

    def __enter__(self):
        self.pressed, self.previous = False, None
        if (threading.current_thread() is threading.main_thread()
                and signal.getsignal(signal.SIGINT) is not signal.SIG_IGN):
            self.previous = signal.signal(signal.SIGINT, self._note)
        return self

    def _note(self, signum, frame):
        self.pressed = True
        raise KeyboardInterrupt

    def __exit__(self, *exception):
        if self.previous is not None:
            signal.signal(signal.SIGINT, self.previous)


def run_serial(spec: SweepSpec, reuse: bool = True, progress: bool = False) -> pd.DataFrame:
    """Run every point in this process; the reference the distributed run must equal.
    Ctrl-C raises SweepInterrupted after keeping what finished (not the point it hit)."""
    from tqdm import tqdm

    keys = point_keys(spec)
    records, todo = _pending(spec, keys, reuse)
    reused = len(records)
    try:
        files = TASKS[spec.task].prepare(spec) if todo else {}
        with _CtrlC() as ctrl_c:
            for key, inputs in tqdm(todo, desc=spec.name, disable=not progress):
                result = run_point(spec.task, inputs, files)
                if ctrl_c.pressed:
                    raise KeyboardInterrupt
                records[key] = _store(spec, key, inputs, result)
    except KeyboardInterrupt:
        raise _interrupted(spec, keys, records, reused) from None
    return _assemble(spec, keys, records, reused)


def check_scheduler_address(address: str, field: str = "scheduler") -> str:
    """Return a dask scheduler address (scheme://host:port, e.g. tcp://10.0.0.5:8786) or
    raise InputError naming the field: a malformed address is refused before connecting."""
    from distributed.comm import parse_address
    from distributed.comm.addressing import parse_host_port
    from distributed.comm.registry import backends

    schemes = sorted(set(backends) - {"inproc"})  # inproc addresses live inside one process
    expected = f"a dask scheduler address scheme://host:port, scheme one of {schemes}"
    try:
        scheme, location = parse_address(address, strict=True)
        host, port = parse_host_port(location)
    except (TypeError, ValueError):
        raise InputError(field, address, expected) from None
    if scheme not in schemes or not host or not 0 < port < 65536:
        raise InputError(field, address, expected)
    return address


def _connect(scheduler: str | None, n_workers: int, connect_timeout: float):
    """(client, the LocalCluster it owns or None): a client of the scheduler at `scheduler`,
    or of a new LocalCluster of `n_workers` processes. A scheduler that does not answer
    within `connect_timeout` seconds is an InputError."""
    from dask.distributed import Client, LocalCluster

    if scheduler is None:
        require_integer("n_workers", n_workers, 1)
        cluster = LocalCluster(n_workers=n_workers, threads_per_worker=1, processes=True,
                               dashboard_address=None, silence_logs=logging.ERROR)
        return Client(cluster), cluster
    check_scheduler_address(scheduler)
    require_number("connect_timeout", connect_timeout, 0.0, lower_open=True)
    try:
        return Client(scheduler, timeout=connect_timeout), None
    except OSError:
        raise InputError("scheduler", scheduler,
                         f"a dask scheduler that answers within {connect_timeout:g} s") from None


def run_sweep(spec: SweepSpec, scheduler: str | None = None, n_workers: int = 2,
              reuse: bool = True, progress: bool = True, retries: int = 3,
              connect_timeout: float = 10.0) -> pd.DataFrame:
    """Run the sweep on dask.distributed: an existing scheduler address, or a LocalCluster
    of `n_workers` processes. A worker that dies has its tasks retried on another; Ctrl-C
    raises SweepInterrupted after keeping what finished.

    The workers need no file of the client: paths in the points are absolute (resolved when
    the sweep file was read) and the FMUs are shipped as bytes."""
    from dask.distributed import as_completed
    from tqdm import tqdm

    keys = point_keys(spec)
    records, todo = _pending(spec, keys, reuse)
    reused = len(records)
    if not todo:
        return _assemble(spec, keys, records, reused)
    client, cluster = _connect(scheduler, n_workers, connect_timeout)
    try:
        files = TASKS[spec.task].prepare(spec)
        shipped = client.scatter(files, broadcast=True) if files else None
        futures = {}
        for key, inputs in todo:
            future = client.submit(run_point, spec.task, inputs, shipped,
                                   key=f"{spec.name}-{key}", retries=retries, pure=False)
            futures[future] = (key, inputs)
        for future in tqdm(as_completed(futures), total=len(futures), desc=spec.name,
                           disable=not progress):
            key, inputs = futures[future]
            records[key] = _store(spec, key, inputs, future.result())
    except KeyboardInterrupt:
        raise _interrupted(spec, keys, records, reused) from None
    finally:
        client.close()
        if cluster is not None:
            cluster.close()
    return _assemble(spec, keys, records, reused)
