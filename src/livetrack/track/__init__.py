"""Multi-object tracking: batched Kalman filter, gated assignment and the track lifecycle.

``from livetrack.track import MultiTracker`` (or ``TRACKERS.build("kalman")``
from :mod:`livetrack.track.registry`) is the entry point; :mod:`.kalman`,
:mod:`.assignment` and :mod:`.offline` are its parts and can be used alone.
``MultiTracker`` loads on first access, so the registries import without numpy.
"""

from __future__ import annotations

from livetrack._lazy import lazy_exports

_EXPORTS = {"MultiTracker": "livetrack.track.multi"}

__all__ = ["MultiTracker"]

__getattr__, __dir__ = lazy_exports(__name__, globals(), _EXPORTS)
