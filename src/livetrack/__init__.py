"""livetrack: live object detection and tracking in video.

The package is organised as a pipeline of small stages (see ``DESIGN``):
frame sources (:mod:`livetrack.io`), background models (:mod:`livetrack.motion`),
detectors (:mod:`livetrack.detect`) and evaluation protocols (:mod:`livetrack.eval`).
"""

from livetrack.errors import ConfigError, DatasetError, LivetrackError, ModelError, SourceError
from livetrack.types import Detections, Frame

__version__ = "0.1.0"

__all__ = [
    "ConfigError",
    "DatasetError",
    "Detections",
    "Frame",
    "LivetrackError",
    "ModelError",
    "SourceError",
    "__version__",
]
