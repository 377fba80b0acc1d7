"""Multi-object tracking: batched Kalman filter, gated assignment and the track lifecycle.

``from livetrack.track import MultiTracker`` (or ``TRACKERS.build("kalman")``
from :mod:`livetrack.track.registry`) is the entry point; :mod:`.kalman`,
:mod:`.assignment` and :mod:`.offline` are its parts and can be used alone.
"""

from __future__ import annotations

from livetrack.track.multi import MultiTracker

__all__ = ["MultiTracker"]
