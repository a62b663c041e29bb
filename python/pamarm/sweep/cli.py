"""`pamarm sweep <sweep-file>`: run a parameter study on dask.distributed.

Every option and the whole sweep file are checked before any point runs (one line, exit 2).
Failed points are summed up one line per distinct error. Ctrl-C prints how many points
finished and where they are kept (pamarm.cli.note_progress), then the KeyboardInterrupt goes
on to pamarm's main, which prints it and exits 130."""

import dataclasses

from ..cli import HelpWithDefaults, emit, note_progress, refuse_options
from ..errors import InputError, require_integer
from ..units import parse_quantity


def _connect_timeout(text: str) -> float:
    """--connect-timeout: a time > 0, seconds or with a unit ('500ms')."""
    seconds = parse_quantity(text, "time", "--connect-timeout")
    if not seconds > 0:
        raise InputError("--connect-timeout", text, "a time > 0 (seconds, or with a unit: '500ms')")
    return seconds


def _failures(frame, varied) -> list[dict]:
    """The failed points grouped by error: each distinct error once, with how many points
    gave it and the varied inputs (SI) of the first of them."""
    groups = {}
    for _, row in frame[frame["status"] != "ok"].iterrows():
        group = groups.setdefault(row["error"], {
            "error": row["error"], "points": 0,
            "first": {name: row[f"in.{name}"] for name in varied}})
        group["points"] += 1
    return list(groups.values())


def _shown(inputs: dict, units: dict) -> str:
    return ", ".join(f"{name}={value:.6g} {units[name]}" if units.get(name) else f"{name}={value!r}"
                     for name, value in inputs.items())


def _check_options(args) -> tuple[int, float]:
    """(local workers, connect timeout in s); options the run would ignore are refused."""
    if args.serial:
        refuse_options(args, ["--scheduler", "--workers", "--connect-timeout"],
                       "with --serial (the points run in this process)")
    if args.scheduler is not None:
        refuse_options(args, ["--workers"], "with --scheduler (its workers run the points)")
    else:
        refuse_options(args, ["--connect-timeout"], "without --scheduler")
    workers = require_integer("--workers", args.workers, 1) if args.workers is not None else 2
    timeout = _connect_timeout(args.connect_timeout) if args.connect_timeout is not None else 10.0
    return workers, timeout


def _run(args) -> int:
    workers, timeout = _check_options(args)
    from .runner import SweepInterrupted, check_scheduler_address, run_serial, run_sweep
    from .spec import check_output, load_sweep

    if args.scheduler is not None:
        check_scheduler_address(args.scheduler, "--scheduler")
    out = check_output("--out", args.out) if args.out is not None else None
    spec = load_sweep(args.sweep_file)
    if out is not None:
        spec = dataclasses.replace(spec, output=out)
    try:
        if args.serial:
            frame = run_serial(spec, reuse=not args.fresh, progress=not args.json)
        else:
            frame = run_sweep(spec, scheduler=args.scheduler, n_workers=workers,
                              reuse=not args.fresh, progress=not args.json,
                              connect_timeout=timeout)
    except SweepInterrupted as stop:
        kept = f"kept in {stop.partial} (marked partial)" if stop.partial else "none kept"
        note_progress(f"{stop.done} of {stop.total} points done, {kept}; "
                      f"a rerun computes only the others")
        raise
    from .plots import plot_sweep

    pictures = plot_sweep(frame, spec.plots, spec.units, spec.output, spec.varied)
    failures = _failures(frame, spec.varied)
    units = {name: spec.units.get(f"in.{name}") for name in spec.varied}
    summary = {
        "sweep": spec.name, "task": spec.task, "points": len(frame),
        "ok": int((frame["status"] == "ok").sum()), "failed": int((frame["status"] != "ok").sum()),
        "reused": frame.attrs["reused"], "computed": frame.attrs["computed"],
        "failures": failures, "units": units,
        "output": str(spec.output), "plots": [str(p) for p in pictures],
    }
    lines = [f"sweep {spec.name} ({spec.task}): {summary['ok']}/{len(frame)} points ok "
             f"({summary['reused']} reused, {summary['computed']} computed), "
             f"written to {spec.output}"]
    lines += [f"  plot: {p}" for p in pictures]
    lines += [f"  failed ({f['points']} point{'s' if f['points'] > 1 else ''}): {f['error']}"
              + (f" (first at {_shown(f['first'], units)})" if f["first"] else "")
              for f in failures]
    emit(summary, args.json, "\n".join(lines))
    return 1 if summary["failed"] else 0


def register(subparsers) -> None:
    parser = subparsers.add_parser("sweep", help="run a parameter study (sweep file)",
                                   formatter_class=HelpWithDefaults)
    parser.add_argument("sweep_file", help="TOML sweep file (see scenarios/sweeps/README.md)")
    parser.add_argument("--scheduler", help="address of an existing dask scheduler, tcp://host:port "
                                            "(default: a local cluster of --workers processes)")
    parser.add_argument("--workers", type=int,
                        help="local worker processes, an integer >= 1 (default 2)")
    parser.add_argument("--connect-timeout",
                        help="how long to wait for the --scheduler to answer, e.g. 30s "
                             "(default 10s)")
    parser.add_argument("--serial", action="store_true", help="run in this process, no dask")
    parser.add_argument("--fresh", action="store_true", help="recompute points already done")
    parser.add_argument("--out", help="result table, a .parquet file (default: output of the "
                                      "sweep file)")
    parser.add_argument("--json", action="store_true", help="print the summary as JSON")
    parser.set_defaults(run=_run)
