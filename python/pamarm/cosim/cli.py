"""`pamarm run scenarios/<name>.toml` (co-simulate a scenario) and `pamarm ssp` (export it as SSP)."""

from pathlib import Path

from ..errors import InputError, PamarmError
from ..scenario import export_ssp, load_scenario
from .failures import CosimError
from .runner import describe_failure, fmu_paths, run_scenario
from ..units import quantity


def _index(text: str) -> int:
    try:
        return int(text)
    except ValueError:
        raise InputError("--variants", text, "comma-separated variant indices (0, 1, ...)") from None


def _run(args) -> int:
    scenario = load_scenario(args.scenario)
    try:
        stop = None if args.stop_time is None else quantity(args.stop_time, "s", "--stop-time")
        variants = None if args.variants is None else [_index(v) for v in args.variants.split(",")]
        run_scenario(scenario, args.out, plots=not args.no_plots, progress=args.progress,
                     variants=variants, stop_time=stop)
    except CosimError as error:
        raise PamarmError(describe_failure(error)) from None
    return 0


def _ssp(args) -> int:
    scenario = load_scenario(args.scenario)
    out = Path(args.out or Path(scenario.outputs["directory"]) / f"{scenario.name}.ssp")
    print(export_ssp(scenario, fmu_paths(scenario), out))
    return 0


def register(subparsers) -> None:
    run = subparsers.add_parser("run", help="co-simulate a scenario file: results, plots, summary")
    run.add_argument("scenario", help="scenario TOML file (see scenarios/README.md)")
    run.add_argument("--out", help="result directory (default: [outputs] directory of the scenario)")
    run.add_argument("--no-plots", action="store_true", help="write results and summary only")
    run.add_argument("--progress", action="store_true", default=None, help="always show a progress bar")
    run.add_argument("--variants", help="run only these variant indices, e.g. 0,3 (default: all)")
    run.add_argument("--stop-time", help="override the scenario's stop time, e.g. 0.5s")
    run.set_defaults(run=_run)
    ssp = subparsers.add_parser("ssp", help="export a scenario as an SSP archive (.ssp)")
    ssp.add_argument("scenario", help="scenario TOML file")
    ssp.add_argument("--out", help="the .ssp file to write")
    ssp.set_defaults(run=_ssp)
