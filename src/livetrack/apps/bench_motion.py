"""``livetrack bench motion``: fps of every background model on the same frames, one core.

Frames are loaded into memory first (CDnet highway from the shared data when
present, resized to ``size`` if asked; otherwise the synthetic scene), then
each model is timed on ``apply`` alone over ``repeats`` fresh runs and the
median is reported beside OpenCV MOG2 measured in the same run.
"""

from __future__ import annotations

import argparse
import json
import statistics
import time
from collections.abc import Sequence

import cv2
import numpy as np

from livetrack.apps.progress import frame_bar
from livetrack.errors import ConfigError
from livetrack.motion.registry import MODELS, build_model
from livetrack.paths import shared_data_dir
from livetrack.textvalues import parse_size

REFERENCE = "mog2"


def load_bench_frames(size: tuple[int, int] | None, n: int) -> tuple[list[np.ndarray], str]:
    """``n`` BGR frames and a description of where they came from."""
    highway = shared_data_dir() / "cdnet2014" / "baseline" / "highway" / "input"
    if highway.is_dir():
        paths = sorted(highway.glob("in*.jpg"))[400 : 400 + n]
        frames = [cv2.imread(str(p), cv2.IMREAD_COLOR) for p in paths]
        if size is not None and (frames[0].shape[1], frames[0].shape[0]) != size:
            frames = [cv2.resize(f, size, interpolation=cv2.INTER_AREA) for f in frames]
        h, w = frames[0].shape[:2]
        return frames, f"CDnet highway frames 401-{400 + len(frames)} at {w}x{h}"
    from livetrack.synth import SceneConfig, SyntheticScene

    w, h = size or (320, 240)
    scene = SyntheticScene(SceneConfig(width=w, height=h, n_frames=n, n_objects=5, seed=1))
    return [scene.render(i)[0] for i in range(n)], f"synthetic scene at {w}x{h}"


def time_model(name: str, frames: Sequence[np.ndarray], repeats: int) -> float:
    """Median frames per second of ``apply`` over ``repeats`` fresh models."""
    runs = []
    for _ in range(repeats):
        model = build_model(name)
        t0 = time.perf_counter()
        for f in frames:
            model.apply(f)
        runs.append(len(frames) / (time.perf_counter() - t0))
    return statistics.median(runs)


def run_motion_bench(
    size: tuple[int, int] | None = None,
    methods: Sequence[str] | None = None,
    frames: int = 200,
    repeats: int = 3,
    progress: bool = True,
) -> list[dict]:
    """Benchmark ``methods`` (default: all registered) and return one row per model.

    Each row has ``method, fps, ms_per_frame, ratio_to_mog2, frames, size, data``.
    """
    for option, value in (("--frames", frames), ("--repeats", repeats)):
        if isinstance(value, bool) or not isinstance(value, int) or value < 1:
            raise ConfigError(f"{option} {value!r}: must be an integer >= 1")
    cv2.setNumThreads(1)
    names = list(methods) if methods else MODELS.names()
    for n in names:
        MODELS.entry(n)  # unknown names fail before any timing
    images, data = load_bench_frames(size, frames)
    h, w = images[0].shape[:2]
    order = [REFERENCE] + [n for n in names if n != REFERENCE]
    fps: dict[str, float] = {}
    with frame_bar(len(order), "bench motion", progress) as bar:
        for name in order:
            bar.set_description(f"bench {name}")
            fps[name] = time_model(name, images, repeats)
            bar.update(1)
    ref = fps[REFERENCE]
    return [
        {
            "method": n,
            "fps": round(fps[n], 1),
            "ms_per_frame": round(1000.0 / fps[n], 3),
            "ratio_to_mog2": round(fps[n] / ref, 3),
            "frames": len(images),
            "size": f"{w}x{h}",
            "data": data,
        }
        for n in order
        if n in names or n == REFERENCE
    ]


def format_table(rows: Sequence[dict]) -> str:
    """A plain-text table of :func:`run_motion_bench` rows."""
    lines = [
        f"{rows[0]['data']}, {rows[0]['frames']} frames, median of runs, one core",
        f"{'method':<20}{'fps':>10}{'ms/frame':>10}{'x MOG2':>9}",
    ]
    for r in rows:
        lines.append(f"{r['method']:<20}{r['fps']:>10.1f}{r['ms_per_frame']:>10.2f}{r['ratio_to_mog2']:>9.2f}")
    return "\n".join(lines)


def command(args: argparse.Namespace) -> int:
    """Run ``livetrack bench motion``; prints the table or JSON rows, returns the exit code."""
    methods = args.methods.split(",") if args.methods else None
    rows = run_motion_bench(
        size=parse_size(args.size) if args.size else None,
        methods=methods,
        frames=args.frames,
        repeats=args.repeats,
        progress=not args.quiet,
    )
    if args.json:
        for row in rows:
            print(json.dumps(row))
    else:
        print(format_table(rows))
    return 0
