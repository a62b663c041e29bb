"""PAM actuator models after seed Ch. 1-4: braid geometry, Gaylord, force balance and
Mooney-Rivlin force laws, presets from the seed's tables, and performance metrics.

The API below is imported on first use (pamarm.lazy_exports): importing pamarm.pam.cli
to build the `pamarm` parser does not load CasADi.
"""

from .. import lazy_exports

__getattr__, __dir__, __all__ = lazy_exports(__name__, {
    ".models": ("MODELS", "force", "force_function"),
    ".parameters": ("NEUTRAL_BRAID_ANGLE", "PamParameters"),
})
