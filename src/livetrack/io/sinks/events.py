"""JSON-lines ``events.jsonl`` as a pipeline sink, flushed every frame."""

from __future__ import annotations

import json
from collections.abc import Iterable
from pathlib import Path

from livetrack.io.events import event_to_dict
from livetrack.io.files import Closeable, LineWriter
from livetrack.types import Event, FrameResult


class EventLog(Closeable):
    """Stream events to a JSON-lines file; also a pipeline sink.

    Parameters
    ----------
    path : str or Path
        The ``.jsonl`` file (its folder is created; an existing file is replaced).

    Attributes
    ----------
    path : Path
        The log file.
    count : int
        Events written so far.
    counts : dict[str, int]
        Events written so far per kind.

    Raises
    ------
    OutputError
        When the file cannot be created or written (names the path).

    Examples
    --------
    >>> import tempfile, os
    >>> path = os.path.join(tempfile.mkdtemp(), "events.jsonl")
    >>> with EventLog(path) as log:
    ...     log.log([Event("track_started", 3, 0.12, 1, {"box": [0, 0, 4, 4]})])
    >>> from livetrack.io.events import read_events
    >>> [e.kind for e in read_events(path)]
    ['track_started']
    """

    def __init__(self, path: str | Path) -> None:
        self.writer = LineWriter(path, "event log")
        self.path = self.writer.path
        self.count = 0
        self.counts: dict[str, int] = {}

    def log(self, events: Iterable[Event]) -> None:
        """Append ``events`` (one line each, one write)."""
        events = list(events)
        self.writer.write_lines(json.dumps(event_to_dict(e), allow_nan=False) for e in events)
        self.count += len(events)
        for e in events:
            self.counts[e.kind] = self.counts.get(e.kind, 0) + 1

    def write(self, result: FrameResult) -> None:
        """Pipeline sink interface: log this frame's events."""
        if result.events:
            self.log(result.events)

    def write_events(self, events: Iterable[Event]) -> None:
        """Pipeline end-of-stream hook: log events that belong to no frame."""
        self.log(events)

    def close(self) -> None:
        """Close the file (idempotent)."""
        self.writer.close()



