"""The `pamarm` command: one subcommand group per part of the system.

Each group lives beside the code it drives (pamarm/<part>/cli.py) and exposes
register(subparsers); this module only assembles them and turns PamarmError into a
one-line message with exit status 2.

Building the parser imports no numpy, pandas, matplotlib, CasADi, SciPy, fmpy or dask, so
that `pamarm --help` answers at once: the group modules import their machinery inside the
command handlers, and the packages re-export their API lazily (pamarm.lazy_exports).
tests/test_cli_front_door.py checks it for every --help.
"""

import argparse
import importlib
import json
import sys

from .errors import PamarmError

COMMAND_GROUPS = ["pam", "arm", "fmu", "scenarios", "sweep"]
"""Modules pamarm.<name>.cli that register subcommands; missing ones are skipped."""


def emit(result, as_json: bool, text: str | None = None) -> None:
    """Print a result as JSON (for scripts) or as the given human-readable text."""
    if as_json:
        print(json.dumps(result, indent=2, default=float))
    else:
        print(text if text is not None else json.dumps(result, indent=2, default=float))


def build_parser() -> argparse.ArgumentParser:
    """The `pamarm` parser with every command group of COMMAND_GROUPS that is installed."""
    parser = argparse.ArgumentParser(prog="pamarm", description=__doc__.splitlines()[0])
    subparsers = parser.add_subparsers(dest="group", required=True)
    for name in COMMAND_GROUPS:
        try:
            module = importlib.import_module(f"pamarm.{name}.cli")
        except ModuleNotFoundError as error:
            if error.name in (f"pamarm.{name}", f"pamarm.{name}.cli"):
                continue
            raise
        module.register(subparsers)
    return parser


def main(argv=None) -> int:
    parser = build_parser()
    args = parser.parse_args(argv)
    try:
        return int(args.run(args) or 0)
    except PamarmError as error:
        print(f"pamarm: error: {error}", file=sys.stderr)
        return 2
    except FileNotFoundError as error:
        print(f"pamarm: error: file not found: {error.filename}", file=sys.stderr)
        return 2


if __name__ == "__main__":
    sys.exit(main())
