"""Tests of livetrack.analytics.kernels: the numba backend gives the numpy backend's results.

A busy scripted scene (tracks moving, parked, coasting, ending, on whole-pixel and
fractional boxes) runs through every step twice, once per backend; events and per-frame
extras must agree (floats to 1e-9).  The scenario tests of each module run on both
backends as well (``tests/analytics/conftest.py``).
"""

from __future__ import annotations

import math

import numpy as np
import pytest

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
from livetrack.analytics.kernels import edge_table, numba_kernels, resolve_backend
from livetrack.errors import ConfigError
from livetrack.types import (
    STATE_CODES,
    TRACK_ENDED,
    Detections,
    Event,
    Frame,
    FrameResult,
    Tracks,
    TrackState,
)

W, H, N = 640, 480, 14


def scene(n_frames: int, seed: int):
    rng = np.random.default_rng(seed)
    centre = rng.uniform([120, 100], [W - 120, H - 100], (N, 2))
    radius = rng.uniform([40, 30], [200, 150], (N, 2))
    omega = rng.uniform(0.3, 1.2, N) * rng.choice([-1, 1], N)
    phase = rng.uniform(0, 2 * np.pi, N)
    parked = np.arange(N) >= 10
    size = rng.uniform([20, 30], [60, 90], (N, 2))
    life = rng.integers(80, 200, N)
    tracking, recovery = (STATE_CODES.index(s) for s in (TrackState.TRACKING, TrackState.RECOVERY))
    locking = STATE_CODES.index(TrackState.LOCKING)
    for i in range(n_frames):
        angle = phase + np.where(parked, 0.0, omega * i / 25)
        x = centre[:, 0] + radius[:, 0] * np.cos(angle) + rng.normal(0, 0.4, N)
        y = centre[:, 1] + radius[:, 1] * np.sin(angle) + rng.normal(0, 0.4, N)
        xyxy = np.stack([x - size[:, 0] / 2, y - size[:, 1], x + size[:, 0] / 2, y], axis=1)
        xyxy[::3] = np.round(xyxy[::3])  # whole-pixel boxes: exactly on zone edges now and then
        gen = i // life
        ids = gen * 100 + np.arange(N)
        state = np.full(N, tracking, np.int8)
        state[(np.arange(N) % 5 == 1) & ((i // 9) % 4 == 0)] = recovery
        state[(i % life) < 2] = locking
        visible = rng.uniform(size=N) > 0.05  # some tracks are not reported now and then
        ended = [
            int(t)
            for t, g in zip(ids.tolist(), ((i + 1) // life).tolist(), strict=True)
            if g != t // 100
        ]
        tracks = Tracks(
            xyxy[visible].astype(np.float32),
            id=ids[visible],
            state=state[visible],
            score=rng.uniform(0.3, 1.0, N)[visible].astype(np.float32),
            class_id=(np.arange(N) % 3)[visible],
        )
        yield tracks, ended


def steps(backend: str) -> list:
    zones = [
        Zone(
            "a",
            [[100, 100], [300, 100], [300, 300], [100, 300]],
            inertia=2,
            exit_delay=3,
            loiter_s={0: 1.0, 2: 2.0},
        ),
        Zone(
            "hex",
            [
                [320 + 90 * math.cos(a), 240 + 70 * math.sin(a)]
                for a in np.linspace(0, 2 * np.pi, 6, endpoint=False)
            ],
            anchor="center",
        ),
        Zone(
            "ell",
            [[0.5, 0.5], [0.9, 0.5], [0.9, 0.95], [0.6, 0.95], [0.6, 0.7], [0.5, 0.7]],
            units="fractions",
            inertia=1,
            exit_delay=1,
            loiter_s=0.5,
        ),
        Zone(
            "cars",
            [[0, 0], [640, 0], [640, 240], [0, 240]],
            classes=[1],
            min_area=900,
            min_score=0.5,
            anchor="all_corners",
            inertia=3,
        ),
    ]
    lines = [
        Line("v", (320, 20), (320, 460), min_frames=2),
        Line("h", (0.1, 0.5), (0.9, 0.5), units="fractions", min_frames=3, once_per_track=True),
        Line("box", (150, 50), (500, 420), anchor="all_corners", min_frames=2, classes=[0, 2]),
    ]
    cal = Calibration(
        [[0, H], [W, H], [0.8 * W, 0], [0.2 * W, 0]], [[0, 0], [20, 0], [20, 60], [0, 60]]
    )
    return [
        ZoneAnalytics(zones, backend=backend),
        LineAnalytics(lines, backend=backend),
        StationaryAnalytics(StationaryConfig(seconds=1.5, max_gap_s=0.3), backend=backend),
        SpeedAnalytics(
            SpeedConfig(
                cal,
                limits=[SpeedLimit(zones[1], 8.0), SpeedLimit("a", 6.0)],
                max_kmh=80,
                release_kmh=1.0,
            ),
            backend=backend,
        ),
        HeatmapAnalytics(HeatmapConfig(grid=(16, 12), bucket_s=3.0), backend=backend),
    ]


def run(backend: str, seed: int):
    image = np.zeros((H, W), np.uint8)
    events, extras = [], []
    pipeline_steps = steps(backend)
    assert {s.backend for s in pipeline_steps} == {backend}
    last = None
    for i, (tracks, ended) in enumerate(scene(500, seed)):
        last = Frame(image, i, i / 25)
        result = FrameResult(
            last, Detections.empty(), tracks, [Event(TRACK_ENDED, i, i / 25, t, {}) for t in ended]
        )
        for step in pipeline_steps:
            result.events.extend(step.update(result))
        events += [e for e in result.events if e.kind != TRACK_ENDED]
        extras.append({k: result.extras[k] for k in ("zones", "lines", "stationary", "speed")})
    for step in pipeline_steps:
        events += step.finish(last)
    return events, extras, pipeline_steps[-1]


def same(a, b) -> bool:
    if isinstance(a, float) and isinstance(b, float):
        return a == pytest.approx(b, rel=1e-9, abs=1e-9)
    if isinstance(a, dict) and isinstance(b, dict):
        return a.keys() == b.keys() and all(same(a[k], b[k]) for k in a)
    if isinstance(a, list | tuple) and isinstance(b, list | tuple):
        return len(a) == len(b) and all(same(x, y) for x, y in zip(a, b, strict=True))
    return a == b


@pytest.mark.parametrize("seed", [0, 1])
def test_numba_backend_matches_numpy(seed, backend):
    if backend == "numpy":
        pytest.skip("runs both backends itself (once, under the numba parameter)")
    ev_np, ex_np, heat_np = run("numpy", seed)
    ev_nb, ex_nb, heat_nb = run("numba", seed)
    kinds = {e.kind for e in ev_np}
    assert {"zone_enter", "zone_exit", "loitering", "line_cross", "stationary", "speeding"} <= kinds
    assert len(ev_np) == len(ev_nb) > 100
    for a, b in zip(ev_np, ev_nb, strict=True):
        assert (a.kind, a.phase, a.frame, a.track_id) == (b.kind, b.phase, b.frame, b.track_id)
        assert same(a.data, b.data), (a, b)
    for i, (a, b) in enumerate(zip(ex_np, ex_nb, strict=True)):
        assert same(a, b), i
    assert heat_np.heat.tolist() == heat_nb.heat.tolist()
    assert heat_np.counts.rows() == heat_nb.counts.rows()


def test_backend_choice_errors(backend):
    with pytest.raises(ConfigError, match="backend='gpu' must be 'auto', 'numpy' or 'numba'"):
        resolve_backend("gpu", "ZoneAnalytics")
    assert resolve_backend("numpy", "X") is None
    if backend == "numba":
        assert resolve_backend("auto", "X") is numba_kernels() is not None
    else:  # numba hidden: auto falls back, numba refuses
        assert resolve_backend("auto", "X") is None
        with pytest.raises(ConfigError, match="backend='numba' needs numba"):
            resolve_backend("numba", "LineAnalytics")


def test_edge_table_layout(backend):
    edges, starts = edge_table(
        [np.array([[0, 0], [4, 0], [4, 3]]), np.array([[0, 0], [1, 0], [0, 1]])]
    )
    assert edges.shape == (6, 11) and starts.tolist() == [0, 3, 6]
    assert edges[1, :4].tolist() == [4, 0, 0, 3]  # from (4, 0), edge vector (0, 3)
