"""Tests of livetrack.detect.motion: plumbing on drawn frames, accuracy on a synthetic scene."""

from __future__ import annotations

import cv2
import numpy as np
import pytest
from scipy.optimize import linear_sum_assignment

from livetrack.detect.motion import MotionDetector
from livetrack.errors import ConfigError
from livetrack.motion.base import FOREGROUND, BackgroundModel
from livetrack.motion.blobs import BlobConfig
from livetrack.synth import SceneConfig, SyntheticScene
from livetrack.types import Frame


class FirstFrameDifference(BackgroundModel):
    """Minimal model for the plumbing tests: the first frame is the background."""

    name = "first_frame_difference"

    def __init__(self, threshold: int = 30) -> None:
        super().__init__()
        self.threshold = threshold
        self._bg: np.ndarray | None = None

    def _apply(self, image: np.ndarray) -> np.ndarray:
        if self._bg is None:
            self._bg = image.copy()
        diff = cv2.absdiff(image, self._bg)
        if diff.ndim == 3:
            diff = diff.max(axis=2)
        return np.where(diff > self.threshold, FOREGROUND, 0).astype(np.uint8)

    def _reset(self) -> None:
        self._bg = None

    def background(self) -> np.ndarray:
        assert self._bg is not None
        return self._bg


def _iou(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Pairwise IoU of xyxy boxes, (len(a), len(b))."""
    lt = np.maximum(a[:, None, :2], b[None, :, :2])
    rb = np.minimum(a[:, None, 2:], b[None, :, 2:])
    inter = np.prod(np.clip(rb - lt, 0, None), axis=2)
    area_a = np.prod(a[:, 2:] - a[:, :2], axis=1)
    area_b = np.prod(b[:, 2:] - b[:, :2], axis=1)
    return inter / (area_a[:, None] + area_b[None, :] - inter)


def _matches(det: np.ndarray, truth: np.ndarray, thr: float = 0.5) -> int:
    """Number of one-to-one pairs with IoU above ``thr`` (optimal assignment)."""
    if len(det) == 0 or len(truth) == 0:
        return 0
    iou = _iou(det, truth)
    r, c = linear_sum_assignment(-iou)
    return int((iou[r, c] > thr).sum())


def test_plumbing_with_a_model_instance():
    bg = np.full((60, 80, 3), 90, np.uint8)
    det = MotionDetector(FirstFrameDifference(), blobs=BlobConfig(min_area=20))
    assert det.last_mask is None
    assert len(det.detect(bg)) == 0
    frame = bg.copy()
    cv2.rectangle(frame, (10, 20), (29, 44), (200, 40, 40), -1)
    out = det.detect(Frame(frame, 1))
    assert out.xyxy.tolist() == [[10, 20, 30, 45]]
    assert det.last_mask is not None and det.last_mask.shape == (60, 80)
    assert det.last_mask[30, 15] == FOREGROUND
    det.reset()
    assert det.last_mask is None
    assert len(det.detect(frame)) == 0  # the frame with the box is the new background


def test_bad_arguments_raise_config_error():
    with pytest.raises(ConfigError, match="no_such_model"):
        MotionDetector("no_such_model")
    with pytest.raises(ConfigError, match="threshold"):
        MotionDetector(FirstFrameDifference(), threshold=10)
    with pytest.raises(ConfigError, match="BlobConfig"):
        MotionDetector(FirstFrameDifference(), blobs={"min_area": 5})
    with pytest.raises(ConfigError, match="histroy"):
        MotionDetector("mog2", histroy=10)


def _score(scene, detectors: list[MotionDetector], warmup: int = 30) -> list[tuple[float, float]]:
    """(recall, precision) at IoU > 0.5 of each detector over the scene, after ``warmup`` frames."""
    n_truth = 0
    n_det = [0] * len(detectors)
    n_match = [0] * len(detectors)
    for frame, truth in scene:
        outs = [d.detect(frame.image) for d in detectors]
        if frame.index < warmup:  # empty warm-up frames plus a few frames of settling
            continue
        n_truth += len(truth.boxes)
        for k, out in enumerate(outs):
            n_det[k] += len(out)
            n_match[k] += _matches(out.xyxy, truth.boxes)
    assert n_truth > 150
    return [(m / n_truth, m / max(n, 1)) for m, n in zip(n_match, n_det, strict=True)]


def test_detections_match_synthetic_truth():
    scene = SyntheticScene(
        SceneConfig(width=320, height=240, n_frames=110, n_objects=4, seed=0, empty_frames=20)
    )
    raw = BlobConfig(open_size=0, close_size=0, merge_gap=-1, fill_holes=False, min_area=1)
    (recall, precision), (_, raw_precision) = _score(
        scene, [MotionDetector("mog2", history=100), MotionDetector("mog2", raw, history=100)]
    )
    # measured 0.916 / 0.959 (seed 0); every truth box counts, even a sliver at the border
    assert recall > 0.85, f"recall {recall:.3f}"
    assert precision > 0.85, f"precision {precision:.3f}"
    # without morphology and minimum area the speckle floods the output (measured 0.64)
    assert raw_precision < 0.75


def test_cast_shadows_are_not_detected_by_default():
    scene = SyntheticScene(
        SceneConfig(
            width=320, height=240, n_frames=110, n_objects=4, seed=0, empty_frames=20, shadows=True
        )
    )
    with_shadow = BlobConfig(include_shadow=True)
    (recall, precision), (_, shadow_precision) = _score(
        scene, [MotionDetector("mog2", history=100), MotionDetector("mog2", with_shadow, history=100)]
    )
    # measured 0.916 / 0.959 without shadows, 0.63 / 0.65 when MOG2's shadow pixels count
    assert recall > 0.85, f"recall {recall:.3f}"
    assert precision > 0.85, f"precision {precision:.3f}"
    assert shadow_precision < 0.8
