"""Kernel mean shift and the colour-histogram helpers: synthetic scenes, unit checks, OTB floor."""

from __future__ import annotations

import cv2
import numpy as np
import pytest

from livetrack.errors import ConfigError, ModelError
from livetrack.eval.sot import box_iou, evaluate_sot
from livetrack.track.single.histograms import (
    background_weights,
    bhattacharyya,
    kernel_region,
    quantize,
    ring_histogram,
    weighted_histogram,
)
from livetrack.track.single.meanshift import MeanShiftTracker, mean_shift
from livetrack.track.single.registry import SINGLE_TRACKERS


def _smooth(rng: np.random.Generator, h: int, w: int, cells: int) -> np.ndarray:
    small = rng.random((cells, cells, 3)).astype(np.float32)
    return cv2.resize(small, (w, h), interpolation=cv2.INTER_CUBIC)


def render(
    n: int, box0=(60, 50, 88, 90), velocity=(2.0, 1.0), growth: float = 1.0, hide=(), seed: int = 0
):
    """A red/yellow textured target moving over a muted textured background; exact boxes.

    ``growth`` is the per-frame size factor; the target is not drawn on frames in ``hide``.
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
        s = growth**t
        tw, th = int(round((x1 - x0) * s)), int(round((y1 - y0) * s))
        cx, cy = (x0 + x1) / 2 + velocity[0] * t, (y0 + y1) / 2 + velocity[1] * t
        bx, by = int(round(cx - tw / 2)), int(round(cy - th / 2))
        img = bg.copy()
        if t not in hide:
            img[by : by + th, bx : bx + tw] = cv2.resize(tex, (tw, th))
        frames.append(np.clip(img + rng.normal(0, 2, img.shape), 0, 255).astype(np.uint8))
        boxes.append([bx, by, bx + tw, by + th])
    return frames, np.array(boxes, np.float64)


def track(tracker, frames, boxes):
    tracker.init(frames[0], boxes[0])
    results = [tracker.update(f) for f in frames[1:]]
    return results, box_iou(np.array([r.box for r in results], np.float64), boxes[1:])


@pytest.mark.parametrize("weighting", ["none", "bwh", "cbwh"])
def test_follows_translating_target(weighting):
    frames, boxes = render(40)
    results, ious = track(MeanShiftTracker(background_weighting=weighting), frames, boxes)
    assert ious.min() > 0.6 and ious.mean() > 0.75, ious
    assert all(r.ok and 0 <= r.score <= 1 for r in results)


@pytest.mark.parametrize("criterion", ["contrast", "bhattacharyya"])
def test_scale_adaptation_follows_growth(criterion):
    frames, boxes = render(45, box0=(50, 40, 78, 80), velocity=(1.5, 0.5), growth=1.015)
    results, ious = track(
        MeanShiftTracker(
            scale_criterion=criterion, scale_step=0.1, scale_bias=1.0, scale_smoothing=0.3
        ),
        frames,
        boxes,
    )
    _, fixed = track(MeanShiftTracker(scale_step=0), frames, boxes)
    width = results[-1].box[2] - results[-1].box[0]
    true_width = boxes[-1, 2] - boxes[-1, 0]
    assert width > 1.3 * (boxes[0, 2] - boxes[0, 0])  # it grew (truth: x1.9)
    assert abs(width - true_width) < 0.3 * true_width
    assert ious[-5:].mean() > fixed[-5:].mean() + 0.1


def test_default_scale_rule_prefers_the_fitting_window():
    # Bhattacharyya-ranked scales shrink inside a target of constant size; contrast does not.
    frames, boxes = render(40, velocity=(1.0, 0.5))
    size = {}
    for criterion in ("contrast", "bhattacharyya"):
        r, _ = track(
            MeanShiftTracker(scale_criterion=criterion, scale_step=0.1, scale_bias=1.0),
            frames,
            boxes,
        )
        size[criterion] = (r[-1].box[2] - r[-1].box[0]) * (r[-1].box[3] - r[-1].box[1])
    true_area = (boxes[-1, 2] - boxes[-1, 0]) * (boxes[-1, 3] - boxes[-1, 1])
    assert abs(size["contrast"] / true_area - 1) < abs(size["bhattacharyya"] / true_area - 1)


def test_lost_when_target_vanishes_keeps_box():
    frames, boxes = render(20, velocity=(1.0, 0.0), hide=range(10, 20))
    tracker = MeanShiftTracker()
    results, _ = track(tracker, frames, boxes)
    assert all(r.ok for r in results[:9])
    hidden = results[10:]
    assert not any(r.ok for r in hidden)
    assert all(r.score < tracker.min_score for r in hidden)
    assert np.array_equal(hidden[0].box, hidden[-1].box) and np.array_equal(
        hidden[0].box, results[8].box
    )


def test_mean_shift_converges_to_blob_centre():
    img = np.full((100, 120, 3), (90, 140, 90), np.uint8)
    img[30:60, 50:70] = (20, 20, 220)  # centre (60, 45)
    bins = quantize(img, 16)
    region = kernel_region(img.shape, 60.0, 45.0, 10.0, 15.0)
    q = weighted_histogram(bins[region.rows, region.cols], region.kernel, 16**3)
    cx, cy, rho, it = mean_shift(bins, q, 54.0, 50.0, 10.0, 15.0, max_iter=100, eps=0.01)
    # Fixed points of the discrete-pixel iteration lie within a pixel of the true centre.
    assert abs(cx - 60) < 1.0 and abs(cy - 45) < 1.0, (cx, cy)
    assert rho > 0.99 and 1 < it < 100


def test_histogram_helpers():
    img = np.zeros((4, 4, 3), np.uint8)
    img[:, :2] = (255, 0, 0)
    img[:, 2:] = (0, 128, 255)
    bins = quantize(img, 4)
    assert bins[0, 0] == 3 * 16 and bins[0, 3] == 0 * 16 + 2 * 4 + 3
    assert quantize(np.array([[0, 63, 64, 255]], np.uint8), 4).tolist() == [[0, 0, 1, 3]]
    p = weighted_histogram(bins, None, 64)
    assert p.sum() == pytest.approx(1.0) and p[48] == pytest.approx(0.5)
    assert bhattacharyya(p, p) == pytest.approx(1.0)
    other = np.zeros(64)
    other[1] = 1.0
    assert bhattacharyya(p, other) == 0.0
    assert weighted_histogram(bins, np.zeros(bins.shape), 64).sum() == 0.0
    # v_u = min(o* / o_u, 1), o* the smallest non-zero o_u; absent colours weigh 1.
    v = background_weights(np.array([0.5, 0.25, 0.0, 0.25]))
    assert v.tolist() == [0.5, 1.0, 1.0, 1.0]


def test_kernel_region_is_epanechnikov_and_clipped():
    region = kernel_region((50, 60), 10.0, 20.0, 5.0, 8.0)
    k = region.kernel
    assert k.max() <= 1 and k.min() >= 0
    r2 = (region.dx / 5.0) ** 2 + (region.dy / 8.0) ** 2
    assert np.allclose(k, np.maximum(0, 1 - r2))
    edge = kernel_region((50, 60), 2.0, 2.0, 5.0, 5.0)
    assert edge.rows.start == 0 and edge.cols.start == 0 and edge.kernel.shape == (7, 7)
    outside = kernel_region((50, 60), -20.0, -20.0, 5.0, 5.0)
    assert outside.kernel.size == 0


def test_cbwh_downweights_colours_of_the_surround():
    img = np.full((60, 60, 3), (100, 160, 100), np.uint8)  # green surround
    img[20:40, 20:40] = (20, 20, 220)  # red target ...
    img[20:40, 20:26] = (100, 160, 100)  # ... whose box also holds some green
    img[14:16, 14:16] = (200, 60, 60)  # a rare blue in the ring sets o* (the smallest o_u)
    box = (20.0, 20.0, 40.0, 40.0)
    tracker = MeanShiftTracker(background_weighting="cbwh")
    tracker.init(img, box)
    red = quantize(np.array([[[20, 20, 220]]], np.uint8), 16)[0, 0]
    green = quantize(np.array([[[100, 160, 100]]], np.uint8), 16)[0, 0]
    assert tracker._q[green] / tracker._q[red] < 0.05 * tracker._q_raw[green] / tracker._q_raw[red]
    ring = ring_histogram(quantize(img, 16), img.shape, box, np.sqrt(3.0), 16**3)
    assert ring[green] > 0.9


def test_bad_input():
    for kwargs, word in [
        ({"bins": 1}, "bins"),
        ({"background_weighting": "x"}, "background"),
        ({"scale_step": 0.7}, "scale_step"),
        ({"scale_criterion": "x"}, "scale_c"),
        ({"min_score": 2.0}, "min_score"),
        ({"max_iter": 0}, "max_iter"),
    ]:
        with pytest.raises(ConfigError, match=word):
            MeanShiftTracker(**kwargs)
    tracker = MeanShiftTracker()
    img = np.zeros((40, 40, 3), np.uint8)
    with pytest.raises(ConfigError, match="init"):
        tracker.update(img)
    with pytest.raises(ConfigError, match="outside"):
        tracker.init(img, (50, 50, 60, 60))
    with pytest.raises(ModelError, match="shape"):
        tracker.init(np.zeros((40, 40, 4), np.uint8), (5, 5, 15, 15))


def test_gray_images_work():
    frames, boxes = render(20)
    gray = [cv2.cvtColor(f, cv2.COLOR_BGR2GRAY) for f in frames]
    _, ious = track(MeanShiftTracker(), gray, boxes)
    assert ious.mean() > 0.6


def test_registry_builds_it():
    tracker = SINGLE_TRACKERS.build("meanshift", bins=8)
    assert isinstance(tracker, MeanShiftTracker) and tracker.bins == 8


def test_otb_crossing_prefix_floor(shared_data):
    seq = shared_data / "sot" / "otb" / "Crossing"
    if not (seq / "img").is_dir():
        pytest.skip(f"OTB Crossing not found under {seq}")
    r = evaluate_sot(seq, MeanShiftTracker(), max_frames=40)
    assert r.frames == 39
    assert r.auc > 0.5, r.auc  # 0.61 measured
