"""The `pamarm` command: one subcommand group per part of the system.

Each group lives beside the code it drives (pamarm/<part>/cli.py) and exposes
register(subparsers); this module only assembles them and turns PamarmError into a
one-line message with exit status 2, Ctrl-C into "pamarm: interrupted" with status 130 and
a closed pipe into a quiet end (see main).

Building the parser imports no numpy, pandas, matplotlib, CasADi, SciPy, fmpy or dask, so
that `pamarm --help` answers at once: the group modules import their machinery inside the
command handlers, and the packages re-export their API lazily (pamarm.lazy_exports).
tests/test_cli_front_door.py checks it for every --help.
"""

import argparse
import importlib
import json
import os
import re
import sys

from .errors import InputError, PamarmError

COMMAND_GROUPS = ["pam", "arm", "fmu", "scenarios", "sweep"]
"""Modules pamarm.<name>.cli that register subcommands; missing ones are skipped."""


def emit(result, as_json: bool, text: str | None = None) -> None:
    """Print a result as JSON (for scripts) or as the given human-readable text."""
    if as_json:
        print(json.dumps(result, indent=2, default=float))
    else:
        print(text if text is not None else json.dumps(result, indent=2, default=float))


def refuse_options(args, options, why: str) -> None:
    """Refuse any of the options that was given although the command would ignore it.

    An option counts as given when its value is neither None nor False (a store_true flag);
    the error names it and says why: f"no {option} {why}".
    """
    for option in options:
        value = getattr(args, option.lstrip("-").replace("-", "_"))
        if value is not None and value is not False:
            raise InputError(option, value, f"no {option} {why}")


class HelpWithDefaults(argparse.HelpFormatter):
    """Help that ends each option's text with its default, unless it has none (None, False)
    or the text already says it: pass as formatter_class to a command's parser."""

    def _get_help_string(self, action):
        text = action.help or ""
        if (not action.option_strings or action.default in (None, False, argparse.SUPPRESS)
                or "default" in text):
            return text
        return text + " (default: %(default)s)"


class OneLineErrorParser(argparse.ArgumentParser):
    """An ArgumentParser whose usage errors are one line, like every other pamarm error.

    argparse prints the usage (several lines) before the error; here the error names the
    command and points at its --help instead. Subcommand parsers inherit the class.
    """

    def error(self, message):
        self.exit(2, f"{self.prog}: error: {message} (see {self.prog} --help)\n")


def build_parser() -> argparse.ArgumentParser:
    """The `pamarm` parser with every command group of COMMAND_GROUPS that is installed."""
    parser = OneLineErrorParser(prog="pamarm", description=__doc__.splitlines()[0])
    parser.add_argument("--version", action="version", version=f"%(prog)s {_package_version()}")
    subparsers = parser.add_subparsers(dest="command", required=True)
    for name in COMMAND_GROUPS:
        try:
            module = importlib.import_module(f"pamarm.{name}.cli")
        except ModuleNotFoundError as error:
            if error.name in (f"pamarm.{name}", f"pamarm.{name}.cli"):
                continue
            raise
        module.register(subparsers)
    return parser


_progress: str | None = None
"""What the running command has finished and where, for the line printed on Ctrl-C."""


def note_progress(text: str | None) -> None:
    """Record what the running command has finished and where it is (e.g. '3/6 points in out/').

    A long command calls this as it goes; if Ctrl-C stops it, `main` prints the last note
    after "pamarm: interrupted" so that the user knows what is on disk. None clears it.
    """
    global _progress
    _progress = text


def _package_version() -> str:
    """The installed pamarm's version (importlib.metadata), or 'unknown' in a bare checkout."""
    from importlib.metadata import PackageNotFoundError, version

    try:
        return version("pamarm")
    except PackageNotFoundError:
        return "unknown"


NEGATIVE_VALUE = re.compile(r"-\.?[0-9]")
"""A token that starts like a negative number ("-1g", "-.5mm"): a value, never an option."""


def join_negative_values(argv) -> list:
    """["--payload", "-1g"] -> ["--payload=-1g"]: argparse reads a value that starts with
    "-" and is no plain number as an option, so "-1g" or "-5mm" would be refused as a
    missing argument instead of reaching the check that names the field. No option name
    starts with a digit, so a token "-<digit>..." or "-.<digit>..." is always a value."""
    joined = []
    for token in argv:
        previous = joined[-1] if joined else ""
        if NEGATIVE_VALUE.match(token) and previous.startswith("--") and "=" not in previous:
            joined[-1] = f"{previous}={token}"
        else:
            joined.append(token)
    return joined


def main(argv=None) -> int:
    """Run one pamarm command and return its exit status.

    Bad input (PamarmError, a missing file) prints one line and returns 2. Ctrl-C prints
    "pamarm: interrupted" and the command's last note_progress, and returns 130 (128 + SIGINT,
    as shells report it). A closed pipe (`pamarm ... | head`) ends quietly with 141
    (128 + SIGPIPE): stdout is pointed at devnull so that the interpreter's final flush does
    not fail again (the Python documentation's recipe for SIGPIPE).
    """
    note_progress(None)
    try:
        args = build_parser().parse_args(join_negative_values(sys.argv[1:] if argv is None else argv))
        status = int(args.run(args) or 0)
        sys.stdout.flush()
        return status
    except PamarmError as error:
        print(f"pamarm: error: {error}", file=sys.stderr)
        return 2
    except FileNotFoundError as error:
        print(f"pamarm: error: file not found: {error.filename}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print("pamarm: interrupted" + (f" ({_progress})" if _progress else ""), file=sys.stderr)
        return 130
    except BrokenPipeError:
        devnull = os.open(os.devnull, os.O_WRONLY)
        os.dup2(devnull, sys.stdout.fileno())
        return 141


if __name__ == "__main__":
    sys.exit(main())
