"""Tests of livetrack.analytics.heatmap: once-per-cell-per-bucket occupancy and the counts."""

from __future__ import annotations

import numpy as np
import pytest

from livetrack.analytics.heatmap import Counts, HeatmapAnalytics, HeatmapConfig
from livetrack.analytics.lines import Line, LineAnalytics
from livetrack.analytics.zones import Zone, ZoneAnalytics
from livetrack.errors import ConfigError
from livetrack.types import TrackState

# 320 x 240 frames on a 4 x 3 grid: cells of 80 x 80 pixels


def test_a_parked_track_counts_once_per_cell_per_bucket(script, at):
    step = HeatmapAnalytics(HeatmapConfig(grid=(4, 3), bucket_s=2.0))
    frames = [[(1, at(40, 40))] for _ in range(125)]  # 5 s: buckets 0, 1 and 2
    script.run([step], frames)
    expect = np.zeros((3, 4), int)
    expect[0, 0] = 3
    assert step.heat.tolist() == expect.tolist()
    assert step.counts.total("track") == 3
    assert step.density()[0, 0] == 1.0


def test_a_moving_track_counts_each_cell_it_visits_once(script, at):
    step = HeatmapAnalytics(HeatmapConfig(grid=(4, 3), bucket_s=60.0))
    xs = [10, 50, 90, 130, 170, 130, 90, 50, 10, 330]  # there and back, then out of the frame
    frames = [[(1, at(x, 100)), (2, at(x, 200))] for x in xs]
    script.run([step], frames)
    assert step.heat.tolist() == [[0, 0, 0, 0], [1, 1, 1, 0], [1, 1, 1, 0]]
    assert step.counts.total("track") == 2


def test_only_observed_tracks_of_the_chosen_classes(script, at):
    step = HeatmapAnalytics(HeatmapConfig(grid=(4, 3), classes=[2]))
    frames = [
        [
            (1, at(40, 40), "tracking", 2),
            (2, at(120, 40), "tracking", 1),
            (3, at(200, 40), TrackState.RECOVERY, 2),
            (4, at(280, 40), TrackState.LOCKING, 2),
        ]
    ]
    script.run([step], frames)
    assert step.heat[0].tolist() == [1, 0, 0, 0]


def test_slot_of_an_ended_track_is_reused_cleanly(script, at):
    step = HeatmapAnalytics(HeatmapConfig(grid=(4, 3)))
    frames = [[(1, at(40, 40))], [(1, at(40, 40))], [(2, at(40, 40))]]
    script.run([step], frames, ended={1: [1]})
    assert step.heat[0, 0] == 2 and step.counts.total("track") == 2


def test_counts_events_of_the_steps_before_per_name_direction_class_and_bucket(script, at):
    zones = ZoneAnalytics([Zone("pad", [[0, 0], [160, 0], [160, 240], [0, 240]], inertia=1)])
    lines = LineAnalytics([Line("mid", (160, 0), (160, 240), min_frames=1)])
    heat = HeatmapAnalytics(HeatmapConfig(bucket_s=1.0))
    # track 1 (class 3) crosses from the zone to the right at frame 3; track 2 (class 5)
    # crosses back at frame 30 (second bucket)
    frames = [
        [
            (1, at(150 if i < 3 else 170, 100), "tracking", 3),
            (2, at(170 if i < 30 else 150, 150), "tracking", 5),
        ]
        for i in range(40)
    ]
    script.run([zones, lines, heat], frames)
    c = heat.counts
    assert c.total("zone_enter", name="pad") == 2
    assert c.total("zone_enter", class_id=5, start_s=1.0) == 1
    assert c.total("line_cross", name="mid", direction="b_to_a") == 1  # moving right: +x side
    assert c.total("line_cross", direction="a_to_b", class_id=5, start_s=1.0, end_s=2.0) == 1
    assert c.total("track") == 4  # two tracks in each of two buckets
    rows = c.rows()
    assert {
        "kind": "line_cross",
        "name": "mid",
        "direction": "a_to_b",
        "class_id": 5,
        "start_s": 1.0,
        "count": 1,
    } in rows
    assert len(c) == len(rows) and dict(iter(c))


def test_counts_buckets():
    c = Counts(60.0)
    assert c.bucket(59.9) == 0 and c.bucket(60.0) == 1 and c.bucket(-0.1) == -1
    c.add("zone_enter", "a", "", 1, 10.0, n=3)
    assert c.total(start_s=0, end_s=60) == 3 and c.total(start_s=60) == 0


@pytest.mark.parametrize(
    ("kwargs", "match"),
    [
        ({"grid": (0, 3)}, r"grid=\(0, 3\) must be two integers >= 1"),
        ({"grid": 8}, "grid=8"),
        ({"bucket_s": 0}, "bucket_s=0"),
        ({"anchor": "all_corners"}, "anchor='all_corners' must be one point"),
        ({"classes": []}, "classes is empty"),
    ],
)
def test_config_errors(kwargs, match):
    with pytest.raises(ConfigError, match=match):
        HeatmapConfig(**kwargs)
