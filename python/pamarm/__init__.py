"""pamarm: soft robotic arms driven by pneumatic artificial muscles.

CasADi models of PAMs (seed Ch. 1-4), pneumatics and the multi-section continuum arm
(seed Ch. 5-6), exported as FMUs and co-simulated by a Python orchestrator.
"""

import importlib
import sys

__version__ = "0.1.0"


def lazy_exports(package: str, exports: dict) -> tuple:
    """A package's re-exported API imported on first use: (__getattr__, __dir__, __all__).

    The package assigns the three to its module globals (PEP 562 module __getattr__).

    exports maps a submodule, relative to package (".models"), to the names the package
    re-exports from it. `from pamarm.pam import PamParameters` then works as with eager
    imports, but importing the package (as `import pamarm.pam.cli` does) loads none of its
    submodules, so the `pamarm` command builds its parser without numpy, CasADi, pandas or
    matplotlib and `pamarm --help` answers at once. A name is imported once, then stored in
    the package like an eager import.

        __getattr__, __dir__, __all__ = lazy_exports(__name__, {".models": ("force",)})
    """
    origin = {name: module for module, names in exports.items() for name in names}

    def __getattr__(name: str):
        if name not in origin:
            raise AttributeError(f"module {package!r} has no attribute {name!r}")
        value = getattr(importlib.import_module(origin[name], package), name)
        setattr(sys.modules[package], name, value)
        return value

    def __dir__() -> list:
        return sorted(set(vars(sys.modules[package])) | set(origin))

    return __getattr__, __dir__, list(origin)
