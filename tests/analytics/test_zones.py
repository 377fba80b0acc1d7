"""Tests of livetrack.analytics.zones: enter / exit with inertia and delay, dwell, loitering."""

from __future__ import annotations

import numpy as np
import pytest

from livetrack.analytics.zones import Zone, ZoneAnalytics
from livetrack.errors import ConfigError
from livetrack.types import TrackState

SQUARE = [[100, 100], [200, 100], [200, 200], [100, 200]]
RECOVERY, LOCKING = TrackState.RECOVERY, TrackState.LOCKING
IN, OUT = (150, 150), (250, 150)  # bottom-centre positions inside / outside SQUARE


def brief(events):
    return [(e.kind, e.phase, e.frame, e.track_id, e.data.get("zone")) for e in events]


def path(points, at, tid=1, **kw):
    """Frames of one track whose bottom centre follows ``points`` (None: not reported)."""
    return [[] if p is None else [(tid, at(*p), *kw.get("extra", ()))] for p in points]


def test_enter_after_inertia_exit_after_delay_and_dwell_from_timestamps(script, at):
    step = ZoneAnalytics([Zone("pad", SQUARE, inertia=3, exit_delay=4)])
    frames = path([(50, 150)] * 5 + [IN] * 10 + [OUT] * 10, at)
    events = script.run([step], frames)
    assert brief(events) == [
        ("zone_enter", "start", 7, 1, "pad"),
        ("zone_exit", "end", 18, 1, "pad"),
    ]
    enter, leave = events
    # dwell: first frame outside (15) minus first frame inside (5), at 25 fps
    assert leave.data["dwell_s"] == pytest.approx(10 / 25) and leave.data["reason"] == "left"
    assert enter.data["box"] == [145.0, 130.0, 155.0, 150.0] and enter.data["class_id"] == 0
    assert enter.data["score"] == pytest.approx(0.9)
    assert enter.data["before"] == {"inside": [], "entered": []}
    assert enter.data["after"] == {"inside": ["pad"], "entered": ["pad"]}
    assert leave.data["after"] == {"inside": [], "entered": ["pad"]}
    assert enter.timestamp == 7 / 25


def test_dwell_uses_irregular_timestamps_of_a_live_source(script, at):
    step = ZoneAnalytics([Zone("pad", SQUARE, inertia=1, exit_delay=1)])
    times = [100.0, 100.5, 100.52, 103.0, 107.25, 107.3]
    frames = path([OUT, IN, IN, IN, OUT, OUT], at)
    events = script.run([step], frames, times=times)
    assert brief(events) == [
        ("zone_enter", "start", 1, 1, "pad"),
        ("zone_exit", "end", 4, 1, "pad"),
    ]
    assert events[1].data["dwell_s"] == pytest.approx(107.25 - 100.5)


def test_no_flicker_short_visits_and_short_absences_change_nothing(script, at):
    step = ZoneAnalytics([Zone("pad", SQUARE, inertia=3, exit_delay=3)])
    # in 1, out, in 2, out: never 3 in a row; then in for good, with 2-frame absences
    pts = [OUT, IN, OUT, IN, IN, OUT] + [IN] * 3 + [OUT, OUT, IN, OUT, OUT, IN, IN]
    events = script.run([step], path(pts, at), finish=False)
    assert brief(events) == [("zone_enter", "start", 8, 1, "pad")]


def test_loitering_per_class_while_standing_still(script, at):
    zone = Zone("bench", SQUARE, inertia=1, exit_delay=1, loiter_s={1: 2.0, 2: 3.0})
    step = ZoneAnalytics([zone])
    frames = []
    for i in range(110):  # three objects standing still; the class-1 one leaves at frame 100
        x = 150 if i < 100 else 250
        frames.append(
            [
                (1, at(x, 150), "tracking", 1),
                (2, at(160, 150), "tracking", 2),
                (3, at(170, 150), "tracking", 3),
            ]
        )
    events = script.run([step], frames)
    assert brief(events) == [
        ("zone_enter", "start", 0, 1, "bench"),
        ("zone_enter", "start", 0, 2, "bench"),
        ("zone_enter", "start", 0, 3, "bench"),
        ("loitering", "start", 50, 1, "bench"),  # 2.0 s for class 1
        ("loitering", "start", 75, 2, "bench"),  # 3.0 s for class 2; class 3 never loiters
        ("loitering", "end", 100, 1, "bench"),
        ("zone_exit", "end", 100, 1, "bench"),
        ("loitering", "end", 109, 2, "bench"),  # the end of the stream closes the rest
        ("zone_exit", "end", 109, 2, "bench"),
        ("zone_exit", "end", 109, 3, "bench"),
    ]
    assert events[3].data["dwell_s"] == pytest.approx(2.0)
    assert events[6].data["dwell_s"] == pytest.approx(4.0)
    assert [e.data["reason"] for e in events[5:]] == ["left", "left"] + ["end_of_stream"] * 3
    assert events[9].data["dwell_s"] == pytest.approx(109 / 25)
    assert script.results[80].extras["zones"]["bench"]["loitering"] == [1, 2]


def test_one_loitering_threshold_for_every_class(script, at):
    step = ZoneAnalytics([Zone("bench", SQUARE, inertia=2, loiter_s=1.0)])
    frames = [[(1, at(*IN), "tracking", 7)] for _ in range(40)]
    events = script.run([step], frames, finish=False)
    # enter time = frame 0 (first frame inside), loitering 1 s later
    assert brief(events) == [
        ("zone_enter", "start", 1, 1, "bench"),
        ("loitering", "start", 25, 1, "bench"),
    ]


def test_occluded_or_coasting_track_does_not_exit(script, at):
    step = ZoneAnalytics([Zone("pad", SQUARE, inertia=1, exit_delay=2)])
    frames = (
        path([IN] * 10, at)
        + [[]] * 10  # not reported for 10 frames
        + [[(1, at(*IN), RECOVERY)]] * 5  # coasting on a predicted box inside
        + path([IN] * 5, at)
        + [[(1, at(*OUT), RECOVERY)]] * 2
    )  # the predicted box leaves: judged on it
    events = script.run([step], frames, finish=False)
    assert brief(events) == [
        ("zone_enter", "start", 0, 1, "pad"),
        ("zone_exit", "end", 31, 1, "pad"),
    ]
    assert events[1].data["dwell_s"] == pytest.approx(30 / 25)


def test_absences_neither_count_nor_break_a_run(script, at):
    step = ZoneAnalytics([Zone("pad", SQUARE, inertia=3, exit_delay=1)])
    events = script.run([step], path([IN, None, None, IN, None, IN], at), finish=False)
    assert brief(events) == [("zone_enter", "start", 5, 1, "pad")]


def test_track_end_closes_open_zones_with_the_last_time_seen_inside(script, at):
    step = ZoneAnalytics(
        [
            Zone("pad", SQUARE, inertia=1, loiter_s=0.2),
            Zone("big", [[0, 0], [320, 0], [320, 240], [0, 240]], inertia=1),
        ]
    )
    frames = path([IN] * 10, at) + [[]] * 5
    events = script.run([step], frames, ended={14: [1]})
    assert brief(events) == [
        ("zone_enter", "start", 0, 1, "pad"),
        ("zone_enter", "start", 0, 1, "big"),
        ("loitering", "start", 5, 1, "pad"),
        ("loitering", "end", 14, 1, "pad"),
        ("zone_exit", "end", 14, 1, "pad"),
        ("zone_exit", "end", 14, 1, "big"),
    ]
    assert all(e.data["reason"] == "track_ended" for e in events[3:])
    assert events[4].data["dwell_s"] == pytest.approx(9 / 25)  # last seen inside at frame 9
    assert events[4].data["before"] == {"inside": ["pad", "big"], "entered": ["pad", "big"]}
    assert events[5].data["after"] == {"inside": [], "entered": ["pad", "big"]}
    assert step.state.find(1) is None and step.members == {"pad": {}, "big": {}}
    assert script.results[-1].extras["zones"]["pad"] == {
        "ids": [],
        "count": 0,
        "by_class": {},
        "loitering": [],
    }


def test_two_overlapping_zones_are_independent(script, at):
    a = Zone("a", SQUARE, inertia=1, exit_delay=1)
    b = Zone("b", [[150, 100], [250, 100], [250, 200], [150, 200]], inertia=2, exit_delay=2)
    step = ZoneAnalytics([a, b])
    xs = [120, 140, 160, 180, 210, 230, 260, 280]  # a only, both, b only, neither
    events = script.run([step], path([(x, 150) for x in xs], at))
    assert brief(events) == [
        ("zone_enter", "start", 0, 1, "a"),
        ("zone_enter", "start", 3, 1, "b"),  # inside b from frame 2, inertia 2
        ("zone_exit", "end", 4, 1, "a"),
        ("zone_exit", "end", 7, 1, "b"),  # outside b from frame 6, delay 2
    ]
    assert events[1].data["before"] == {"inside": ["a"], "entered": ["a"]}
    assert events[1].data["after"] == {"inside": ["a", "b"], "entered": ["a", "b"]}
    assert events[2].data["after"] == {"inside": ["b"], "entered": ["a", "b"]}
    assert events[3].data["dwell_s"] == pytest.approx(4 / 25)
    zones = script.results[3].extras["zones"]
    assert zones["a"]["ids"] == [1] and zones["b"] == {
        "ids": [1],
        "count": 1,
        "by_class": {0: 1},
        "loitering": [],
    }


def test_one_frame_enters_and_leaves_several_zones_in_zone_order(script, at):
    a = Zone("a", SQUARE, inertia=1, exit_delay=1)
    b = Zone("b", [[100, 100], [210, 100], [210, 210], [100, 210]], inertia=1, exit_delay=1)
    events = script.run([ZoneAnalytics([a, b])], path([OUT, IN, OUT], at), finish=False)
    assert brief(events) == [
        ("zone_enter", "start", 1, 1, "a"),
        ("zone_enter", "start", 1, 1, "b"),
        ("zone_exit", "end", 2, 1, "a"),
        ("zone_exit", "end", 2, 1, "b"),
    ]
    assert events[1].data["before"]["inside"] == ["a"]
    assert events[3].data["before"]["inside"] == ["b"] and events[3].data["after"]["inside"] == []


def test_filters_gate_entry_only(script, at):
    zone = Zone(
        "cars",
        SQUARE,
        inertia=1,
        exit_delay=1,
        classes=[2],
        min_area=150,
        max_area=1000,
        min_score=0.5,
    )
    frames = []
    for i in range(12):
        score = 0.9 if i < 6 else 0.1  # decays after entering: stays inside
        w = 10 if i < 3 else 20  # 10 x 20 = 200 px^2 ok; 20 x 20 = 400 ok; both within limits
        frames.append(
            [
                (1, at(150, 150, w=w), "tracking", 2, score),
                (2, at(150, 150), "tracking", 1, 0.9),  # wrong class
                (3, at(150, 150, w=5), "tracking", 2, 0.9),  # 100 px^2: too small
                (4, at(150, 150, w=60), "tracking", 2, 0.9),  # 1200 px^2: too large
                (5, at(150, 150), "tracking", 2, 0.3 if i < 8 else 0.6),  # enters when it scores
            ]
        )
    events = script.run([ZoneAnalytics([zone])], frames, finish=False)
    assert brief(events) == [
        ("zone_enter", "start", 0, 1, "cars"),
        ("zone_enter", "start", 8, 5, "cars"),
    ]


def test_anchor_choice(script, at):
    zones = [
        Zone("bottom", SQUARE, inertia=1),
        Zone("centre", SQUARE, inertia=1, anchor="center"),
        Zone("whole", SQUARE, inertia=1, anchor="all_corners"),
    ]
    # box 145..155 x 190..210: bottom centre (150, 210) outside, centre (150, 200) on the edge
    frames = [[(1, [145, 190, 155, 210])], [(2, [145, 150, 155, 170])], [(3, [95, 150, 105, 170])]]
    events = script.run([ZoneAnalytics(zones)], frames, finish=False)
    assert brief(events) == [
        ("zone_enter", "start", 0, 1, "centre"),
        ("zone_enter", "start", 1, 2, "bottom"),
        ("zone_enter", "start", 1, 2, "centre"),
        ("zone_enter", "start", 1, 2, "whole"),
        ("zone_enter", "start", 2, 3, "bottom"),
        ("zone_enter", "start", 2, 3, "centre"),
    ]


def test_unconfirmed_tracks_are_ignored(script, at):
    step = ZoneAnalytics([Zone("pad", SQUARE, inertia=1)])
    events = script.run([step], [[(1, at(*IN), LOCKING)]] * 5, finish=False)
    assert events == [] and len(step.state) == 0


def test_fraction_polygon_resolved_with_the_frame_size(script, at):
    # the left half of a 320 x 240 frame
    step = ZoneAnalytics(
        [
            Zone(
                "left",
                [[0, 0], [0.5, 0], [0.5, 1], [0, 1]],
                units="fractions",
                inertia=1,
                exit_delay=1,
            )
        ]
    )
    events = script.run([step], path([(100, 100), (159, 100), (161, 100)], at), finish=False)
    assert brief(events) == [
        ("zone_enter", "start", 0, 1, "left"),
        ("zone_exit", "end", 2, 1, "left"),
    ]


def test_many_tracks_and_slot_reuse(script, at):
    step = ZoneAnalytics([Zone("pad", SQUARE, inertia=1, exit_delay=1)])
    frames = [[(tid, at(110 + 2 * tid, 150)) for tid in range(40)]] * 3
    ended = {2: list(range(40))}
    events = script.run([step], frames, ended=ended)
    assert sum(e.kind == "zone_enter" for e in events) == 40
    assert sum(e.kind == "zone_exit" and e.data["reason"] == "track_ended" for e in events) == 40
    assert len(step.state) == 0 and step.state.capacity >= 40
    assert script.results[1].extras["zones"]["pad"]["count"] == 40


@pytest.mark.parametrize(
    ("kwargs", "match"),
    [
        ({"polygon": [[0, 0], [10, 10], [10, 0], [0, 10]]}, "'z': polygon edges 0 and 2 cross"),
        ({"polygon": [[0, 0], [5, 5], [10, 10]]}, "'z': polygon has zero area"),
        ({"polygon": [[0, 0], [2, 0], [2, 2]], "units": "fractions"}, "outside 0-1"),
        ({"inertia": 0}, "inertia=0 must be an integer >= 1"),
        ({"exit_delay": 1.5}, "exit_delay=1.5 must be an integer"),
        ({"anchor": "feet"}, "anchor 'feet'"),
        ({"min_score": 2}, "min_score=2 must be a finite number >= 0.0 and <= 1.0"),
        ({"min_area": 10, "max_area": 5}, "max_area=5.0 is below min_area=10.0"),
        ({"loiter_s": -1}, "loiter_s=-1"),
        ({"loiter_s": {1: "long"}}, r"loiter_s\[1\]='long'"),
        ({"classes": []}, "classes is empty"),
        ({"name": ""}, "zone name '' must be a non-empty string"),
    ],
)
def test_zone_config_errors_are_one_line(kwargs, match):
    args = {"name": "z", "polygon": SQUARE, **kwargs}
    with pytest.raises(ConfigError, match=match) as info:
        Zone(**args)
    assert "\n" not in str(info.value)


def test_step_config_errors():
    with pytest.raises(ConfigError, match="at least one Zone"):
        ZoneAnalytics([])
    with pytest.raises(ConfigError, match="zone name 'a' is used twice"):
        ZoneAnalytics([Zone("a", SQUARE), Zone("a", SQUARE)])
    with pytest.raises(ConfigError, match="is not a Zone"):
        ZoneAnalytics([SQUARE])


def test_zone_is_a_plain_value():
    z = Zone("a", np.array(SQUARE), classes=np.array([1, 2]))
    assert z.polygon == ((100.0, 100.0), (200.0, 100.0), (200.0, 200.0), (100.0, 200.0))
    assert z.classes == (1, 2) and z == Zone("a", SQUARE, classes=(1, 2))
    assert z.loiter_threshold(1) == float("inf")


def test_anchors_on_zone_corners_and_edges_are_inside(script, at):
    # every vertex of the square and of a concave L, and a point on an edge: inside
    ell = [[100, 100], [150, 100], [150, 150], [200, 150], [200, 200], [100, 200]]
    step = ZoneAnalytics([Zone("sq", SQUARE, inertia=1), Zone("ell", ell, inertia=1)])
    points = [(100, 100), (200, 100), (200, 200), (100, 200), (150, 150), (175, 150)]
    frames = [[(k + 1, at(x, y)) for k, (x, y) in enumerate(points)]]
    events = script.run([step], frames, finish=False)
    inside = {(e.track_id, e.data["zone"]) for e in events}
    assert inside == {(k + 1, "sq") for k in range(6)} | {
        (1, "ell"),
        (3, "ell"),
        (4, "ell"),
        (5, "ell"),
        (6, "ell"),
    }
