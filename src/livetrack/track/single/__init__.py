"""Single-object trackers: ``init(image, box)`` then ``update(image) -> TrackResult``."""

from livetrack.track.single.base import SingleTracker, TrackResult

__all__ = ["SingleTracker", "TrackResult"]
