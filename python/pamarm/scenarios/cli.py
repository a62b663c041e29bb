"""`pamarm run SCENARIO` (co-simulate), `pamarm ssp SCENARIO` (export as SSP) and
`pamarm optimize SCENARIO` (optimal reaches to its [optimization] targets).

The heavy parts (CasADi, fmpy, the optimizer) are imported when a command runs, not when
the parser is built, so that `pamarm --help` answers at once.
"""

from pathlib import Path

from ..errors import InputError, PamarmError
from .spec import FORMULATIONS


def _indices(text: str, count: int) -> list:
    """The variant indices of --variants ('0,3'), each in 0..count-1."""
    expected = f"comma-separated variant indices in 0..{count - 1}"
    try:
        indices = [int(part) for part in text.split(",")]
    except ValueError:
        raise InputError("--variants", text, expected) from None
    if not all(0 <= index < count for index in indices):
        raise InputError("--variants", text, expected)
    return indices


def _run(args) -> int:
    from ..cli import emit, note_progress
    from ..cosim.failures import CosimError
    from .checks import check_directory
    from .runner import describe_failure, run_scenario
    from .spec import load_scenario

    scenario = load_scenario(args.scenario)
    if args.out is not None:
        check_directory(args.out, "--out")
    if args.stop_time is not None:
        scenario = scenario.stopping_at(args.stop_time, "--stop-time")
    variants = None if args.variants is None else _indices(args.variants, len(scenario.variants()))
    summaries = []
    try:
        run_scenario(scenario, args.out, plots=not args.no_plots, progress=args.progress,
                     variants=variants, note=note_progress, report=summaries.append,
                     echo=(lambda text: None) if args.json else print)
    except CosimError as error:
        raise PamarmError(describe_failure(error)) from None
    if args.json:
        emit(summaries, True)
    return 0


def _ssp(args) -> int:
    import zipfile

    from ..cli import emit
    from .runner import fmu_paths
    from .spec import load_scenario
    from .ssp import export_ssp

    scenario = load_scenario(args.scenario)
    out = Path(args.out or Path(scenario.outputs["directory"]) / f"{scenario.name}.ssp")
    warnings = []
    collect = {"warn": warnings.append} if args.json else {}   # else warnings go to stderr
    written = export_ssp(scenario, fmu_paths(scenario), out, **collect)
    with zipfile.ZipFile(written) as archive:   # the scenario's FMUs and its blocks' FMUs
        packed = sorted(Path(n).stem for n in archive.namelist()
                        if n.startswith("resources/") and n.endswith(".fmu"))
    emit({"ssp": str(written), "components": packed,
          "warnings": warnings}, args.json, str(written))
    return 0


def _optimize(args) -> int:
    import numpy as np

    from ..cli import emit
    from .checks import check_directory
    from .optimal import end_progress, optimize_scenario, progress_printer
    from .spec import load_scenario

    if args.intervals is not None and args.intervals < 2:
        raise InputError("--intervals", args.intervals, "an integer >= 2")
    check_directory(args.out, "--out")
    scenario = load_scenario(args.scenario)
    targets = len(scenario.optimization["targets"]) if scenario.optimization else 0
    try:
        plan = optimize_scenario(scenario, args.out, args.intervals,
                                 progress=progress_printer(targets),
                                 formulation=args.formulation)
    finally:
        end_progress()
    result = {"csv": str(plan.csv), "png": str(plan.png),
              "targets": [{"tip_m": list(t.target.tip), "tip_error_m": t.tip_error,
                           "iterations": t.iterations, "solve_s": t.solve_seconds,
                           "air_mass_kg": t.air_mass} for t in plan.trajectories]}
    lines = [f"{k + 1}: tip {np.round(np.array(t.target.tip) * 1e3, 2).tolist()} mm reached to "
             f"{t.tip_error * 1e3:.2e} mm in {t.iterations} iterations, {t.solve_seconds:.2f} s"
             for k, t in enumerate(plan.trajectories)]
    emit(result, args.json, "\n".join(lines + [f"wrote {plan.csv}", f"wrote {plan.png}"]))
    return 0


def register(subparsers) -> None:
    run = subparsers.add_parser("run", help="co-simulate a scenario file: results, plots, summary")
    run.add_argument("scenario", help="scenario TOML file (see scenarios/README.md)")
    run.add_argument("--out", help="result directory (default: [outputs] directory of the scenario)")
    run.add_argument("--no-plots", action="store_true", help="write results and summary only")
    run.add_argument("--progress", action="store_true", default=None, help="always show a progress bar")
    run.add_argument("--variants", help="run only these variant indices, e.g. 0,3 (default: all)")
    run.add_argument("--stop-time", help="override the scenario's stop time, e.g. 0.5s")
    run.add_argument("--json", action="store_true",
                     help="print a summary per run as JSON (final values in SI with a units "
                          "map, files written, real-time factor, reach error) instead of text")
    run.set_defaults(run=_run)
    ssp = subparsers.add_parser("ssp", help="export a scenario as an SSP archive (.ssp)")
    ssp.add_argument("scenario", help="scenario TOML file")
    ssp.add_argument("--out", help="the .ssp file to write (default: <outputs directory>/<scenario name>.ssp)")
    ssp.add_argument("--json", action="store_true",
                     help="print the archive, its components and the master settings SSP cannot carry as JSON")
    ssp.set_defaults(run=_ssp)
    optimize = subparsers.add_parser("optimize", help="optimal pressure trajectories to targets",
                                     description="Optimal set-point trajectories to the scenario's "
                                     "[optimization] targets, on the scenario's own arm.")
    optimize.add_argument("scenario", help="scenario TOML with an [optimization] table")
    optimize.add_argument("--out", default="results", help="output folder (default results/)")
    optimize.add_argument("--intervals", type=int, default=None,
                          help="collocation intervals (default: the scenario's, else 50)")
    optimize.add_argument("--formulation", choices=FORMULATIONS, default=None,
                          help="collocation (the full plant) or quasi-static (the slow "
                               "mechanics; default: the scenario's, else collocation)")
    optimize.add_argument("--json", action="store_true", help="print the result as JSON")
    optimize.set_defaults(run=_optimize)
