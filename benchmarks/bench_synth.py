"""Rendering speed of the synthetic scene generator (``livetrack.synth``), one core.

The scene renders every test and the built-in demo, so it must stay cheap: the
docs quote about half a millisecond per 320x240 frame.  Prints the median over
several runs of 100 frames with every effect switched on.

    python benchmarks/bench_synth.py [--repeats 5]
"""

from __future__ import annotations

import argparse
import statistics
import time

import cv2

from livetrack.synth import SyntheticScene


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--repeats", type=int, default=5, help="runs of 100 frames (default: 5)")
    args = p.parse_args()
    cv2.setNumThreads(1)
    scene = SyntheticScene(n_objects=6, shadows=True, occluder=True, waving=True, jitter=1.0)
    scene.render(0)
    runs = []
    for _ in range(max(1, args.repeats)):
        start = time.perf_counter()
        for i in range(50, 150):
            scene.render(i)
        runs.append((time.perf_counter() - start) / 100)
    print(f"synthetic scene 320x240, every effect on: {1e3 * statistics.median(runs):.2f} ms per "
          f"frame (median of {len(runs)} runs of 100 frames, one core)")


if __name__ == "__main__":
    main()
