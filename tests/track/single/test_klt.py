"""livetrack.track.single.klt: median flow with forward-backward and NCC filtering."""

from __future__ import annotations

import cv2
import numpy as np
import pytest

from livetrack.errors import ConfigError
from livetrack.eval.sot import box_iou, evaluate_sot
from livetrack.track.single.klt import MedianFlowTracker, patch_ncc
from livetrack.track.single.registry import SINGLE_TRACKERS


def _texture(rng: np.random.Generator, h: int, w: int, cells: int, lo: int, hi: int) -> np.ndarray:
    small = rng.integers(lo, hi, (cells, cells, 3)).astype(np.uint8)
    return cv2.resize(small, (w, h), interpolation=cv2.INTER_CUBIC)


def _target(rng: np.random.Generator) -> np.ndarray:
    """A smooth, corner-rich texture that Lucas-Kanade tracks well."""
    return cv2.GaussianBlur(cv2.resize(rng.integers(0, 256, (10, 10, 3)).astype(np.uint8), (80, 96),
                                       interpolation=cv2.INTER_NEAREST), (5, 5), 1.5)


def _sequence(n: int = 30, zoom: float = 1.0, seed: int = 0) -> tuple[list[np.ndarray], np.ndarray]:
    """Target moving right and bobbing on a smooth background, growing to ``zoom``; exact boxes."""
    rng = np.random.default_rng(seed)
    bg = _texture(rng, 240, 320, 10, 60, 160)
    target = _target(rng)
    frames, boxes = [], []
    for t in range(n):
        s = 1.0 + (zoom - 1.0) * t / (n - 1)
        tw, th = int(round(40 * s)), int(round(48 * s))
        x0 = int(round(110 + 2.0 * t - tw / 2))
        y0 = int(round(120 + 8.0 * np.sin(t / 6.0) - th / 2))
        img = bg.copy()
        img[y0 : y0 + th, x0 : x0 + tw] = cv2.resize(target, (tw, th), interpolation=cv2.INTER_AREA)
        frames.append(img)
        boxes.append((x0, y0, x0 + tw, y0 + th))
    return frames, np.array(boxes, np.float64)


def test_registry_builds_it_and_documents_every_parameter():
    assert SINGLE_TRACKERS.factory("klt") is MedianFlowTracker
    params = SINGLE_TRACKERS.describe("klt")
    assert params and all(p.doc for p in params), [p.name for p in params if not p.doc]


def test_patch_ncc():
    rng = np.random.default_rng(1)
    img = cv2.GaussianBlur(rng.integers(0, 256, (60, 60)).astype(np.uint8), (5, 5), 1.0)
    pts = np.array([[20.0, 20.0], [30.5, 25.25], [40.0, 35.0]])
    np.testing.assert_allclose(patch_ncc(img, pts, img, pts, 9), 1.0, atol=1e-5)
    np.testing.assert_allclose(patch_ncc(img, pts, 255 - img, pts, 9), -1.0, atol=1e-5)
    shifted = np.roll(img, 3, axis=1)
    np.testing.assert_allclose(patch_ncc(img, pts, shifted, pts + [3, 0], 9), 1.0, atol=1e-5)
    assert patch_ncc(np.full((30, 30), 9, np.uint8), pts[:1] / 2, img, pts[:1], 7)[0] == 0.0


def test_follows_translation_and_a_1_3x_zoom():
    frames, boxes = _sequence(n=30, zoom=1.3)
    trk = MedianFlowTracker()
    trk.init(frames[0], boxes[0])
    out = [trk.update(f) for f in frames[1:]]
    assert all(r.ok for r in out)
    ious = box_iou(np.array([r.box for r in out], np.float64), boxes[1:])
    assert ious.min() > 0.8, ious
    ratio = (out[-1].box[2] - out[-1].box[0]) / (boxes[0, 2] - boxes[0, 0])
    assert 1.22 < ratio < 1.38


def test_forward_backward_error_rejects_points_on_an_occluder():
    frames, boxes = _sequence(n=2)
    a = frames[0]
    b = frames[1].copy()
    # a textured occluder appears over the left third of the target in the second frame only
    x1, y1, x2, y2 = boxes[1].astype(int)
    occ_x2 = x1 + (x2 - x1) // 3
    b[y1 - 5 : y2 + 5, x1 - 8 : occ_x2] = _texture(np.random.default_rng(7), y2 - y1 + 10,
                                                   occ_x2 - x1 + 8, 6, 0, 255)
    trk = MedianFlowTracker(grid=12)
    trk.init(a, boxes[0])
    r = trk.update(b)
    assert r.ok
    p0 = trk.points0
    # points whose true position in frame 2 is under the occluder
    true1 = p0 + (boxes[1, :2] - boxes[0, :2])
    covered = true1[:, 0] < occ_x2 - 1
    assert covered.sum() >= 12
    assert not trk.inliers[covered].any()
    assert trk.inliers[~covered].sum() >= 10
    np.testing.assert_allclose(r.box, boxes[1], atol=1.0)


def test_reports_lost_on_an_unrelated_frame():
    frames, boxes = _sequence(n=3)
    trk = MedianFlowTracker()
    trk.init(frames[0], boxes[0])
    good = trk.update(frames[1])
    assert good.ok and good.score > 0.5
    noise = np.random.default_rng(3).integers(0, 256, frames[0].shape).astype(np.uint8)
    lost = trk.update(noise)
    assert not lost.ok and trk.fb_error > trk.max_fb_error
    np.testing.assert_array_equal(lost.box, good.box)


@pytest.mark.parametrize(
    "kwargs, match",
    [({"grid": 1}, "grid"), ({"win_size": 2}, "win_size"), ({"max_fb_error": 0}, "max_fb_error"),
     ({"min_points": 1}, "min_points"), ({"max_level": -1}, "max_level")],
)
def test_bad_parameters_raise(kwargs, match):
    with pytest.raises(ConfigError, match=match):
        MedianFlowTracker(**kwargs)


def test_real_data_floor(shared_data):
    seq = shared_data / "sot" / "otb" / "Football1"
    if not seq.is_dir():
        pytest.skip(f"{seq} is absent")
    r = evaluate_sot(seq, MedianFlowTracker(), max_frames=30)
    assert r.mean_iou > 0.65, r.as_dict()
