"""Tests of livetrack.analytics.speed: calibration, ground speed and heading, capping, speeding."""

from __future__ import annotations

import numpy as np
import pytest

from livetrack.analytics.speed import (
    Calibration,
    SpeedAnalytics,
    SpeedConfig,
    SpeedLimit,
    homography,
    speed_of,
)
from livetrack.analytics.zones import Zone, ZoneAnalytics
from livetrack.errors import ConfigError

# A camera looking along the world +Y axis: u = 160 + 2.4 (X - 50) / (1 + Y / 100),
# v = 60 + 180 / (1 + Y / 100).  The 100 m x 100 m world square maps to the trapezoid
# (40, 240), (280, 240), (220, 120), (100, 120).
G = np.array([[2.4, 1.6, 40.0], [0.0, 0.6, 240.0], [0.0, 0.01, 1.0]])
WORLD = np.array([[0, 0], [100, 0], [100, 100], [0, 100]], float)


def to_image(p):
    q = np.c_[np.atleast_2d(p), np.ones(len(np.atleast_2d(p)))] @ G.T
    return q[:, :2] / q[:, 2:]


IMAGE = to_image(WORLD)
CAL = Calibration(IMAGE, WORLD)


def ground_box(g, w=10.0, h=20.0):
    return [g[0] - w / 2, g[1] - h, g[0] + w / 2, g[1]]


def drive(start, kmh, heading_deg, frames, fps=25.0):
    """World positions of an object driving at ``kmh`` towards ``heading_deg`` from ``start``."""
    d = np.array([np.cos(np.radians(heading_deg)), np.sin(np.radians(heading_deg))]) * kmh / 3.6
    return np.asarray(start, float) + d * (np.arange(frames)[:, None] / fps)


def frames_of(world, tid=1, rounded=False):
    out = []
    for g in to_image(world):
        box = np.round(ground_box(g)) if rounded else ground_box(g)
        out.append([(tid, list(box))])
    return out


def test_homography_recovers_the_camera():
    h = homography(IMAGE, WORLD)
    inv = np.linalg.inv(G)
    assert np.allclose(h, inv / inv[2, 2], rtol=1e-9, atol=1e-12)
    assert np.allclose(CAL.to_world(IMAGE), WORLD, atol=1e-9)
    assert CAL.covers(np.array([[160, 200], [40, 240], [30, 240], [160, 100]])).tolist() == [
        True,
        True,
        False,
        False,
    ]


@pytest.mark.parametrize("kmh", [5, 30, 80, 150])
@pytest.mark.parametrize("heading", [0, 45, 90, 200, 315])
def test_speed_and_heading_of_scripted_ground_motion(script, kmh, heading):
    step = SpeedAnalytics(SpeedConfig(CAL, max_kmh=200))
    world = drive((50, 50), kmh, heading, 30)
    world -= (world[-1] - world[0]) / 2  # centred on (50, 50)
    script.run([step], frames_of(world))
    speed = speed_of(script.results[-1].extras["speed"], 1)
    assert speed["speed_kmh"] == pytest.approx(kmh, rel=0.05)
    assert speed["mean_kmh"] == pytest.approx(kmh, rel=0.05)
    assert speed["max_kmh"] == pytest.approx(kmh, rel=0.05)
    assert (speed["heading_deg"] - heading + 180) % 360 - 180 == pytest.approx(0, abs=0.5)


@pytest.mark.parametrize("kmh", [30, 50, 80])
@pytest.mark.parametrize("heading", [0, 45, 90, 135, 200, 270, 315])
@pytest.mark.parametrize("centre", [(50, 20), (50, 50)])
def test_speed_within_5_percent_on_whole_pixel_boxes(script, kmh, heading, centre):
    # boxes rounded to whole pixels, as a blob detector gives them: the largest error
    # measured over this grid is 2.2 % (80 km/h at heading 270 near the camera); 5 % is the
    # issue's bound.  Below ~30 km/h far from the camera (1 px = 1.25 m) rounding alone
    # gives up to 12 %, which no 1 s filter removes.
    step = SpeedAnalytics(SpeedConfig(CAL))
    world = drive(centre, kmh, heading, 30)
    world -= (world[-1] - world[0]) / 2
    script.run([step], frames_of(world, rounded=True))
    assert speed_of(script.results[-1].extras["speed"], 1)["speed_kmh"] == pytest.approx(
        kmh, rel=0.05
    )


def test_speed_waits_for_the_window_and_is_none_outside_the_calibrated_area(script):
    step = SpeedAnalytics(SpeedConfig(CAL, min_span_s=0.3))
    world = drive((50, 30), 36, 0, 20)  # 10 m/s along +X
    frames = frames_of(world)
    frames += [[(1, ground_box((30.0, 230.0)))]]  # left of the trapezoid: uncalibrated
    frames += [[(2, ground_box((160.0, 100.0)))]]  # above the far edge (beyond 100 m)
    script.run([step], frames)
    speeds = [r.extras["speed"] for r in script.results]
    assert [speed_of(s, 1)["speed_kmh"] is None for s in speeds[:9]] == [True] * 8 + [False]
    assert speed_of(speeds[19], 1)["speed_kmh"] == pytest.approx(36)  # from frame 8: 8 / 25 s
    assert speed_of(speeds[20], 1)["speed_kmh"] is None
    assert speed_of(speeds[20], 1)["max_kmh"] == pytest.approx(36)
    assert speed_of(speeds[21], 2) == {
        "speed_kmh": None,
        "mean_kmh": None,
        "max_kmh": None,
        "heading_deg": None,
    }
    assert speeds[21] == {
        "ids": [2],
        "speed_kmh": [None],
        "mean_kmh": [None],
        "max_kmh": [None],
        "heading_deg": [None],
    }


def test_speed_is_capped(script):
    step = SpeedAnalytics(SpeedConfig(CAL, max_kmh=120))
    world = drive((50, 5), 250, 90, 30)  # 80 m in 1.16 s
    script.run([step], frames_of(world))
    speed = speed_of(script.results[-1].extras["speed"], 1)
    assert speed["speed_kmh"] == 120 and speed["max_kmh"] == 120 and speed["mean_kmh"] == 120


def test_still_object_has_no_heading(script):
    step = SpeedAnalytics(SpeedConfig(CAL))
    script.run([step], frames_of(np.tile([[50.0, 50.0]], (30, 1))))
    speed = speed_of(script.results[-1].extras["speed"], 1)
    assert speed["speed_kmh"] == pytest.approx(0, abs=1e-6) and speed["heading_deg"] is None


LEFT_HALF = Zone("left", [[0, 0], [160, 0], [160, 240], [0, 240]])


def test_speeding_starts_over_the_limit_and_ends_when_it_slows(script):
    limit = SpeedLimit(LEFT_HALF, 50)
    step = SpeedAnalytics(SpeedConfig(CAL, limits=[limit], release_kmh=2))
    fast = drive((10, 30), 70, 90, 40)  # along +Y, staying in the left half of the image
    slow = drive(fast[-1] + (0, 30 / 3.6 / 25), 30, 90, 50)
    events = script.run([step], frames_of(np.concatenate([fast, slow])))
    speeds = [speed_of(r.extras["speed"], 1)["speed_kmh"] for r in script.results]
    first = next(i for i, s in enumerate(speeds) if s is not None)
    assert first == 8  # the window spans 0.3 s
    assert [(e.kind, e.phase) for e in events] == [("speeding", "start"), ("speeding", "end")]
    start, end = events
    assert start.frame == first and start.data["speed_kmh"] == pytest.approx(70)
    assert start.data["zone"] == "left" and start.data["limit_kmh"] == 50
    assert start.data["heading_deg"] == pytest.approx(90)
    below = next(i for i in range(40, 90) if speeds[i] < 48)
    assert end.frame == below and end.data["reason"] == "slowed"
    assert speeds[below - 1] >= 48 and end.data["speed_kmh"] == pytest.approx(
        speeds[below], abs=1e-3
    )
    assert end.data["max_kmh"] == pytest.approx(70)
    assert end.data["duration_s"] == pytest.approx((below - first) / 25)


def test_speeding_ends_when_leaving_the_zone_or_the_track(script):
    step = SpeedAnalytics(SpeedConfig(CAL, limits=[SpeedLimit(LEFT_HALF, 50)]))
    world = drive((20, 30), 90, 0, 40)  # along +X: crosses u = 160 in the image
    u = to_image(world)[:, 0]
    out = int(np.argmax(u > 160))
    frames = frames_of(world) + frames_of(drive((10, 30), 90, 90, 20), tid=2)
    ended = {len(frames) - 1: [2]}
    frames[-1] = []
    events = script.run([step], frames, ended=ended)
    assert [(e.track_id, e.phase, e.frame, e.data.get("reason")) for e in events] == [
        (1, "start", 8, None),
        (1, "end", out, "left_zone"),
        (2, "start", 48, None),
        (2, "end", 59, "track_ended"),
    ]


def test_speed_limit_by_zone_name_reads_the_zone_step(script):
    zones = ZoneAnalytics([Zone("lot", [[0, 0], [160, 0], [160, 240], [0, 240]], inertia=1)])
    step = SpeedAnalytics(SpeedConfig(CAL, limits=[SpeedLimit("lot", 30)]))
    events = script.run([zones, step], frames_of(drive((10, 30), 40, 90, 20)))
    assert [(e.kind, e.phase, e.frame) for e in events if e.kind == "speeding"] == [
        ("speeding", "start", 8),
        ("speeding", "end", 19),
    ]
    assert events[-1].data["reason"] == "end_of_stream"
    lonely = SpeedAnalytics(SpeedConfig(CAL, limits=[SpeedLimit("lot", 30)]))
    with pytest.raises(ConfigError, match="speed limit zone 'lot' is not in result.extras"):
        script.run([lonely], frames_of(drive((10, 30), 40, 90, 2)))


@pytest.mark.parametrize(
    ("image", "world", "match"),
    [
        ([[0, 0], [10, 10], [20, 20], [0, 30]], WORLD, "image points 0, 1 and 2 are collinear"),
        (IMAGE, [[0, 0], [1, 0], [2, 0], [0, 1]], "world points 0, 1 and 2 are collinear"),
        ([[0, 0], [10, 0], [10, 0], [0, 10]], WORLD, "image points 1 and 2 are the same"),
        ([[0, 0], [10, 0], [10, np.nan], [0, 10]], WORLD, "image points have a non-finite value"),
        (IMAGE, [[0, 0], [1, 0], [1, np.inf], [0, 1]], "world points have a non-finite value"),
        ([[0, 0], [10, 0], [10, 10]], WORLD, "image points must be four"),
        ([[0, 0], [10, 10], [10, 0], [0, 10]], WORLD, "image points make a self-intersecting"),
        (IMAGE, WORLD[[0, 1, 3, 2]], "world points make a self-intersecting"),
        ([[0, 0], [10, 0], [10, 10], [7, 3]], WORLD, "folds the area through the horizon"),
    ],
)
def test_calibration_errors_are_one_line(image, world, match):
    with pytest.raises(ConfigError, match=match) as info:
        Calibration(image, world, name="north")
    assert "\n" not in str(info.value) and "'north'" in str(info.value)


@pytest.mark.parametrize(
    ("kwargs", "match"),
    [
        ({"window_s": 0}, "window_s=0"),
        ({"min_span_s": 2.0}, "min_span_s=2.0 is longer than window_s"),
        ({"max_kmh": -5}, "max_kmh=-5"),
        ({"max_samples": 1}, "max_samples=1"),
        ({"limits": [SpeedLimit("a", 30), SpeedLimit("a", 40)]}, "a zone has two limits"),
        ({"limits": [("a", 30)]}, "is not a SpeedLimit"),
        ({"calibration": "cam"}, "calibration='cam' must be a Calibration"),
    ],
)
def test_speed_config_errors(kwargs, match):
    with pytest.raises(ConfigError, match=match):
        SpeedConfig(**{"calibration": CAL, **kwargs})
    with pytest.raises(ConfigError, match="limit_kmh=0"):
        SpeedLimit("a", 0)


def test_long_runs_and_wall_clock_timestamps_keep_the_speed_exact(script):
    # 2 fps for 30 minutes from a wall-clock origin: the sums' time origin moves every 600 s
    step = SpeedAnalytics(SpeedConfig(CAL, window_s=3.0, min_span_s=1.0, max_samples=8))
    n = 3600
    t0 = 1.7e9
    times = [t0 + i / 2 for i in range(n)]
    x = 30 + 20 * np.sin(np.arange(n) / 2 / 60)  # back and forth along X, 1 minute period
    world = np.stack([x, np.full(n, 40.0)], axis=1)
    script.run([step], frames_of(world), times=times)
    speed = speed_of(script.results[-1].extras["speed"], 1)["speed_kmh"]
    # the least-squares slope of the samples of the last 3 s (7 at 2 fps, ends included)
    t = np.arange(n - 7, n) / 2
    expect = 3.6 * abs(np.polyfit(t, 30 + 20 * np.sin(t / 60), 1)[0])
    # float32 boxes round the positions to ~1e-5 px: measured 5e-6 relative on this slow speed
    assert speed == pytest.approx(expect, rel=1e-4)
    assert step._origin > t0 + 1200  # the origin moved (twice), the sums moved with it
