"""The front door: `pamarm --help` and every subcommand's --help load no heavy library.

Building the parser and printing any help must not import numpy, pandas, matplotlib,
CasADi, SciPy, fmpy or dask (seconds of imports before a line of help). A fresh Python
process builds the parser and asks every command for its --help, with a meta-path
witness that notes which pamarm modules were importing when a heavy library was first
asked for, so that a failure names the import chain to cut.
"""

import json
import subprocess
import sys
from pathlib import Path

import pytest

HEAVY = ("numpy", "pandas", "matplotlib", "casadi", "scipy", "fmpy", "dask")
"""Top-level libraries that no --help may load."""

PAMARM = Path(sys.executable).with_name("pamarm")
"""The console script installed beside this interpreter (what a user runs)."""

CHILD = r"""
import argparse, contextlib, io, json, sys

heavy = sys.argv[1].split(",")
chains = {}


class Witness:
    '''A meta-path finder that finds nothing: it notes, for the first import of each heavy
    library, the chain of pamarm modules on the stack (outermost first).'''

    def find_spec(self, name, path=None, target=None):
        top = name.partition(".")[0]
        if top in heavy and top not in chains:
            chain, frame = [], sys._getframe(1)
            while frame is not None:
                module = frame.f_globals.get("__name__", "")
                if module.startswith("pamarm") and module not in chain:
                    chain.append(module)
                frame = frame.f_back
            chains[top] = " -> ".join(reversed(chain)) + " -> " + top
        return None


def loaded():
    '''The heavy libraries loaded so far, each with the chain that imported it.'''
    return {top: chains.get(top, "(loaded before pamarm)") for top in heavy if top in sys.modules}


def commands(parser, prefix=()):
    '''Every command path: () for `pamarm` itself, then ('fmu',), ('fmu', 'build'), ...'''
    yield prefix
    for action in parser._actions:
        if isinstance(action, argparse._SubParsersAction):
            for name, subparser in action.choices.items():
                yield from commands(subparser, prefix + (name,))


sys.meta_path.insert(0, Witness())
from pamarm.cli import build_parser

parser = build_parser()
report = {"build": loaded(), "helps": []}
for command in commands(parser):
    out = io.StringIO()
    with contextlib.redirect_stdout(out):
        try:
            parser.parse_args([*command, "--help"])
            code = None
        except SystemExit as stop:
            code = stop.code
    report["helps"].append({"command": command, "code": code, "out": out.getvalue(),
                            "heavy": loaded()})
print(json.dumps(report))
"""
"""The child process: builds the parser, prints every --help, reports heavy imports as JSON."""


def _chains(heavy: dict) -> str:
    return "; ".join(f"{top} imported by {chain}" for top, chain in heavy.items())


@pytest.fixture(scope="module")
def front_door() -> dict:
    """The child's report: heavy imports after building the parser and after each --help."""
    result = subprocess.run([sys.executable, "-c", CHILD, ",".join(HEAVY)], check=True,
                            capture_output=True, text=True)
    return json.loads(result.stdout)


def test_building_the_parser_imports_no_heavy_library(front_door):
    assert not front_door["build"], _chains(front_door["build"])


def test_every_help_imports_no_heavy_library(front_door):
    offending = {" ".join(["pamarm", *h["command"], "--help"]): _chains(h["heavy"])
                 for h in front_door["helps"] if h["heavy"]}
    assert not offending, "\n".join(f"{command}: {chains}" for command, chains in offending.items())


def test_every_help_exits_0_with_its_usage(front_door):
    commands = {tuple(h["command"]) for h in front_door["helps"]}
    assert {("pam", "force"), ("arm", "pose"), ("fmu", "build"), ("run",), ("sweep",)} <= commands
    for h in front_door["helps"]:
        assert h["code"] == 0, h["command"]
        assert h["out"].startswith("usage: " + " ".join(["pamarm", *h["command"]])), h["out"]


def test_the_pamarm_command_answers_help():
    result = subprocess.run([str(PAMARM), "--help"], capture_output=True, text=True)
    assert result.returncode == 0, result.stderr
    assert result.stdout.startswith("usage: pamarm")
    for group in ("pam", "arm", "fmu", "run", "sweep"):
        assert group in result.stdout


def test_model_choices_of_the_parser_are_the_models():
    """pam/cli.py spells out the --model choices so the parser needs no CasADi."""
    from pamarm.pam import cli, identification, models

    assert cli.MODELS == models.MODELS
    assert cli.FITTABLE_MODELS == identification.FITTABLE_MODELS


@pytest.mark.parametrize("package", ["pamarm.pam", "pamarm.arm", "pamarm.fmu", "pamarm.sweep"])
def test_lazy_packages_export_their_api(package):
    """Every name of a lazy package's __all__ is listed by dir() and comes with `import *`;
    unknown names still raise AttributeError."""
    namespace = {}
    exec(f"from {package} import *", namespace)
    module = sys.modules[package]
    for name in module.__all__:
        assert namespace[name] is getattr(module, name)
        assert name in dir(module)
    with pytest.raises(AttributeError):
        module.no_such_name  # noqa: B018


def test_from_import_of_a_lazy_package():
    from pamarm.pam import PamParameters, force
    from pamarm.pam.models import force as models_force
    from pamarm.pam.parameters import PamParameters as parameters_class

    assert PamParameters is parameters_class and force is models_force
