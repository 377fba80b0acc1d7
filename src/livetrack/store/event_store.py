"""The event store: :func:`open_store` and :class:`EventStore` (add, flush, query, count).

One interface over SQLite (the default: a file in the job's output folder) and
PostgreSQL (shared deployments).  Events are buffered by :meth:`EventStore.add`
and written by :meth:`EventStore.flush` in one transaction (a batched
``executemany`` of ``INSERT ... ON CONFLICT DO NOTHING`` on the natural key, so
a repeated or resumed run stores nothing twice); a failed flush keeps its
events buffered and loses nothing already committed.  Queries
(:meth:`~EventStore.events`, :meth:`~EventStore.counts`,
:meth:`~EventStore.cameras`) run in SQL on both back ends; counts are grouped
into UTC buckets of 15 minutes, an hour or a day by the database itself.
The tables and their versions are :mod:`livetrack.store.schema`; locations,
engines and error messages :mod:`livetrack.store.backend`.  This module
implements no paper.
"""

from __future__ import annotations

import time as _time
from collections.abc import Iterable, Sequence
from pathlib import Path
from typing import Any

from sqlalchemy import Engine, func, select
from sqlalchemy.dialects import postgresql as pg_dialect
from sqlalchemy.dialects import sqlite as sqlite_dialect

from livetrack.errors import OutputError
from livetrack.io.files import Closeable
from livetrack.store.backend import (
    BUSY_TIMEOUT_S,
    DB_ERRORS,
    Target,
    check_sqlite_file,
    make_engine,
    parse_target,
    store_error,
)
from livetrack.store.rows import ROW_COLUMNS, Bucket, StoredEvent, event_row
from livetrack.store.schema import NATURAL_KEY, bucket_start, ensure_schema, events, read_meta
from livetrack.store.times import bucket_width
from livetrack.types import Event


class EventStore(Closeable):
    """Events in a SQLite file or a PostgreSQL database; made by :func:`open_store`.

    One thread writes through one store (its buffer is not locked); a reader in
    another thread or process opens its own (SQLite's WAL lets readers run beside
    the writer and see committed rows only).

    Attributes
    ----------
    target : Target
        Where it lives (``target.label`` names it in messages, password masked).
    backend : str
        ``"sqlite"`` or ``"postgresql"``.
    schema_version : int
        The schema of the database (after any migration on open).
    written : int
        Events handed to the database by successful flushes (duplicates included).
    stored : int
        Of those, the rows actually added (a duplicate of a stored event is skipped).
    """

    def __init__(self, engine: Engine, target: Target, schema_version: int) -> None:
        self.engine = engine
        self.target = target
        self.backend = target.backend
        self.schema_version = schema_version
        self.written = 0
        self.stored = 0
        self._pending: list[dict[str, Any]] = []
        self._closed = False
        dialect = pg_dialect if self.backend == "postgresql" else sqlite_dialect
        self._insert = dialect.insert(events).on_conflict_do_nothing(index_elements=NATURAL_KEY)
        self._sql, self._params = _driver_insert(self._insert, engine, ROW_COLUMNS)

    def __repr__(self) -> str:
        return f"EventStore({self.target.label!r}, pending={len(self._pending)})"

    @property
    def label(self) -> str:
        """The store's name in messages (path, or URL with the password masked)."""
        return self.target.label

    @property
    def pending(self) -> int:
        """Events added but not yet flushed."""
        return len(self._pending)

    def _check_open(self) -> None:
        if self._closed:
            raise OutputError(f"{self.label}: the event store is closed; open it again")

    # ------------------------------------------------------------------ writing

    def add(self, events_: Iterable[Event], times: float | Sequence[float] | None = None, *,
            camera: str = "") -> None:
        """Buffer events for the next :meth:`flush`.

        Parameters
        ----------
        events_ : iterable of Event
            The events.
        times : float or sequence of float, optional
            When they happened, UTC epoch seconds: one time for all, or one per
            event; default the wall clock now.
        camera : str
            The camera of events whose own ``camera`` is empty.

        Raises
        ------
        ValueError
            When ``times`` has another length than ``events_``.
        TypeError
            When an event's ``data`` is not JSON-serialisable.
        """
        self._check_open()
        batch = list(events_)
        if times is None or isinstance(times, int | float):
            stamp = _time.time() if times is None else float(times)
            stamps: Sequence[float] = [stamp] * len(batch)
        else:
            stamps = list(times)
            if len(stamps) != len(batch):
                raise ValueError(f"EventStore.add: {len(batch)} events but {len(stamps)} times")
        rows = [event_row(e, t, camera) for e, t in zip(batch, stamps, strict=True)]
        self._pending.extend(rows)  # all or nothing: a bad event adds none of the batch

    def flush(self) -> int:
        """Write the buffered events in one transaction; return how many rows were new.

        Raises
        ------
        OutputError
            When the database cannot be written (read-only, locked, unreachable,
            full); the events stay buffered for the next try.
        """
        self._check_open()
        if not self._pending:
            return 0
        rows = self._pending
        try:
            with self.engine.connect().execution_options(livetrack_write=True) as conn:
                with conn.begin():
                    result = conn.exec_driver_sql(self._sql, self._params(rows))
                    added = int(result.rowcount)
        except DB_ERRORS as exc:
            raise store_error(self.target, exc, f"write {len(rows)} events") from None
        self._pending = []
        self.written += len(rows)
        self.stored += added
        return added

    # ------------------------------------------------------------------ reading

    def _where(self, camera: str | None, kind: str | None, phase: str | None,
               zone: str | None, line: str | None, class_id: int | None,
               track_id: int | None, since: float | None, until: float | None) -> list[Any]:
        c = events.c
        conds = []
        for column, value in ((c.camera, camera), (c.kind, kind), (c.phase, phase),
                              (c.zone, zone), (c.line, line)):
            if value is not None:
                conds.append(column == str(value))
        if class_id is not None:
            conds.append(c.class_id == int(class_id))
        if track_id is not None:
            conds.append(c.track_id == int(track_id))
        if since is not None:
            conds.append(c.time >= float(since))
        if until is not None:
            conds.append(c.time < float(until))
        return conds

    def _read(self, stmt: Any, doing: str) -> list[Any]:
        self._check_open()
        try:
            with self.engine.connect() as conn:
                return list(conn.execute(stmt))
        except DB_ERRORS as exc:
            raise store_error(self.target, exc, doing) from None

    def events(self, *, camera: str | None = None, kind: str | None = None,
               phase: str | None = None, zone: str | None = None, line: str | None = None,
               class_id: int | None = None, track_id: int | None = None,
               since: float | None = None, until: float | None = None,
               limit: int | None = None, newest_first: bool = False) -> list[StoredEvent]:
        """Stored events, oldest first, that match every filter given.

        Parameters
        ----------
        camera, kind, phase, zone, line : str, optional
            Keep events with this value (``zone=""``: events with no zone).
        class_id, track_id : int, optional
            Keep events of this class or track.
        since, until : float, optional
            Keep events with ``since <= time < until`` (UTC epoch seconds).
        limit : int, optional
            At most this many (the oldest; the newest with ``newest_first``).
        newest_first : bool
            Order newest first (the dashboard's timeline).

        Returns
        -------
        list of StoredEvent
            Ordered by time, then insertion (or the reverse).
        """
        stmt = select(events).where(*self._where(camera, kind, phase, zone, line, class_id,
                                                 track_id, since, until))
        if newest_first:
            stmt = stmt.order_by(events.c.time.desc(), events.c.id.desc())
        else:
            stmt = stmt.order_by(events.c.time, events.c.id)
        if limit is not None:
            stmt = stmt.limit(max(0, int(limit)))
        return [StoredEvent.from_row(r) for r in self._read(stmt, "read events")]

    def counts(self, by: str = "hour", *, kind: str | None = None, phase: str | None = None,
               zone: str | None = None, line: str | None = None, class_id: int | None = None,
               camera: str | None = None, since: float | None = None,
               until: float | None = None) -> list[Bucket]:
        """Events per UTC time bucket, kind, phase, zone, line, direction and class, counted in SQL.

        Parameters
        ----------
        by : str
            ``"15min"``, ``"hour"`` or ``"day"`` (:data:`livetrack.store.times.BUCKETS`).
        kind, phase, zone, line, class_id, camera, since, until
            Filters, as in :meth:`events`.  A lasting event (a dwell, loitering)
            is one ``start``, some ``update`` and one ``end`` row, so the phase is
            part of each bucket: count the ``start`` (or ``instant``) rows to count
            occurrences.

        Returns
        -------
        list of Bucket
            Ordered by start, kind, phase, zone, line, direction, class.

        Raises
        ------
        ConfigError
            For an unknown ``by``.
        """
        width = bucket_width(by)
        c = events.c
        start = bucket_start(c.time, width).label("start")
        keys = (c.kind, c.phase, c.zone, c.line, c.direction, c.class_id)
        stmt = (
            select(start, *keys, func.count().label("n"))
            .where(*self._where(camera, kind, phase, zone, line, class_id, None, since, until))
            .group_by(start, *keys)
            .order_by(start, *keys[:-1], c.class_id.nulls_first())  # the same on both back ends
        )
        return [
            Bucket(float(r.start), width, r.kind, r.phase, r.zone or None, r.line or None,
                   r.direction or None, None if r.class_id is None else int(r.class_id), int(r.n))
            for r in self._read(stmt, "count events")
        ]

    def cameras(self) -> list[str]:
        """The distinct cameras of the stored events, sorted."""
        stmt = select(events.c.camera).distinct().order_by(events.c.camera)
        return [r.camera for r in self._read(stmt, "read cameras")]

    def last_frame(self, camera: str) -> int | None:
        """The highest frame index stored for ``camera`` (None when it has no event).

        A live camera's frame numbers start again at 0 when its process restarts;
        the dashboard continues them from here so that the natural key keeps
        telling new events from re-stored ones.
        """
        stmt = select(func.max(events.c.frame)).where(events.c.camera == camera)
        rows = self._read(stmt, "read the last frame")
        value = rows[0][0] if rows else None
        return None if value is None else int(value)

    def meta(self) -> dict[str, str]:
        """The ``meta`` table: ``schema_version``, ``created_at``, ``livetrack_version``, ..."""
        self._check_open()
        try:
            with self.engine.connect() as conn:
                return read_meta(conn)
        except DB_ERRORS as exc:
            raise store_error(self.target, exc, "read the meta table") from None

    # ------------------------------------------------------------------ lifetime

    def close(self) -> None:
        """Flush what is buffered, then release the connections (idempotent).

        Raises
        ------
        OutputError
            When the final flush fails (the connections are released anyway).
        """
        if self._closed:
            return
        try:
            self.flush()
        finally:
            self._closed = True
            self.engine.dispose()


def _driver_insert(insert: Any, engine: Engine, columns: Sequence[str]) -> tuple[str, Any]:
    """The dialect's ``INSERT ... ON CONFLICT DO NOTHING`` as driver SQL, and a row converter.

    The statement is compiled once by SQLAlchemy for the engine's dialect; each flush
    hands the rows to the driver's ``executemany`` (sqlite3's, or psycopg's pipelined
    one) after the types' own bind processing, which skips SQLAlchemy's per-row
    parameter handling (the larger part of a flush's Python time).  Both drivers then
    count the rows added.
    """
    dialect = engine.dialect
    compiled = insert.compile(dialect=dialect, column_keys=list(columns), for_executemany=True)
    if compiled.positional:
        names = list(compiled.positiontup)
    else:
        names = list(compiled.binds)
    procs = []
    for i, name in enumerate(names):
        bind_type = compiled.binds[name].type
        proc = bind_type.dialect_impl(dialect).bind_processor(dialect)
        if proc is not None:
            procs.append((i, name, proc))
    from operator import itemgetter

    pick = itemgetter(*names)

    if compiled.positional:
        def convert(rows: list[dict[str, Any]]) -> list[Any]:
            out = []
            for r in rows:
                values = list(pick(r))
                for i, _, proc in procs:
                    values[i] = proc(values[i])
                out.append(tuple(values))
            return out
    else:
        def convert(rows: list[dict[str, Any]]) -> list[Any]:
            out = []
            for r in rows:
                values = dict(zip(names, pick(r), strict=True))
                for _, name, proc in procs:
                    values[name] = proc(values[name])
                out.append(values)
            return out

    return str(compiled), convert


def open_store(target: str | Path, *, create: bool = True,
               busy_timeout_s: float = BUSY_TIMEOUT_S) -> EventStore:
    """Open (creating or migrating) the event store at ``target``.

    Parameters
    ----------
    target : str or Path
        A SQLite file path (a folder means ``FOLDER/events.sqlite``), a
        ``sqlite:///path`` URL, or ``postgresql://user[:password]@host:port/db``
        (``postgres://`` and ``postgresql+psycopg://`` too).
    create : bool
        Create the file and tables when missing (writers); readers pass False
        and get an error instead of an empty store.
    busy_timeout_s : float
        SQLite: how long a writer waits for another writer's lock.

    Returns
    -------
    EventStore
        Close it (or use ``with``) to flush and release the connections.

    Raises
    ------
    ConfigError
        For a malformed URL or unknown scheme, a file that is not a SQLite
        database, a missing store when ``create`` is False, or a database
        written by a newer schema.
    OutputError
        When the database cannot be written or reached (read-only file or
        folder, PostgreSQL server down: the message says how to check it).

    Examples
    --------
    >>> import tempfile
    >>> from livetrack.types import Event
    >>> with open_store(tempfile.mkdtemp()) as store:
    ...     store.add([Event("line_cross", 5, 0.2, 1, {"line": "gate"})], times=3600.0)
    ...     store.flush()
    ...     [(e.kind, e.line, e.time) for e in store.events(line="gate")]
    1
    [('line_cross', 'gate', 3600.0)]
    """
    t = parse_target(target)
    if t.backend == "sqlite":
        check_sqlite_file(t, create=create)
    engine = make_engine(t, busy_timeout_s=busy_timeout_s)
    try:
        with engine.connect().execution_options(livetrack_write=create) as conn:
            with conn.begin():
                version = ensure_schema(conn, t.label, create=create)
    except BaseException as exc:
        engine.dispose()
        if isinstance(exc, DB_ERRORS):
            raise store_error(t, exc, "open the event store") from None
        raise
    return EventStore(engine, t, version)


__all__ = ["EventStore", "open_store"]
