"""Background subtraction: one module per model, blobs, options and a registry."""

from livetrack.motion.base import BACKGROUND, FOREGROUND, SHADOW, BackgroundModel
from livetrack.motion.registry import DEFAULT_MODEL, MODELS, build_model

__all__ = ["BACKGROUND", "DEFAULT_MODEL", "FOREGROUND", "MODELS", "SHADOW", "BackgroundModel", "build_model"]
