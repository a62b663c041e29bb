"""`pamarm fmu build [names] --fmi 2|3 --out DIR` and `pamarm fmu check DIR`.

The components, the FMU builder and fmpy are imported by the command that runs, not when
the parser is built, so that `pamarm --help` answers at once.
"""

from __future__ import annotations

from ..cli import emit
from ..errors import InputError


def _parse_param(text: str):
    """key=value with value as int, float, bool or string."""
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
    return key, value


def _build(args) -> int:
    from ..components.base import component_registry
    from .build import build_fmu

    names = args.names or sorted(component_registry())
    params = dict(_parse_param(p) for p in args.param)
    built = {}
    for name in names:
        built[name] = str(build_fmu(name, fmi_version=args.fmi, out_dir=args.out, **params))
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
    build.add_argument("--fmi", type=int, choices=(2, 3), default=2, help="FMI version")
    build.add_argument("--out", default=".", help="output folder (default: .)")
    build.add_argument("--param", action="append", default=[],
                       help="factory keyword key=value, e.g. model=force_balance (repeatable)")
    build.add_argument("--json", action="store_true", help="print JSON")
    build.set_defaults(run=_build)
    check = commands.add_parser("check", help="validate and smoke-run every .fmu in a folder")
    check.add_argument("directory")
    check.add_argument("--json", action="store_true", help="print JSON")
    check.set_defaults(run=_check)
