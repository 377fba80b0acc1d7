"""The sink protocol: what the pipeline calls on every output."""

from __future__ import annotations

from collections.abc import Iterable
from typing import Protocol, runtime_checkable

from livetrack.types import Event, FrameResult


@runtime_checkable
class Sink(Protocol):
    """A pipeline output: ``write(result)`` per frame, ``close()`` once.

    A sink may also define ``write_events(events)``: it then also gets the
    events that belong to no frame (tracks still open at the end of the stream).
    """

    def write(self, result: FrameResult) -> None: ...

    def close(self) -> None: ...


def has_end_events(sink: object) -> bool:
    """Whether ``sink`` wants the end-of-stream events (defines ``write_events``)."""
    return callable(getattr(sink, "write_events", None))


def write_end_events(sink: object, events: Iterable[Event]) -> None:
    """Give ``events`` to ``sink.write_events`` when it has one."""
    if has_end_events(sink):
        sink.write_events(list(events))  # type: ignore[attr-defined]
