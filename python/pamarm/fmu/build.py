"""Compile and pack component FMUs (FMI 2.0 / 3.0, ME + CS, sources inside), cached.

A build generates the model C code, hashes it together with the shared C layer, the
compiler flags and the FMI version, and reuses fmu/build/<name>-fmi<v>-<hash>/ when it
exists: a second build of an unchanged component only regenerates and hashes. Compiled
model objects are cached by their own hash, so FMI 2 and FMI 3 builds share them. A file
lock makes concurrent builds (pytest-xdist workers) wait for each other, not collide.
"""

from __future__ import annotations

import fcntl
import hashlib
import json
import os
import shutil
import subprocess
import tempfile
import time
import zipfile
from contextlib import contextmanager
from pathlib import Path

from ..components.base import create_component
from ..errors import InputError, PamarmError
from .codegen import dependencies, write_model_sources
from .model_description import build_description, model_description

C_LAYER = Path(os.environ.get("PAMARM_FMU_C", Path(__file__).resolve().parents[3] / "fmu"))
"""The shared C layer (fmu/src, fmu/include); PAMARM_FMU_C overrides the location."""

BUILD_ROOT = Path(os.environ.get("PAMARM_FMU_BUILD", C_LAYER / "build"))
"""Cache of built FMUs and compiled objects."""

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
GENERATORS = [Path(__file__).with_name(n) for n in ("build.py", "codegen.py", "model_description.py")]
"""The Python modules that shape an FMU; their text is part of the cache key."""


def _fmi_headers(fmi_version: int) -> list:
    prefix = f"fmi{fmi_version}"
    names = (["Functions.h", "FunctionTypes.h", "TypesPlatform.h"] if fmi_version == 2
             else ["Functions.h", "FunctionTypes.h", "PlatformTypes.h"])
    return [prefix + n for n in names]


def _shared_sources(fmi_version: int) -> list:
    """The hand-written C layer of one FMI version: model and solver code (every fmu/src
    .c and .h but the other version's adapter) and the official headers."""
    other = {name for version, name in ADAPTERS.items() if version != fmi_version}
    sources = [path for path in sorted((C_LAYER / "src").iterdir())
               if path.suffix in (".c", ".h") and path.name not in other]
    return sources + [C_LAYER / "include" / f for f in _fmi_headers(fmi_version)]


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


def build_fmu(component_name: str, fmi_version: int = 2, out_dir=None, **params) -> Path:
    """Build (or reuse from the cache) the FMU of a registered component; return its path.

    fmi_version 2 or 3; params go to the component factory (preset=..., model=...,
    n_sections=...). With out_dir the .fmu is copied there; otherwise the cached file is
    returned. The FMU holds ME and CS, binaries for this platform, sources/ and
    buildDescription.xml.
    """
    if fmi_version not in PLATFORM:
        raise InputError("fmi_version", fmi_version, "2 or 3")
    component = create_component(component_name, **params)
    identifier = _model_identifier(component_name, params)
    with tempfile.TemporaryDirectory() as scratch:
        sources = Path(scratch)
        generated = write_model_sources(component, "TOKEN_PLACEHOLDER", component.tolerance,
                                        sources)
        shared = _shared_sources(fmi_version)
        digest = hashlib.sha256()
        for path in sorted(shared) + sorted(sources.iterdir()):
            digest.update(path.name.encode() + path.read_bytes())
        for generator in GENERATORS:   # a change of the XML or packing code rebuilds too
            digest.update(generator.read_bytes())
        digest.update(json.dumps([fmi_version, identifier, CC, CFLAGS, WARNINGS, VECTORIZE]).encode())
        key = digest.hexdigest()
        token = "{%s-%s-%s-%s-%s}" % (key[:8], key[8:12], key[12:16], key[16:20], key[20:32])
        target_dir = BUILD_ROOT / f"{identifier}-fmi{fmi_version}-{key[:16]}"
        fmu_path = target_dir / f"{identifier}.fmu"
        if not fmu_path.exists():
            with _locked(BUILD_ROOT / f".{target_dir.name}.lock"):
                if not fmu_path.exists():
                    _assemble(component, identifier, fmi_version, token, sources, shared,
                              generated, target_dir, fmu_path)
    if out_dir is None:
        return fmu_path
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    shutil.copy2(fmu_path, out / fmu_path.name)
    return out / fmu_path.name


def _assemble(component, identifier, fmi_version, token, sources, shared, generated,
              target_dir, fmu_path) -> None:
    """Compile, link and zip one FMU into target_dir (called under the build lock)."""
    data = sources / "model_data.c"
    data.write_text(data.read_text().replace('"TOKEN_PLACEHOLDER"', f'"{token}"'))
    for path in shared:
        shutil.copy2(path, sources / path.name)
    c_files = sorted(p.name for p in sources.glob("*.c"))
    all_files = sorted(p.name for p in sources.iterdir())
    objects_dir = BUILD_ROOT / "objects"
    objects_dir.mkdir(parents=True, exist_ok=True)
    started = time.perf_counter()
    objects = [_compile(sources / f, objects_dir, sources, warnings=f not in generated["files"])
               for f in c_files]
    library = sources / f"{identifier}.so"
    _run([CC, "-shared", "-o", str(library), *map(str, objects), "-lm"], sources)
    compile_seconds = time.perf_counter() - started
    description = model_description(component, fmi_version, identifier, token, c_files,
                                     dependencies(component), component.tolerance)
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
        {"component": component.name, "fmi_version": fmi_version, "token": token,
         "compile_seconds": round(compile_seconds, 3),
         "instructions": generated["instructions"]}, indent=2))
    if target_dir.exists():
        shutil.rmtree(target_dir)
    os.replace(staging, target_dir)
