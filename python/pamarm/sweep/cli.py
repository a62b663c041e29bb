"""`pamarm sweep <sweep-file>`: run a parameter study on dask.distributed."""

import dataclasses
from pathlib import Path

from ..cli import emit
from ..errors import InputError, require_integer
from ..units import parse_quantity


def _connect_timeout(text: str) -> float:
    """--connect-timeout: a time > 0, seconds or with a unit ('500ms')."""
    seconds = parse_quantity(text, "time", "--connect-timeout")
    if not seconds > 0:
        raise InputError("--connect-timeout", text, "a time > 0 (seconds, or with a unit: '500ms')")
    return seconds


def _run(args) -> int:
    require_integer("--workers", args.workers, 1)
    timeout = _connect_timeout(args.connect_timeout)
    from .runner import check_scheduler_address, run_serial, run_sweep
    from .spec import load_sweep

    if args.scheduler is not None:
        check_scheduler_address(args.scheduler, "--scheduler")
    spec = load_sweep(args.sweep_file)
    if args.out is not None:
        spec = dataclasses.replace(spec, output=Path(args.out))
    if args.serial:
        frame = run_serial(spec, reuse=not args.fresh, progress=not args.json)
    else:
        frame = run_sweep(spec, scheduler=args.scheduler, n_workers=args.workers,
                          reuse=not args.fresh, progress=not args.json, connect_timeout=timeout)
    from .plots import plot_sweep
    from .tasks import TASKS

    pictures = plot_sweep(frame, spec.plots, TASKS[spec.task], spec.output.parent)
    failed = frame[frame["status"] != "ok"]
    inputs = [c for c in frame.columns if c.startswith("in.")]
    summary = {
        "sweep": spec.name, "task": spec.task, "points": len(frame),
        "ok": int((frame["status"] == "ok").sum()), "failed": len(failed),
        "reused": frame.attrs["reused"], "computed": frame.attrs["computed"],
        "failures": [{**{c[3:]: row[c] for c in inputs}, "error": row["error"]}
                     for _, row in failed.iterrows()],
        "output": str(spec.output), "plots": [str(p) for p in pictures],
    }
    lines = [f"sweep {spec.name} ({spec.task}): {summary['ok']}/{len(frame)} points ok "
             f"({summary['reused']} reused, {summary['computed']} computed), "
             f"written to {spec.output}"]
    lines += [f"  plot: {p}" for p in pictures]
    lines += [f"  failed: {f}" for f in summary["failures"]]
    emit(summary, args.json, "\n".join(lines))
    return 1 if len(failed) else 0


def register(subparsers) -> None:
    parser = subparsers.add_parser("sweep", help="run a parameter study (sweep file)")
    parser.add_argument("sweep_file", help="TOML sweep file (see scenarios/sweeps/README.md)")
    parser.add_argument("--scheduler", help="address of an existing dask scheduler, tcp://host:port")
    parser.add_argument("--workers", type=int, default=2,
                        help="local worker processes, >= 1 (default 2; not with --scheduler)")
    parser.add_argument("--connect-timeout", default="10s",
                        help="how long to wait for the --scheduler to answer (default 10s)")
    parser.add_argument("--serial", action="store_true", help="run in this process, no dask")
    parser.add_argument("--fresh", action="store_true", help="recompute points already done")
    parser.add_argument("--out", help="Parquet output file (default from the sweep file)")
    parser.add_argument("--json", action="store_true", help="print the summary as JSON")
    parser.set_defaults(run=_run)
