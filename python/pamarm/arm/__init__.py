"""The multi-section PAM continuum arm (seed Ch. 5-6): description, kinematics, dynamics.

The API below is imported on first use (pamarm.lazy_exports): importing pamarm.arm.cli
to build the `pamarm` parser does not load numpy or CasADi.
"""

from .. import lazy_exports

__getattr__, __dir__, __all__ = lazy_exports(__name__, {
    ".description": ("ArmDescription", "SectionDescription", "default_arm", "load_arm"),
    ".dynamics": ("ArmModel", "kinetic_lumping_ratio"),
})
