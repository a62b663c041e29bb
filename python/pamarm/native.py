"""C source text (hand-written, or generated from CasADi Functions) compiled once into a shared
library, cached by a hash of the text and the flags.

The compiled parts outside the FMUs (the co-simulation loop, the optimizer's point derivatives)
live in the user's cache, <cache>/<part>/<name>_<hash>.so (pamarm.resources.cache_dir:
$PAMARM_CACHE, else $XDG_CACHE_HOME/pamarm, else ~/.cache/pamarm). Concurrent builders each
compile into a temporary file and rename it into place, so they never see a partial library.
"""

import hashlib
import os
import subprocess
import tempfile
from pathlib import Path

import casadi as ca

from .errors import PamarmError
from .resources import cache_dir


def shared_library(name: str, source: str, part: str, flags=("-O2",)) -> Path:
    """Path of <cache>/<part>/<name>_<hash>.so compiled from `source` (C text) with gcc and `flags`."""
    digest = hashlib.sha256("\0".join([source, *flags]).encode()).hexdigest()[:16]
    directory = cache_dir(part)
    library = directory / f"{name}_{digest}.so"
    if library.is_file():
        return library
    directory.mkdir(parents=True, exist_ok=True)
    with tempfile.TemporaryDirectory(dir=directory) as work:
        c_file = Path(work) / f"{name}.c"
        c_file.write_text(source)
        partial = Path(work) / library.name
        command = [os.environ.get("CC", "gcc"), *flags, "-shared", "-fPIC", str(c_file), "-o", str(partial), "-lm"]
        result = subprocess.run(command, capture_output=True, text=True)
        if result.returncode != 0:
            raise PamarmError(f"gcc failed on {name}: {result.stderr[-600:]}")
        os.replace(partial, library)
    return library


def generated_source(name: str, functions) -> str:
    """C text of CasADi Functions from CasADi's code generator (no header), one file `name`."""
    generator = ca.CodeGenerator(name, {"with_header": False})
    for function in functions:
        generator.add(function)
    return generator.dump()
