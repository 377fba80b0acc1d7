"""Time norfair's Tracker.update on the MOT speed-benchmark workloads (norfair virtualenv).

Usage: python norfair_worker.py WORKLOADS.npz REPEATS

``WORKLOADS.npz`` is written by ``livetrack.apps.bench_mot.save_workloads``: for
each workload ``<name>.boxes`` (all detections, rows ``x1, y1, x2, y2, score``)
and ``<name>.offsets`` (frame ``k`` is ``boxes[offsets[k]:offsets[k + 1]]``), so
norfair sees exactly the arrays livetrack and motpy see.  Tracker settings:
``Tracker(distance_function="iou", distance_threshold=0.7)`` (IoU >= 0.3) with
norfair's other defaults.  Detections are built before the clock starts.
Prints one line ``NORFAIR_RESULT {json}`` with the median updates per second of
each workload.  Needs only numpy and norfair (numpy < 2: run
``benchmarks/peers/setup_norfair.sh``); the caller pins it with ``taskset -c 0``.
"""

import json
import statistics
import sys
import time

import norfair
import numpy as np
from norfair import Detection, Tracker


def frames_of(data, name):
    boxes, offsets = data[f"{name}.boxes"], data[f"{name}.offsets"]
    return [boxes[offsets[k] : offsets[k + 1]] for k in range(len(offsets) - 1)]


def to_detections(frames):
    return [
        [Detection(points=r[:4].reshape(2, 2), scores=np.array([r[4], r[4]])) for r in f]
        for f in frames
    ]


def median_ups(frames, repeats):
    runs = []
    for _ in range(repeats):
        dets = to_detections(frames)
        tracker = Tracker(distance_function="iou", distance_threshold=0.7)
        t0 = time.perf_counter()
        for d in dets:
            tracker.update(detections=d)
        runs.append(len(dets) / max(time.perf_counter() - t0, 1e-9))
    return statistics.median(runs), runs


def main() -> None:
    path, repeats = sys.argv[1], int(sys.argv[2])
    data = np.load(path)
    names = [k[: -len(".boxes")] for k in data.files if k.endswith(".boxes")]
    results = {}
    for name in names:
        ups, runs = median_ups(frames_of(data, name), repeats)
        results[name] = {"ups": ups, "runs": runs}
    info = {"norfair": norfair.__version__, "numpy": np.__version__, "results": results}
    print("NORFAIR_RESULT " + json.dumps(info), flush=True)


if __name__ == "__main__":
    main()
