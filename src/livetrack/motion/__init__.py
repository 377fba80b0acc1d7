"""Background subtraction: one module per model, blobs, options and a registry.

The names below load on first access, so ``livetrack.motion.registry`` (the model
names the command line offers) imports without numpy.
"""

from livetrack._lazy import lazy_exports

_EXPORTS = {
    "BACKGROUND": "livetrack.motion.base",
    "FOREGROUND": "livetrack.motion.base",
    "SHADOW": "livetrack.motion.base",
    "BackgroundModel": "livetrack.motion.base",
    "DEFAULT_MODEL": "livetrack.motion.registry",
    "MODELS": "livetrack.motion.registry",
    "build_model": "livetrack.motion.registry",
}

__all__ = ["BACKGROUND", "DEFAULT_MODEL", "FOREGROUND", "MODELS", "SHADOW", "BackgroundModel", "build_model"]

__getattr__, __dir__ = lazy_exports(__name__, globals(), _EXPORTS)
