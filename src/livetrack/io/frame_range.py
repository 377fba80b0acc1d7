"""A part of a finite source: frames ``start`` up to ``stop``, with their own indices.

One job: :class:`FrameRange` wraps an open file, folder or synthetic source and
yields only frames ``start <= index < stop``, keeping each frame's index and
timestamp in the whole source, so that tracks, events and MOTChallenge rows of
a segment line up with those of the whole file (the archive runner
:mod:`livetrack.batch` cuts long videos this way).  Video files skip the first
``start`` frames with ``grab()`` (demux and decode without the colour
conversion); other sources read and drop them.  This module implements no paper.
"""

from __future__ import annotations

from livetrack.errors import ConfigError
from livetrack.io.frame_source import FrameSource
from livetrack.types import Frame


class FrameRange(FrameSource):
    """Frames ``start <= index < stop`` of ``source``.

    Parameters
    ----------
    source : FrameSource
        An open, finite source positioned at its first frame (it is closed with
        this one).
    start : int
        First frame to yield (0-based, in ``source``'s numbering).
    stop : int or None
        One past the last frame to yield; ``None``: to the end.

    Raises
    ------
    ConfigError
        When ``start`` is negative, ``stop <= start``, or ``source`` is live.

    Examples
    --------
    >>> from livetrack.io.sources import open_source
    >>> with FrameRange(open_source("synth:n_frames=10,seed=1"), 4, 7) as part:
    ...     [f.index for f in part]
    [4, 5, 6]
    """

    def __init__(self, source: FrameSource, start: int, stop: int | None = None) -> None:
        if start < 0 or (stop is not None and stop <= start):
            raise ConfigError(f"frame range {start}..{stop}: need 0 <= start < stop")
        if getattr(source, "is_live", False):
            raise ConfigError(f"{source.name}: a live source has no frame range; use a file")
        self.source = source
        self.start = int(start)
        self.stop = None if stop is None else int(stop)
        self.name = source.name
        self.fps = source.fps
        self.size = source.size
        self.error = None
        count = source.frame_count
        end = count if self.stop is None else (self.stop if count is None else min(self.stop, count))
        self.frame_count = None if end is None else max(0, end - self.start)
        self._skipped = False

    def _skip(self) -> None:
        skip = getattr(self.source, "skip", None)
        if callable(skip):
            skip(self.start)
        else:
            for _ in range(self.start):
                if self.source.read() is None:
                    break
        self._skipped = True

    def read(self) -> Frame | None:
        """The next frame of the range, or ``None`` after ``stop`` (or the source's end)."""
        if not self._skipped:
            self._skip()
        frame = self.source.read()
        if frame is None or (self.stop is not None and frame.index >= self.stop):
            self.error = self.error or getattr(self.source, "error", None)
            return None
        return frame

    def close(self) -> None:
        """Close the wrapped source."""
        self.source.close()
