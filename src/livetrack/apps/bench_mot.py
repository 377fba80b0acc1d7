"""``livetrack bench mot``: updates per second of the multi-object tracker and its peers, one core.

Speed is ``tracker.update`` calls per second on the detections of each frame as
given (no score filter applied by the benchmark), median of ``repeats`` runs of
a fresh tracker over the whole workload.  Two workloads:

- ``synthetic-20``: 20 boxes moving with constant velocity (bouncing off the
  image border) for 500 frames in 1280x720, seeded; each box jittered by 2 px,
  missed with probability 0.1, plus Poisson(1) false positives per frame
  (:func:`synthetic_workload`);
- ``mot15``: the public Faster R-CNN detections of the six MOT15 training
  sequences in the shared data (Leal-Taixé et al., arXiv:1504.01942; the
  detections published with SORT, Bewley et al., ICIP 2016), every frame
  ``1..seqLength``, one row per sequence and ``mot15-all`` (all frames over all
  time).

Peers, measured in the same run:

- motpy 0.0.10 (``pip install motpy``): ``MultiObjectTracker(dt=1.0)`` with its
  defaults: constant-velocity, static-box-size Kalman model
  (``constant_velocity_and_static_box_size_2d``), IoU matching with
  ``min_iou=0.1``, ``max_staleness=12``; ``step(detections)`` is the update.
- norfair (numpy < 2, so in its own virtualenv made by
  ``benchmarks/peers/setup_norfair.sh``): ``Tracker(distance_function="iou",
  distance_threshold=0.7)`` (IoU >= 0.3, as SORT) with its other defaults
  (``hit_counter_max=15``, ``OptimizedKalmanFilterFactory``), run by
  ``benchmarks/peers/norfair_worker.py`` pinned with ``taskset -c 0`` on the
  very same arrays (saved to an ``.npz``).  Skipped with a note when the
  virtualenv or the worker script (repository checkouts only) is absent.

Detections are converted to each library's own type before the clock starts.
livetrack and motpy run in this process pinned to one CPU
(``os.sched_setaffinity``), OpenCV limited to one thread.
"""

from __future__ import annotations

import argparse
import json
import os
import shutil
import statistics
import subprocess
import tempfile
import time
from collections.abc import Callable, Sequence
from pathlib import Path
from typing import Any

import numpy as np

from livetrack.apps.timing import one_core
from livetrack.errors import ConfigError

Workload = list[np.ndarray]
"""One ``(N, 5)`` float64 array ``x1, y1, x2, y2, score`` per frame, in frame order."""

PEERS = ("motpy", "norfair")
_ROOT = Path(__file__).resolve().parents[3]  # the repository root in a checkout
NORFAIR_WORKER = _ROOT / "benchmarks" / "peers" / "norfair_worker.py"
NORFAIR_VENV = Path(os.environ.get("NORFAIR_VENV", _ROOT / "benchmarks" / ".peers" / "norfair"))


# --------------------------------------------------------------------------- workloads


def synthetic_workload(
    n_objects: int = 20,
    frames: int = 500,
    seed: int = 0,
    size: tuple[int, int] = (1280, 720),
    noise: float = 2.0,
    miss_rate: float = 0.1,
    false_positives: float = 1.0,
) -> Workload:
    """Detections of ``n_objects`` boxes moving at constant velocity, with noise, misses, clutter.

    Parameters
    ----------
    n_objects : int
        Objects present in every frame (they bounce off the image border).
    frames : int
        Number of frames.
    seed : int
        Seed of the generator; the same seed gives the same workload.
    size : (int, int)
        Image ``(width, height)``.
    noise : float
        Standard deviation of the per-coordinate box jitter in pixels.
    miss_rate : float
        Probability that an object's detection is missing in a frame.
    false_positives : float
        Mean number of clutter detections per frame (Poisson).

    Returns
    -------
    list of np.ndarray
        Per frame an ``(N, 5)`` array ``x1, y1, x2, y2, score``, rows shuffled.
    """
    rng = np.random.default_rng(seed)
    width, height = size
    bw = rng.uniform(30, 90, n_objects)
    wh = np.column_stack([bw, bw * rng.uniform(1.5, 2.5, n_objects)])
    top = np.maximum(np.array([width, height]) - wh, 1.0)
    pos = rng.uniform(0, 1, (n_objects, 2)) * top
    vel = rng.uniform(-4, 4, (n_objects, 2))
    out: Workload = []
    for _ in range(frames):
        pos += vel
        low, high = pos < 0, pos > top
        vel[low | high] *= -1
        pos = np.clip(pos, 0, top)
        boxes = np.hstack([pos, pos + wh]) + rng.normal(0, noise, (n_objects, 4))
        keep = rng.random(n_objects) >= miss_rate
        scores = rng.uniform(0.6, 1.0, n_objects)
        true = np.column_stack([boxes, scores])[keep]
        n_fp = rng.poisson(false_positives)
        fp_wh = rng.uniform(20, 80, (n_fp, 2))
        fp_xy = rng.uniform(0, 1, (n_fp, 2)) * (np.array([width, height]) - fp_wh)
        fp = np.column_stack([fp_xy, fp_xy + fp_wh, rng.uniform(0.3, 0.9, n_fp)])
        det = np.vstack([true, fp])
        out.append(det[rng.permutation(len(det))])
    return out


def mot15_workloads(root: str | Path | None = None) -> dict[str, Workload]:
    """The MOT15 detections of every sequence under ``root`` (default: the shared data).

    Every frame ``1..length`` is present (empty arrays where a frame has no
    detection); detections are kept as given.  Returns ``{}`` when the folder
    is absent.
    """
    from livetrack.io.mot import find_mot_sequences, read_mot_rows
    from livetrack.paths import shared_data_dir

    base = Path(root) if root is not None else shared_data_dir() / "mot" / "mot15"
    if not base.is_dir():
        return {}
    out: dict[str, Workload] = {}
    for seq in find_mot_sequences(base):
        if not seq.det_path.is_file():
            continue
        rows = read_mot_rows(seq.det_path, kind="detections")
        n = seq.length or (int(rows[:, 0].max()) if len(rows) else 0)
        frame = rows[:, 0].astype(np.int64)
        det = np.column_stack([rows[:, 2:4], rows[:, 2:4] + rows[:, 4:6], rows[:, 6]])
        order = np.argsort(frame, kind="stable")
        cuts = np.searchsorted(frame[order], np.arange(1, n + 2))
        out[seq.name] = [det[order[cuts[k] : cuts[k + 1]]] for k in range(n)]
    return out


def save_workloads(path: str | Path, workloads: dict[str, Workload]) -> Path:
    """Save workloads to an ``.npz`` (``<name>.boxes`` stacked, ``<name>.offsets`` frame starts)."""
    arrays: dict[str, np.ndarray] = {}
    for name, frames in workloads.items():
        lengths = np.array([len(f) for f in frames], np.int64)
        arrays[f"{name}.boxes"] = np.vstack(frames) if frames else np.zeros((0, 5))
        arrays[f"{name}.offsets"] = np.concatenate([[0], np.cumsum(lengths)])
    np.savez(path, **arrays)
    return Path(path)


# --------------------------------------------------------------------------- timing


def _median_ups(make: Callable[[], tuple[Callable[[Any], Any], list[Any]]], repeats: int) -> float:
    """Median updates per second of ``update`` over its prepared per-frame inputs."""
    runs = []
    for _ in range(repeats):
        update, inputs = make()
        t0 = time.perf_counter()
        for item in inputs:
            update(item)
        runs.append(len(inputs) / max(time.perf_counter() - t0, 1e-9))
    return statistics.median(runs)


def build_livetrack(tracker: str = "kalman") -> Any:
    """livetrack's multi-object tracker from the registry (``MultiTracker()`` if none yet)."""
    try:
        from livetrack.track.registry import TRACKERS
    except ModuleNotFoundError as exc:
        if exc.name != "livetrack.track.registry":
            raise
        from livetrack.track.multi import MultiTracker

        if tracker != "kalman":
            raise ConfigError(
                f"tracker {tracker!r}: no tracker registry yet; use 'kalman'"
            ) from None
        return MultiTracker()
    return TRACKERS.build(tracker)


def time_livetrack(frames: Workload, repeats: int = 5, tracker: str = "kalman") -> float:
    """Median ``MultiTracker.update`` calls per second on ``frames``."""
    from livetrack.types import Detections

    build_livetrack(tracker)  # an unknown name fails before any timing

    def make() -> tuple[Callable[[Any], Any], list[Any]]:
        dets = [Detections(f[:, :4], f[:, 4], np.zeros(len(f), np.int32)) for f in frames]
        return build_livetrack(tracker).update, dets

    return _median_ups(make, repeats)


def motpy_version() -> str | None:
    """The installed motpy version, or None."""
    try:
        from importlib.metadata import version

        return version("motpy")
    except Exception:
        return None


def time_motpy(frames: Workload, repeats: int = 5) -> float:
    """Median ``motpy.MultiObjectTracker.step`` calls per second (defaults, ``dt=1``)."""
    from motpy import Detection, MultiObjectTracker

    def make() -> tuple[Callable[[Any], Any], list[Any]]:
        dets = [[Detection(box=r[:4], score=float(r[4])) for r in f] for f in frames]
        return MultiObjectTracker(dt=1.0).step, dets

    return _median_ups(make, repeats)


def norfair_python() -> Path | None:
    """The norfair virtualenv's interpreter, or None when it (or the worker script) is absent."""
    py = NORFAIR_VENV / "bin" / "python"
    if not py.exists() or not NORFAIR_WORKER.is_file():
        return None
    installed = any(NORFAIR_VENV.glob("lib/python*/site-packages/norfair/__init__.py"))
    return py if installed else None


def time_norfair(workloads: dict[str, Workload], repeats: int = 5) -> dict[str, Any] | None:
    """Run the norfair worker on the same arrays; its JSON result, or None when unavailable."""
    py = norfair_python()
    if py is None:
        return None
    with tempfile.TemporaryDirectory(prefix="livetrack-bench-") as tmp:
        npz = save_workloads(Path(tmp) / "workloads.npz", workloads)
        cmd = [str(py), str(NORFAIR_WORKER), str(npz), str(repeats)]
        if shutil.which("taskset"):
            cmd = ["taskset", "-c", str(min(os.sched_getaffinity(0))), *cmd]
        env = dict(os.environ, OMP_NUM_THREADS="1", OPENBLAS_NUM_THREADS="1", MKL_NUM_THREADS="1")
        proc = subprocess.run(cmd, capture_output=True, text=True, env=env)
    if proc.returncode != 0:
        tail = (proc.stderr or proc.stdout).strip().splitlines()[-1:] or ["no output"]
        raise ConfigError(
            f"norfair worker failed ({tail[0][:200]}); rerun benchmarks/peers/setup_norfair.sh"
        )
    line = next((x for x in proc.stdout.splitlines() if x.startswith("NORFAIR_RESULT ")), None)
    if line is None:
        raise ConfigError(
            "norfair worker printed no result line; rerun benchmarks/peers/setup_norfair.sh"
        )
    return json.loads(line.split(" ", 1)[1])


# --------------------------------------------------------------------------- the benchmark


def run_mot_bench(
    repeats: int = 5,
    workloads: Sequence[str] = ("synthetic", "mot15"),
    peers: Sequence[str] = PEERS,
    tracker: str = "kalman",
    mot15_root: str | Path | None = None,
    synthetic_frames: int = 500,
) -> list[dict[str, Any]]:
    """Benchmark livetrack's tracker and the peers on the workloads; one row per workload.

    Returns
    -------
    list of dict
        Rows with ``workload, frames, detections_per_frame, tracker,
        livetrack_ups, motpy_ups, ratio_to_motpy, norfair_ups,
        ratio_to_norfair, repeats, note``; a peer that was not measured has
        ``None`` and the reason in ``note``.  MOT15 rows are per sequence plus
        ``mot15-all`` (all frames over all time).
    """
    if repeats < 1:
        raise ConfigError(f"repeats={repeats}: must be at least 1")
    unknown = set(workloads) - {"synthetic", "mot15"}
    if unknown:
        raise ConfigError(
            f"unknown workload(s) {', '.join(sorted(unknown))}; choose synthetic, mot15"
        )
    bad = set(peers) - set(PEERS)
    if bad:
        raise ConfigError(
            f"unknown peer(s) {', '.join(sorted(bad))}; choose from {', '.join(PEERS)}"
        )
    data: dict[str, Workload] = {}
    notes: list[str] = []
    if "synthetic" in workloads:
        data["synthetic-20"] = synthetic_workload(frames=synthetic_frames)
    mot15: dict[str, Workload] = {}
    if "mot15" in workloads:
        mot15 = mot15_workloads(mot15_root)
        if not mot15:
            notes.append("MOT15 detections absent (shared data)")
        data.update(mot15)
    if not data:
        raise ConfigError("no workload to run: the MOT15 detections are absent; add 'synthetic'")
    peer_note: dict[str, str] = {}
    use_motpy = "motpy" in peers
    if use_motpy and motpy_version() is None:
        use_motpy = False
        peer_note["motpy"] = "motpy not installed (pip install motpy)"
    with one_core():
        times: dict[str, dict[str, float]] = {}
        for name, frames in data.items():
            t = {"livetrack": time_livetrack(frames, repeats, tracker)}
            if use_motpy:
                t["motpy"] = time_motpy(frames, repeats)
            times[name] = t
        nf = time_norfair(data, repeats) if "norfair" in peers else None
    if "norfair" in peers and nf is None:
        peer_note["norfair"] = "norfair venv absent (benchmarks/peers/setup_norfair.sh)"
    if nf is not None:
        for name, res in nf["results"].items():
            times[name]["norfair"] = float(res["ups"])
    if mot15:
        total = sum(len(data[n]) for n in mot15)
        agg = {}
        for lib in times[next(iter(mot15))]:
            agg[lib] = total / sum(len(data[n]) / times[n][lib] for n in mot15)
        times["mot15-all"] = agg
        data["mot15-all"] = [f for n in mot15 for f in data[n]]
    versions = {
        "motpy": motpy_version() if use_motpy else None,
        "norfair": nf.get("norfair") if nf else None,
    }
    rows = []
    for name, t in times.items():
        frames = data[name]
        row: dict[str, Any] = {
            "workload": name,
            "frames": len(frames),
            "detections_per_frame": round(sum(len(f) for f in frames) / max(len(frames), 1), 2),
            "tracker": tracker,
            "livetrack_ups": round(t["livetrack"], 1),
        }
        for peer in PEERS:
            ups = t.get(peer)
            row[f"{peer}_ups"] = None if ups is None else round(ups, 1)
            row[f"ratio_to_{peer}"] = None if ups is None else round(t["livetrack"] / ups, 2)
            row[f"{peer}_version"] = versions[peer]
        row["repeats"] = repeats
        row["note"] = "; ".join(notes + list(peer_note.values()))
        rows.append(row)
    return rows


def format_table(rows: Sequence[dict[str, Any]]) -> str:
    """A plain-text table of :func:`run_mot_bench` rows."""

    def cell(v: Any, fmt: str) -> str:
        return "-" if v is None else format(v, fmt)

    lines = [
        f"tracker.update calls per second, median of {rows[0]['repeats']} runs, one core "
        f"(livetrack tracker {rows[0]['tracker']!r})",
        f"{'workload':<16}{'frames':>7}{'det/fr':>7}{'livetrack':>11}{'motpy':>9}{'x motpy':>9}"
        f"{'norfair':>9}{'x norfair':>10}",
    ]
    for r in rows:
        lines.append(
            f"{r['workload']:<16}{r['frames']:>7}{r['detections_per_frame']:>7.1f}{r['livetrack_ups']:>11.0f}"
            f"{cell(r['motpy_ups'], '.0f'):>9}{cell(r['ratio_to_motpy'], '.1f'):>9}"
            f"{cell(r['norfair_ups'], '.0f'):>9}{cell(r['ratio_to_norfair'], '.1f'):>10}"
        )
    if rows[0]["note"]:
        lines.append(f"note: {rows[0]['note']}")
    return "\n".join(lines)


def command(args: argparse.Namespace) -> int:
    """Run ``livetrack bench mot``; prints the table or JSON rows, returns the exit code."""
    peers = (
        []
        if args.peers.strip().lower() == "none"
        else [s.strip() for s in args.peers.split(",") if s.strip()]
    )
    if args.frames < 1:
        raise ConfigError(f"--frames {args.frames}: must be at least 1")
    rows = run_mot_bench(
        repeats=args.repeats,
        workloads=[s.strip() for s in args.workloads.split(",") if s.strip()],
        peers=peers,
        tracker=args.tracker,
        synthetic_frames=args.frames,
    )
    if args.json:
        for r in rows:
            print(json.dumps(r))
    else:
        print(format_table(rows))
    return 0
