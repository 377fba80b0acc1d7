"""The event store as a pipeline sink: buffer each frame's events, commit about once a second.

:class:`StoreSink` gives every event of every :class:`~livetrack.types.FrameResult`
(and the end-of-stream events) to an :class:`~livetrack.store.EventStore` and
commits when ``commit_interval`` seconds of wall clock have passed since the last
commit (or ``max_pending`` events wait), and on close.  A kill therefore loses at
most the events of the last interval; everything committed before stays, and the
database stays valid (SQLite in WAL mode, PostgreSQL transactions).  Re-running
the same job into the same database adds nothing twice (the natural key of
:mod:`livetrack.store.schema`).

An event's ``time`` is the wall clock when its frame reaches the sink for live
sources, and ``time_base + event.timestamp`` for files (``time_base`` defaults
to the sink's creation time, so a file processed now gets times from now on;
pass the recording's start to store real times).  This module implements no paper.
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable, Iterable
from pathlib import Path

from livetrack.errors import ConfigError, LivetrackError
from livetrack.io.files import Closeable
from livetrack.store.event_store import EventStore, open_store
from livetrack.types import Event, FrameResult


class StoreSink(Closeable):
    """Write the pipeline's events to an event store, committing every ``commit_interval`` s.

    Parameters
    ----------
    store : EventStore or str or Path
        An open store, or a target for :func:`~livetrack.store.open_store` (a
        path, a folder for ``FOLDER/events.sqlite``, or a URL).
    camera : str
        The camera of events that name none (a single-camera job's name).
    commit_interval : float
        Commit when at least this many seconds (``clock``) have passed since the
        last commit; 0 commits every frame that has events.
    max_pending : int or None
        Also commit as soon as this many events wait (bounds memory and the loss
        on a kill for very busy streams); None: no limit.
    live : bool
        A live source (camera, stream): event times are the wall clock at the
        frame.  Otherwise ``time_base + event.timestamp``.
    time_base : float, optional
        UTC epoch seconds of the source's frame 0 (files); default the sink's
        creation time.
    clock : callable
        Monotonic seconds for the commit interval (default :func:`time.monotonic`).
    wall_clock : callable
        UTC epoch seconds (default :func:`time.time`).
    on_commit : callable, optional
        Called with :attr:`committed` after every commit.
    close_store : bool, optional
        Close the store on :meth:`close`; default True when the sink opened it.

    Attributes
    ----------
    store : EventStore
        The store written to.
    committed : int
        Events committed so far (a duplicate of an already stored event counts:
        it is safely in the database).
    commits : int
        Commits so far.

    Raises
    ------
    ConfigError
        For a negative or non-finite ``commit_interval`` or a ``max_pending`` below 1,
        and the errors of :func:`~livetrack.store.open_store`.

    Examples
    --------
    >>> import tempfile
    >>> sink = StoreSink(tempfile.mkdtemp(), camera="gate", time_base=0.0)
    >>> sink.write_events([Event("line_cross", 25, 1.0, 4, {"line": "in"})])
    >>> sink.close(); sink.committed
    1
    """

    def __init__(
        self,
        store: EventStore | str | Path,
        *,
        camera: str = "",
        commit_interval: float = 1.0,
        max_pending: int | None = 10_000,
        live: bool = False,
        time_base: float | None = None,
        clock: Callable[[], float] = time.monotonic,
        wall_clock: Callable[[], float] = time.time,
        on_commit: Callable[[int], None] | None = None,
        close_store: bool | None = None,
    ) -> None:
        interval = float(commit_interval)
        if not math.isfinite(interval) or interval < 0:
            raise ConfigError(
                f"StoreSink: commit_interval={commit_interval!r} must be a finite number of "
                "seconds >= 0 (default 1.0)"
            )
        if max_pending is not None and (isinstance(max_pending, bool) or int(max_pending) < 1):
            raise ConfigError(f"StoreSink: max_pending={max_pending!r} must be >= 1 or None")
        opened = not isinstance(store, EventStore)
        self.store = open_store(store) if opened else store
        self.camera = str(camera)
        self.commit_interval = interval
        self.max_pending = None if max_pending is None else int(max_pending)
        self.live = bool(live)
        self.clock = clock
        self.wall_clock = wall_clock
        self.time_base = float(wall_clock() if time_base is None else time_base)
        self.on_commit = on_commit
        self.close_store = opened if close_store is None else bool(close_store)
        self.committed = 0
        self.commits = 0
        self._last_commit = clock()
        self._closed = False

    def _times(self, events: list[Event]) -> list[float]:
        now = self.wall_clock()
        if self.live:
            return [now] * len(events)
        out = []
        for e in events:
            t = self.time_base + float(e.timestamp)
            out.append(t if math.isfinite(t) else now)
        return out

    def _add(self, events: Iterable[Event]) -> None:
        batch = list(events)
        if batch:
            self.store.add(batch, self._times(batch), camera=self.camera)

    def commit(self) -> None:
        """Write the buffered events now, in one transaction.

        Raises
        ------
        OutputError
            When the store cannot be written (the events stay buffered).
        """
        n = self.store.pending
        if n:
            self.store.flush()
            self.committed += n
            self.commits += 1
            if self.on_commit is not None:
                self.on_commit(self.committed)
        self._last_commit = self.clock()

    def write(self, result: FrameResult) -> None:
        """Pipeline sink interface: buffer this frame's events, commit when the interval is up."""
        self._add(result.events)
        pending = self.store.pending
        if pending and (self.clock() - self._last_commit >= self.commit_interval
                        or (self.max_pending is not None and pending >= self.max_pending)):
            self.commit()

    def write_events(self, events: Iterable[Event]) -> None:
        """Pipeline end-of-stream hook: buffer events that belong to no frame (committed on close)."""
        self._add(events)

    def close(self) -> None:
        """Commit what is buffered and close the store if the sink opened it (idempotent)."""
        if self._closed:
            return
        self._closed = True
        error: LivetrackError | None = None
        try:
            self.commit()
        except LivetrackError as exc:
            error = exc
        if self.close_store:
            try:
                self.store.close()
            except LivetrackError as exc:
                error = error or exc
        if error is not None:
            raise error


__all__ = ["StoreSink"]
