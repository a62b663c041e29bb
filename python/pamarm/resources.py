"""Where the package finds its own files and where it keeps what it compiles.

The FMU C layer (the repository's fmu/) and the Modelica library (modelica/) stay at the
repository's top level; pyproject.toml maps them onto the packages pamarm.c_layer and
pamarm.modelica_library, so importlib.resources finds them both in an editable install of
a checkout and in an installed wheel. Compiled parts (FMUs, the co-simulation loop, the
optimizer's derivatives) go to the user's cache directory, never into the install or the
checkout, so an installed package builds FMUs from any folder; the PAM presets a user saves
go to the user's preset folder (preset_dir).
"""

from __future__ import annotations

import os
from importlib import resources
from pathlib import Path


def c_layer() -> Path:
    """The hand-written FMU C layer: src/ (FMI adapters, model and solver code) and
    include/ (the FMI standard headers and their LICENSE.txt)."""
    return Path(resources.files("pamarm.c_layer"))


def modelica_library() -> Path:
    """The folder holding the Modelica package PAMArm (PAMArm/package.mo): the folder to put
    on a Modelica tool's library path."""
    return Path(resources.files("pamarm.modelica_library"))


def cache_dir(part: str) -> Path:
    """The cache folder of one kind of compiled part ("fmu", "cosim", "optimize"), not created.

    Root: $PAMARM_CACHE if set, else $XDG_CACHE_HOME/pamarm (the XDG base directory
    specification ignores a relative XDG_CACHE_HOME), else ~/.cache/pamarm. Read at every
    call, so a test or a process can move the cache by setting the variable.
    """
    root = os.environ.get("PAMARM_CACHE")
    if not root:
        xdg = os.environ.get("XDG_CACHE_HOME", "")
        base = Path(xdg) if os.path.isabs(xdg) else Path.home() / ".cache"
        root = base / "pamarm"
    return Path(root) / part


def preset_dir() -> Path:
    """The folder of the user's saved PAM presets (`pamarm pam fit --save-preset NAME`), not
    created: $PAMARM_HOME/presets if PAMARM_HOME is set, else $XDG_CONFIG_HOME/pamarm/presets
    (an absolute XDG_CONFIG_HOME only, as for the cache), else ~/.config/pamarm/presets.
    Read at every call, like cache_dir."""
    home = os.environ.get("PAMARM_HOME")
    if home:
        return Path(home) / "presets"
    xdg = os.environ.get("XDG_CONFIG_HOME", "")
    base = Path(xdg) if os.path.isabs(xdg) else Path.home() / ".config"
    return base / "pamarm" / "presets"
