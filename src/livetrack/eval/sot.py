"""One-pass evaluation (OPE) of a single-object tracker on an OTB or VOT sequence.

The protocol of Wu, Lim & Yang ("Online Object Tracking: A Benchmark", CVPR
2013; "Object Tracking Benchmark", TPAMI 2015):

- the tracker is initialised once, on the first frame that has ground truth,
  with the ground-truth box, and never re-initialised (a lost tracker stays
  lost: its box still counts, with whatever overlap it has);
- every later frame with ground truth is scored; frames without ground truth
  are still given to the tracker but not scored;
- **success AUC**: mean over the IoU thresholds ``0, 0.05, ..., 1`` of the
  fraction of scored frames whose IoU with the ground truth is ``> threshold``
  (the area under OTB's success plot; it equals the published ``overlap``);
- **precision@20**: fraction of scored frames whose centre error is ``<= 20``
  pixels (OTB's precision plot at its reference threshold);
- **mean IoU** over the scored frames;
- **fps**: scored and unscored ``update`` calls divided by the time spent in
  ``update`` alone (image reading and scoring are not timed).

Unlike the OTB Matlab toolkit, which scores the initialisation frame too (IoU 1),
the initialisation frame is not scored here, so short sequences are not
flattered; on OTB lengths the difference is below 0.01 AUC.
The published OTB-100 scores of the original trackers (jwlim's
``tracker_benchmark`` results) are read by :func:`load_otb_peer_scores`.
"""

from __future__ import annotations

import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from livetrack.errors import ConfigError, DatasetError
from livetrack.io.files import read_json
from livetrack.io.sot import SotSequence, read_sot_sequence
from livetrack.paths import shared_data_dir

#: IoU thresholds of the success plot (OTB: ``0:0.05:1``)
SUCCESS_THRESHOLDS = np.linspace(0.0, 1.0, 21)
#: centre-error threshold of the reported precision, pixels
PRECISION_THRESHOLD = 20.0
#: where jwlim's OTB results live below the shared data folder
PEER_RESULTS = Path("sot") / "peer_results" / "otb_tracker_benchmark_jwlim" / "OPE"


# --------------------------------------------------------------------------- measures


def box_iou(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Intersection over union of matching rows of two ``(N, 4)`` ``xyxy`` arrays.

    A box with a non-finite coordinate or no area has IoU 0 with everything.

    Examples
    --------
    >>> float(box_iou(np.array([[0, 0, 10, 10]]), np.array([[5, 0, 15, 10]]))[0])
    0.3333333333333333
    """
    a = np.atleast_2d(np.asarray(a, dtype=np.float64))
    b = np.atleast_2d(np.asarray(b, dtype=np.float64))
    iw = np.minimum(a[:, 2], b[:, 2]) - np.maximum(a[:, 0], b[:, 0])
    ih = np.minimum(a[:, 3], b[:, 3]) - np.maximum(a[:, 1], b[:, 1])
    inter = np.clip(iw, 0, None) * np.clip(ih, 0, None)
    area_a = np.clip(a[:, 2] - a[:, 0], 0, None) * np.clip(a[:, 3] - a[:, 1], 0, None)
    area_b = np.clip(b[:, 2] - b[:, 0], 0, None) * np.clip(b[:, 3] - b[:, 1], 0, None)
    union = area_a + area_b - inter
    with np.errstate(invalid="ignore", divide="ignore"):
        iou = np.where(union > 0, inter / union, 0.0)
    return np.nan_to_num(iou, nan=0.0, posinf=0.0, neginf=0.0)


def center_error(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Euclidean distance between the centres of matching rows; ``inf`` for a non-finite box."""
    a = np.atleast_2d(np.asarray(a, dtype=np.float64))
    b = np.atleast_2d(np.asarray(b, dtype=np.float64))
    ca = (a[:, :2] + a[:, 2:4]) / 2
    cb = (b[:, :2] + b[:, 2:4]) / 2
    err = np.hypot(ca[:, 0] - cb[:, 0], ca[:, 1] - cb[:, 1])
    return np.where(np.isfinite(err), err, np.inf)


def success_curve(ious: np.ndarray, thresholds: np.ndarray = SUCCESS_THRESHOLDS) -> np.ndarray:
    """Fraction of frames with IoU ``> t`` for each threshold ``t`` (OTB's success plot)."""
    ious = np.asarray(ious, dtype=np.float64).reshape(-1)
    if ious.size == 0:
        return np.zeros(len(thresholds))
    return (ious[None, :] > np.asarray(thresholds)[:, None]).mean(axis=1)


def success_auc(ious: np.ndarray) -> float:
    """Area under the success plot: mean of :func:`success_curve` over ``0, 0.05, ..., 1``."""
    return float(success_curve(ious).mean())


def precision_at(errors: np.ndarray, threshold: float = PRECISION_THRESHOLD) -> float:
    """Fraction of frames whose centre error is ``<= threshold`` pixels (OTB's precision)."""
    errors = np.asarray(errors, dtype=np.float64).reshape(-1)
    return float((errors <= threshold).mean()) if errors.size else 0.0


# --------------------------------------------------------------------------- protocol


@dataclass
class SotResult:
    """One-pass evaluation of one tracker on one sequence.

    Attributes
    ----------
    sequence, tracker : str
        Names of the sequence and the tracker.
    auc : float
        Success AUC (mean fraction of frames with IoU above ``0, 0.05, ..., 1``).
    precision20 : float
        Fraction of scored frames with centre error ``<= 20`` px.
    mean_iou : float
        Mean IoU over the scored frames.
    fps : float
        ``update`` calls per second of time spent inside ``update``.
    frames : int
        Number of scored frames.
    updates : int
        Number of ``update`` calls (scored or not).
    update_seconds : float
        Time spent inside ``update``.
    ious, center_errors : np.ndarray
        Per scored frame.
    scored : np.ndarray
        0-based indices of the scored frames.
    boxes : np.ndarray
        ``(len(sequence), 4)`` tracker boxes (the init box on the first frame,
        NaN before it).
    ok : np.ndarray
        ``(len(sequence),)`` bool: the tracker's own ``ok`` flag per frame.
    """

    sequence: str
    tracker: str
    auc: float
    precision20: float
    mean_iou: float
    fps: float
    frames: int = 0
    updates: int = 0
    update_seconds: float = 0.0
    ious: np.ndarray = field(default_factory=lambda: np.zeros(0), repr=False)
    center_errors: np.ndarray = field(default_factory=lambda: np.zeros(0), repr=False)
    scored: np.ndarray = field(default_factory=lambda: np.zeros(0, dtype=int), repr=False)
    boxes: np.ndarray = field(default_factory=lambda: np.zeros((0, 4)), repr=False)
    ok: np.ndarray = field(default_factory=lambda: np.zeros(0, dtype=bool), repr=False)

    def as_dict(self) -> dict[str, Any]:
        """``sequence, tracker, auc, precision20, mean_iou, fps`` as plain JSON values."""
        return {
            "sequence": self.sequence,
            "tracker": self.tracker,
            "auc": round(float(self.auc), 4),
            "precision20": round(float(self.precision20), 4),
            "mean_iou": round(float(self.mean_iou), 4),
            "fps": round(float(self.fps), 2),
        }


def _build_tracker(tracker: Any, params: dict[str, Any] | None) -> tuple[Any, str]:
    if isinstance(tracker, str):
        from livetrack.track.single.registry import SINGLE_TRACKERS

        return SINGLE_TRACKERS.build(tracker, **(params or {})), tracker
    if params:
        raise ConfigError("evaluate_sot: params apply only when the tracker is given by name")
    if not (callable(getattr(tracker, "init", None)) and callable(getattr(tracker, "update", None))):
        raise ConfigError(
            f"evaluate_sot: {tracker!r} is not a single-object tracker; "
            "pass a registry name or an object with init(image, box) and update(image)"
        )
    return tracker, getattr(tracker, "name", "") or type(tracker).__name__


def evaluate_sot(
    seq_dir_or_sequence: str | Path | SotSequence,
    tracker: Any,
    name: str = "",
    *,
    params: dict[str, Any] | None = None,
    max_frames: int | None = None,
    on_frame: Callable[[int, int], None] | None = None,
) -> SotResult:
    """Run ``tracker`` once through a sequence and score it with the OTB one-pass protocol.

    Parameters
    ----------
    seq_dir_or_sequence : str, Path or SotSequence
        A sequence folder (OTB or VOT layout, see :mod:`livetrack.io.sot`) or a
        sequence already read.
    tracker : SingleTracker or str
        A fresh tracker (anything with ``init(image, box)`` and
        ``update(image) -> TrackResult``), or a name of
        :data:`livetrack.track.single.registry.SINGLE_TRACKERS`.
    name : str
        Tracker name in the result (default: the registry name or ``tracker.name``).
    params : dict, optional
        Constructor parameters when ``tracker`` is a registry name.
    max_frames : int, optional
        Stop after this many frames of the sequence (a quick check; counts
        from the first image).
    on_frame : callable, optional
        ``on_frame(done, total)`` after every frame (progress bars).

    Returns
    -------
    SotResult

    Raises
    ------
    DatasetError
        For a broken sequence folder or an unreadable image.
    ConfigError
        For an unknown tracker name or bad parameters, or ``max_frames < 2``.

    Examples
    --------
    >>> r = evaluate_sot("../shared/data/sot/otb/Crossing", "csrt")  # doctest: +SKIP
    >>> sorted(r.as_dict())  # doctest: +SKIP
    ['auc', 'fps', 'mean_iou', 'precision20', 'sequence', 'tracker']
    """
    seq = (
        seq_dir_or_sequence
        if isinstance(seq_dir_or_sequence, SotSequence)
        else read_sot_sequence(seq_dir_or_sequence)
    )
    if max_frames is not None and max_frames < 2:
        raise ConfigError(f"max_frames={max_frames}: need at least 2 frames (init + one update)")
    trk, default_name = _build_tracker(tracker, params)
    label = name or default_name
    n = len(seq) if max_frames is None else min(len(seq), max_frames)
    start = seq.first_frame
    if start >= n - 1:
        raise DatasetError(
            f"{seq.root}: the first annotated frame is {start + 1}, leaving no frame to track "
            f"within {n} frames"
        )
    gt_ok = seq.has_groundtruth
    boxes = np.full((len(seq), 4), np.nan)
    oks = np.zeros(len(seq), dtype=bool)
    first = seq.read_frame(start)
    seq.check_inside(first.shape[1], first.shape[0])
    trk.init(first, seq.boxes[start])
    boxes[start], oks[start] = seq.boxes[start], True
    elapsed, updates = 0.0, 0
    total = n - start
    if on_frame is not None:
        on_frame(1, total)
    for i in range(start + 1, n):
        image = seq.read_frame(i)
        t0 = time.perf_counter()
        result = trk.update(image)
        elapsed += time.perf_counter() - t0
        updates += 1
        boxes[i] = np.asarray(result.box, dtype=np.float64).reshape(4)
        oks[i] = bool(result.ok)
        if on_frame is not None:
            on_frame(i - start + 1, total)
    scored = np.flatnonzero(gt_ok[:n])
    scored = scored[scored > start]
    ious = box_iou(boxes[scored], seq.boxes[scored])
    errors = center_error(boxes[scored], seq.boxes[scored])
    return SotResult(
        sequence=seq.name,
        tracker=label,
        auc=success_auc(ious),
        precision20=precision_at(errors),
        mean_iou=float(ious.mean()) if ious.size else 0.0,
        fps=updates / elapsed if elapsed > 0 else float("inf"),
        frames=int(scored.size),
        updates=updates,
        update_seconds=elapsed,
        ious=ious,
        center_errors=errors,
        scored=scored,
        boxes=boxes[:n],
        ok=oks[:n],
    )


def mean_row(results: Sequence[SotResult], sequence: str = "mean") -> SotResult:
    """Unweighted mean over sequences of AUC, precision@20 and mean IoU; fps over all updates.

    The fps of the mean row is total updates over total update time (the
    frame-weighted harmonic mean of the per-sequence fps), the figure a live
    user sees.
    """
    if not results:
        raise ConfigError("mean_row: no results to average")
    trackers = sorted({r.tracker for r in results})
    updates = sum(r.updates for r in results)
    seconds = sum(r.update_seconds for r in results)
    return SotResult(
        sequence=sequence,
        tracker=trackers[0] if len(trackers) == 1 else "+".join(trackers),
        auc=float(np.mean([r.auc for r in results])),
        precision20=float(np.mean([r.precision20 for r in results])),
        mean_iou=float(np.mean([r.mean_iou for r in results])),
        fps=updates / seconds if seconds > 0 else float("nan"),
        frames=sum(r.frames for r in results),
        updates=updates,
        update_seconds=seconds,
    )


# --------------------------------------------------------------------------- published scores


@dataclass(frozen=True)
class PeerScore:
    """Published one-pass OTB score of one tracker (jwlim's ``tracker_benchmark`` results).

    Attributes
    ----------
    tracker : str
        The benchmark's code (``TM``, ``MS``, ``KMS``, ``CSK``, ...).
    auc : float
        Success AUC over all sequences (``overlap`` / 100 in ``ALL.json``).
    precision20 : float
        Precision at 20 px (``precisionList[20]``).
    per_sequence_iou : dict[str, float]
        Mean IoU per sequence (``seqs``/``overlapScores``).
    """

    tracker: str
    auc: float
    precision20: float
    per_sequence_iou: dict[str, float]


def load_otb_peer_scores(
    root: str | Path | None = None,
    trackers: Sequence[str] | None = None,
    benchmark: str = "tb100",
) -> dict[str, PeerScore]:
    """Read the published OTB scores of the classical trackers.

    Parameters
    ----------
    root : str or Path, optional
        The ``.../otb_tracker_benchmark_jwlim/OPE`` folder (default: below
        :func:`livetrack.paths.shared_data_dir`).
    trackers : sequence of str, optional
        Codes to read (default: every folder with a score file).
    benchmark : str
        ``"tb100"`` (OTB-100, TPAMI 2015) or ``"cvpr13"`` (OTB-50, CVPR 2013).

    Returns
    -------
    dict[str, PeerScore]
        By tracker code, in the order asked (alphabetical by default).

    Raises
    ------
    DatasetError
        When the folder or an asked tracker's ``ALL.json`` is missing or malformed.
    """
    base = Path(root) if root is not None else shared_data_dir() / PEER_RESULTS
    if not base.is_dir():
        raise DatasetError(
            f"{base}: no published OTB results folder; set LIVETRACK_DATA to the shared data"
        )
    names = list(trackers) if trackers else sorted(p.name for p in base.iterdir() if p.is_dir())
    out: dict[str, PeerScore] = {}
    for code in names:
        path = base / code / f"scores_{benchmark}" / "ALL.json"
        if not path.is_file():
            if trackers:
                raise DatasetError(f"{path}: missing; no published {benchmark} score of {code}")
            continue
        data = read_json(path, "OTB score file", DatasetError)
        try:
            out[code] = PeerScore(
                tracker=code,
                auc=float(np.mean(data["successRateList"])),
                precision20=float(data["precisionList"][20]),
                per_sequence_iou={
                    str(s): float(v)
                    for s, v in zip(data["seqs"], data["overlapScores"], strict=True)
                },
            )
        except (ValueError, KeyError, TypeError, IndexError) as exc:
            raise DatasetError(f"{path}: malformed OTB score file ({exc})") from None
    return out
