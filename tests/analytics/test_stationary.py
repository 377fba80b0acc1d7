"""Tests of livetrack.analytics.stationary: still periods, hysteresis, occlusion, counts."""

from __future__ import annotations

import pytest

from livetrack.analytics.stationary import StationaryAnalytics, StationaryConfig
from livetrack.errors import ConfigError
from livetrack.types import TrackState

RECOVERY, LOCKING = TrackState.RECOVERY, TrackState.LOCKING
BOX = (100.0, 100.0, 120.0, 140.0)  # 20 x 40: tolerance 0.1 = 2 px in x, 4 px in y


def moved(dx=0.0, dy=0.0, box=BOX):
    return [box[0] + dx, box[1] + dy, box[2] + dx, box[3] + dy]


def brief(events):
    return [(e.kind, e.phase, e.frame, e.track_id, e.data.get("reason")) for e in events]


def step_of(**kw):
    return StationaryAnalytics(StationaryConfig(**{"seconds": 2.0, **kw}))


def test_becomes_stationary_after_seconds_despite_jitter(script):
    step = step_of()
    jitter = [(0, 0), (1, -1), (0.5, 1.5), (-1, -3), (1.5, 3.5)]  # within 2 px x, 4 px y of frame 0
    frames = [[(1, moved(*jitter[i % 5]))] for i in range(60)]
    events = script.run([step], frames)
    assert brief(events) == [
        ("stationary", "start", 50, 1, None),
        ("stationary", "end", 59, 1, "end_of_stream"),
    ]
    assert events[0].data["duration_s"] == pytest.approx(2.0)
    assert events[0].data["box"] == moved(0, 0) and events[0].data["class_id"] == 0
    assert events[1].data["duration_s"] == pytest.approx(59 / 25)


def test_small_moves_and_a_brief_occlusion_neither_end_nor_restart_it(script):
    step = step_of(max_gap_s=1.0)
    frames = [[(1, moved())] for _ in range(60)]
    frames += [[(1, moved(4, 8))] for _ in range(20)]  # beyond 2 / 4 px, within release 6 / 12
    frames += [[]] * 15  # occluded 15 frames ...
    frames += [[(1, moved(30, 0), RECOVERY)] for _ in range(6)]  # ... then coasting (not judged)
    frames += [[(1, moved(-5, 10))] for _ in range(20)]  # seen again 22 frames (0.88 s) later
    events = script.run([step], frames)
    assert brief(events) == [
        ("stationary", "start", 50, 1, None),
        ("stationary", "end", 120, 1, "end_of_stream"),
    ]
    assert script.results[90].extras["stationary"] == {"stationary": 1, "moving": 0, "ids": [1]}


def test_a_real_move_ends_it_and_a_new_still_period_starts_at_the_new_place(script):
    step = step_of()
    frames = [[(1, moved())] for _ in range(60)] + [[(1, moved(10, 0))] for _ in range(60)]
    events = script.run([step], frames, finish=False)
    assert brief(events) == [
        ("stationary", "start", 50, 1, None),
        ("stationary", "end", 60, 1, "moved"),
        ("stationary", "start", 110, 1, None),
    ]
    assert events[1].data["duration_s"] == pytest.approx(59 / 25)  # frames 0 .. 59 still
    assert events[1].data["box"] == moved()  # the box it stood at


def test_slow_drift_is_never_stationary(script):
    step = step_of()
    frames = [[(1, moved(0.1 * i, 0))] for i in range(200)]  # 2.5 px/s: 5 px in 2 s
    assert script.run([step], frames) == []


def test_unseen_longer_than_max_gap_ends_it(script):
    step = step_of(max_gap_s=0.9)
    frames = [[(1, moved())] for _ in range(60)] + [[]] * 30 + [[(1, moved())] for _ in range(10)]
    events = script.run([step], frames, finish=False)
    # last seen at frame 59; 23 frames = 0.92 s later the gap exceeds 0.9 s
    assert brief(events) == [
        ("stationary", "start", 50, 1, None),
        ("stationary", "end", 82, 1, "unseen"),
    ]
    assert events[1].data["duration_s"] == pytest.approx(59 / 25)


def test_track_end_ends_it_and_frees_the_slot(script):
    step = step_of()
    frames = [[(1, moved()), (2, moved(50, 0))] for _ in range(60)] + [[(2, moved(50, 0))]] * 3
    events = script.run([step], frames, ended={61: [1]}, finish=False)
    assert brief(events) == [
        ("stationary", "start", 50, 1, None),
        ("stationary", "start", 50, 2, None),
        ("stationary", "end", 61, 1, "track_ended"),
    ]
    assert step.state.find(1) is None and step.stationary_ids == {2}


def test_counts_moving_and_stationary(script):
    step = step_of()
    frames = [
        [
            (1, moved()),
            (2, moved(2 * i, 0)),
            (3, moved(0, 50), RECOVERY),
            (4, moved(0, 90), LOCKING),
        ]
        for i in range(55)
    ]
    script.run([step], frames, finish=False)
    assert script.results[10].extras["stationary"] == {"stationary": 0, "moving": 3, "ids": []}
    assert script.results[54].extras["stationary"] == {"stationary": 1, "moving": 2, "ids": [1]}


def test_class_filter_and_min_tolerance(script):
    step = step_of(classes=[3], min_tolerance_px=5.0)
    small = (10.0, 10.0, 14.0, 14.0)  # 4 x 4: 0.4 px tolerance, raised to 5 px
    frames = [
        [(1, moved(4 * (i % 2), 0, small), "tracking", 3), (2, moved(), "tracking", 1)]
        for i in range(60)
    ]
    assert brief(script.run([step], frames, finish=False)) == [("stationary", "start", 50, 1, None)]


@pytest.mark.parametrize(
    ("kwargs", "match"),
    [
        ({"seconds": 0}, "seconds=0 must be a finite number > 0"),
        ({"tolerance": -0.1}, "tolerance=-0.1"),
        (
            {"tolerance": 0.3, "release_tolerance": 0.2},
            "release_tolerance=0.2 must be >= tolerance=0.3",
        ),
        ({"max_gap_s": float("nan")}, "max_gap_s=nan"),
        ({"min_tolerance_px": "2"}, "min_tolerance_px='2'"),
        ({"classes": []}, "classes is empty"),
    ],
)
def test_config_errors_are_one_line(kwargs, match):
    with pytest.raises(ConfigError, match=match) as info:
        StationaryConfig(**kwargs)
    assert "\n" not in str(info.value)


def test_seen_again_just_after_the_gap_ran_out_ends_and_starts_a_new_period(script):
    step = step_of(max_gap_s=0.9)
    # last seen at frame 59; the frames without it are not given to the step at all (a
    # tracker that reports nothing calls no step), so the gap is found when it is seen again
    frames = [[(1, moved())] for _ in range(60)] + [[(1, moved())] for _ in range(60)]
    times = [i / 25 for i in range(60)] + [(i + 23) / 25 for i in range(60, 120)]
    events = script.run([step], frames, times=times, finish=False)
    assert brief(events) == [
        ("stationary", "start", 50, 1, None),
        ("stationary", "end", 60, 1, "unseen"),
        ("stationary", "start", 110, 1, None),
    ]
    assert events[1].data["duration_s"] == pytest.approx(59 / 25)
