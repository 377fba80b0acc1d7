"""CamShift: synthetic colour blobs with exact boxes, the collapse/explosion guard, OTB floor."""

from __future__ import annotations

import cv2
import numpy as np
import pytest

from livetrack.errors import ConfigError
from livetrack.eval.sot import box_iou, evaluate_sot
from livetrack.track.single.camshift import CamShiftTracker
from livetrack.track.single.registry import SINGLE_TRACKERS


def _smooth(rng: np.random.Generator, h: int, w: int, cells: int) -> np.ndarray:
    small = rng.random((cells, cells, 3)).astype(np.float32)
    return cv2.resize(small, (w, h), interpolation=cv2.INTER_CUBIC)


def render(n: int, box0=(60, 50, 88, 90), velocity=(2.0, 1.0), growth: float = 1.0, seed: int = 0):
    """A saturated red/orange target over a muted gray-green textured background."""
    rng = np.random.default_rng(seed)
    h, w = 180, 260
    gray = 70 + 90 * _smooth(rng, h, w, 14)[..., :1]
    bg = np.concatenate([gray * 0.9, gray * 1.05, gray * 0.85], axis=2)  # low saturation
    mix = np.clip(_smooth(rng, 40, 28, 6)[..., :1] * 1.4 - 0.2, 0, 1)
    tex = np.array([30, 30, 210], np.float32) * (1 - mix) + np.array([20, 110, 230]) * mix
    x0, y0, x1, y1 = box0
    frames, boxes = [], []
    for t in range(n):
        s = growth**t
        tw, th = int(round((x1 - x0) * s)), int(round((y1 - y0) * s))
        cx, cy = (x0 + x1) / 2 + velocity[0] * t, (y0 + y1) / 2 + velocity[1] * t
        bx, by = int(round(cx - tw / 2)), int(round(cy - th / 2))
        img = bg.copy()
        img[by : by + th, bx : bx + tw] = cv2.resize(tex, (tw, th))
        frames.append(np.clip(img + rng.normal(0, 2, img.shape), 0, 255).astype(np.uint8))
        boxes.append([bx, by, bx + tw, by + th])
    return frames, np.array(boxes, np.float64)


def track(tracker, frames, boxes):
    tracker.init(frames[0], boxes[0])
    results = [tracker.update(f) for f in frames[1:]]
    return results, box_iou(np.array([r.box for r in results], np.float64), boxes[1:])


@pytest.mark.parametrize("channels", ["h", "hs"])
@pytest.mark.parametrize("background", ["ratio", "contrast", "none"])
def test_follows_colour_blob(channels, background):
    frames, boxes = render(40)
    results, ious = track(CamShiftTracker(channels=channels, background=background), frames, boxes)
    assert ious.min() > 0.6 and ious.mean() > 0.75, ious
    assert all(r.ok for r in results)


def test_size_follows_growth():
    frames, boxes = render(40, box0=(40, 40, 68, 80), velocity=(1.0, 0.5), growth=1.02)
    results, ious = track(CamShiftTracker(), frames, boxes)
    assert ious[-5:].min() > 0.7, ious
    area = (results[-1].box[2] - results[-1].box[0]) * (results[-1].box[3] - results[-1].box[1])
    assert area > 1.8 * 28 * 40  # truth: x2.2


def test_uncalibrated_extent_is_too_large():
    frames, boxes = render(20)
    _, calibrated = track(CamShiftTracker(), frames, boxes)
    raw, _ = track(
        CamShiftTracker(calibrate_size=False, max_area=10.0, max_area_change=10.0), frames, boxes
    )
    w = raw[-1].box[2] - raw[-1].box[0]
    assert w > 1.1 * (boxes[-1, 2] - boxes[-1, 0])  # +-2 sigma of a flat blob exceeds it
    assert calibrated.mean() > 0.75


def test_guard_rejects_explosion_and_collapse_and_keeps_box():
    frames, boxes = render(20)
    tracker = CamShiftTracker()
    tracker.init(frames[0], boxes[0])
    for f in frames[1:10]:
        good = tracker.update(f)
    assert good.ok
    window = tracker._window
    # Explosion: the whole frame turns the target's colour.
    flood = np.zeros_like(frames[10])
    flood[:] = (30, 30, 210)
    r = tracker.update(flood)
    assert not r.ok and np.array_equal(r.box, good.box) and tracker._window == window
    # Collapse: the target vanishes (only the low-saturation background is left).
    empty = frames[10].copy()
    x0, y0, x1, y1 = boxes[10].astype(int)
    empty[y0:y1, x0:x1] = frames[0][5 : 5 + y1 - y0, 5 : 5 + x1 - x0]
    r = tracker.update(empty)
    assert not r.ok and np.array_equal(r.box, good.box)
    # The target is back: tracking resumes.
    r = tracker.update(frames[11])
    assert r.ok and box_iou(np.array([r.box], np.float64), boxes[11:12])[0] > 0.6


def test_low_saturation_and_dark_pixels_are_masked():
    frames, boxes = render(2)
    tracker = CamShiftTracker(channels="h")
    tracker.init(frames[0], boxes[0])
    img = np.zeros((10, 30, 3), np.uint8)
    img[:, :10] = (30, 30, 210)  # the target's red
    img[:, 10:20] = (110, 110, 120)  # reddish hue but nearly gray
    img[:, 20:] = (3, 3, 20)  # red hue but too dark
    prob = tracker.back_projection(img)
    assert prob[:, :10].min() > 0
    assert prob[:, 10:].max() == 0


def test_bad_input():
    for kwargs, word in [
        ({"channels": "rgb"}, "channels"),
        ({"hue_bins": 1}, "hue_bins"),
        ({"background": "x"}, "background"),
        ({"min_area": 2.0}, "min_area"),
        ({"min_value": 200, "max_value": 100}, "min_value"),
        ({"max_iter": 0}, "max_iter"),
    ]:
        with pytest.raises(ConfigError, match=word):
            CamShiftTracker(**kwargs)
    tracker = CamShiftTracker()
    with pytest.raises(ConfigError, match="init"):
        tracker.update(np.zeros((20, 20, 3), np.uint8))
    with pytest.raises(ConfigError, match="empty box"):
        tracker.init(np.zeros((20, 20, 3), np.uint8), (5, 5, 5.5, 10))


def test_registry_builds_it():
    tracker = SINGLE_TRACKERS.build("camshift", channels="h")
    assert isinstance(tracker, CamShiftTracker) and tracker.channels == "h"


def test_vot_ball1_prefix_floor(shared_data):
    seq = shared_data / "sot" / "vot2015" / "ball1"
    if not (seq / "groundtruth.txt").is_file():
        pytest.skip(f"VOT2015 ball1 not found under {seq}")
    r = evaluate_sot(seq, CamShiftTracker(), max_frames=30)
    assert r.frames == 29
    assert r.auc > 0.45, r.auc
