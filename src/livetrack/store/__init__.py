"""The event store: every event of every camera, in SQLite (default) or PostgreSQL (shared).

:func:`open_store` opens a SQLite file (a path, or ``sqlite:///path``; by default
``events.sqlite`` in the job's output folder) or a PostgreSQL database
(``postgresql://user@host:port/db``) and returns an :class:`EventStore`:
``add`` (buffered), ``flush`` (one transaction), ``events(...)`` and
``counts(by="15min" | "hour" | "day", ...)`` queries, ``cameras()``.
:class:`StoreSink` is the pipeline sink that feeds one, committing about once a
second.  The schema is versioned and migrated on open
(:mod:`livetrack.store.schema`); a run repeated on the same database stores no
event twice.

Why this stack: SQLAlchemy 2 Core with psycopg 3 gives one dialect-neutral
query layer for both back ends (the same ``select`` / ``insert`` code, the DDL
rendered per dialect), connection pooling, and ``INSERT ... ON CONFLICT DO
NOTHING`` through the dialects' ``insert`` constructs with batched
``executemany``; the store is two tables and a few queries, so no ORM is needed.
psycopg's binary wheel carries libpq, so nothing has to be installed beside pip.

=======================  =================================================
:func:`open_store`        open / create / migrate a store (path or URL)
:class:`EventStore`       add, flush, events, counts, cameras, close
:class:`StoreSink`        the pipeline sink (commit interval, kill-safe)
:class:`StoredEvent`      one stored row, ``data`` decoded
:class:`Bucket`           one line of ``counts``
:func:`parse_time`        ISO 8601 or epoch seconds -> UTC epoch seconds
=======================  =================================================

Names load lazily: ``import livetrack.store`` imports neither SQLAlchemy nor numpy.
"""

from __future__ import annotations

from livetrack._lazy import lazy_exports

_EXPORTS: dict[str, str] = {
    "open_store": "livetrack.store.event_store",
    "EventStore": "livetrack.store.event_store",
    "StoreSink": "livetrack.store.sink",
    "StoredEvent": "livetrack.store.rows",
    "Bucket": "livetrack.store.rows",
    "SCHEMA_VERSION": "livetrack.store.schema",
    "BUCKETS": "livetrack.store.times",
    "parse_time": "livetrack.store.times",
    "format_time": "livetrack.store.times",
}

__all__ = list(_EXPORTS)

__getattr__, __dir__ = lazy_exports(__name__, globals(), _EXPORTS)
