"""Tests of livetrack.analytics.lines: directed crossings with persistence, counts, edge cases."""

from __future__ import annotations

import pytest

from livetrack.analytics.lines import Line, LineAnalytics
from livetrack.errors import ConfigError
from livetrack.types import TrackState

RECOVERY, LOCKING = TrackState.RECOVERY, TrackState.LOCKING
# drawn left to right at y = 120 between x = 50 and 250: its left side is above it
GATE = dict(name="gate", a=(50, 120), b=(250, 120))


def brief(events):
    return [(e.kind, e.frame, e.track_id, e.data["line"], e.data["direction"]) for e in events]


def walk(ys, at, x=150, tid=1, state=TrackState.TRACKING, cls=0):
    """Frames of one track whose box bottom centre is at ``(x, y)`` for each y (x may vary)."""
    xs = x if isinstance(x, list) else [x] * len(ys)
    return [[(tid, at(px, y), state, cls)] for px, y in zip(xs, ys, strict=True)]


def test_crossing_down_is_a_to_b_and_fires_on_the_min_frames_th_frame(script, at):
    step = LineAnalytics([Line(**GATE, min_frames=3)])
    events = script.run([step], walk([100, 105, 110, 115, 125, 130, 135, 140], at))
    assert brief(events) == [("line_cross", 6, 1, "gate", "a_to_b")]
    e = events[0]
    assert (
        e.phase == "instant" and e.data["class_id"] == 0 and e.data["box"] == [145, 115, 155, 135]
    )
    assert step.counts == {"gate": {"a_to_b": {0: 1}, "b_to_a": {}}}
    assert script.results[-1].extras["lines"]["gate"] == {
        "a_to_b": {"total": 1, "by_class": {0: 1}},
        "b_to_a": {"total": 0, "by_class": {}},
    }


def test_crossing_up_is_b_to_a_and_names_are_configurable(script, at):
    step = LineAnalytics([Line(**GATE, min_frames=2, directions=("in", "out"))])
    events = script.run([step], walk([140, 130, 110, 100], at))
    assert brief(events) == [("line_cross", 3, 1, "gate", "out")]
    assert step.total("gate") == 1 and step.total("gate", "in") == 0


def test_vertical_line_drawn_downwards_has_its_left_at_plus_x(script, at):
    # walking down the screen, the left hand points to +x: moving from +x to -x is a_to_b
    step = LineAnalytics([Line("v", (160, 0), (160, 240), min_frames=1)])
    events = script.run([step], walk([150] * 4, at, x=[200, 180, 140, 120]))
    assert brief(events) == [("line_cross", 2, 1, "v", "a_to_b")]


def test_flicker_across_the_line_counts_nothing(script, at):
    step = LineAnalytics([Line(**GATE, min_frames=3)])
    ys = [110, 112, 114] + [125, 115] * 6 + [125, 126, 115, 125, 127, 114, 113]
    assert script.run([step], walk(ys, at)) == []
    assert step.total("gate") == 0


def test_cross_and_come_back_counts_twice_or_once_per_track(script, at):
    ys = [100, 104, 108, 130, 134, 138, 110, 106, 102]
    twice = LineAnalytics([Line(**GATE, min_frames=3)])
    assert brief(script.run([twice], walk(ys, at))) == [
        ("line_cross", 5, 1, "gate", "a_to_b"),
        ("line_cross", 8, 1, "gate", "b_to_a"),
    ]
    once = LineAnalytics([Line(**GATE, min_frames=3, once_per_track=True)])
    assert brief(script.run([once], walk(ys, at))) == [("line_cross", 5, 1, "gate", "a_to_b")]
    # another track is counted again
    assert len(script.run([once], walk(ys, at, tid=2))) == 1


def test_crossing_beyond_the_line_end_counts_nothing_but_moves_the_side(script, at):
    step = LineAnalytics([Line(**GATE, min_frames=2)])
    # down at x = 300 (beyond B at x = 250): nothing; back up through the segment: counted
    xs = [300] * 4 + [150] * 4
    ys = [100, 110, 130, 140, 140, 130, 110, 100]
    assert brief(script.run([step], walk(ys, at, x=xs))) == [("line_cross", 7, 1, "gate", "b_to_a")]


def test_path_cut_at_the_end_point_counts_but_not_just_past_it(script, at):
    step = LineAnalytics([Line(**GATE, min_frames=1)])
    frames = [[(1, at(250, 110)), (2, at(250.5, 110))], [(1, at(250, 130)), (2, at(250.5, 130))]]
    assert brief(script.run([step], frames)) == [("line_cross", 1, 1, "gate", "a_to_b")]


def test_diagonal_path_checked_between_last_old_and_first_new_position(script, at):
    step = LineAnalytics([Line(**GATE, min_frames=1)])
    # the step from (240, 110) to (270, 130) meets y = 120 at x = 255: past B
    assert script.run([step], walk([110, 130], at, x=[240, 270])) == []
    step = LineAnalytics([Line(**GATE, min_frames=1)])
    # from (230, 110) to (260, 130): at x = 245, on the segment
    assert len(script.run([step], walk([110, 130], at, x=[230, 260]))) == 1


def test_crossing_near_the_frame_edge(script, at):
    # a line across the whole 320 x 240 frame near its bottom; objects cross at its very ends
    # and leave the frame right after min_frames frames on the far side
    step = LineAnalytics([Line("bottom", (0, 225), (320, 225), min_frames=2)])
    frames = [[(1, at(319.5, y)), (2, at(0.2, y)), (3, at(320, y))] for y in (215, 220, 230, 236)]
    events = script.run([step], frames, ended={3: [1, 2, 3]})
    assert sorted(brief(events)) == [
        ("line_cross", 3, tid, "bottom", "a_to_b") for tid in (1, 2, 3)
    ]
    assert len(step.state) == 0  # ended tracks free their slots


def test_unconfirmed_tracks_count_nothing(script, at):
    step = LineAnalytics([Line(**GATE, min_frames=2)])
    ys = [100, 105, 110, 130, 135, 140]
    assert script.run([step], walk(ys, at, state=LOCKING)) == []
    # locking above, confirmed only below: it never settled above the line
    frames = walk([100, 105, 110], at, tid=2, state=LOCKING) + walk([130, 135, 140, 145], at, tid=2)
    assert script.run([step], frames) == []


def test_crossing_while_coasting_counts_when_seen_again(script, at):
    step = LineAnalytics([Line(**GATE, min_frames=2)])
    frames = (
        walk([100, 105, 110], at)
        + walk([118, 126, 134], at, state=RECOVERY)
        + [[]]
        + walk([150, 155], at)
    )
    assert brief(script.run([step], frames)) == [("line_cross", 8, 1, "gate", "a_to_b")]


def test_all_corners_needs_the_whole_box_across_and_straddling_is_neutral(script, at):
    step = LineAnalytics([Line(**GATE, min_frames=2, anchor="all_corners")])
    # boxes 20 px tall: bottom at 125..135 straddles y = 120 (top above it)
    ys = [100, 110, 125, 130, 135, 150, 160]
    assert brief(script.run([step], walk(ys, at))) == [("line_cross", 6, 1, "gate", "a_to_b")]


def test_counts_per_class_and_direction_with_a_class_filter(script, at):
    step = LineAnalytics(
        [Line(**GATE, min_frames=1), Line("cars", (50, 120), (250, 120), min_frames=1, classes=[2])]
    )
    down, up = [100, 140], [140, 100]
    frames = [
        a + b + c
        for a, b, c in zip(
            walk(down, at, tid=1, cls=1),
            walk(down, at, tid=2, cls=2),
            walk(up, at, tid=3, cls=2),
            strict=True,
        )
    ]
    events = script.run([step], frames)
    assert len(events) == 5
    assert step.counts == {
        "gate": {"a_to_b": {1: 1, 2: 1}, "b_to_a": {2: 1}},
        "cars": {"a_to_b": {2: 1}, "b_to_a": {2: 1}},
    }
    assert script.results[-1].extras["lines"]["cars"]["a_to_b"] == {"total": 1, "by_class": {2: 1}}


def test_fraction_line_resolved_with_the_frame_size(script, at):
    step = LineAnalytics([Line("mid", (0.5, 0), (0.5, 1), units="fractions", min_frames=1)])
    events = script.run([step], walk([100, 100], at, x=[150, 170]))  # across x = 160
    assert brief(events) == [("line_cross", 1, 1, "mid", "b_to_a")]


@pytest.mark.parametrize(
    ("kwargs", "match"),
    [
        ({"a": (10, 10), "b": (10, 10)}, "'l': A and B are the same point"),
        ({"a": (0.5, 0.5), "b": (0.5, 0.5), "units": "fractions"}, "zero-length line"),
        ({"a": (0, 0), "b": (2, 1), "units": "fractions"}, "outside 0-1"),
        ({"min_frames": 0}, "min_frames=0 must be an integer >= 1"),
        ({"directions": ("in", "in")}, "two different names"),
        ({"directions": "in"}, "two different names"),
        ({"anchor": "head"}, "anchor 'head'"),
        ({"once_per_track": 1}, "once_per_track=1"),
    ],
)
def test_line_config_errors_are_one_line(kwargs, match):
    args = {"name": "l", "a": (0, 0), "b": (10, 0), **kwargs}
    with pytest.raises(ConfigError, match=match) as info:
        Line(**args)
    assert "\n" not in str(info.value)


def test_step_config_errors():
    with pytest.raises(ConfigError, match="at least one Line"):
        LineAnalytics([])
    with pytest.raises(ConfigError, match="line name 'g' is used twice"):
        LineAnalytics([Line("g", (0, 0), (1, 0)), Line("g", (0, 1), (1, 1))])
