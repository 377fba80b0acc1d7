"""Cost of the analytics steps per frame: 20 scripted tracks, 10 zones, 10 lines, one core.

Issue 10 asks for all analytics together to cost at most 0.2 ms per frame with 20
tracks, 10 zones and 10 lines on one core.  The scene is scripted (no detector, no
tracker): 20 tracks in a 1280x720 frame, 15 moving on smooth loops at 10-60 km/h through
zones and across lines, 5 parked; every track lives 400 frames, then ends (``track_ended``)
and a new id takes its place; one track in ten coasts (``RECOVERY``) for a few frames now
and then.  The steps are those a deployment would run: ``ZoneAnalytics`` (10 zones, one
with loitering), ``LineAnalytics`` (10 lines), ``StationaryAnalytics``, ``SpeedAnalytics``
(a calibration over the frame, two zone speed limits) and ``HeatmapAnalytics``.  Prints the
milliseconds per frame of each step and of all of them, median of several runs of
``--frames`` frames, for the numba backend (the default where numba is installed) and
the numpy one.

    python benchmarks/bench_analytics.py [--frames 2000] [--repeats 5] [--backend both]
                                         [--write-readme]
"""

from __future__ import annotations

import argparse
import statistics
import sys
import time
from pathlib import Path

import numpy as np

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
from livetrack.apps.timing import one_core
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

sys.path.insert(0, str(Path(__file__).resolve().parent))
from readme_tables import cpu_name, write_readme_section  # noqa: E402

W, H = 1280, 720
FPS = 25.0
N_TRACKS = 20
LIFE = 400  # frames per track id


def scene(n_frames: int, seed: int = 0) -> list[tuple[Tracks, list[int]]]:
    """Per frame: the tracks and the ids that end in it."""
    rng = np.random.default_rng(seed)
    centre = rng.uniform([200, 150], [W - 200, H - 150], (N_TRACKS, 2))
    radius = rng.uniform([80, 60], [350, 250], (N_TRACKS, 2))
    omega = rng.uniform(0.2, 0.8, N_TRACKS) * rng.choice([-1, 1], N_TRACKS)  # rad/s
    phase = rng.uniform(0, 2 * np.pi, N_TRACKS)
    parked = np.arange(N_TRACKS) >= 15
    size = rng.uniform([30, 50], [90, 140], (N_TRACKS, 2))
    offset = rng.integers(0, LIFE, N_TRACKS)  # ids change at different frames
    tracking = STATE_CODES.index(TrackState.TRACKING)
    recovery = STATE_CODES.index(TrackState.RECOVERY)
    out = []
    for i in range(n_frames):
        t = i / FPS
        angle = phase + np.where(parked, 0.0, omega * t)
        gx = centre[:, 0] + radius[:, 0] * np.cos(angle)
        gy = centre[:, 1] + radius[:, 1] * np.sin(angle)
        jitter = rng.normal(0, 0.5, (N_TRACKS, 2))
        x = gx + jitter[:, 0]
        y = gy + jitter[:, 1]
        xyxy = np.stack([x - size[:, 0] / 2, y - size[:, 1], x + size[:, 0] / 2, y], axis=1)
        generation = (i + offset) // LIFE
        ids = generation * N_TRACKS + np.arange(N_TRACKS) + 1
        state = np.full(N_TRACKS, tracking, np.int8)
        state[(np.arange(N_TRACKS) % 10 == 3) & ((i // 7) % 9 == 0)] = recovery
        ended = [
            int(tid)
            for tid, g in zip(ids.tolist(), ((i + 1 + offset) // LIFE).tolist(), strict=True)
            if g != (tid - 1) // N_TRACKS
        ]
        tracks = Tracks(
            xyxy.astype(np.float32),
            id=ids,
            state=state,
            score=np.full(N_TRACKS, 0.9, np.float32),
            class_id=(np.arange(N_TRACKS) % 3).astype(np.int32),
        )
        out.append((tracks, ended))
    return out


def build_steps(backend: str = "auto") -> list[tuple[str, object]]:
    """The five steps, configured as a deployment of 10 zones and 10 lines would be."""
    zones = []
    for k in range(10):
        cx, cy = 140 + (k % 5) * 250, 200 + (k // 5) * 320
        if k % 2:
            poly = [
                [cx - 110, cy - 90],
                [cx + 110, cy - 90],
                [cx + 110, cy + 90],
                [cx - 110, cy + 90],
            ]
        else:
            poly = [
                [cx + 120 * np.cos(a), cy + 100 * np.sin(a)]
                for a in np.linspace(0, 2 * np.pi, 6, endpoint=False)
            ]
        zones.append(
            Zone(
                f"z{k}",
                poly,
                inertia=3,
                exit_delay=3,
                loiter_s={0: 20.0, 1: 30.0} if k == 0 else None,
            )
        )
    lines = [
        Line(f"l{k}", (60 + 120 * k, 80), (60 + 120 * k + 40, H - 80), min_frames=3)
        for k in range(10)
    ]
    cal = Calibration(
        [[0, H], [W, H], [W * 0.8, 0], [W * 0.2, 0]],
        [[0, 0], [40, 0], [40, 80], [0, 80]],
        name="bench",
    )
    limits = [SpeedLimit(zones[3], 30.0), SpeedLimit(zones[6], 40.0)]
    return [
        ("zones", ZoneAnalytics(zones, backend=backend)),
        ("lines", LineAnalytics(lines, backend=backend)),
        ("stationary", StationaryAnalytics(StationaryConfig(seconds=5.0), backend=backend)),
        ("speed", SpeedAnalytics(SpeedConfig(cal, limits=limits), backend=backend)),
        ("heatmap", HeatmapAnalytics(HeatmapConfig(grid=(32, 18), bucket_s=60.0), backend=backend)),
    ]


def run_once(
    frames: list[tuple[Tracks, list[int]]], backend: str = "auto"
) -> tuple[dict[str, float], int]:
    """Seconds per step over the frames, and the number of events."""
    steps = build_steps(backend)
    spent = dict.fromkeys((name for name, _ in steps), 0.0)
    image = np.zeros((H, W), np.uint8)
    empty = Detections.empty()
    clock = time.perf_counter
    n_events = 0
    for i, (tracks, ended) in enumerate(frames):
        ts = i / FPS
        events = [Event(TRACK_ENDED, i, ts, tid, {}) for tid in ended]
        result = FrameResult(Frame(image, i, ts), empty, tracks, events)
        for name, step in steps:
            t0 = clock()
            out = step.update(result)
            spent[name] += clock() - t0
            events.extend(out)
        n_events += len(events) - len(ended)
    return spent, n_events


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--frames", type=int, default=2000)
    ap.add_argument("--repeats", type=int, default=5)
    ap.add_argument(
        "--backend",
        default="both",
        choices=["both", "numba", "numpy"],
        help="the steps' backend (default: both, numba first)",
    )
    ap.add_argument("--write-readme", action="store_true",
                    help="write the table between the analytics-table markers of README.md")
    args = ap.parse_args()
    frames = scene(args.frames)
    tables = {}
    for backend in ("numba", "numpy") if args.backend == "both" else (args.backend,):
        with one_core():
            run_once(frames[:100], backend)  # warm up (imports, compilation, allocations)
            runs = [run_once(frames, backend) for _ in range(max(1, args.repeats))]
        tables[backend] = summarise(runs, args.frames)
    names = list(next(iter(tables.values()))[0])
    events = next(iter(tables.values()))[2]
    text = [
        f"{N_TRACKS} scripted tracks, 10 zones, 10 lines, stationary and speed (two zone limits) "
        f"and the heatmap, {W}x{H}: ms per frame, median of {args.repeats} runs of "
        f"{args.frames} frames, one core of {cpu_name()}, numpy {np.__version__}; {events} "
        "events per run. Regenerate: `python benchmarks/bench_analytics.py --write-readme`.",
        "",
        "| step | " + " | ".join(f"{b} (ms)" for b in tables) + " |",
        "|---|" + "---:|" * len(tables),
    ]
    for n in names:
        text.append(f"| {n} | " + " | ".join(f"{t[0][n]:.3f}" for t in tables.values()) + " |")
    text.append("| **total** | " + " | ".join(f"**{t[1]:.3f}**" for t in tables.values()) + " |")
    print("\n".join(text))
    if args.write_readme:
        write_readme_section("analytics-table", "\n".join(text))
    return 0


def summarise(runs: list[tuple[dict[str, float], int]],
              n_frames: int) -> tuple[dict[str, float], float, int]:
    """Median ms per frame of each step, of all of them, and the events of a run."""
    names = list(runs[0][0])
    per_step = {n: statistics.median(1e3 * r[0][n] / n_frames for r in runs) for n in names}
    total = statistics.median(1e3 * sum(r[0].values()) / n_frames for r in runs)
    return per_step, total, runs[0][1]


if __name__ == "__main__":
    sys.exit(main())
