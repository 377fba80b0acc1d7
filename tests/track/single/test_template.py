"""Template-matching tracker: synthetic scenes with exact boxes, policies, errors, OTB floor."""

from __future__ import annotations

import cv2
import numpy as np
import pytest

from livetrack.errors import ConfigError, ModelError
from livetrack.eval.sot import evaluate_sot
from livetrack.track.single.registry import SINGLE_TRACKERS
from livetrack.track.single.template import TemplateTracker, sample_patch


def _smooth(rng: np.random.Generator, h: int, w: int, cells: int) -> np.ndarray:
    small = rng.random((cells, cells, 3)).astype(np.float32)
    return cv2.resize(small, (w, h), interpolation=cv2.INTER_CUBIC)


def _texture(seed: int, h: int = 40, w: int = 28, inverted: bool = False) -> np.ndarray:
    """A saturated red/yellow textured target (BGR float32); ``inverted`` swaps the colours."""
    rng = np.random.default_rng(seed)
    mix = np.clip(_smooth(rng, h, w, 6)[..., :1] * 1.4 - 0.2, 0, 1)
    if inverted:
        mix = 1 - mix
    a, b = np.array([30, 30, 210], np.float32), np.array([40, 200, 240], np.float32)
    return a * (1 - mix) + b * mix


def render(
    n: int,
    box0=(60, 50, 88, 90),
    velocity=(2.0, 1.0),
    growth: float = 1.0,
    textures=None,
    occluder=None,
    seed: int = 0,
):
    """Frames and exact xyxy boxes of a textured target moving over a textured background.

    ``growth``: per-frame size factor; ``textures(t)``: target texture at frame t;
    ``occluder(t)``: an xyxy box drawn in flat gray over everything, or None.
    """
    rng = np.random.default_rng(seed)
    h, w = 180, 260
    bg = (60 + 110 * _smooth(rng, h, w, 14) + 25 * rng.random((h, w, 3))).astype(np.float32)
    bg[..., 2] *= 0.6  # muted, greenish: unlike the target
    x0, y0, x1, y1 = box0
    frames, boxes = [], []
    for t in range(n):
        tex = textures(t) if textures is not None else _texture(1)
        s = growth**t
        tw, th = int(round((x1 - x0) * s)), int(round((y1 - y0) * s))
        cx = (x0 + x1) / 2 + velocity[0] * t
        cy = (y0 + y1) / 2 + velocity[1] * t
        bx, by = int(round(cx - tw / 2)), int(round(cy - th / 2))
        img = bg.copy()
        img[by : by + th, bx : bx + tw] = cv2.resize(tex, (tw, th), interpolation=cv2.INTER_LINEAR)
        if occluder is not None and occluder(t) is not None:
            ox0, oy0, ox1, oy1 = occluder(t)
            img[oy0:oy1, ox0:ox1] = 128
        frames.append(np.clip(img + rng.normal(0, 2, img.shape), 0, 255).astype(np.uint8))
        boxes.append([bx, by, bx + tw, by + th])
    return frames, np.array(boxes, np.float32)


def iou(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    a, b = np.atleast_2d(a), np.atleast_2d(b)
    ix = np.clip(np.minimum(a[:, 2], b[:, 2]) - np.maximum(a[:, 0], b[:, 0]), 0, None)
    iy = np.clip(np.minimum(a[:, 3], b[:, 3]) - np.maximum(a[:, 1], b[:, 1]), 0, None)
    inter = ix * iy
    area = lambda r: (r[:, 2] - r[:, 0]) * (r[:, 3] - r[:, 1])  # noqa: E731
    return inter / (area(a) + area(b) - inter)


def track(tracker, frames, boxes):
    tracker.init(frames[0], boxes[0])
    results = [tracker.update(f) for f in frames[1:]]
    out = np.array([r.box for r in results])
    return results, iou(out, boxes[1:])


@pytest.mark.parametrize("method", ["ncc", "ssd"])
@pytest.mark.parametrize("update", ["fixed", "adaptive", "drift_corrected"])
def test_follows_translating_target(method, update):
    frames, boxes = render(40)
    results, ious = track(TemplateTracker(method=method, update=update), frames, boxes)
    assert ious.min() > 0.8, ious
    assert all(r.ok for r in results)
    assert all(0 <= r.score <= 1 for r in results)


def test_multi_scale_follows_growth():
    frames, boxes = render(40, box0=(40, 40, 68, 80), velocity=(1.0, 0.5), growth=1.02)
    _, ious = track(TemplateTracker(), frames, boxes)
    _, fixed_ious = track(TemplateTracker(scales=(1.0,)), frames, boxes)
    assert ious[-5:].min() > 0.75, ious
    assert ious[-5:].mean() > fixed_ious[-5:].mean() + 0.15


def test_occluder_stops_updates_and_reports_lost():
    # A flat gray bar covers the target completely on frames 15..19.
    def occluder(t):
        return (40, 20, 180, 150) if 15 <= t < 20 else None

    frames, boxes = render(40, velocity=(1.0, 0.5), occluder=occluder)
    tracker = TemplateTracker(update="adaptive", learning_rate=1.0)
    tracker.init(frames[0], boxes[0])
    for f in frames[1:15]:
        tracker.update(f)
    before = tracker._template.copy()
    hidden = [tracker.update(f) for f in frames[15:20]]
    assert not any(r.ok for r in hidden)
    assert all(r.score < tracker.lost_threshold for r in hidden)
    assert np.array_equal(tracker._template, before)  # no update below the threshold
    assert np.array_equal(hidden[-1].box, hidden[0].box)  # last good box kept
    after = [tracker.update(f) for f in frames[20:]]
    assert all(r.ok for r in after[3:])
    assert iou(np.array([r.box for r in after[3:]]), boxes[23:]).min() > 0.7


def _rotated(angle: float, h: int = 40, w: int = 28) -> np.ndarray:
    """The target's texture turned by ``angle`` degrees inside its box (in-plane rotation)."""
    side = 64
    big = _texture(3, side, side)
    m = cv2.getRotationMatrix2D((side / 2, side / 2), angle, 1.0)
    turned = cv2.warpAffine(big, m, (side, side), flags=cv2.INTER_LINEAR)
    y0, x0 = (side - h) // 2, (side - w) // 2
    return turned[y0 : y0 + h, x0 : x0 + w]


def _turning(t: int) -> np.ndarray:
    return _rotated(float(np.clip(3.0 * (t - 5), 0, 90)))


def test_adaptive_follows_appearance_change_better_than_fixed():
    frames, boxes = render(50, textures=_turning)
    fixed_results, fixed = track(TemplateTracker(update="fixed"), frames, boxes)
    _, adaptive = track(TemplateTracker(update="adaptive"), frames, boxes)
    assert adaptive.min() > 0.8, adaptive
    assert min(r.score for r in fixed_results) < 0.6  # the first template matches ever worse
    assert adaptive[-15:].mean() > fixed[-15:].mean() + 0.3


def _sticker(n: int = 50, width: int = 16, fade=(6, 20), removed: int = 32):
    """A blue textured sticker fades in over the target's right part and is then removed."""
    frames, boxes = render(n)
    blue = _texture(9, 40, width)[..., ::-1]
    out = []
    for t, (f, b) in enumerate(zip(frames, boxes, strict=True)):
        f = f.astype(np.float32)
        a = float(np.clip((t - fade[0]) / (fade[1] - fade[0]), 0, 1)) if t < removed else 0.0
        x0, y0, x1, y1 = b.astype(int)
        f[y0:y1, x1 - width : x1] = (1 - a) * f[y0:y1, x1 - width : x1] + a * blue
        out.append(f.astype(np.uint8))
    return out, boxes


def test_drift_corrected_reanchors_to_first_template():
    # The adaptive template absorbs the sticker; once it is removed that template fits
    # the target badly and slides off it (drift), while drift_corrected sees the first
    # template match again, resets to it and stays on the target.
    frames, boxes = _sticker()
    tracker = TemplateTracker(update="drift_corrected")
    tracker.init(frames[0], boxes[0])
    ious, reset_to_first = [], []
    for f, b in zip(frames[1:], boxes[1:], strict=True):
        before = tracker.reanchor_count
        ious.append(iou(tracker.update(f).box, b)[0])
        if tracker.reanchor_count > before:
            reset_to_first.append(np.array_equal(tracker._template, tracker._first))
    assert len(reset_to_first) >= 1 and all(reset_to_first)
    ious = np.array(ious)
    assert ious.min() > 0.8, ious
    adaptive = TemplateTracker(update="adaptive")
    _, adaptive_ious = track(adaptive, frames, boxes)
    assert adaptive.reanchor_count == 0
    assert adaptive_ious[-15:].mean() < ious[-15:].mean() - 0.2


def test_sample_patch_identity_and_scaling():
    img = (np.arange(40 * 50, dtype=np.float32).reshape(40, 50) % 251).astype(np.uint8)
    patch = sample_patch(img, 25.0, 20.0, 1.0, 10, 8)
    assert np.array_equal(patch, img[16:24, 20:30].astype(np.float32))
    ramp = np.tile(np.arange(50, dtype=np.uint8) * 2, (40, 1))
    half = sample_patch(ramp, 25.0, 20.0, 2.0, 10, 8)
    assert np.allclose(np.diff(half[0]), 4.0)  # step 2 pixels along a slope of 2


def test_bad_input():
    with pytest.raises(ConfigError, match="method"):
        TemplateTracker(method="sad")
    with pytest.raises(ConfigError, match="update"):
        TemplateTracker(update="sometimes")
    with pytest.raises(ConfigError, match="scales"):
        TemplateTracker(scales=())
    with pytest.raises(ConfigError, match="lost_threshold"):
        TemplateTracker(lost_threshold=0.8, update_threshold=0.5)
    tracker = TemplateTracker()
    img = np.zeros((50, 50, 3), np.uint8)
    with pytest.raises(ConfigError, match="init"):
        tracker.update(img)
    with pytest.raises(ConfigError, match="empty box"):
        tracker.init(img, (10, 10, 10, 20))
    with pytest.raises(ConfigError, match="outside"):
        tracker.init(img, (60, 60, 70, 70))
    with pytest.raises(ModelError, match="uint8"):
        tracker.init(img.astype(np.float32), (10, 10, 20, 20))


def test_registry_builds_it():
    tracker = SINGLE_TRACKERS.build("ncc", method="ssd")
    assert isinstance(tracker, TemplateTracker) and tracker.method == "ssd"


def test_otb_crossing_prefix_floor(shared_data):
    seq = shared_data / "sot" / "otb" / "Crossing"
    if not (seq / "img").is_dir():
        pytest.skip(f"OTB Crossing not found under {seq}")
    r = evaluate_sot(seq, TemplateTracker(), max_frames=40)
    assert r.frames == 39
    assert r.auc > 0.7, r.auc  # 0.83 measured
