"""Where an event store lives: a target (path or URL) -> a configured SQLAlchemy engine.

One job: turn what a user gives (``events.sqlite``, ``sqlite:///run/events.sqlite``,
``postgresql://user@host:5432/db``, ``postgresql+psycopg://...``) into a
:class:`Target` and an :class:`~sqlalchemy.engine.Engine` set up for the store,
and turn the database errors that reach a user into one-line livetrack errors.

- SQLite: WAL journal (readers never block the writer, a killed writer loses only
  its open transaction), ``synchronous=NORMAL`` (a commit is durable against a
  process kill; the WAL is synced at checkpoints), a busy timeout, and explicit
  ``BEGIN`` / ``BEGIN IMMEDIATE`` so that transactions mean what they say (the
  pysqlite recipe of the SQLAlchemy documentation).
- PostgreSQL: psycopg 3 (``postgresql+psycopg``), a connection pool with
  pre-ping, a connect timeout, ``application_name=livetrack``, and many-row
  inserts through psycopg's own pipelined ``executemany``.

Error messages name the target with any password masked.  This module
implements no paper.
"""

from __future__ import annotations

import os
import re
import sqlite3
from dataclasses import dataclass
from pathlib import Path

from sqlalchemy import create_engine, event
from sqlalchemy.engine import URL, Engine, make_url
from sqlalchemy.exc import ArgumentError, DBAPIError, SQLAlchemyError

from livetrack.errors import ConfigError, LivetrackError, OutputError

#: the file name of a store given as a folder (a job's output folder)
DEFAULT_FILENAME = "events.sqlite"
#: seconds a SQLite writer waits for another one before giving up
BUSY_TIMEOUT_S = 10.0
#: seconds a PostgreSQL connection attempt may take
CONNECT_TIMEOUT_S = 5

_SQLITE_MAGIC = b"SQLite format 3\x00"
_PG_SCHEMES = {"postgresql", "postgres", "postgresql+psycopg"}
_SQLITE_SCHEMES = {"sqlite", "sqlite+pysqlite"}
_HELP = "use a file path, sqlite:///path or postgresql://user@host:port/db"


@dataclass(frozen=True)
class Target:
    """A parsed store location.

    Attributes
    ----------
    backend : str
        ``"sqlite"`` or ``"postgresql"``.
    url : sqlalchemy.engine.URL
        What the engine connects to (``sqlite+pysqlite:///...`` or ``postgresql+psycopg://...``).
    label : str
        The location as messages show it: the path, or the URL as given with the password masked.
    path : Path or None
        The SQLite file.
    """

    backend: str
    url: URL
    label: str
    path: Path | None = None


def parse_target(target: str | Path) -> Target:
    """The :class:`Target` of a path or URL.

    A path (or ``sqlite:///relative/path``, ``sqlite:////absolute/path``) is a
    SQLite file; an existing folder means ``FOLDER/events.sqlite``.
    ``postgresql://``, ``postgres://`` and ``postgresql+psycopg://`` URLs are
    PostgreSQL through psycopg 3.

    Raises
    ------
    ConfigError
        For an unknown scheme, a malformed URL, another PostgreSQL driver, or
        an in-memory SQLite database (a store must outlive the process).

    Examples
    --------
    >>> t = parse_target("postgresql://cam:secret@127.0.0.1:5432/events")
    >>> t.backend, t.label, t.url.drivername
    ('postgresql', 'postgresql://cam:***@127.0.0.1:5432/events', 'postgresql+psycopg')
    >>> parse_target("sqlite:///run/events.sqlite").path
    PosixPath('run/events.sqlite')
    """
    if isinstance(target, Path) or "://" not in str(target):
        text = str(target).strip()
        if not text:
            raise ConfigError(f"event store {target!r}: empty; {_HELP}")
        return _sqlite_target(Path(text).expanduser())
    raw = str(target).strip()
    scheme = raw.split("://", 1)[0].lower()
    try:
        url = make_url(raw)
    except (ArgumentError, ValueError) as exc:
        raise ConfigError(f"event store URL {_mask(raw)}: malformed ({exc}); {_HELP}") from None
    if scheme in _SQLITE_SCHEMES:
        if not url.database or url.database == ":memory:":
            raise ConfigError(
                f"event store URL {_mask(raw)}: names no file (an in-memory database would vanish "
                "with the process); write sqlite:///path/events.sqlite"
            )
        return _sqlite_target(Path(url.database).expanduser())
    if scheme in _PG_SCHEMES:
        label = url.render_as_string(hide_password=True)
        return Target("postgresql", url.set(drivername="postgresql+psycopg"), label)
    if scheme.startswith("postgresql+"):
        raise ConfigError(
            f"event store URL {_mask(raw)}: driver {scheme.split('+', 1)[1]!r} is not the one "
            "livetrack uses; write postgresql://... (psycopg 3)"
        )
    raise ConfigError(f"event store URL {_mask(raw)}: unknown scheme {scheme!r}; {_HELP}")


def _sqlite_target(path: Path) -> Target:
    if path.is_dir():
        path = path / DEFAULT_FILENAME
    return Target("sqlite", URL.create("sqlite+pysqlite", database=str(path)), str(path), path)


def _mask(raw: str) -> str:
    """``raw`` with the password of ``scheme://user:password@host`` replaced by ``***``."""
    return re.sub(r"^([^:/]+://[^:/@]*):[^@]*@", r"\1:***@", raw)


def check_sqlite_file(target: Target, *, create: bool) -> None:
    """Refuse a SQLite target that cannot be a store, before connecting to it.

    Raises
    ------
    ConfigError
        When the file is missing and ``create`` is False, or exists and is not a
        SQLite database.
    OutputError
        When ``create`` is True and the file is read-only, or its folder cannot be
        created or written (SQLite writes its WAL journal beside the file).
    """
    path = target.path
    assert path is not None
    if not path.exists():
        if not create:
            raise ConfigError(
                f"{path}: no such event store file; check the path (a job that stores events "
                "creates it)"
            )
        try:
            path.parent.mkdir(parents=True, exist_ok=True)
        except OSError as exc:
            raise OutputError(
                f"{path.parent}: cannot create the event store's folder "
                f"({exc.strerror or exc}); choose a writable place"
            ) from None
        if not os.access(path.parent, os.W_OK | os.X_OK):
            raise OutputError(
                f"{path}: cannot create the SQLite file: its folder is not writable; make it "
                "writable or choose another place"
            )
        return
    if path.is_dir():
        raise ConfigError(f"{path}: is a folder; give the event store's file name")
    try:
        with open(path, "rb") as f:
            head = f.read(len(_SQLITE_MAGIC))
    except OSError as exc:
        raise OutputError(
            f"{path}: cannot read the event store ({exc.strerror or exc}); check its permissions"
        ) from None
    if head and head != _SQLITE_MAGIC:
        raise ConfigError(
            f"{path}: is not a SQLite database; choose a new file name or an event store file"
        )
    if create and not os.access(path, os.W_OK):
        raise OutputError(
            f"{path}: the SQLite file is read-only; make it writable (chmod u+w) or choose "
            "another file"
        )
    if create and not os.access(path.parent, os.W_OK | os.X_OK):
        raise OutputError(
            f"{path}: its folder is not writable and SQLite keeps its WAL journal beside the "
            "file; make the folder writable or choose another place"
        )


def make_engine(target: Target, *, busy_timeout_s: float = BUSY_TIMEOUT_S) -> Engine:
    """The engine of ``target``, configured for the store (see the module notes)."""
    if target.backend == "postgresql":
        # use_insertmanyvalues=False: an INSERT of many rows goes to psycopg's own
        # executemany (one prepared statement, pipelined), which counts the rows added and
        # is faster here than one huge multi-row VALUES statement per batch
        return create_engine(
            target.url,
            pool_pre_ping=True,
            use_insertmanyvalues=False,
            connect_args={"connect_timeout": CONNECT_TIMEOUT_S, "application_name": "livetrack"},
        )
    engine = create_engine(target.url, connect_args={"timeout": busy_timeout_s})
    busy_ms = int(busy_timeout_s * 1000)

    @event.listens_for(engine, "connect")
    def _sqlite_connect(dbapi_conn, _record) -> None:  # noqa: ANN001
        dbapi_conn.isolation_level = None  # no implicit transactions: BEGIN is ours
        cursor = dbapi_conn.cursor()
        try:
            cursor.execute(f"PRAGMA busy_timeout = {busy_ms}")
            cursor.execute("PRAGMA journal_mode = WAL")
            cursor.execute("PRAGMA synchronous = NORMAL")
        finally:
            cursor.close()

    @event.listens_for(engine, "begin")
    def _sqlite_begin(conn) -> None:  # noqa: ANN001
        write = conn.get_execution_options().get("livetrack_write", False)
        conn.exec_driver_sql("BEGIN IMMEDIATE" if write else "BEGIN")

    return engine


def _first_line(exc: BaseException) -> str:
    orig = getattr(exc, "orig", None) or exc
    lines = [ln.strip() for ln in str(orig).splitlines() if ln.strip()]
    return lines[0] if lines else type(orig).__name__


def store_error(target: Target, exc: BaseException, doing: str) -> LivetrackError:
    """One-line livetrack error for a database error raised while ``doing`` (``"write events"``).

    SQLite: read-only file or folder and a full disk are :class:`OutputError`, a
    file that is not a database a :class:`ConfigError`.  PostgreSQL: a server that
    cannot be reached is an :class:`OutputError` naming the URL (password masked)
    and how to check the server.
    """
    if isinstance(exc, LivetrackError):
        return exc
    reason = _first_line(exc)
    low = reason.lower()
    where = target.label
    if target.backend == "sqlite":
        if "readonly" in low or "read-only" in low:
            return OutputError(
                f"{where}: cannot {doing}: the SQLite file or its folder is read-only; make both "
                "writable (the WAL journal lives beside the file) or choose another place"
            )
        if "unable to open database file" in low:
            return OutputError(
                f"{where}: cannot {doing}: SQLite cannot open or create the file (its folder is "
                "missing or not writable); choose a writable place"
            )
        if "not a database" in low or "malformed" in low:
            return ConfigError(
                f"{where}: is not a usable SQLite database ({reason}); choose a new file name"
            )
        if "locked" in low or "busy" in low:
            return OutputError(
                f"{where}: cannot {doing}: the database stayed locked by another writer for "
                f"{BUSY_TIMEOUT_S:g} s; stop the other writer or use another file"
            )
        if "full" in low or "disk i/o" in low:
            return OutputError(f"{where}: cannot {doing} ({reason}); free some disk space")
        return OutputError(f"{where}: cannot {doing} ({reason}); check the file and its folder")
    url = target.url
    if _is_connection_error(exc):
        host, port = url.host or "localhost", url.port or 5432
        if "does not exist" in low:
            return OutputError(
                f"{where}: {reason}; create it (createdb -h {host} -p {port} "
                f"-U {url.username or 'USER'} {url.database}) or fix the URL"
            )
        if "authentication" in low or "password" in low:
            return OutputError(
                f"{where}: the server refused the login ({reason}); check the user and password"
            )
        return OutputError(
            f"{where}: cannot reach the PostgreSQL server ({reason}); check that it runs and "
            f"accepts this user and database: pg_isready -h {host} -p {port}"
        )
    return OutputError(f"{where}: cannot {doing} ({reason}); check the database and its grants")


def _is_connection_error(exc: BaseException) -> bool:
    orig = getattr(exc, "orig", None)
    if isinstance(exc, DBAPIError) and exc.connection_invalidated:
        return True
    try:
        import psycopg
    except ImportError:  # pragma: no cover - psycopg is a dependency
        return False
    if isinstance(orig, psycopg.OperationalError):
        sqlstate = getattr(orig, "sqlstate", None)
        # no SQLSTATE: libpq failed before the server answered; 08xxx: connection
        # exceptions; 28xxx: authentication; 3D000: no such database
        return sqlstate is None or sqlstate[:2] in ("08", "28") or sqlstate == "3D000"
    return False


#: what a caller catches around store operations: both layers' errors
DB_ERRORS: tuple[type[BaseException], ...] = (SQLAlchemyError, sqlite3.Error)

__all__ = [
    "BUSY_TIMEOUT_S",
    "DB_ERRORS",
    "DEFAULT_FILENAME",
    "Target",
    "check_sqlite_file",
    "make_engine",
    "parse_target",
    "store_error",
]
