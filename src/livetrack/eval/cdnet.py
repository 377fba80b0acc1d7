"""The CDnet 2014 evaluation protocol for background models.

Frames inside ``temporalROI.txt`` only are counted (every frame is still fed
to the model so it can learn).  Pixels whose ground truth is 0, 50 or 255 are
evaluated (85 = outside ROI and 170 = unknown are ignored); positive means
ground truth 255; predicted foreground means mask value 255 (shadow 127 counts
as background).  References: Goyette et al., CVPRW 2012; Wang et al., CVPRW 2014.
"""

from __future__ import annotations

import time
from collections.abc import Callable
from dataclasses import asdict, dataclass
from pathlib import Path

import numpy as np

from livetrack.errors import DatasetError
from livetrack.io.cdnet import GT_MOTION, GT_SHADOW, GT_STATIC, read_cdnet_sequence
from livetrack.io.images import read_image
from livetrack.motion.base import FOREGROUND, BackgroundModel


def confusion_counts(mask: np.ndarray, groundtruth: np.ndarray) -> tuple[int, int, int, int]:
    """TP, FP, FN, TN of one predicted mask against one CDnet ground-truth image.

    Parameters
    ----------
    mask : np.ndarray
        Predicted uint8 mask; only the value 255 counts as foreground.
    groundtruth : np.ndarray
        CDnet ground truth (0, 50, 85, 170, 255).

    Examples
    --------
    >>> gt = np.array([[0, 50, 85, 170, 255, 255]], np.uint8)
    >>> pred = np.array([[255, 255, 255, 255, 255, 0]], np.uint8)
    >>> confusion_counts(pred, gt)
    (1, 2, 1, 0)
    """
    if mask.shape != groundtruth.shape:
        raise DatasetError(f"mask shape {mask.shape} differs from ground truth {groundtruth.shape}")
    valid = (groundtruth == GT_STATIC) | (groundtruth == GT_SHADOW) | (groundtruth == GT_MOTION)
    positive = groundtruth == GT_MOTION
    predicted = mask == FOREGROUND
    tp = int(np.count_nonzero(predicted & positive))
    fp = int(np.count_nonzero(predicted & valid & ~positive))
    fn = int(np.count_nonzero(~predicted & positive))
    tn = int(np.count_nonzero(valid)) - tp - fp - fn
    return tp, fp, fn, tn


@dataclass
class CdnetResult:
    """Counts and scores of one model on one sequence."""

    sequence: str
    method: str
    tp: int
    fp: int
    fn: int
    tn: int
    fps: float

    @property
    def precision(self) -> float:
        return self.tp / (self.tp + self.fp) if self.tp + self.fp else 0.0

    @property
    def recall(self) -> float:
        return self.tp / (self.tp + self.fn) if self.tp + self.fn else 0.0

    @property
    def f_measure(self) -> float:
        p, r = self.precision, self.recall
        return 2 * p * r / (p + r) if p + r else 0.0

    def as_dict(self) -> dict:
        """The JSON record: ``sequence, method, tp, fp, fn, tn, precision, recall, f_measure, fps``."""
        d = asdict(self)
        fps = d.pop("fps")
        d.update(precision=self.precision, recall=self.recall, f_measure=self.f_measure, fps=fps)
        return d


def evaluate_sequence(
    seq_dir: str | Path,
    model: BackgroundModel,
    method: str = "",
    *,
    max_frames: int | None = None,
    on_frame: Callable[[int, int], None] | None = None,
) -> CdnetResult:
    """Run ``model`` over a CDnet sequence and count pixels inside its temporal ROI.

    Parameters
    ----------
    seq_dir : str or Path
        CDnet sequence folder.
    model : BackgroundModel
        A fresh model; it sees every frame from the first.
    method : str
        Name recorded in the result.
    max_frames : int, optional
        Stop after this many frames (for quick checks); counts cover the ROI
        frames seen so far.
    on_frame : callable, optional
        Called as ``on_frame(done, total)`` after each frame (progress bars).

    Returns
    -------
    CdnetResult
        Counts and the model's throughput (frames per second of ``apply`` alone).
    """
    seq = read_cdnet_sequence(seq_dir)
    last = seq.roi_last if max_frames is None else min(seq.roi_last, max_frames)
    tp = fp = fn = tn = 0
    elapsed = 0.0
    for k in range(1, last + 1):
        image = read_image(seq.inputs[k - 1], error=DatasetError,
                           fix=f"input frame {k} is corrupt, re-download the CDnet sequence")
        t0 = time.perf_counter()
        mask = model.apply(image)
        elapsed += time.perf_counter() - t0
        if k >= seq.roi_first:
            a, b, c, d = confusion_counts(mask, seq.read_groundtruth(k, mask.shape))
            tp, fp, fn, tn = tp + a, fp + b, fn + c, tn + d
        if on_frame is not None:
            on_frame(k, last)
    fps = last / elapsed if elapsed > 0 else float("inf")
    return CdnetResult(seq.name, method or getattr(model, "name", type(model).__name__), tp, fp, fn, tn, fps)
