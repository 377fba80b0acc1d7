"""The analytics steps in a real livetrack.Pipeline on a synthetic scene: they plug in.

Motion detector + multi-object tracker on ``synth:`` frames, every analytics step after
them, a sink that also receives the end-of-stream events.  Line counts are compared with
crossings computed from the scene's exact ground truth.
"""

from __future__ import annotations

import collections

import pytest

import livetrack
from livetrack.analytics import (
    Calibration,
    HeatmapAnalytics,
    HeatmapConfig,
    Line,
    LineAnalytics,
    SpeedAnalytics,
    SpeedConfig,
    SpeedLimit,
    StationaryAnalytics,
    StationaryConfig,
    Zone,
    ZoneAnalytics,
)
from livetrack.io.sources import open_source

SPEC = "synth:n_frames=200,n_objects=3,seed={seed},empty_frames=10"


class Collect:
    """A sink keeping every event (end-of-stream ones included) and every frame's extras."""

    def __init__(self) -> None:
        self.events: list = []
        self.extras: list = []

    def write(self, result) -> None:
        self.events.extend(result.events)
        self.extras.append(result.extras)

    def write_events(self, events) -> None:
        self.events.extend(events)

    def close(self) -> None:
        pass


def truth_crossings(seed: int) -> collections.Counter:
    """Crossings of x = 160 (the line below, drawn downwards) by the true boxes' bottom centres,
    each side held for two frames as ``min_frames=2`` requires."""
    src = open_source(SPEC.format(seed=seed))
    runs: dict[int, tuple[int, int]] = {}
    settled: dict[int, int] = {}
    out: collections.Counter = collections.Counter()
    for i in range(len(src.scene)):
        _, truth = src.scene.render(i)
        for box, tid in zip(truth.boxes.tolist(), truth.ids.tolist(), strict=True):
            side = 1 if (box[0] + box[2]) / 2 > 160 else -1  # +1: left of a downward line
            prev = runs.get(tid, (0, 0))
            runs[tid] = (side, prev[1] + 1) if prev[0] == side else (side, 1)
            if runs[tid][1] >= 2:
                if settled.get(tid) == -side:
                    out["a_to_b" if side < 0 else "b_to_a"] += 1
                settled[tid] = side
    return out


@pytest.mark.parametrize("seed", [1, 2])
def test_every_step_runs_in_a_pipeline_and_counts_match_the_truth(seed, backend):
    zones = ZoneAnalytics(
        [
            Zone(
                "left",
                [[0, 0], [0.5, 0], [0.5, 1], [0, 1]],
                units="fractions",
                inertia=2,
                exit_delay=2,
                loiter_s=1.0,
            ),
            Zone(
                "bottom",
                [[0, 0.5], [1, 0.5], [1, 1], [0, 1]],
                units="fractions",
                inertia=2,
                exit_delay=2,
            ),
        ]
    )
    lines = LineAnalytics([Line("mid", (0.5, 0), (0.5, 1), units="fractions", min_frames=2)])
    stationary = StationaryAnalytics(StationaryConfig(seconds=1.0))
    cal = Calibration(
        [[0, 0], [320, 0], [320, 240], [0, 240]], [[0, 0], [32, 0], [32, 24], [0, 24]]
    )
    speed = SpeedAnalytics(SpeedConfig(cal, limits=[SpeedLimit("bottom", 5.0)]))
    heat = HeatmapAnalytics(HeatmapConfig(grid=(8, 6), bucket_s=2.0))
    steps = [zones, lines, stationary, speed, heat]
    assert {s.backend for s in steps} == {backend}
    sink = Collect()
    with open_source(SPEC.format(seed=seed)) as src:
        stats = livetrack.Pipeline(
            src, livetrack.MotionDetector(), livetrack.MultiTracker.for_motion(), steps, [sink]
        ).run()
    assert stats.frames == 200
    assert all({"zones", "lines", "stationary", "speed"} <= set(x) for x in sink.extras)
    kinds = collections.Counter((e.kind, e.phase) for e in sink.events)
    assert kinds["zone_enter", "start"] >= 2  # objects walk through both zones
    # every visit, loitering, stationary and speeding period that starts also ends
    for kind, first, last in [
        ("zone_enter", "start", "end"),
        ("loitering", "start", "end"),
        ("stationary", "start", "end"),
        ("speeding", "start", "end"),
    ]:
        opened = collections.Counter(
            (e.track_id, e.data.get("zone"))
            for e in sink.events
            if e.kind == kind and e.phase == first
        )
        end_kind = "zone_exit" if kind == "zone_enter" else kind
        closed = collections.Counter(
            (e.track_id, e.data.get("zone"))
            for e in sink.events
            if e.kind == end_kind and e.phase == last
        )
        assert opened == closed, kind
    # crossings against the truth: equal on seeds 1-4 when measured (tracker fragments could
    # add or lose one; the margin allows one per direction)
    truth = truth_crossings(seed)
    for direction in ("a_to_b", "b_to_a"):
        assert abs(lines.total("mid", direction) - truth[direction]) <= 1, direction
    assert lines.total("mid") >= 2
    assert heat.heat.sum() > 0 and heat.counts.total("line_cross") == lines.total("mid")
    assert heat.counts.total("zone_enter") == kinds["zone_enter", "start"]
