"""Fast mean shift on the difference image: integral-image moments, mode seeking, tracking."""

from __future__ import annotations

import cv2
import numpy as np
import pytest

from livetrack.errors import ConfigError, ModelError
from livetrack.eval.sot import box_iou, evaluate_sot
from livetrack.track.single.fast_meanshift import (
    FastMeanShiftTracker,
    integral_moments,
    link_modes,
    seek_modes,
    window_moments,
)
from livetrack.track.single.registry import SINGLE_TRACKERS


def _smooth(rng: np.random.Generator, h: int, w: int, cells: int) -> np.ndarray:
    small = rng.random((cells, cells, 3)).astype(np.float32)
    return cv2.resize(small, (w, h), interpolation=cv2.INTER_CUBIC)


def render(
    n: int, box0=(60, 50, 88, 90), velocity=(2.0, 1.0), stop_at: int | None = None, seed: int = 0
):
    """A red/yellow textured target moving over a static muted background; exact boxes.

    From frame ``stop_at`` on the target stands still.
    """
    rng = np.random.default_rng(seed)
    h, w = 180, 260
    bg = (60 + 110 * _smooth(rng, h, w, 14) + 25 * rng.random((h, w, 3))).astype(np.float32)
    bg[..., 2] *= 0.6
    mix = np.clip(_smooth(rng, 40, 28, 6)[..., :1] * 1.4 - 0.2, 0, 1)
    tex = np.array([30, 30, 210], np.float32) * (1 - mix) + np.array([40, 200, 240]) * mix
    x0, y0, x1, y1 = box0
    frames, boxes = [], []
    for t in range(n):
        k = t if stop_at is None else min(t, stop_at)
        bx, by = int(round(x0 + velocity[0] * k)), int(round(y0 + velocity[1] * k))
        img = bg.copy()
        img[by : by + (y1 - y0), bx : bx + (x1 - x0)] = tex
        frames.append(np.clip(img + rng.normal(0, 2, img.shape), 0, 255).astype(np.uint8))
        boxes.append([bx, by, bx + (x1 - x0), by + (y1 - y0)])
    return frames, np.array(boxes, np.float64)


def track(tracker, frames, boxes):
    tracker.init(frames[0], boxes[0])
    results = [tracker.update(f) for f in frames[1:]]
    return results, box_iou(np.array([r.box for r in results], np.float64), boxes[1:])


def test_integral_moments_equal_brute_force():
    rng = np.random.default_rng(3)
    weight = rng.random((37, 53))
    integrals = integral_moments(weight)
    cx = rng.uniform(-5, 58, 200)
    cy = rng.uniform(-5, 42, 200)
    ax, ay = 6.3, 4.7
    m00, m10, m01, area = window_moments(integrals, cx, cy, ax, ay)
    ys, xs = np.mgrid[0:37, 0:53]
    for i in range(cx.size):  # brute force over a few windows (test only)
        x0, x1 = np.clip(np.rint([cx[i] - ax, cx[i] + ax]), 0, 53).astype(int)
        y0, y1 = np.clip(np.rint([cy[i] - ay, cy[i] + ay]), 0, 37).astype(int)
        block = weight[y0:y1, x0:x1]
        assert m00[i] == pytest.approx(block.sum(), abs=1e-9)
        assert m10[i] == pytest.approx((block * (xs[y0:y1, x0:x1] + 0.5)).sum(), abs=1e-8)
        assert m01[i] == pytest.approx((block * (ys[y0:y1, x0:x1] + 0.5)).sum(), abs=1e-8)
        assert area[i] == (x1 - x0) * (y1 - y0)
    assert np.any(area == 0) and np.any(area == 12 * 10)  # windows outside and fully inside


def test_seek_modes_climbs_to_blob_centroids_and_links_them():
    weight = np.zeros((80, 100))
    weight[20:30, 10:24] = 1.0  # centroid (17, 25)
    weight[50:66, 60:70] = 0.5  # centroid (65, 58)
    integrals = integral_moments(weight)
    sx = np.array([12.0, 22.0, 15.0, 68.0, 58.0])
    sy = np.array([22.0, 28.0, 31.0, 50.0, 64.0])
    mx, my, dens = seek_modes(integrals, sx, sy, 8.0, 8.0, eps=0.01)
    assert np.allclose(mx[:3], 17.0, atol=0.6) and np.allclose(my[:3], 25.0, atol=0.6)
    assert np.allclose(mx[3:], 65.0, atol=0.6) and np.allclose(my[3:], 58.0, atol=0.6)
    lx, ly, ld = link_modes(mx, my, dens, 8.0, 8.0)
    assert lx.size == 2 and ld[0] > ld[1]  # densest first
    assert abs(lx[0] - 17) < 0.6 and abs(lx[1] - 65) < 0.6


@pytest.mark.parametrize("motion", ["frame_difference", "background_difference"])
def test_follows_moving_target(motion):
    frames, boxes = render(40)
    results, ious = track(FastMeanShiftTracker(motion=motion), frames, boxes)
    assert ious.min() > 0.6 and ious.mean() > 0.75, ious
    assert all(r.ok for r in results)


def test_pure_motion_follows_a_moving_target():
    frames, boxes = render(40)
    _, ious = track(FastMeanShiftTracker(color_weight=0.0), frames, boxes)
    assert ious.mean() > 0.4, ious  # the frame-difference mode lags half a step behind


def test_colour_cue_keeps_a_static_target():
    frames, boxes = render(45, stop_at=15)
    results, ious = track(FastMeanShiftTracker(), frames, boxes)
    assert ious[20:].min() > 0.7 and all(r.ok for r in results[20:])
    motion_only, _ = track(FastMeanShiftTracker(color_weight=0.0), frames, boxes)
    assert not any(r.ok for r in motion_only[20:])  # no motion, no mode: lost


def test_modes_are_reported_in_image_coordinates():
    frames, boxes = render(10)
    tracker = FastMeanShiftTracker()
    results, _ = track(tracker, frames, boxes)
    box = results[-1].box
    centre = ((box[0] + box[2]) / 2, (box[1] + box[3]) / 2)
    assert tracker.modes.shape[1] == 3
    d = np.hypot(tracker.modes[:, 0] - centre[0], tracker.modes[:, 1] - centre[1])
    assert d.min() < 1e-3  # the box is float32


def test_bad_input():
    for kwargs, word in [
        ({"motion": "flow"}, "motion"),
        ({"color_weight": 1.5}, "color_weight"),
        ({"motion_scale": 0}, "motion_scale"),
        ({"n_samples": 0}, "n_samples"),
        ({"search_factor": 0.5}, "search_factor"),
    ]:
        with pytest.raises(ConfigError, match=word):
            FastMeanShiftTracker(**kwargs)
    with pytest.raises(ConfigError, match="2-D"):
        integral_moments(np.zeros((4, 4, 3)))
    tracker = FastMeanShiftTracker()
    tracker.init(np.zeros((40, 40, 3), np.uint8), (5, 5, 15, 15))
    with pytest.raises(ModelError, match="frame size changed"):
        tracker.update(np.zeros((50, 40, 3), np.uint8))


def test_registry_builds_it():
    tracker = SINGLE_TRACKERS.build("fast_meanshift", motion="background_difference")
    assert isinstance(tracker, FastMeanShiftTracker)


def test_otb_crossing_prefix_floor(shared_data):
    seq = shared_data / "sot" / "otb" / "Crossing"
    if not (seq / "img").is_dir():
        pytest.skip(f"OTB Crossing not found under {seq}")
    r = evaluate_sot(seq, FastMeanShiftTracker(), max_frames=40)
    assert r.frames == 39
    assert r.auc > 0.55, r.auc  # 0.71 measured
