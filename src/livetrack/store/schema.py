"""The event store's schema: its tables, its recorded version, and the steps that migrate it.

Two tables, the same on SQLite and PostgreSQL (SQLAlchemy Core renders the DDL
of each):

- ``meta``: ``key -> value`` rows; ``schema_version`` (the number of the last
  migration step applied), ``created_at`` (ISO 8601 UTC), ``livetrack_version``
  (the livetrack that created the database) and ``migrated_at`` after an upgrade.
- ``events``: one row per stored :class:`~livetrack.types.Event`: ``id``,
  ``camera``, ``kind``, ``phase``, ``track_id``, ``class_id``, ``frame``,
  ``video_ts`` (seconds in the source), ``time`` (UTC epoch seconds of the
  event), ``zone``, ``line``, ``direction``, ``score``, the box ``x1, y1, x2, y2``,
  ``snapshot`` (a JPEG path relative to the output folder) and ``data`` (the
  event's whole ``data`` dict as JSON text).  The columns are copies of the
  ``data`` keys of the same name, for filtering and indexing.

The natural key ``(camera, kind, phase, track_id, frame, zone, line, direction)``
is UNIQUE, with absent values stored as ``''`` (text) and ``-1`` (track id) rather
than NULL, because both back ends treat NULLs as distinct in a UNIQUE constraint.
Writers insert with ``ON CONFLICT DO NOTHING``, so a resumed or repeated run on
the same database never stores an event twice.

:func:`ensure_schema` runs when a store is opened: it creates the tables in an
empty database, applies the steps of :data:`MIGRATIONS` that a database of an
older version lacks (in one transaction, under a lock), and refuses a database
written by a newer schema than this code knows.  A new schema version is one more
entry in :data:`MIGRATIONS` plus the matching change to the tables below.
This module implements no paper.
"""

from __future__ import annotations

from collections.abc import Callable
from datetime import UTC, datetime

from sqlalchemy import (
    BigInteger,
    Column,
    Connection,
    Double,
    Index,
    Integer,
    MetaData,
    String,
    Table,
    Text,
    UniqueConstraint,
    inspect,
    literal_column,
    select,
    text,
)
from sqlalchemy.ext.compiler import compiles
from sqlalchemy.sql.expression import ColumnElement, FunctionElement

from livetrack.errors import ConfigError

#: the schema this code writes (the last step of :data:`MIGRATIONS`)
SCHEMA_VERSION = 1

metadata = MetaData()

meta = Table(
    "meta", metadata,
    Column("key", String(64), primary_key=True),
    Column("value", Text, nullable=False),
)

#: a 64-bit id that is also SQLite's rowid alias (an INTEGER PRIMARY KEY)
_ID = BigInteger().with_variant(Integer, "sqlite")

#: the columns whose values make an event unique (none of them NULL)
NATURAL_KEY = ("camera", "kind", "phase", "track_id", "frame", "zone", "line", "direction")

events = Table(
    "events", metadata,
    Column("id", _ID, primary_key=True, autoincrement=True),
    Column("camera", Text, nullable=False, server_default=""),
    Column("kind", Text, nullable=False),
    Column("phase", Text, nullable=False),
    Column("track_id", BigInteger, nullable=False, server_default=text("-1")),
    Column("class_id", Integer),
    Column("frame", BigInteger, nullable=False),
    Column("video_ts", Double),
    Column("time", Double, nullable=False),
    Column("zone", Text, nullable=False, server_default=""),
    Column("line", Text, nullable=False, server_default=""),
    Column("direction", Text, nullable=False, server_default=""),
    Column("score", Double),
    Column("x1", Double),
    Column("y1", Double),
    Column("x2", Double),
    Column("y2", Double),
    Column("snapshot", Text),
    Column("data", Text, nullable=False, server_default="{}"),
    UniqueConstraint(*NATURAL_KEY, name="uq_events_natural_key"),
)
# the queries of EventStore.events / counts: a time range, optionally one camera, kind,
# zone, line, class or track; the natural key's index serves camera + kind lookups too
Index("ix_events_time", events.c.time)
Index("ix_events_camera_time", events.c.camera, events.c.time)
Index("ix_events_kind_time", events.c.kind, events.c.time)
Index("ix_events_zone_time", events.c.zone, events.c.time)
Index("ix_events_line_time", events.c.line, events.c.time)
Index("ix_events_class_time", events.c.class_id, events.c.time)
Index("ix_events_track", events.c.track_id, events.c.time)


def _create_v1(conn: Connection) -> None:
    """Version 1: the ``meta`` and ``events`` tables and their indexes."""
    metadata.create_all(conn, checkfirst=True)


#: migration steps by the version they produce; a database at version ``v`` gets
#: steps ``v + 1 .. SCHEMA_VERSION`` in order (an empty database starts at 0)
MIGRATIONS: dict[int, Callable[[Connection], None]] = {
    1: _create_v1,
}


class bucket_start(FunctionElement):  # noqa: N801 - an SQL function, named like one
    """SQL: the start of the ``width``-second bucket holding ``time`` (floor to a multiple).

    PostgreSQL gets ``floor(time / width) * width``; SQLite, whose ``floor`` exists
    only in builds with the math functions, gets the same floor from an integer cast.
    ``width`` is a trusted integer and is rendered inline, so the expression is
    identical in ``SELECT`` and ``GROUP BY``.
    """

    inherit_cache = True
    type = Double()

    def __init__(self, column: ColumnElement, width: int) -> None:
        # the width is a clause (a literal), so it is part of the statement's cache key
        super().__init__(column, literal_column(str(int(width))))


def _operands(element: bucket_start, compiler, **kw) -> tuple[str, str]:  # noqa: ANN001
    column, width = element.clauses
    return compiler.process(column, **kw), compiler.process(width, **kw)


@compiles(bucket_start)
def _bucket_default(element: bucket_start, compiler, **kw) -> str:  # noqa: ANN001
    t, w = _operands(element, compiler, **kw)
    return f"(floor({t} / {w}) * {w})"


@compiles(bucket_start, "sqlite")
def _bucket_sqlite(element: bucket_start, compiler, **kw) -> str:  # noqa: ANN001
    t, w = _operands(element, compiler, **kw)
    q = f"CAST({t} / {w} AS INTEGER)"  # truncates toward zero: one less below zero
    return f"(({q} - ({t} < {q} * {w})) * {w})"


def read_meta(conn: Connection) -> dict[str, str]:
    """Every ``meta`` row as a dict (empty when the table holds none)."""
    return {k: v for k, v in conn.execute(select(meta.c.key, meta.c.value))}


def _write_meta(conn: Connection, values: dict[str, str]) -> None:
    keys = list(values)
    conn.execute(meta.delete().where(meta.c.key.in_(keys)))
    conn.execute(meta.insert(), [{"key": k, "value": values[k]} for k in keys])


def _now_iso() -> str:
    return datetime.now(UTC).isoformat(timespec="seconds").replace("+00:00", "Z")


def ensure_schema(conn: Connection, label: str, *, create: bool = True) -> int:
    """Create or migrate the store's tables inside ``conn``'s transaction; return the version.

    Parameters
    ----------
    conn : Connection
        A connection inside a write transaction (the caller commits).  On
        PostgreSQL a transaction-scoped advisory lock makes concurrent openers
        wait for each other; SQLite's writer lock does the same.
    label : str
        The store's name for messages (a path, or a URL with its password masked).
    create : bool
        Create the tables in a database that has none; when False such a
        database is refused (readers never create a store).

    Raises
    ------
    ConfigError
        When the database was written by a newer schema than :data:`SCHEMA_VERSION`,
        has no store and ``create`` is False, holds an ``events`` table that is not
        livetrack's, or has an unreadable ``schema_version``.
    """
    if conn.dialect.name == "postgresql":
        conn.execute(text("SELECT pg_advisory_xact_lock(hashtext('livetrack.store.schema'))"))
    inspector = inspect(conn)
    version = 0
    if inspector.has_table("meta"):
        raw = read_meta(conn).get("schema_version", "0")
        try:
            version = int(raw)
        except ValueError:
            raise ConfigError(
                f"{label}: meta.schema_version is {raw!r}, not a number; the database is not a "
                "livetrack event store or is damaged; choose another"
            ) from None
    elif inspector.has_table("events"):
        raise ConfigError(
            f"{label}: holds an events table but no livetrack meta table; it is not a livetrack "
            "event store; choose another database or file"
        )
    if version > SCHEMA_VERSION:
        from livetrack import __version__

        raise ConfigError(
            f"{label}: event store schema version {version} is newer than this livetrack "
            f"{__version__} knows ({SCHEMA_VERSION}); upgrade livetrack or choose another database"
        )
    if version == 0 and not create:
        raise ConfigError(
            f"{label}: holds no livetrack event store; check the path or URL "
            "(a job that stores events creates it)"
        )
    if version == SCHEMA_VERSION:
        return version
    for step in range(version + 1, SCHEMA_VERSION + 1):
        MIGRATIONS[step](conn)
    values = {"schema_version": str(SCHEMA_VERSION)}
    if version == 0:
        from livetrack import __version__

        values |= {"created_at": _now_iso(), "livetrack_version": __version__}
    else:
        values["migrated_at"] = _now_iso()
    _write_meta(conn, values)
    return SCHEMA_VERSION


__all__ = [
    "MIGRATIONS",
    "NATURAL_KEY",
    "SCHEMA_VERSION",
    "bucket_start",
    "ensure_schema",
    "events",
    "meta",
    "metadata",
    "read_meta",
]
