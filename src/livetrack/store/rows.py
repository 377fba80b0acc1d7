"""Events as store rows and back: the ``events`` columns of one :class:`~livetrack.types.Event`.

:func:`event_row` copies the analytics keys of an event's ``data`` (``zone``,
``line``, ``direction``, ``class_id``, ``score``, ``box``, ``snapshot``) into
their columns, normalising absent natural-key values to ``''`` / ``-1`` (see
:mod:`livetrack.store.schema`), and keeps the whole ``data`` dict as JSON text
(numpy values become plain JSON, as in the JSON-lines format).
:class:`StoredEvent` is a row read back, with ``data`` decoded; :class:`Bucket`
one line of a count query.  This module implements no paper.
"""

from __future__ import annotations

import json
import math
from dataclasses import asdict, dataclass, field
from enum import Enum
from pathlib import Path
from typing import Any

import numpy as np

from livetrack.io.events import event_to_dict
from livetrack.types import Event

#: the columns :func:`event_row` fills (every ``events`` column but ``id``)
ROW_COLUMNS = ("camera", "kind", "phase", "track_id", "class_id", "frame", "video_ts", "time",
               "zone", "line", "direction", "score", "x1", "y1", "x2", "y2", "snapshot", "data")


def _number(value: Any) -> float | None:
    if isinstance(value, bool):
        return None
    try:
        x = float(value)
    except (TypeError, ValueError):
        return None
    return x if math.isfinite(x) else None


def _integer(value: Any) -> int | None:
    x = _number(value)
    return int(x) if x is not None and x == int(x) else None


def _json_default(value: Any) -> Any:
    """What :func:`json.dumps` cannot write itself: numpy values, paths, enums, sets."""
    if isinstance(value, np.ndarray | np.generic):
        return value.tolist()
    if isinstance(value, Path):
        return str(value)
    if isinstance(value, Enum):
        return value.value
    if isinstance(value, set | frozenset):
        return list(value)
    raise TypeError(f"{type(value).__name__} is not JSON serialisable")


def _data_json(event: Event) -> str:
    """``event.data`` as compact JSON text, as the JSON-lines format writes it."""
    try:  # the common case in one C call: plain values, numpy through the default hook
        return json.dumps(event.data, allow_nan=False, separators=(",", ":"),
                          default=_json_default)
    except (TypeError, ValueError):  # non-finite floats (-> null), odd keys: the full cleaning
        data = event_to_dict(event)["data"]
        return json.dumps(data, allow_nan=False, separators=(",", ":"))


def event_row(event: Event, time: float, camera: str = "") -> dict[str, Any]:
    """The ``events`` row of ``event`` happening at ``time`` (UTC epoch seconds).

    Parameters
    ----------
    event : Event
        The event; its ``data`` must be JSON-serialisable (numpy values are fine;
        non-finite floats become ``null``).
    time : float
        When it happened, UTC epoch seconds.
    camera : str
        The camera for an event whose own ``camera`` is empty.

    Raises
    ------
    TypeError
        When ``data`` holds a value JSON cannot represent.

    Examples
    --------
    >>> row = event_row(Event("line_cross", 12, 0.48, 3, {"line": "gate", "box": [1, 2, 3, 4]}), 60.0)
    >>> row["line"], row["zone"], (row["x1"], row["y2"]), row["data"]
    ('gate', '', (1.0, 4.0), '{"line":"gate","box":[1,2,3,4]}')
    """
    data = event.data
    get = data.get
    box = get("box")
    x1 = y1 = x2 = y2 = None
    if box is not None and not isinstance(box, str | bytes | dict):
        try:
            corners = [_number(v) for v in box]
        except TypeError:  # not a sequence
            corners = []
        if len(corners) == 4 and None not in corners:
            x1, y1, x2, y2 = corners
    zone, line, direction, snapshot = get("zone"), get("line"), get("direction"), get("snapshot")
    ts = float(event.timestamp)
    return {
        "camera": str(event.camera) or str(camera),
        "kind": str(event.kind),
        "phase": str(event.phase),
        "track_id": int(event.track_id),
        "class_id": _integer(get("class_id")),
        "frame": int(event.frame),
        "video_ts": ts if math.isfinite(ts) else None,
        "time": float(time),
        "zone": "" if zone is None else str(zone),
        "line": "" if line is None else str(line),
        "direction": "" if direction is None else str(direction),
        "score": _number(get("score")),
        "x1": x1,
        "y1": y1,
        "x2": x2,
        "y2": y2,
        "snapshot": None if snapshot is None else str(snapshot),
        "data": _data_json(event),
    }


@dataclass(frozen=True, slots=True)
class StoredEvent:
    """One stored event, as :meth:`EventStore.events <livetrack.store.EventStore.events>` returns it.

    Attributes
    ----------
    id : int
        The row id (increasing in insertion order).
    camera, kind, phase : str
        As in :class:`~livetrack.types.Event` (``camera`` ``""`` for a single-camera job).
    track_id : int
        The track, or -1.
    class_id : int or None
        ``data["class_id"]`` when it had one.
    frame : int
        0-based frame index in the source.
    video_ts : float or None
        Seconds in the source (:attr:`Event.timestamp <livetrack.types.Event.timestamp>`).
    time : float
        When it happened, UTC epoch seconds.
    zone, line, direction : str or None
        From ``data``; None when absent.
    score : float or None
        ``data["score"]``.
    x1, y1, x2, y2 : float or None
        ``data["box"]`` in pixels.
    snapshot : str or None
        ``data["snapshot"]``: a JPEG path relative to the output folder.
    data : dict
        The event's whole ``data`` dict, decoded.
    """

    id: int
    camera: str
    kind: str
    phase: str
    track_id: int
    class_id: int | None
    frame: int
    video_ts: float | None
    time: float
    zone: str | None
    line: str | None
    direction: str | None
    score: float | None
    x1: float | None
    y1: float | None
    x2: float | None
    y2: float | None
    snapshot: str | None
    data: dict[str, Any] = field(default_factory=dict)

    @classmethod
    def from_row(cls, row: Any) -> StoredEvent:
        """From a result row of the ``events`` table (all columns)."""
        m = row._mapping
        return cls(
            id=int(m["id"]), camera=m["camera"], kind=m["kind"], phase=m["phase"],
            track_id=int(m["track_id"]),
            class_id=None if m["class_id"] is None else int(m["class_id"]),
            frame=int(m["frame"]), video_ts=m["video_ts"], time=float(m["time"]),
            zone=m["zone"] or None, line=m["line"] or None, direction=m["direction"] or None,
            score=m["score"], x1=m["x1"], y1=m["y1"], x2=m["x2"], y2=m["y2"],
            snapshot=m["snapshot"], data=json.loads(m["data"] or "{}"),
        )

    @property
    def box(self) -> tuple[float, float, float, float] | None:
        """``(x1, y1, x2, y2)`` or None."""
        if self.x1 is None or self.y1 is None or self.x2 is None or self.y2 is None:
            return None
        return (self.x1, self.y1, self.x2, self.y2)

    def to_event(self) -> Event:
        """The :class:`~livetrack.types.Event` it was stored from."""
        ts = self.video_ts if self.video_ts is not None else float("nan")
        return Event(self.kind, self.frame, ts, self.track_id, dict(self.data), self.phase,
                     self.camera)

    def as_dict(self) -> dict[str, Any]:
        """Every field as plain JSON values."""
        return asdict(self)


@dataclass(frozen=True, slots=True)
class Bucket:
    """How many events of one kind (and phase, zone, line, direction, class) fell in one bucket.

    Attributes
    ----------
    start : float
        The bucket's start, UTC epoch seconds (a multiple of its width).
    width : int
        Its length in seconds (900, 3600 or 86400).
    kind, phase : str
        The events' kind and phase.
    zone, line, direction : str or None
        None when the events had none.
    class_id : int or None
        None when the events had none.
    count : int
        Number of events.
    """

    start: float
    width: int
    kind: str
    phase: str
    zone: str | None
    line: str | None
    direction: str | None
    class_id: int | None
    count: int

    @property
    def end(self) -> float:
        """The bucket's end (exclusive), UTC epoch seconds."""
        return self.start + self.width

    def as_dict(self) -> dict[str, Any]:
        """Every field as plain JSON values."""
        return asdict(self)


__all__ = ["ROW_COLUMNS", "Bucket", "StoredEvent", "event_row"]
