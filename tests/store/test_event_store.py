"""Tests of livetrack.store.event_store on SQLite and PostgreSQL: add, flush, query, count, dedup."""

from __future__ import annotations

import sqlite3

import numpy as np
import pytest

from livetrack.errors import OutputError
from livetrack.store import Bucket, StoredEvent, open_store, parse_time
from livetrack.types import Event

T0 = parse_time("2026-12-17T08:00")


def _events() -> list[tuple[Event, float]]:
    """Analytics events of two cameras with known times (seconds after T0)."""
    return [
        (Event("zone_enter", 10, 0.4, 1, {"zone": "door", "class_id": 0, "score": 0.9,
                                           "box": [1, 2, 11, 22]}, camera="north"), 10.0),
        (Event("line_cross", 12, 0.48, 1, {"line": "gate", "direction": "in", "class_id": 0,
                                            "box": np.array([3.5, 4, 13, 24], np.float32),
                                            "speed_kmh": np.float64(12.5)}, camera="north"), 899.0),
        (Event("line_cross", 40, 1.6, 2, {"line": "gate", "direction": "out", "class_id": 2},
               camera="north"), 900.0),
        (Event("zone_exit", 90, 3.6, 1, {"zone": "door", "dwell_s": 3.2}, camera="north"), 3599.0),
        (Event("stationary", 100, 4.0, 3, {"zone": "door", "snapshot": "snaps/3.jpg",
                                            "before": {"moving": True},
                                            "after": {"moving": False}}, "start", "south"), 3600.0),
        (Event("track_started", 5, 0.2, 7, {"box": [0, 0, 4, 4]}, camera="south"), 86400.0),
    ]


def _fill(store) -> list[tuple[Event, float]]:
    evs = _events()
    for e, dt in evs:
        store.add([e], times=T0 + dt)
    assert store.flush() == len(evs)
    return evs


def test_events_round_trip_with_columns_and_data(store_target):
    with open_store(store_target) as store:
        assert store.pending == 0
        evs = _fill(store)
        rows = store.events()
    assert [r.kind for r in rows] == [e.kind for e, _ in evs]  # oldest first
    assert all(isinstance(r, StoredEvent) for r in rows)
    cross = rows[1]
    assert (cross.camera, cross.phase, cross.track_id, cross.class_id, cross.frame) == (
        "north", "instant", 1, 0, 12)
    assert (cross.line, cross.direction, cross.zone) == ("gate", "in", None)
    assert cross.box == (3.5, 4.0, 13.0, 24.0) and cross.time == pytest.approx(T0 + 899)
    assert cross.video_ts == pytest.approx(0.48)
    assert cross.data == {"line": "gate", "direction": "in", "class_id": 0,
                          "box": [3.5, 4.0, 13.0, 24.0], "speed_kmh": 12.5}
    still = rows[4]
    assert (still.phase, still.snapshot, still.zone) == ("start", "snaps/3.jpg", "door")
    assert still.data["before"] == {"moving": True} and still.box is None
    assert rows[0].score == pytest.approx(0.9) and rows[5].class_id is None
    back = still.to_event()
    assert back == Event("stationary", 100, 4.0, 3, still.data, "start", "south")


def test_filters_limit_and_cameras(store_target):
    with open_store(store_target) as store:
        _fill(store)

        def kinds(**kw):
            return [r.kind for r in store.events(**kw)]

        assert kinds(camera="south") == ["stationary", "track_started"]
        assert kinds(kind="line_cross") == ["line_cross", "line_cross"]
        assert kinds(phase="end") == ["zone_exit"]
        assert kinds(zone="door") == ["zone_enter", "zone_exit", "stationary"]
        assert kinds(line="gate", class_id=2) == ["line_cross"]
        assert kinds(track_id=1) == ["zone_enter", "line_cross", "zone_exit"]
        assert kinds(since=T0 + 900, until=T0 + 3600) == ["line_cross", "zone_exit"]  # [since, until)
        assert kinds(limit=2) == ["zone_enter", "line_cross"]
        assert kinds(camera="east") == []
        assert store.cameras() == ["north", "south"]


def test_counts_per_bucket_in_sql(store_target):
    with open_store(store_target) as store:
        _fill(store)
        quarter = store.counts("15min")
        hours = store.counts("hour", kind="line_cross")
        days = store.counts("day", camera="north")
        doors = store.counts("hour", zone="door", since=T0, until=T0 + 3600)
    assert all(isinstance(b, Bucket) for b in quarter)
    assert [(b.start - T0, b.kind, b.count) for b in quarter] == [
        (0, "line_cross", 1), (0, "zone_enter", 1),      # 08:00:10 and 08:14:59
        (900, "line_cross", 1),                          # 08:15:00 starts the next quarter
        (2700, "zone_exit", 1),                          # 08:59:59
        (3600, "stationary", 1),                         # 09:00:00
        (86400, "track_started", 1),                     # the next day
    ]
    assert quarter[0].width == 900 and quarter[0].end == quarter[0].start + 900
    # one hour, two directions: a bucket per kind, phase, zone, line, direction and class
    assert [(b.start - T0, b.line, b.direction, b.class_id, b.count) for b in hours] == [
        (0, "gate", "in", 0, 1), (0, "gate", "out", 2, 1)]
    midnight = parse_time("2026-12-17")  # day buckets start at 00:00 UTC
    assert [(b.start, b.count) for b in days] == [(midnight, 1)] * 4
    assert {b.kind for b in days} == {"zone_enter", "line_cross", "zone_exit"}
    assert [(b.kind, b.phase, b.zone) for b in doors] == [
        ("zone_enter", "start", "door"), ("zone_exit", "end", "door")]
    assert [b.count for b in doors] == [1, 1]


def test_counts_add_up_and_floor_times_before_the_epoch(store_target):
    with open_store(store_target) as store:
        for i in range(7):
            store.add([Event("line_cross", i, 0.0, i, {"line": "a"})], times=T0 + 100 * i)
        store.add([Event("line_cross", 99, 0.0, 99, {"line": "a"})], times=-1.0)
        store.flush()
        buckets = store.counts("15min", line="a")
    assert [(b.start, b.count) for b in buckets] == [
        (-900.0, 1), (T0, 7)]  # 0..600 s after T0; -1 s falls in the bucket before the epoch


def test_a_repeated_run_stores_nothing_twice(store_target):
    with open_store(store_target) as store:
        _fill(store)
    with open_store(store_target) as store:  # the same job again, later
        for e, dt in _events():
            store.add([e], times=T0 + dt + 5000)
        assert store.flush() == 0
        assert store.written == 6 and store.stored == 0
        # no zone / line / direction / track: the NULL-free key still makes them equal
        plain = [Event("busy", 3, 0.1), Event("busy", 3, 0.1), Event("busy", 4, 0.2)]
        store.add(plain, times=T0)
        assert store.flush() == 2
        # same frame and track, another zone: a different event
        store.add([Event("zone_enter", 10, 0.4, 1, {"zone": "window"}, camera="north")], times=T0)
        assert store.flush() == 1
        assert len(store.events()) == 6 + 2 + 1
        assert store.events(kind="line_cross")[0].time == pytest.approx(T0 + 899)  # first kept


def test_add_takes_one_time_or_one_per_event_and_default_camera(store_target):
    with open_store(store_target) as store:
        store.add([Event("a", 1), Event("b", 2, camera="cam2")], times=[100.0, 101.0],
                  camera="cam1")
        store.add([Event("c", 3)], times=102.0)
        store.add([Event("d", 4)])  # the wall clock now
        with pytest.raises(ValueError, match="2 events but 1 times"):
            store.add([Event("e", 5), Event("f", 6)], times=[T0])
        with pytest.raises(TypeError):  # a bad event adds none of its batch
            store.add([Event("g", 7), Event("h", 8, data={"x": object()})], times=T0)
        assert store.pending == 4
        store.flush()
        rows = store.events()
    assert [(r.kind, r.camera) for r in rows] == [
        ("a", "cam1"), ("b", "cam2"), ("c", ""), ("d", "")]
    assert rows[2].time == 102.0 and rows[3].time > 1.7e9  # the wall clock: after 2023


def test_close_flushes_and_closed_store_says_so(store_target):
    store = open_store(store_target)
    store.add([Event("a", 1)], times=T0)
    store.close()
    store.close()  # idempotent
    with pytest.raises(OutputError, match="closed"):
        store.add([Event("b", 2)])
    with open_store(store_target, create=False) as again:
        assert [r.kind for r in again.events()] == ["a"]


def test_a_failed_flush_keeps_its_events_and_loses_nothing_committed(tmp_path):
    path = tmp_path / "events.sqlite"
    store = open_store(path, busy_timeout_s=0.05)
    store.add([Event("a", 1)], times=T0)
    store.flush()
    blocker = sqlite3.connect(path, isolation_level=None)
    blocker.execute("BEGIN IMMEDIATE")  # another writer holds the lock
    store.add([Event("b", 2), Event("c", 3)], times=T0)
    with pytest.raises(OutputError) as exc:
        store.flush()
    msg = str(exc.value)
    assert "\n" not in msg and "locked" in msg and str(path) in msg
    assert store.pending == 2
    assert [r.kind for r in store.events()] == ["a"]  # the committed event is there
    blocker.execute("ROLLBACK")
    blocker.close()
    assert store.flush() == 2
    assert [r.kind for r in store.events()] == ["a", "b", "c"]
    store.close()
