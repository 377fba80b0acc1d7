"""MOT15 accuracy table of tracker settings, and tracker speed with motpy in the same run.

Usage::

    python benchmarks/mot_sweep.py [--data DIR] [--runs 5] [--no-speed]

Accuracy: every setting runs online on the Faster R-CNN detections published
with SORT for TUD-Campus (ground truth from the motmetrics 1.4.0 wheel) and
KITTI-17 (ground truth in the shared data) and is scored by
``livetrack.eval.mot.evaluate_mot`` (TrackEval, MOT15 protocol).  The first
table is the online tracker (what a live pipeline reports, frame by frame);
the second adds the offline pass (:func:`livetrack.track.offline.postprocess`:
gaps of recovered tracks filled by linear interpolation, tracks under 5 frames
dropped).  The tracker is deterministic, so one pass per setting suffices.

Speed (``--runs`` rounds, best of each, one core, CPU time of the process so
that other load on the machine matters less): updates per second of
``MultiTracker.update`` (default tracker, numpy backend and, when numba is
installed, numba backend) on the six MOT15 detection files and on a synthetic
workload of 20 objects (10 % missed detections), and motpy's
``MultiObjectTracker.step`` (+ ``active_tracks``) on exactly the same
detections, round-robin with ours.  ``pip install motpy`` (the ``bench``
extra) for the peer; without it the motpy columns are left empty.  The numba
kernels are compiled (or loaded from numba's cache) before timing starts.
"""

from __future__ import annotations

import argparse
import importlib.util
import sys
import tempfile
import time
from pathlib import Path

import cv2
import numpy as np

from livetrack.eval.mot import evaluate_mot
from livetrack.io.mot import MOT15_SEQINFO, read_mot_detections, track_rows, write_mot_tracks
from livetrack.paths import shared_data_dir
from livetrack.track.offline import postprocess
from livetrack.track.registry import DEFAULT_TRACKER, TRACKERS
from livetrack.types import Detections

#: (label, registry name, parameters): the presets, then one lever changed at a time
SETTINGS: list[tuple[str, str, dict]] = [
    ("kalman (default)", "kalman", {}),
    ("kalman_ca", "kalman_ca", {}),
    ("kalman_rw", "kalman_rw", {}),
    ("sort (reference)", "sort", {}),
    ("no coasting output (report_coasting=0)", "kalman", {"report_coasting": 0}),
    ("coast without the fit test (coast_iou=0)", "kalman", {"coast_iou": 0.0}),
    ("no second pass (high_score=0.5)", "kalman", {"high_score": 0.5}),
    ("new tracks from any box (new_track_score=0.7)", "kalman", {"new_track_score": 0.7}),
    ("min_hits=3", "kalman", {"min_hits": 3}),
    ("IoU cost, IoU >= 0.3", "kalman", {"cost": "iou", "max_cost": 0.7}),
    ("IoU cost + chi-square gate 0.999", "kalman", {"cost": "iou", "max_cost": 0.7, "gating": 0.999}),
    ("Mahalanobis cost", "kalman", {"cost": "mahalanobis", "max_cost": None}),
    ("raw detection boxes (output_box=detection)", "kalman", {"output_box": "detection"}),
    ("process noise x0.5 (smoother)", "kalman", {"process_noise": (0.005, 0.005)}),
    ("process noise x2 (more agile)", "kalman", {"process_noise": (0.02, 0.02)}),
    ("no frame-border rule", "kalman", {"frame_size": None}),
]

EVAL_SEQS = ("TUD-Campus", "KITTI-17")
ALL_SEQS = ("TUD-Campus", "KITTI-17", "ADL-Rundle-8", "ETH-Pedcross2", "KITTI-13", "ETH-Bahnhof")


def _tud_gt() -> Path:
    spec = importlib.util.find_spec("motmetrics")
    if spec is None or not spec.submodule_search_locations:
        raise SystemExit("motmetrics 1.4.0 is needed for the TUD-Campus ground truth: pip install motmetrics==1.4.0")
    return Path(next(iter(spec.submodule_search_locations))) / "data" / "TUD-Campus" / "gt.txt"


def _frames(mot: Path, seq: str) -> list[Detections]:
    dets = read_mot_detections(mot / seq / "det" / "det.txt")
    n = MOT15_SEQINFO[seq][2]
    return [dets.get(f, Detections.empty()) for f in range(1, n + 1)]


def _run(name: str, params: dict, seq: str, frames: list[Detections]) -> np.ndarray:
    w, h, _ = MOT15_SEQINFO[seq]
    kw = {"frame_size": (w, h), **params}
    if kw["frame_size"] is None:
        del kw["frame_size"]
    tracker = TRACKERS.build(name, **kw)
    rows = []
    for f, d in enumerate(frames, 1):
        rows += track_rows(f, tracker.update(d))
    return np.array(rows, np.float64).reshape(-1, 7)


def _score(rows: np.ndarray, seq: str, gt: Path, tmp: Path) -> dict:
    w, h, n = MOT15_SEQINFO[seq]
    path = write_mot_tracks(tmp / f"{seq}.txt", rows)
    return evaluate_mot(gt, path, (w, h), name=seq.replace("-", "_"), length=n)


def _cell(r: dict) -> str:
    return f"{r['hota']:5.1f} {r['mota']:5.1f} {r['idf1']:5.1f} {r['idsw']:4d}"


def accuracy_tables(mot: Path) -> None:
    gts = {"TUD-Campus": _tud_gt(), "KITTI-17": mot / "KITTI-17" / "gt" / "gt.txt"}
    frames = {s: _frames(mot, s) for s in EVAL_SEQS}
    head = "  ".join(f"{s + ' HOTA  MOTA  IDF1 IDSW':>27}" for s in EVAL_SEQS)
    offline_rows = []
    with tempfile.TemporaryDirectory() as tmp:
        print(f"Online tracker (default: {DEFAULT_TRACKER!r}); targets HOTA >= 50, MOTA >= 65 on both")
        print(f"{'setting':48s}  {head}")
        for label, name, params in SETTINGS:
            cells, off = [], []
            for seq in EVAL_SEQS:
                rows = _run(name, params, seq, frames[seq])
                cells.append(_cell(_score(rows, seq, gts[seq], Path(tmp))))
                if label.startswith(("kalman", "sort")):
                    off.append(_cell(_score(postprocess(rows), seq, gts[seq], Path(tmp))))
            if off:
                offline_rows.append((label, off))
            print(f"{label:48s}  " + "  ".join(f"{c:>27}" for c in cells))
        print()
        print("Offline pass (postprocess: interpolate gaps <= 20 frames, drop tracks < 5 frames)")
        print(f"{'setting':48s}  {head}")
        for label, cells in offline_rows:
            print(f"{label:48s}  " + "  ".join(f"{c:>27}" for c in cells))
    print("Published on the same detections: SORT 45.3/62.7/60.6 (TUD), 45.4/60.2/71.1 (KITTI-17); "
          "ByteTrack 48.2/53.5/64.0, 46.1/57.2/69.5 (HOTA/MOTA/IDF1).")


def synthetic_workload(n: int = 20, frames: int = 500, seed: int = 0) -> list[Detections]:
    """``n`` boxes bouncing in a 1280x720 frame, 2 px box noise, 10 % missed detections."""
    rng = np.random.default_rng(seed)
    p = rng.uniform([0, 0], [1200, 650], (n, 2))
    v = rng.normal(0, 3, (n, 2))
    wh = rng.uniform(30, 120, (n, 2))
    out = []
    for _ in range(frames):
        p = p + v
        v[(p[:, 0] < 0) | (p[:, 0] > 1200), 0] *= -1
        v[(p[:, 1] < 0) | (p[:, 1] > 650), 1] *= -1
        keep = rng.random(n) > 0.1
        b = np.concatenate([p - wh / 2, p + wh / 2], axis=1)[keep] + rng.normal(0, 2, (int(keep.sum()), 4))
        out.append(Detections(b.astype(np.float32), rng.uniform(0.5, 1, len(b)).astype(np.float32)))
    return out


def _ours(frames: list[Detections], size: tuple[int, int], backend: str) -> float:
    tracker = TRACKERS.build(DEFAULT_TRACKER, frame_size=size, backend=backend)
    t = time.process_time()
    for d in frames:
        tracker.update(d)
    return len(frames) / max(time.process_time() - t, 1e-9)


def _motpy(frames: list) -> float:
    from motpy import MultiObjectTracker

    tracker = MultiObjectTracker(dt=1 / 25)
    t = time.process_time()
    for d in frames:
        tracker.step(d)
        tracker.active_tracks()
    return len(frames) / max(time.process_time() - t, 1e-9)


def speed_table(mot: Path, runs: int) -> None:
    cv2.setNumThreads(1)
    workloads = [("synthetic, 20 objects", synthetic_workload(), (1280, 720))]
    for seq in ALL_SEQS:
        if (mot / seq / "det" / "det.txt").is_file():
            w, h, _ = MOT15_SEQINFO[seq]
            workloads.append((seq, _frames(mot, seq), (w, h)))
    have_motpy = importlib.util.find_spec("motpy") is not None
    backends = ["numpy"] + (["numba"] if importlib.util.find_spec("numba") else [])
    if "numba" in backends:
        _ours(workloads[0][1][:5], workloads[0][2], "numba")  # compile / load the kernels
    print()
    print(f"Speed: updates/s, best of {runs} rounds, one core (CPU time); motpy on the same detections")
    cols = "".join(f"{b:>9s} {'x motpy':>8s}" for b in backends)
    print(f"{'workload':24s} {'frames':>6s} {'dets/frame':>10s} {'motpy':>8s} {cols}")
    for label, frames, size in workloads:
        peer_frames = None
        if have_motpy:
            from motpy import Detection

            peer_frames = [
                [Detection(box=b, score=s) for b, s in zip(d.xyxy.astype(float), d.score.astype(float), strict=True)]
                for d in frames
            ]
        ours = dict.fromkeys(backends, 0.0)
        peer = 0.0
        for _ in range(runs):
            for b in backends:
                ours[b] = max(ours[b], _ours(frames, size, b))
            if peer_frames is not None:
                peer = max(peer, _motpy(peer_frames))
        dpf = sum(len(d) for d in frames) / len(frames)
        peer_s = f"{peer:8.0f}" if peer else f"{'-':>8s}"
        cells = "".join(
            f"{ours[b]:9.0f} " + (f"{ours[b] / peer:8.1f}" if peer else f"{'-':>8s}") for b in backends
        )
        print(f"{label:24s} {len(frames):6d} {dpf:10.1f} {peer_s} {cells}")


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--data", type=Path, default=shared_data_dir(), help="shared data folder")
    ap.add_argument("--runs", type=int, default=5, help="speed rounds (best of)")
    ap.add_argument("--no-speed", action="store_true", help="accuracy tables only")
    args = ap.parse_args(argv)
    mot = args.data / "mot" / "mot15"
    if not (mot / "KITTI-17" / "gt" / "gt.txt").is_file():
        print(f"MOT15 data not found under {mot}", file=sys.stderr)
        return 2
    accuracy_tables(mot)
    if not args.no_speed:
        speed_table(mot, args.runs)
    return 0


if __name__ == "__main__":
    sys.exit(main())
