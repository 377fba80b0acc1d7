"""Speed/accuracy table of Kestrel settings on CDnet 2014 highway, OpenCV MOG2 in the same run.

Usage::

    python benchmarks/kestrel_sweep.py [--seq DIR] [--runs 5] [--timing-frames 600]

Accuracy (F-measure, precision, recall) comes from one pass of
``livetrack.eval.cdnet.evaluate_sequence`` per setting over the whole sequence
(the model is deterministic for a given seed).  Speed is measured separately
on one core (``cv2.setNumThreads(1)``): the first ``--timing-frames`` frames
are decoded once into memory, then every setting (and MOG2) applies a fresh
model to them, round-robin, ``--runs`` times; the table gives the median fps of
``apply()`` and its ratio to MOG2's median from the same runs, so load on the
machine affects every row alike.
"""

from __future__ import annotations

import argparse
import statistics
import sys
import time
from pathlib import Path

import cv2
import numpy as np

from livetrack.eval.cdnet import evaluate_sequence
from livetrack.io.cdnet import read_cdnet_sequence
from livetrack.motion.registry import DEFAULT_MODEL, build_model
from livetrack.paths import shared_data_dir

#: (label, registry name, parameters): the presets first, then one change at a time
SETTINGS: list[tuple[str, str, dict]] = [
    ("kestrel (default preset)", "kestrel", {}),
    ("kestrel_best", "kestrel_best", {}),
    ("kestrel feedback=False", "kestrel", {"feedback": False}),
    ("kestrel samples=8 color_radius=10", "kestrel", {"samples": 8, "color_radius": 10}),
    ("kestrel scale=0.25 post_median=3", "kestrel", {"scale": 0.25, "post_median": 3}),
    ("kestrel texture=True", "kestrel", {"texture": True}),
    ("kestrel scale=1.0", "kestrel", {"scale": 1.0}),
    ("kestrel_best feedback=False", "kestrel_best", {"feedback": False}),
    ("kestrel_best texture=True", "kestrel_best", {"texture": True}),
    ("kestrel_best post_close=0 fill_holes=False", "kestrel_best", {"post_close": 0, "fill_holes": False}),
    ("mog2 (OpenCV, peer)", "mog2", {}),
]


def _cpu_name() -> str:
    try:
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            if line.startswith("model name"):
                return line.split(":", 1)[1].strip()
    except OSError:
        pass
    return "unknown CPU"


def _fps(name: str, params: dict, frames: list[np.ndarray]) -> float:
    model = build_model(name, **params)
    elapsed = 0.0
    for image in frames:
        t0 = time.perf_counter()
        model.apply(image)
        elapsed += time.perf_counter() - t0
    return len(frames) / elapsed


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--seq", type=Path, default=shared_data_dir() / "cdnet2014" / "baseline" / "highway")
    ap.add_argument("--runs", type=int, default=5, help="timing runs per setting (median reported)")
    ap.add_argument("--timing-frames", type=int, default=600, help="frames per timing run")
    args = ap.parse_args()
    cv2.setNumThreads(1)
    seq = read_cdnet_sequence(args.seq)  # raises DatasetError with the reason when absent

    accuracy = {}
    for label, name, params in SETTINGS:
        accuracy[label] = evaluate_sequence(seq.root, build_model(name, **params), name)
        print(f"evaluated {label}", file=sys.stderr, flush=True)

    frames = [cv2.imread(str(p), cv2.IMREAD_COLOR) for p in seq.inputs[: args.timing_frames]]
    speeds: dict[str, list[float]] = {label: [] for label, _, _ in SETTINGS}
    for run in range(args.runs):
        for label, name, params in SETTINGS:
            speeds[label].append(_fps(name, params, frames))
        print(f"timing run {run + 1}/{args.runs} done", file=sys.stderr, flush=True)
    median = {label: statistics.median(v) for label, v in speeds.items()}
    mog2 = median["mog2 (OpenCV, peer)"]

    h, w = frames[0].shape[:2]
    print(
        f"CDnet 2014 `{seq.root.parent.name}/{seq.root.name}` ({w}x{h}), F/P/R over the temporal ROI "
        f"{seq.roi_first}-{seq.roi_last}; fps of apply() on one core of {_cpu_name()}, median of "
        f"{args.runs} runs over {len(frames)} frames, OpenCV {cv2.__version__}. "
        f"Default model: `{DEFAULT_MODEL}`.\n"
    )
    print("| setting | F | precision | recall | fps | x MOG2 |")
    print("|---|---:|---:|---:|---:|---:|")
    for label, _, _ in SETTINGS:
        r = accuracy[label]
        print(
            f"| {label} | {r.f_measure:.4f} | {r.precision:.4f} | {r.recall:.4f} "
            f"| {median[label]:.0f} | {median[label] / mog2:.2f} |"
        )
    return 0


if __name__ == "__main__":
    sys.exit(main())
