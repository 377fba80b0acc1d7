"""Multi-object tracking: batched Kalman filter, gated assignment and the track lifecycle.

``from livetrack.track import MultiTracker`` (or ``TRACKERS.build("kalman")``
from :mod:`livetrack.track.registry`) is the entry point; :mod:`.kalman`,
:mod:`.assignment` and :mod:`.offline` are its parts and can be used alone;
:class:`MultiTrackerConfig` (:mod:`.config`) holds its validated parameters and
:mod:`.kernels` its compiled (numba) backend.
``MultiTracker`` and ``MultiTrackerConfig`` load on first access, so the registries import
without numpy.
"""

from __future__ import annotations

from livetrack._lazy import lazy_exports

_EXPORTS = {"MultiTracker": "livetrack.track.multi", "MultiTrackerConfig": "livetrack.track.config"}

__all__ = ["MultiTracker", "MultiTrackerConfig"]

__getattr__, __dir__ = lazy_exports(__name__, globals(), _EXPORTS)
