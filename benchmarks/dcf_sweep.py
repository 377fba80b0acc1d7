"""Accuracy / speed table of DCF settings, median flow and the particle filter, CSRT in the same run.

Usage::

    python benchmarks/dcf_sweep.py [--repeats 3] [--max-frames N] [--quick]

Every setting runs the one-pass OTB protocol (:func:`livetrack.eval.sot.evaluate_sot`;
Wu, Lim & Yang, CVPR 2013) on OTB Crossing, Football1, Human3_first199 and VOT2015
ball1 from the shared data, on one core (``cv2.setNumThreads(1)``), with OpenCV's
CSRT (``cv2.TrackerCSRT``, Lukežič et al., CVPR 2017; initialised with integer
``x, y, w, h``) as the reference.  The settings are run round-robin ``--repeats``
times: accuracy is the same on every pass (the trackers are deterministic; the
particle filter is seeded), fps is the median over the passes of all updates over
their time (``update()`` alone, image decoding not timed), so a load change on the
machine hits every row alike.  The table gives the per-sequence success AUC, the
mean, the fps, and the fps ratio to CSRT's median fps from the same passes.
"""

from __future__ import annotations

import argparse
import statistics
import sys
from pathlib import Path
from typing import Any

import cv2
import numpy as np

from livetrack.eval.sot import evaluate_sot, mean_row
from livetrack.io.sot import read_sot_sequence
from livetrack.paths import shared_data_dir
from livetrack.track.single.registry import SINGLE_TRACKERS

SEQUENCES = ("otb/Crossing", "otb/Football1", "otb/Human3_first199", "vot2015/ball1")

#: (label, registry name, parameters): the default first, then one change at a time
SETTINGS: list[tuple[str, str, dict[str, Any]]] = [
    ("dcf (default)", "dcf", {}),
    ("dcf color_merge=0 (KCF + DSST, no histograms)", "dcf", {"color_merge": 0.0}),
    ("dcf n_scales=0 (no scale filter)", "dcf", {"n_scales": 0}),
    ("dcf learning_rate=0.01", "dcf", {"learning_rate": 0.01}),
    ("dcf learning_rate=0.02 hist_lr=0.04 (KCF/Staple rates)", "dcf",
     {"learning_rate": 0.02, "hist_learning_rate": 0.04}),
    ("dcf template_size=64", "dcf", {"template_size": 64}),
    ("dcf template_size=128", "dcf", {"template_size": 128}),
    ("dcf color=lab+cn", "dcf", {"color": "lab+cn"}),
    ("dcf padding=1.5 (KCF)", "dcf", {"padding": 1.5}),
    ("klt (median flow)", "klt", {}),
    ("klt use_ncc=False", "klt", {"use_ncc": False}),
    ("particle", "particle", {}),
    ("particle motion=random_walk", "particle", {"motion": "random_walk"}),
    ("csrt (OpenCV, reference)", "csrt", {}),
]
QUICK = {"dcf (default)", "klt (median flow)", "particle", "csrt (OpenCV, reference)"}


def _cpu_name() -> str:
    try:
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            if line.startswith("model name"):
                return line.split(":", 1)[1].strip()
    except OSError:
        pass
    return "unknown CPU"


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeats", type=int, default=3, help="round-robin passes for the fps median")
    ap.add_argument("--max-frames", type=int, default=None, help="only the first N frames")
    ap.add_argument("--quick", action="store_true", help="only dcf, klt, particle and csrt")
    args = ap.parse_args(argv)
    root = shared_data_dir() / "sot"
    seqs = [read_sot_sequence(root / s) for s in SEQUENCES if (root / s).is_dir()]
    if len(seqs) < len(SEQUENCES):
        print(f"missing sequences under {root}; found {[s.name for s in seqs]}", file=sys.stderr)
        if not seqs:
            return 2
    settings = [s for s in SETTINGS if not args.quick or s[0] in QUICK]
    cv2.setNumThreads(1)
    auc: dict[str, dict[str, float]] = {}
    fps: dict[str, list[float]] = {label: [] for label, _, _ in settings}
    seq_fps: dict[str, dict[str, list[float]]] = {label: {} for label, _, _ in settings}
    for rep in range(args.repeats):
        for label, name, params in settings:
            results = [evaluate_sot(s, SINGLE_TRACKERS.build(name, **params), name=label,
                                    max_frames=args.max_frames) for s in seqs]
            m = mean_row(results)
            fps[label].append(m.fps)
            for r in results:
                seq_fps[label].setdefault(r.sequence, []).append(r.fps)
            if rep == 0:
                auc[label] = {r.sequence: r.auc for r in results}
                auc[label]["mean"] = m.auc
            print(f"pass {rep + 1}/{args.repeats} {label}: mean AUC {m.auc:.3f}, {m.fps:.1f} fps",
                  file=sys.stderr, flush=True)
    ref = "csrt (OpenCV, reference)"
    ref_fps = statistics.median(fps[ref]) if ref in fps else float("nan")
    ref_seq = {k: statistics.median(v) for k, v in seq_fps.get(ref, {}).items()}
    names = [s.name for s in seqs]
    print(f"One-pass success AUC and update fps, one core of {_cpu_name()}, OpenCV {cv2.__version__}, "
          f"median fps of {args.repeats} round-robin passes"
          + (f", first {args.max_frames} frames" if args.max_frames else "") + ".")
    print()
    print("| setting | " + " | ".join(names) + " | mean AUC | fps | fps / CSRT | "
          + " | ".join(f"fps/CSRT {n}" for n in names) + " |")
    print("|---|" + "---:|" * (2 * len(names) + 3))
    for label, _, _ in settings:
        f = statistics.median(fps[label])
        per = [statistics.median(seq_fps[label][n]) / ref_seq[n] if n in ref_seq else np.nan
               for n in names]
        print(f"| {label} | " + " | ".join(f"{auc[label][n]:.3f}" for n in names)
              + f" | {auc[label]['mean']:.3f} | {f:.1f} | {f / ref_fps:.2f} | "
              + " | ".join(f"{p:.2f}" for p in per) + " |")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
