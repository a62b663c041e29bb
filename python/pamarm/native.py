"""C source text (hand-written, or generated from CasADi Functions) compiled once into a shared
library, cached by a hash of the text and the flags.

The compiled parts outside the FMUs (the co-simulation loop, the optimizer's point derivatives)
live in the user's cache, <cache>/<part>/<name>_<hash>.so (pamarm.resources.cache_dir:
$PAMARM_CACHE, else $XDG_CACHE_HOME/pamarm, else ~/.cache/pamarm). Concurrent builders each
compile into a temporary file and rename it into place, so they never see a partial library.
NativeFunction calls a compiled CasADi Function on numpy buffers through ctypes.
"""

import ctypes
import hashlib
import os
import subprocess
import tempfile
from pathlib import Path

import casadi as ca
import numpy as np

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


class NativeFunction:
    """A CasADi Function's generated C, compiled once (shared_library) and called through
    ctypes on preallocated numpy buffers: CasADi's own call from Python converts every
    argument and result to and from DM, which costs more than evaluating a mid-sized
    Function (measured for the MPC's 15-sample stage Function: 1.0 ms of conversions on a
    1.2 ms call). Inputs and outputs must be dense; results are column-major copies of the
    buffers."""

    def __init__(self, function: ca.Function, part: str, flags=("-O1",)):
        name = function.name()
        for index in range(function.n_out()):
            if not function.sparsity_out(index).is_dense():
                raise PamarmError(f"{name}: output {function.name_out(index)} is not dense")
        self.function = function
        self.library = ctypes.CDLL(str(shared_library(name, generated_source(name, [function]), part, flags)))
        self._evaluate = getattr(self.library, name)
        self._evaluate.restype = ctypes.c_int
        self.inputs = [np.zeros(function.size_in(i), order="F") for i in range(function.n_in())]
        self.outputs = [np.zeros(function.size_out(i), order="F") for i in range(function.n_out())]
        pointer = ctypes.POINTER(ctypes.c_double)
        self._arg = (pointer * max(1, function.sz_arg()))(
            *[a.ctypes.data_as(pointer) for a in self.inputs])
        self._res = (pointer * max(1, function.sz_res()))(
            *[r.ctypes.data_as(pointer) for r in self.outputs])
        self._iw = (ctypes.c_longlong * max(1, function.sz_iw()))()
        self._w = (ctypes.c_double * max(1, function.sz_w()))()

    def __call__(self, *arguments) -> list:
        for buffer, value in zip(self.inputs, arguments):
            buffer.reshape(-1, order="F")[:] = np.ravel(value, order="F")
        if self._evaluate(self._arg, self._res, self._iw, self._w, 0):
            raise PamarmError(f"{self.function.name()}: the compiled function failed")
        return [output.copy() for output in self.outputs]
