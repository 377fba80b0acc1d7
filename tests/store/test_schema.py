"""Tests of livetrack.store.schema: creation, the recorded version, migration, refusal."""

from __future__ import annotations

import sqlite3

import pytest
from sqlalchemy import create_engine, inspect, text

import livetrack
from livetrack.errors import ConfigError
from livetrack.store import open_store, schema
from livetrack.store.backend import parse_target


def _engine(target: str):
    return create_engine(parse_target(target).url)


def test_a_new_store_has_the_tables_indexes_key_and_version(store_target):
    with open_store(store_target) as store:
        assert store.schema_version == schema.SCHEMA_VERSION == 1
        meta = store.meta()
    assert meta["schema_version"] == "1"
    assert meta["livetrack_version"] == livetrack.__version__
    assert meta["created_at"].endswith("Z") and meta["created_at"][:2] == "20"
    engine = _engine(store_target)
    try:
        insp = inspect(engine)
        assert {"meta", "events"} <= set(insp.get_table_names())
        columns = [c["name"] for c in insp.get_columns("events")]
        assert columns == ["id", "camera", "kind", "phase", "track_id", "class_id", "frame",
                           "video_ts", "time", "zone", "line", "direction", "score", "x1", "y1",
                           "x2", "y2", "snapshot", "data"]
        unique = insp.get_unique_constraints("events")
        assert [u["column_names"] for u in unique] == [list(schema.NATURAL_KEY)]
        indexes = {ix["name"] for ix in insp.get_indexes("events")}
        assert {"ix_events_time", "ix_events_camera_time", "ix_events_kind_time",
                "ix_events_zone_time", "ix_events_line_time", "ix_events_class_time",
                "ix_events_track"} <= indexes
    finally:
        engine.dispose()


def test_sqlite_store_is_in_wal_mode(tmp_path):
    path = tmp_path / "events.sqlite"
    open_store(path).close()
    with sqlite3.connect(path) as conn:
        assert conn.execute("PRAGMA journal_mode").fetchone()[0] == "wal"


def test_reopening_changes_nothing(store_target):
    with open_store(store_target) as store:
        first = store.meta()
    with open_store(store_target) as store:
        assert store.meta() == first


def test_an_older_store_is_migrated_once_on_open(store_target, monkeypatch):
    open_store(store_target).close()  # version 1
    applied = []

    def step_2(conn):
        conn.execute(text("CREATE INDEX ix_events_snapshot ON events (snapshot)"))
        applied.append(2)

    monkeypatch.setattr(schema, "SCHEMA_VERSION", 2)
    monkeypatch.setitem(schema.MIGRATIONS, 2, step_2)
    with open_store(store_target) as store:
        assert store.schema_version == 2
        meta = store.meta()
    assert meta["schema_version"] == "2" and "migrated_at" in meta
    assert meta["livetrack_version"] == livetrack.__version__  # the creator's, kept
    with open_store(store_target) as store:
        assert store.schema_version == 2
    assert applied == [2]  # not applied again
    engine = _engine(store_target)
    try:
        assert "ix_events_snapshot" in {ix["name"] for ix in inspect(engine).get_indexes("events")}
    finally:
        engine.dispose()


def test_a_failed_migration_changes_nothing(store_target, monkeypatch):
    open_store(store_target).close()

    def step_2(conn):
        conn.execute(text("CREATE INDEX ix_events_half ON events (snapshot)"))
        raise ConfigError("step 2 failed on purpose")

    monkeypatch.setattr(schema, "SCHEMA_VERSION", 2)
    monkeypatch.setitem(schema.MIGRATIONS, 2, step_2)
    with pytest.raises(ConfigError, match="on purpose"):
        open_store(store_target)
    monkeypatch.undo()
    with open_store(store_target) as store:
        assert store.meta()["schema_version"] == "1"
    engine = _engine(store_target)
    try:
        assert "ix_events_half" not in {ix["name"] for ix in inspect(engine).get_indexes("events")}
    finally:
        engine.dispose()


def test_a_newer_schema_is_refused_in_one_line(store_target):
    open_store(store_target).close()
    engine = _engine(store_target)
    try:
        with engine.begin() as conn:
            conn.execute(text("UPDATE meta SET value = '99' WHERE key = 'schema_version'"))
    finally:
        engine.dispose()
    with pytest.raises(ConfigError) as exc:
        open_store(store_target)
    msg = str(exc.value)
    assert "\n" not in msg
    assert "schema version 99 is newer" in msg and "(1)" in msg and "upgrade livetrack" in msg
    assert "***" in msg or "postgresql" not in msg  # a URL is shown masked


def test_a_foreign_events_table_is_refused(tmp_path):
    path = tmp_path / "other.sqlite"
    with sqlite3.connect(path) as conn:
        conn.execute("CREATE TABLE events (what TEXT)")
    with pytest.raises(ConfigError, match="not a livetrack event store"):
        open_store(path)
    with sqlite3.connect(path) as conn:  # left as it was
        assert conn.execute("SELECT name FROM sqlite_master WHERE type='table'").fetchall() == [
            ("events",)]


def test_readers_do_not_create_a_store_in_an_empty_database(store_target):
    if store_target.startswith("postgresql"):
        with pytest.raises(ConfigError, match="holds no livetrack event store"):
            open_store(store_target, create=False)
        engine = _engine(store_target)
        try:
            assert inspect(engine).get_table_names() == []
        finally:
            engine.dispose()
    else:
        with pytest.raises(ConfigError, match="no such event store file"):
            open_store(store_target, create=False)
