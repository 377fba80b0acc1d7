"""Single-object trackers: ``init(image, box)`` then ``update(image) -> TrackResult``.

The names below load on first access, so ``livetrack.track.single.registry``
imports without numpy or OpenCV.
"""

from livetrack._lazy import lazy_exports

_EXPORTS = {
    "SingleTracker": "livetrack.track.single.base",
    "TrackResult": "livetrack.track.single.base",
}

__all__ = ["SingleTracker", "TrackResult"]

__getattr__, __dir__ = lazy_exports(__name__, globals(), _EXPORTS)
