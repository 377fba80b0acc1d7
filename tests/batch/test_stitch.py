"""Joining segments: ids carried across a cut, warm-up rows and events dropped."""

from __future__ import annotations

import numpy as np

from livetrack.batch.plan import Segment
from livetrack.batch.stitch import SegmentPart, match_ids, stitch


def _track(tid: int, frames: range, x0: float, speed: float = 2.0) -> np.ndarray:
    return np.array([[f, tid, x0 + speed * f, 50.0, 20.0, 30.0, 1.0] for f in frames])


def test_match_needs_agreeing_frames() -> None:
    a = np.vstack([_track(4, range(90, 101), 0), _track(9, range(90, 101), 300)])
    b = np.vstack([_track(1, range(90, 101), 300), _track(2, range(90, 101), 0),
                   _track(3, range(99, 101), 600)])  # 3: only two frames, elsewhere
    assert match_ids(a, b) == {1: 9, 2: 4}
    assert match_ids(a[:0], b) == {}


def test_stitch_keeps_ids_across_the_cut() -> None:
    # two objects cross the cut at frame 100 (0-based), a third is born after it
    s0, s1 = Segment(0, 0, 100, 0), Segment(1, 100, None, 80)
    p0 = SegmentPart(s0, np.vstack([_track(1, range(1, 101), 0), _track(2, range(30, 101), 200)]),
                     [{"kind": "track_started", "frame": 0, "track_id": 1},
                      {"kind": "track_started", "frame": 29, "track_id": 2}])
    p1 = SegmentPart(s1, np.vstack([_track(5, range(85, 161), 0), _track(6, range(81, 131), 200),
                                    _track(7, range(120, 161), 500)]),
                     [{"kind": "track_started", "frame": 84, "track_id": 5},  # warm-up: dropped
                      {"kind": "line_cross", "frame": 110, "track_id": 6},
                      {"kind": "track_started", "frame": 119, "track_id": 7},
                      {"kind": "track_ended", "frame": 130, "track_id": 6}])
    rows, events, joins = stitch([p0, p1])
    assert sorted(np.unique(rows[:, 1]).astype(int)) == [1, 2, 3]
    frames = rows[:, 0]
    assert len(frames) == len(np.unique(rows[:, :2], axis=0))  # no frame counted twice
    assert set(rows[rows[:, 1] == 1, 0].astype(int)) == set(range(1, 161))
    assert set(rows[rows[:, 1] == 2, 0].astype(int)) == set(range(30, 131))
    assert [(e["kind"], e["track_id"]) for e in events] == [
        ("track_started", 1), ("track_started", 2), ("line_cross", 2), ("track_started", 3),
        ("track_ended", 2)]
    assert joins == [{"frame": 100, "matched": 2, "ended": 0, "dropped": 0}]


def test_unmatched_warm_up_tracks_are_dropped_and_orphans_ended() -> None:
    s0, s1 = Segment(0, 0, 100, 0), Segment(1, 100, None, 80)
    p0 = SegmentPart(s0, _track(1, range(1, 101), 0),
                     [{"kind": "track_started", "frame": 0, "timestamp": 0.0, "track_id": 1,
                       "camera": "c"}, {"kind": "x", "frame": 50, "timestamp": 2.0,
                                        "track_id": -1, "camera": "c"}])
    # segment 1 lost track 1 and has a ghost (born in its warm-up, unmatched)
    p1 = SegmentPart(s1, _track(3, range(82, 120), 400),
                     [{"kind": "track_started", "frame": 81, "track_id": 3},
                      {"kind": "track_ended", "frame": 119, "track_id": 3}])
    rows, events, joins = stitch([p0, p1])
    assert set(rows[:, 1].astype(int)) == {1} and rows[:, 0].max() == 100
    assert [(e["kind"], e["track_id"], e["frame"]) for e in events] == [
        ("track_started", 1, 0), ("x", -1, 50), ("track_ended", 1, 99)]
    assert events[-1]["data"] == {"reason": "segment_cut"} and events[-1]["timestamp"] == 3.96
    assert joins == [{"frame": 100, "matched": 0, "ended": 1, "dropped": 1}]
