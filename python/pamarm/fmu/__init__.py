"""FMU export of the components: C code generation, modelDescription, compile, pack, check.

build_fmu(name, fmi_version=2, out_dir=None, **params) -> Path builds (or takes from the
content-hash cache) the FMU of a registered component. It is imported on first use
(pamarm.lazy_exports): importing pamarm.fmu.cli to build the `pamarm` parser does not
load CasADi or fmpy.
"""

from .. import lazy_exports

__getattr__, __dir__, __all__ = lazy_exports(__name__, {".build": ("build_fmu",)})
