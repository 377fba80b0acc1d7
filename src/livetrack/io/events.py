"""JSON-lines event log: one JSON object per :class:`livetrack.types.Event`, flushed per frame.

Each line is ``{"kind": ..., "frame": ..., "timestamp": ..., "track_id": ...,
"data": {...}}`` with ``frame`` the 0-based frame index of the event (as in
:class:`livetrack.types.Frame`; MOTChallenge files count from 1) and ``data``
the event's extra fields (numpy arrays become lists).  The format is JSON Lines
(https://jsonlines.org): the file is appended and flushed after every frame, so
whatever a crash or Ctrl-C leaves behind is a valid log of every frame written
so far.  This module implements no paper.
"""

from __future__ import annotations

import json
import math
from collections.abc import Iterable, Iterator
from enum import Enum
from pathlib import Path
from types import TracebackType
from typing import IO, Any

import numpy as np

from livetrack.errors import DatasetError, SourceError
from livetrack.io.sinks import ensure_dir
from livetrack.types import Detections, Event, Frame, Track


def _clean(value: Any) -> Any:
    """``value`` as plain JSON types: numpy values become Python ones, non-finite floats
    ``None``, tuples and sets lists, enums their value, paths strings."""
    if isinstance(value, dict):
        return {str(k): _clean(v) for k, v in value.items()}
    if isinstance(value, np.ndarray):
        return _clean(value.tolist())
    if isinstance(value, list | tuple | set | frozenset):
        return [_clean(v) for v in value]
    if isinstance(value, np.generic):
        return _clean(value.item())
    if isinstance(value, bool | int | str) or value is None:
        return value
    if isinstance(value, float):
        return value if math.isfinite(value) else None
    if isinstance(value, Path):
        return str(value)
    if isinstance(value, Enum):
        return _clean(value.value)
    raise TypeError(f"{type(value).__name__} is not JSON serialisable")


def event_to_dict(event: Event) -> dict[str, Any]:
    """The JSON object of one event (``kind, frame, timestamp, track_id, data``)."""
    return {
        "kind": str(event.kind),
        "frame": int(event.frame),
        "timestamp": _clean(float(event.timestamp)),
        "track_id": int(event.track_id),
        "data": _clean(dict(event.data)),
    }


def event_from_dict(record: dict[str, Any]) -> Event:
    """Inverse of :func:`event_to_dict` (``data`` values stay as JSON gave them)."""
    ts = record.get("timestamp")
    return Event(
        kind=str(record["kind"]),
        frame=int(record["frame"]),
        timestamp=float(ts) if ts is not None else float("nan"),
        track_id=int(record.get("track_id", -1)),
        data=dict(record.get("data") or {}),
    )


class EventLog:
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
    SourceError
        When the file cannot be created or written (names the path).

    Examples
    --------
    >>> import tempfile, os
    >>> path = os.path.join(tempfile.mkdtemp(), "events.jsonl")
    >>> with EventLog(path) as log:
    ...     log.log([Event("track_started", 3, 0.12, 1, {"box": [0, 0, 4, 4]})])
    >>> [e.kind for e in read_events(path)]
    ['track_started']
    """

    def __init__(self, path: str | Path) -> None:
        self.path = Path(path)
        ensure_dir(self.path.parent)
        try:
            self._file: IO[str] | None = open(self.path, "w", encoding="utf-8")  # noqa: SIM115
        except OSError as exc:
            raise SourceError(
                f"{self.path}: cannot create the event log ({exc.strerror or exc}); "
                "choose another --out folder"
            ) from None
        self.count = 0
        self.counts: dict[str, int] = {}

    def log(self, events: Iterable[Event]) -> None:
        """Append ``events`` (one line each) and flush the file."""
        if self._file is None:
            raise SourceError(f"{self.path}: the event log is closed; open a new EventLog")
        lines = []
        for event in events:
            lines.append(json.dumps(event_to_dict(event), allow_nan=False))
            self.count += 1
            self.counts[event.kind] = self.counts.get(event.kind, 0) + 1
        try:
            if lines:
                self._file.write("\n".join(lines) + "\n")
            self._file.flush()
        except OSError as exc:
            raise SourceError(
                f"{self.path}: cannot write the event log ({exc.strerror or exc}); "
                "check free disk space"
            ) from None

    def write(
        self, frame: Frame, detections: Detections, tracks: list[Track], events: list[Event]
    ) -> None:
        """Pipeline sink interface: log this frame's events (flushed)."""
        self.log(events)

    def write_events(self, events: Iterable[Event]) -> None:
        """Pipeline end-of-stream hook: log events that belong to no frame (flushed)."""
        self.log(events)

    def close(self) -> None:
        """Flush and close the file (idempotent)."""
        if self._file is not None:
            self._file.close()
            self._file = None

    def __enter__(self) -> EventLog:
        return self

    def __exit__(
        self,
        exc_type: type[BaseException] | None,
        exc: BaseException | None,
        tb: TracebackType | None,
    ) -> None:
        self.close()


def iter_events(path: str | Path) -> Iterator[Event]:
    """Read a JSON-lines event log lazily.

    Raises
    ------
    DatasetError
        On a missing file or a line that is not an event object (names the line).
    """
    path = Path(path)
    try:
        f = open(path, encoding="utf-8")  # noqa: SIM115
    except OSError as exc:
        raise DatasetError(f"{path}: cannot read the event log ({exc.strerror or exc})") from None
    with f:
        for n, line in enumerate(f, 1):
            if not line.strip():
                continue
            try:
                record = json.loads(line)
                yield event_from_dict(record)
            except (ValueError, KeyError, TypeError) as exc:
                raise DatasetError(
                    f"{path}:{n}: not an event object ({exc}); expected "
                    '{"kind": ..., "frame": ..., "timestamp": ..., "track_id": ..., "data": {...}}'
                ) from None


def read_events(path: str | Path) -> list[Event]:
    """Every event of a JSON-lines log (see :func:`iter_events`)."""
    return list(iter_events(path))
