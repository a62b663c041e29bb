"""`pamarm fmu build [names] --fmi 2|3 --out DIR` and `pamarm fmu check DIR`.

The components, the FMU builder and fmpy are imported by the command that runs, not when
the parser is built, so that `pamarm --help` answers at once.
"""

from __future__ import annotations

from ..cli import emit
from ..errors import InputError


def _parse_param(text: str):
    """key=value with value as int, float, bool, a quantity converted to SI ('653.325kPa' ->
    653325.0, units.to_si) or a string."""
    from ..units import to_si

    if "=" not in text:
        raise InputError("--param", text, "key=value")
    key, value = text.split("=", 1)
    for convert in (int, float):
        try:
            return key, convert(value)
        except ValueError:
            pass
    if value.lower() in ("true", "false"):
        return key, value.lower() == "true"
    return key, to_si(value, f"--param {key}")


def _as_param_error(error: InputError, given: dict) -> InputError:
    """A factory's error about one of its keywords, named as the --param the user wrote
    (factories name a keyword 'pressure' or 'build.n_sections'); other errors unchanged."""
    key = error.field.removeprefix("build.")
    if key in given:
        return InputError(f"--param {key}", given[key], error.expected)
    return error


def _build(args) -> int:
    from pathlib import Path

    from ..components.base import component_registry
    from .build import build_fmu

    if Path(args.out).exists() and not Path(args.out).is_dir():
        raise InputError("--out", args.out, "a folder (this is an existing file)")
    names = args.names or sorted(component_registry())
    params = dict(_parse_param(p) for p in args.param)
    given = dict(p.split("=", 1) for p in args.param)   # the values as written, for messages
    built = {}
    try:
        for name in names:
            built[name] = str(build_fmu(name, fmi_version=args.fmi, out_dir=args.out, **params))
    except InputError as error:
        raise _as_param_error(error, given) from None
    emit(built, args.json, "\n".join(built.values()))
    return 0


def _check(args) -> int:
    from .check import check_directory

    report = check_directory(args.directory)
    lines = [f"{name}: {'ok' if not problems else '; '.join(problems)}"
             for name, problems in report.items()]
    emit(report, args.json, "\n".join(lines))
    return 0 if all(not problems for problems in report.values()) else 1


def register(subparsers) -> None:
    """Add the `fmu` command group."""
    parser = subparsers.add_parser("fmu", help="build and check the component FMUs")
    commands = parser.add_subparsers(dest="fmu_command", required=True)
    build = commands.add_parser("build", help="build FMUs of registered components (cached)")
    build.add_argument("names", nargs="*", help="component names (default: all)")
    build.add_argument("--fmi", type=int, choices=(2, 3), default=2, help="FMI version (default: 2)")
    build.add_argument("--out", default=".", help="output folder (default: .)")
    build.add_argument("--param", action="append", default=[],
                       help="factory keyword key=value, e.g. model=force_balance or "
                            "pressure=653.325kPa (units converted to SI; repeatable)")
    build.add_argument("--json", action="store_true", help="print JSON")
    build.set_defaults(run=_build)
    check = commands.add_parser("check", help="validate and smoke-run every .fmu in a folder")
    check.add_argument("directory", help="a folder of .fmu files, or one .fmu file")
    check.add_argument("--json", action="store_true", help="print JSON")
    check.set_defaults(run=_check)
