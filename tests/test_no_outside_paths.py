"""The checkout carries everything it reads: no tracked file names a path of this machine.

Tests, modules, benchmarks and scenarios that read an absolute path (a shared data folder,
a scratch directory, a home directory) pass here and fail or test nothing on any other
machine. Data belongs in the package (python/pamarm/data/, found with importlib.resources)
and scratch files in pytest's tmp_path.
"""

import re
import subprocess
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
CHECKED = ("tests", "python", "benchmarks", "scenarios")
OUTSIDE = re.compile(r"/(?:work|tmp|home|root)/|\.\./shared")
"""Absolute machine paths, and the relative way out of the checkout to the shared folder."""


def tracked_files():
    listed = subprocess.run(["git", "ls-files", "-z", *CHECKED], cwd=ROOT, check=True,
                            capture_output=True).stdout.decode()
    return [ROOT / name for name in listed.split("\0") if name]


def test_no_tracked_file_names_a_path_outside_the_checkout():
    found = []
    for path in tracked_files():
        if not path.is_file():
            continue  # deleted in the working tree, not yet committed
        content = path.read_bytes()
        if b"\0" in content:
            continue  # binary (figures, FMUs)
        for number, line in enumerate(content.decode("utf-8", "replace").splitlines(), 1):
            if OUTSIDE.search(line):
                found.append(f"{path.relative_to(ROOT)}:{number}: {line.strip()}")
    assert not found, "paths outside the checkout:\n" + "\n".join(found)
