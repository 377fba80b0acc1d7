"""Multi-object tracking: batched Kalman filter, gated assignment and the track lifecycle.

``from livetrack.track import MultiTracker`` (or ``TRACKERS.build("kalman")``
from :mod:`livetrack.track.registry`) is the entry point; :mod:`.kalman`,
:mod:`.assignment` and :mod:`.offline` are its parts and can be used alone;
:class:`MultiTrackerConfig` (:mod:`.config`) holds its validated parameters and
:mod:`.kernels` its compiled (numba) backend.
"""

from __future__ import annotations

from livetrack.track.config import MultiTrackerConfig
from livetrack.track.multi import MultiTracker

__all__ = ["MultiTracker", "MultiTrackerConfig"]
