"""Compile and pack component FMUs (FMI 2.0 / 3.0, ME + CS, sources inside), cached.

An FMU's cache key is known without building anything: the component name and its build
keywords (floats normalized), the FMI version, the compiler and its flags, the text of the
shared C layer, the user's saved PAM presets (pamarm.resources.preset_dir), and the version
of what generates the model code: the Python modules of this builder and of the components
with every pamarm module they import, the package data the models read, and the versions
of CasADi, NumPy, SciPy and Python. A build whose key is
in the cache (<cache>/fmu/<name>-fmi<v>-<hash>/, pamarm.resources.cache_dir) returns it
without creating the component or generating code. A miss generates, compiles and packs;
compiled objects are cached by their own content, so FMI 2 and FMI 3 builds of one
component share them. A file lock makes concurrent builds (pytest-xdist workers) wait for
each other, and a finished FMU folder appears by an atomic rename, never half-written.
"""

from __future__ import annotations

import fcntl
import functools
import hashlib
import json
import os
import platform
import re
import shutil
import subprocess
import tempfile
import time
import zipfile
from contextlib import contextmanager
from importlib import metadata
from pathlib import Path

from ..components.base import COMPONENT_MODULES, COUNT_KEYWORDS, create_component
from ..errors import InputError, PamarmError
from ..pam.presets import saved_preset_files
from ..resources import c_layer, cache_dir
from .codegen import dependencies, write_model_sources
from .model_description import build_description, model_description

CC = os.environ.get("CC", "gcc")
CFLAGS = ["-O2", "-fPIC", "-fvisibility=hidden", "-std=gnu11", "-Werror"]
WARNINGS = ["-Wall", "-Wextra"]
"""Warnings enabled (and made errors) for the hand-written layer; generated code gets -Werror."""
VECTORIZE = ["-fvect-cost-model=cheap"]
"""Also for the hand-written layer: -O2 alone vectorizes only loops whose trip count is known
at compile time, and the solver's loops over the states are not (arm doStep: 6 % fewer
instructions)."""

BIG_SOURCE = 1_000_000
"""Generated files above this size (bytes) compile with -O1: gcc -O2 time grows steeply."""

PLATFORM = {2: "linux64", 3: "x86_64-linux"}
ADAPTERS = {2: "fmi2.c", 3: "fmi3.c"}
"""The FMI adapter of each version; every other fmu/src/*.c and *.h is model-side code."""

PACKAGE = Path(__file__).resolve().parents[1]
"""The pamarm package folder (python/pamarm in a checkout)."""

KEY_ROOTS = ("pamarm.fmu.build", "pamarm.components.base",
             *(f"pamarm.components.{module}" for module in COMPONENT_MODULES))
"""Where the search for the Python code that shapes an FMU starts: this builder (it imports
the code generator and the modelDescription writer) and the modules registering components
(imported by name, which a search of import statements cannot see)."""

KEYED_LIBRARIES = ("casadi", "numpy", "scipy")
"""Distributions whose version is part of the cache key: CasADi writes the model C code, and
the models compute their constants with NumPy and SciPy."""


def _fmi_headers(fmi_version: int) -> list:
    prefix = f"fmi{fmi_version}"
    names = (["Functions.h", "FunctionTypes.h", "TypesPlatform.h"] if fmi_version == 2
             else ["Functions.h", "FunctionTypes.h", "PlatformTypes.h"])
    return [prefix + n for n in names]


def _shared_sources(fmi_version: int) -> list:
    """The hand-written C layer of one FMI version: model and solver code (every fmu/src
    .c and .h but the other version's adapter) and the official headers."""
    layer = c_layer()
    other = {name for version, name in ADAPTERS.items() if version != fmi_version}
    sources = [path for path in sorted((layer / "src").iterdir())
               if path.suffix in (".c", ".h") and path.name not in other]
    return sources + [layer / "include" / f for f in _fmi_headers(fmi_version)]


def _module_path(name: str) -> Path | None:
    """The source file of the pamarm module `name`; None for other modules and for names
    that are not modules (a function imported from a module)."""
    parts = name.split(".")
    if parts[0] != "pamarm":
        return None
    base = PACKAGE.joinpath(*parts[1:])
    for path in (base / "__init__.py", base.with_suffix(".py")):
        if path.is_file():
            return path
    return None


IMPORT_STATEMENT = re.compile(
    r"^[ \t]*(?:from[ \t]+(?P<dots>\.*)(?P<module>[\w.]*)[ \t]+import[ \t]+(?P<names>\([^)]*\)|.*)"
    r"|import[ \t]+(?P<modules>.*))", re.MULTILINE)
"""An import statement starting a line, also inside a function; a parenthesized name list
may span lines. Six times faster than parsing the modules with ast, and a docstring line
that reads like an import can only add a file to the key, never drop one."""


def _listed(text: str) -> list:
    """The names of an import list: "a as b, c  # note" or "(a,\n c)" -> ["a", "c"]."""
    text = re.sub(r"#.*", "", text)
    for mark in "()\\":   # brackets and line continuations
        text = text.replace(mark, " ")
    return [item.split()[0] for item in text.split(",") if item.split()]


def _imported_names(name: str, path: Path) -> list:
    """Absolute names of what the import statements of module `name` (file `path`) import:
    `from .x import y` in pamarm.p.m gives pamarm.p.x and pamarm.p.x.y (y may be a
    submodule)."""
    package = (name if path.name == "__init__.py" else name.rpartition(".")[0]).split(".")
    names = []
    for statement in IMPORT_STATEMENT.finditer(path.read_text()):
        if statement["modules"] is not None:
            names += _listed(statement["modules"])
            continue
        level = len(statement["dots"])
        anchor = package[:len(package) - level + 1] if level else []
        module = ".".join(anchor + ([statement["module"]] if statement["module"] else []))
        names += [module] + [f"{module}.{alias}" for alias in _listed(statement["names"])]
    return names


@functools.cache
def generator_files() -> tuple:
    """The files that generate an FMU's code and XML: the pamarm modules reached from
    KEY_ROOTS through import statements (with the packages their import runs) and every
    file of the package data (pamarm/data, where the models read the PAM presets and the
    arm's description). Searched once per process: a running process generates with the
    code it has imported."""
    found, pending = {}, list(KEY_ROOTS)
    while pending:
        name = pending.pop()
        path = _module_path(name)
        if path is None or name in found:
            continue
        found[name] = path
        pending += _imported_names(name, path) + [name.rpartition(".")[0]]
    data = [path for path in (PACKAGE / "data").iterdir() if path.is_file()]
    return tuple(sorted(found.values())) + tuple(sorted(data))


@functools.cache
def _generator_version() -> str:
    """Digest of what generates the model code, the same for every FMU of a process: the text
    of generator_files() (named relative to the package, so a checkout and an installed wheel
    of the same source agree) and the versions of Python and KEYED_LIBRARIES."""
    digest = hashlib.sha256(json.dumps(
        [platform.python_version()] + [metadata.version(name) for name in KEYED_LIBRARIES]).encode())
    for path in generator_files():
        digest.update(path.relative_to(PACKAGE).as_posix().encode()
                      + hashlib.sha256(path.read_bytes()).digest())
    return digest.hexdigest()


def _normalized(key: str, value):
    """A build keyword as the cache key and the factory see it, so that the spellings of one
    value give one FMU (one cache entry, one GUID). Floats are rounded to 15 significant
    digits, despite the last-bit differences of their unit conversions (4.1 bar is
    409999.99999999994 Pa, 0.41 MPa is 410000.0 Pa); an int becomes a float (653325 and
    '653.325kPa' are one pressure) unless the keyword counts things (COUNT_KEYWORDS:
    n_sections must be an integer, and a factory refuses 3.0 for it)."""
    if isinstance(value, int) and not isinstance(value, bool) and key not in COUNT_KEYWORDS:
        value = float(value)
    if isinstance(value, float):
        return float(f"{value:.15g}")
    if isinstance(value, (list, tuple)):
        return type(value)(_normalized(key, item) for item in value)
    if isinstance(value, dict):   # a table of values (the arm's parameters), keys sorted
        return {name: _normalized(name, value[name]) for name in sorted(value)}
    return value


def _cache_key(component_name: str, fmi_version: int, keywords: dict) -> str:
    """Hex digest naming an FMU in the cache: the description of the component (name and
    normalized keywords), the FMI version, the compiler and flags, the generator version, the
    text of this version's C layer and the user's saved PAM presets (read at every call: a
    preset saved again under its name changes the FMUs built from it)."""
    digest = hashlib.sha256(json.dumps(
        [component_name, keywords, fmi_version, CC, CFLAGS, WARNINGS, VECTORIZE, BIG_SOURCE,
         _generator_version()], sort_keys=True, default=repr).encode())
    layer = c_layer()
    for path in _shared_sources(fmi_version):
        digest.update(path.relative_to(layer).as_posix().encode()
                      + hashlib.sha256(path.read_bytes()).digest())
    for name, path in saved_preset_files().items():
        digest.update(name.encode() + hashlib.sha256(path.read_bytes()).digest())
    return digest.hexdigest()


@contextmanager
def _locked(path: Path):
    """Exclusive advisory lock on path (created) for the duration of the block."""
    path.parent.mkdir(parents=True, exist_ok=True)
    with open(path, "a+") as handle:
        fcntl.flock(handle, fcntl.LOCK_EX)
        try:
            yield
        finally:
            fcntl.flock(handle, fcntl.LOCK_UN)


def _run(command: list, cwd: Path) -> None:
    result = subprocess.run(command, cwd=cwd, capture_output=True, text=True)
    if result.returncode != 0:
        raise PamarmError(f"compiler failed: {' '.join(command)}\n{result.stderr[-4000:]}")


def _compile(source: Path, objects: Path, include: Path, warnings: bool) -> Path:
    """Compile one C file into the object cache (keyed by content and flags); return the .o."""
    flags = CFLAGS + (WARNINGS + VECTORIZE if warnings else [])
    if source.stat().st_size > BIG_SOURCE:
        flags = ["-O1" if f == "-O2" else f for f in flags]
    headers = b"".join(h.read_bytes() for h in sorted(include.glob("*.h")))
    digest = hashlib.sha256(source.read_bytes() + headers
                            + " ".join([CC] + flags).encode()).hexdigest()[:20]
    target = objects / f"{source.stem}-{digest}.o"
    if target.exists():
        return target
    with _locked(objects / f".{target.name}.lock"):
        if not target.exists():
            scratch = target.with_suffix(f".{os.getpid()}.tmp")
            _run([CC, *flags, "-I", str(include), "-c", str(source), "-o", str(scratch)],
                 source.parent)
            os.replace(scratch, target)
    return target


def _model_identifier(name: str, params: dict) -> str:
    """C identifier of the FMU: the component name plus its non-default keywords."""
    parts = [name] + [f"{k}_{v}" for k, v in sorted(params.items())]
    return "".join(c if c.isalnum() else "_" for c in "_".join(str(p) for p in parts))


def fmu_file_name(identifier: str, fmi_version: int) -> str:
    """The .fmu file name of a build: the model identifier, with "-fmi3" for FMI 3, so that
    the FMI 2 and FMI 3 builds of one component can share an output folder."""
    return f"{identifier}{'-fmi3' if fmi_version == 3 else ''}.fmu"


def build_fmu(component_name: str, fmi_version: int = 2, out_dir=None, **params) -> Path:
    """Build (or reuse from the cache) the FMU of a registered component; return its path.

    fmi_version 2 or 3; params go to the component factory (preset=..., model=...,
    n_sections=...), normalized first (_normalized: floats rounded to 15 significant digits,
    ints of non-count keywords as floats). With out_dir (a folder, created if missing) the
    .fmu is copied there as fmu_file_name(); otherwise the cached file is returned. The FMU
    holds ME and CS, binaries for this platform, sources/ and buildDescription.xml. A cached
    FMU is found from its key alone: the component is created and its code generated only on
    a miss.
    """
    _check_target(fmi_version, out_dir)
    keywords = {name: _normalized(name, value) for name, value in params.items()}
    identifier = _model_identifier(component_name, keywords)
    key = _cache_key(component_name, fmi_version, keywords)
    # unknown names fail in create_component, on a miss
    return _cached_fmu(lambda: create_component(component_name, **keywords), keywords,
                       identifier, fmi_version, key, out_dir)


def build_component_fmu(component, fmi_version: int = 2, out_dir=None) -> Path:
    """Build (or reuse from the cache) the FMU of a Component object that is not in the
    registry, such as the law of a scenario block (pamarm.scenarios.block_fmus); return its
    path. Its cache key is the component's content (component_content) in place of a
    registry name and keywords, so equal laws share one FMU and a changed table gets a new
    one; out_dir as for build_fmu."""
    _check_target(fmi_version, out_dir)
    identifier = _model_identifier(component.name, {})
    key = _cache_key(identifier, fmi_version, {"content": component_content(component)})
    return _cached_fmu(lambda: component, {}, identifier, fmi_version, key, out_dir)


def component_content(component) -> str:
    """Digest of everything of a Component that shapes its FMU: its fields (variables,
    description, tolerance, ...) and its CasADi Functions in their serialized form."""
    digest = hashlib.sha256()
    for name, value in sorted(vars(component).items()):
        if name == "checks":
            value = [(message, function.serialize()) for message, function in value]
        elif hasattr(value, "serialize"):
            value = value.serialize()
        digest.update(f"{name}={value!r};".encode())
    return digest.hexdigest()


def _check_target(fmi_version: int, out_dir) -> None:
    if fmi_version not in PLATFORM:
        raise InputError("fmi_version", fmi_version, "2 or 3")
    if out_dir is not None and Path(out_dir).exists() and not Path(out_dir).is_dir():
        raise InputError("out_dir", str(out_dir), "a folder (this is an existing file)")


def _cached_fmu(make_component, keywords, identifier, fmi_version, key, out_dir) -> Path:
    """The FMU of cache key `key`: from the cache, or assembled from make_component() under
    the build lock on a miss; copied into out_dir if given."""
    cache = cache_dir("fmu")
    target_dir = cache / f"{identifier}-fmi{fmi_version}-{key[:16]}"
    fmu_path = target_dir / fmu_file_name(identifier, fmi_version)
    if not fmu_path.exists():
        component = make_component()
        with _locked(cache / f".{target_dir.name}.lock"):
            if not fmu_path.exists():
                _assemble(component, keywords, identifier, fmi_version, key, target_dir,
                          fmu_path)
    if out_dir is None:
        return fmu_path
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    shutil.copy2(fmu_path, out / fmu_path.name)
    return out / fmu_path.name


def _assemble(component, keywords, identifier, fmi_version, key, target_dir, fmu_path) -> None:
    """Generate the model code, compile, link and zip one FMU into target_dir (called under
    the build lock); the folder is staged beside it and renamed into place."""
    token = "{%s-%s-%s-%s-%s}" % (key[:8], key[8:12], key[12:16], key[16:20], key[20:32])
    shared = _shared_sources(fmi_version)
    with tempfile.TemporaryDirectory() as scratch:
        sources = Path(scratch)
        generated = write_model_sources(component, token, sources)
        for path in shared:
            shutil.copy2(path, sources / path.name)
        c_files = sorted(p.name for p in sources.glob("*.c"))
        all_files = sorted(p.name for p in sources.iterdir())
        objects_dir = cache_dir("fmu") / "objects"
        objects_dir.mkdir(parents=True, exist_ok=True)
        started = time.perf_counter()
        objects = [_compile(sources / f, objects_dir, sources, warnings=f not in generated["files"])
                   for f in c_files]
        library = sources / f"{identifier}.so"
        _run([CC, "-shared", "-o", str(library), *map(str, objects), "-lm"], sources)
        compile_seconds = time.perf_counter() - started
        description = model_description(component, fmi_version, identifier, token, c_files,
                                         dependencies(component))
        staging = target_dir.with_name(target_dir.name + f".{os.getpid()}.tmp")
        shutil.rmtree(staging, ignore_errors=True)
        staging.mkdir(parents=True)
        archive = staging / fmu_path.name
        with zipfile.ZipFile(archive, "w", zipfile.ZIP_DEFLATED) as zf:
            zf.writestr("modelDescription.xml", description)
            zf.write(library, f"binaries/{PLATFORM[fmi_version]}/{identifier}.so")
            for name in all_files:
                zf.write(sources / name, f"sources/{name}")
            zf.writestr("sources/buildDescription.xml",
                        build_description(identifier, c_files, fmi_version))
            zf.writestr("documentation/index.html",
                        f"<html><body><h1>{component.name}</h1><p>{component.description}</p>"
                        f"<pre>{component.documentation}</pre></body></html>\n")
    (staging / "build.json").write_text(json.dumps(
        {"component": component.name, "keywords": keywords, "fmi_version": fmi_version,
         "token": token, "compile_seconds": round(compile_seconds, 3),
         "instructions": generated["instructions"]}, indent=2, default=repr))
    if target_dir.exists():
        shutil.rmtree(target_dir)
    os.replace(staging, target_dir)
