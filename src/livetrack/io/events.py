"""The JSON-lines event format: one JSON object per :class:`livetrack.types.Event`.

Each line is ``{"kind": ..., "phase": ..., "camera": ..., "frame": ...,
"timestamp": ..., "track_id": ..., "data": {...}}`` with ``frame`` the 0-based frame index of the event (as in
:class:`livetrack.types.Frame`; MOTChallenge files count from 1) and ``data``
the event's extra fields (numpy arrays become lists).  The format is JSON Lines
(https://jsonlines.org).  This module converts and reads events; the writer is
the pipeline sink :class:`livetrack.io.sinks.EventLog`, which appends and
flushes after every frame.  This module implements no paper.
"""

from __future__ import annotations

import json
import math
from collections.abc import Iterator
from enum import Enum
from pathlib import Path
from typing import Any

import numpy as np

from livetrack.errors import DatasetError
from livetrack.types import Event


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
    """The JSON object of one event (``kind, phase, camera, frame, timestamp, track_id, data``)."""
    return {
        "kind": str(event.kind),
        "phase": str(event.phase),
        "camera": str(event.camera),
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
        phase=str(record.get("phase") or ""),
        camera=str(record.get("camera") or ""),
    )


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
        lines = enumerate(f, 1)
        n = 0
        while True:
            try:
                n, line = next(lines)
            except StopIteration:
                return
            except UnicodeDecodeError as exc:
                raise DatasetError(f"{path}:{n + 1}: is not UTF-8 text (byte {exc.start} of the "
                                   "block read there); pass a livetrack event log") from None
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
