"""Tests of livetrack.store.sink.StoreSink: commit interval (injected clocks), times, pipeline use."""

from __future__ import annotations

import numpy as np
import pytest

import livetrack
from livetrack.errors import ConfigError
from livetrack.io.sources import open_source
from livetrack.pipeline import Pipeline
from livetrack.store import EventStore, StoreSink, open_store
from livetrack.types import Detections, Event, Frame, FrameResult, Tracks


class Clock:
    """A clock the test moves by hand."""

    def __init__(self, t: float = 0.0) -> None:
        self.t = t

    def __call__(self) -> float:
        return self.t


def _result(index: int, n_events: int, fps: float = 10.0) -> FrameResult:
    frame = Frame(np.zeros((4, 4, 3), np.uint8), index, index / fps)
    events = [Event("line_cross", index, index / fps, k, {"line": "gate"}) for k in range(n_events)]
    return FrameResult(frame, Detections.empty(), Tracks.empty(), events)


def _stored(target) -> int:
    with open_store(target, create=False) as other:  # another connection: committed rows only
        return len(other.events())


def test_commits_when_the_interval_has_passed_and_on_close(store_target):
    clock = Clock(100.0)
    commits = []
    sink = StoreSink(store_target, commit_interval=1.0, clock=clock, wall_clock=lambda: 5e8,
                     on_commit=commits.append)
    sink.write(_result(0, 2))
    clock.t = 100.5
    sink.write(_result(1, 2))
    assert (sink.store.pending, sink.committed, _stored(store_target)) == (4, 0, 0)
    clock.t = 101.0  # one second after the sink started: commit, even on a frame without events
    sink.write(_result(2, 0))
    assert (sink.store.pending, sink.committed, sink.commits) == (0, 4, 1)
    assert _stored(store_target) == 4 and commits == [4]
    clock.t = 101.9
    sink.write(_result(3, 1))
    assert (sink.committed, _stored(store_target)) == (4, 4)
    clock.t = 102.0  # the interval counts from the last commit
    sink.write(_result(4, 1))
    assert (sink.committed, sink.commits, _stored(store_target)) == (6, 2, 6)
    clock.t = 102.1
    sink.write(_result(5, 3))
    sink.close()
    assert (sink.committed, sink.commits, commits) == (9, 3, [4, 6, 9])
    assert _stored(store_target) == 9
    sink.close()  # idempotent


def test_zero_interval_commits_every_frame_with_events_and_max_pending_caps(tmp_path):
    clock = Clock()
    sink = StoreSink(tmp_path / "a.sqlite", commit_interval=0, clock=clock)
    sink.write(_result(0, 0))
    assert sink.commits == 0  # nothing to commit
    sink.write(_result(1, 2))
    sink.write(_result(2, 1))
    assert (sink.commits, sink.committed) == (2, 3)
    sink.close()
    capped = StoreSink(tmp_path / "b.sqlite", commit_interval=60, max_pending=5, clock=clock)
    for i in range(4):
        capped.write(_result(i, 2))  # 2, 4, 6 -> commit, 2
    assert (capped.commits, capped.committed, capped.store.pending) == (1, 6, 2)
    capped.close()
    assert capped.committed == 8


def test_times_are_time_base_plus_timestamp_for_files_and_the_wall_clock_live(tmp_path):
    wall = Clock(1_800_000_000.0)
    file_sink = StoreSink(tmp_path / "f.sqlite", time_base=1_700_000_000.0, wall_clock=wall)
    file_sink.write(_result(25, 1))  # timestamp 2.5 s
    file_sink.write_events([Event("track_ended", 30, 3.0, 1, {"reason": "end_of_stream"})])
    file_sink.close()
    default_sink = StoreSink(tmp_path / "d.sqlite", wall_clock=wall)  # base: creation time
    wall.t += 100
    default_sink.write(_result(10, 1))
    default_sink.close()
    live_sink = StoreSink(tmp_path / "l.sqlite", live=True, time_base=0.0, wall_clock=wall)
    wall.t = 1_800_000_500.0
    live_sink.write(_result(99, 1))
    live_sink.close()
    with open_store(tmp_path / "f.sqlite") as s:
        assert [r.time for r in s.events()] == pytest.approx([1_700_000_002.5, 1_700_000_003.0])
        assert [r.video_ts for r in s.events()] == pytest.approx([2.5, 3.0])
    with open_store(tmp_path / "d.sqlite") as s:
        assert [r.time for r in s.events()] == pytest.approx([1_800_000_001.0])
    with open_store(tmp_path / "l.sqlite") as s:
        assert [r.time for r in s.events()] == pytest.approx([1_800_000_500.0])


def test_camera_is_the_events_own_or_the_sinks(tmp_path):
    sink = StoreSink(tmp_path, camera="gate")  # a folder: FOLDER/events.sqlite
    sink.write_events([Event("a", 1), Event("b", 2, camera="yard")])
    sink.close()
    with open_store(tmp_path / "events.sqlite") as s:
        assert [(r.kind, r.camera) for r in s.events()] == [("a", "gate"), ("b", "yard")]
        assert s.cameras() == ["gate", "yard"]


def test_a_given_store_stays_open_unless_asked(tmp_path):
    store = open_store(tmp_path / "e.sqlite")
    sink = StoreSink(store)
    sink.write_events([Event("a", 1)])
    sink.close()
    assert [r.kind for r in store.events()] == ["a"]  # committed, store still usable
    StoreSink(store, close_store=True).close()
    with pytest.raises(livetrack.OutputError, match="closed"):
        store.events()


@pytest.mark.parametrize("kwargs", [{"commit_interval": -1}, {"commit_interval": float("nan")},
                                    {"max_pending": 0}])
def test_bad_parameters_are_config_errors(tmp_path, kwargs):
    with pytest.raises(ConfigError, match="StoreSink"):
        StoreSink(tmp_path / "x.sqlite", **kwargs)


def test_public_names():
    from livetrack.io import sinks

    assert livetrack.StoreSink is sinks.StoreSink is StoreSink
    assert livetrack.EventStore is EventStore and livetrack.open_store is open_store


def test_pipeline_stores_every_event_with_its_camera(store_target):
    def two_per_frame(result):
        f = result.frame
        return [Event("line_cross", f.index, f.timestamp, k, {"line": "gate", "class_id": k})
                for k in (1, 2)]

    with open_source("synth:n_frames=12,width=32,height=32,n_objects=0") as src:
        sink = StoreSink(store_target, time_base=1_000_000.0)
        stats = Pipeline(src, None, None, [two_per_frame], [sink], camera="cam-7").run()
    assert stats.frames == 12 and sink.committed == 24
    with open_store(store_target, create=False) as store:
        rows = store.events()
        assert len(rows) == 24 and {r.camera for r in rows} == {"cam-7"}
        assert [r.frame for r in rows[::2]] == list(range(12))
        assert rows[-1].time == pytest.approx(1_000_000.0 + 11 / src.fps)
        assert [b.count for b in store.counts("hour", class_id=2)] == [12]


def test_importing_the_sinks_or_the_store_package_imports_no_sqlalchemy():
    import os
    import subprocess
    import sys
    from pathlib import Path

    src = Path(livetrack.__file__).resolve().parents[1]
    env = dict(os.environ, PYTHONPATH=os.pathsep.join([str(src), os.environ.get("PYTHONPATH", "")]))
    code = ("import sys, livetrack.io.sinks, livetrack.store, livetrack.store.times\n"
            "print(sorted(m for m in sys.modules if m.split('.')[0] in ('sqlalchemy', 'psycopg')))\n"
            "from livetrack.io.sinks import StoreSink\n"
            "print(StoreSink.__module__, 'sqlalchemy' in sys.modules)\n")
    proc = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, env=env,
                          timeout=120)
    assert proc.returncode == 0, proc.stderr
    assert proc.stdout.split("\n")[:2] == ["[]", "livetrack.store.sink True"]
