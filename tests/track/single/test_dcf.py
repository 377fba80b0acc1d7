"""livetrack.track.single.dcf: KCF + colour histograms + DSST scale."""

from __future__ import annotations

import cv2
import numpy as np
import pytest

from livetrack.errors import ConfigError
from livetrack.eval.sot import box_iou, evaluate_sot
from livetrack.track.single.dcf import DCFTracker, color_name_table, fhog
from livetrack.track.single.registry import SINGLE_TRACKERS


def _texture(rng: np.random.Generator, h: int, w: int, cells: int, lo: int, hi: int) -> np.ndarray:
    small = rng.integers(lo, hi, (cells, cells, 3)).astype(np.uint8)
    return cv2.resize(small, (w, h), interpolation=cv2.INTER_CUBIC)


def _sequence(n: int = 40, zoom: float = 1.0, occlude: bool = False, seed: int = 0,
              size: tuple[int, int] = (240, 320)) -> tuple[list[np.ndarray], np.ndarray]:
    """A blocky colourful target moving on a smooth muted background; exact xyxy boxes.

    The target's size grows linearly to ``zoom`` times its first size; with ``occlude`` a
    textured gray bar covers about half of it for six frames mid-way.
    """
    rng = np.random.default_rng(seed)
    h, w = size
    bg = _texture(rng, h, w, 12, 60, 160)
    bg = cv2.add(bg, rng.integers(0, 20, (h, w, 3)).astype(np.uint8))
    target = cv2.resize(rng.integers(0, 256, (6, 5, 3)).astype(np.uint8), (50, 60),
                        interpolation=cv2.INTER_NEAREST)
    frames, boxes = [], []
    for t in range(n):
        s = 1.0 + (zoom - 1.0) * t / (n - 1)
        tw, th = int(round(40 * s)), int(round(48 * s))
        cx = 110 + 2.0 * t
        cy = 120 + 12.0 * np.sin(t / 8.0)
        x0, y0 = int(round(cx - tw / 2)), int(round(cy - th / 2))
        img = bg.copy()
        img[y0 : y0 + th, x0 : x0 + tw] = cv2.resize(target, (tw, th), interpolation=cv2.INTER_AREA)
        if occlude and n // 2 <= t < n // 2 + 6:
            bar = _texture(np.random.default_rng(99), h, 24, 4, 90, 110)
            bx = int(round(cx))
            img[:, bx - 12 : bx + 12] = bar
        frames.append(img)
        boxes.append((x0, y0, x0 + tw, y0 + th))
    return frames, np.array(boxes, np.float64)


def _track(trk, frames, boxes):
    trk.init(frames[0], boxes[0])
    out = [trk.update(f) for f in frames[1:]]
    ious = box_iou(np.array([r.box for r in out], np.float64), boxes[1:])
    return out, ious


def test_registry_builds_it_and_documents_every_parameter():
    assert SINGLE_TRACKERS.factory("dcf") is DCFTracker
    assert isinstance(SINGLE_TRACKERS.build("dcf", padding=1.0), DCFTracker)
    params = SINGLE_TRACKERS.describe("dcf")
    assert params and all(p.doc for p in params), [p.name for p in params if not p.doc]


def test_fhog_shape_and_contrast_invariance():
    rng = np.random.default_rng(0)
    img = cv2.GaussianBlur(rng.random((32, 48)).astype(np.float32), (5, 5), 1.0)
    f = fhog(img, 4)
    assert f.shape == (8, 12, 31) and f.dtype == np.float32
    # block normalisation: a contrast change leaves the features (nearly) unchanged
    np.testing.assert_allclose(fhog(img * 3.0, 4), f, atol=2e-3)
    assert fhog(np.stack([img, img]), 4).shape == (2, 8, 12, 31)
    # flat patch -> no gradient energy
    assert np.abs(fhog(np.full((16, 16), 7.0, np.float32), 4)).max() < 1e-6
    with pytest.raises(ConfigError, match="multiple of the cell size"):
        fhog(np.zeros((30, 32), np.float32), 4)


def test_color_name_table_is_a_distribution_and_names_primaries():
    t = color_name_table(32)
    assert t.shape == (32**3, 11)
    np.testing.assert_allclose(t.sum(axis=1), 1.0, atol=1e-5)

    def name(b, g, r):
        return int(np.argmax(t[((b >> 3) * 32 + (g >> 3)) * 32 + (r >> 3)]))

    assert name(0, 0, 0) == 0  # black
    assert name(255, 255, 255) == 9  # white
    assert name(40, 150, 50) == 4  # green (BGR)
    assert name(30, 30, 210) == 8  # red (BGR)


@pytest.mark.parametrize("shift", [(8, -4), (6, 5)])
def test_filter_response_peaks_at_the_true_shift(shift):
    frames, boxes = _sequence(n=2)
    img = frames[0]
    box = np.array([100, 96, 132, 128], np.float64)  # 32 x 32: window 80 -> template 80, 4 px cells
    trk = DCFTracker(padding=1.5, template_size=80, n_scales=0, color_merge=0.0)
    trk.init(img, box)
    dx, dy = shift
    moved = np.roll(img, (dy, dx), axis=(0, 1))
    r = trk.update(moved)
    gh, gw = trk.response.shape
    assert (gh, gw) == (20, 20)
    iy, ix = np.unravel_index(np.argmax(trk.response), trk.response.shape)
    # 4 px per cell; a half-cell shift may round either way
    assert abs((iy - gh // 2) * 4 - dy) <= 2 and abs((ix - gw // 2) * 4 - dx) <= 2
    np.testing.assert_allclose(r.box, box + [dx, dy, dx, dy], atol=0.75)
    assert r.ok and 0 < r.score <= 1 and trk.psr > 10


def test_follows_translation_and_scale_of_a_1_3x_zoom():
    frames, boxes = _sequence(n=40, zoom=1.3)
    out, ious = _track(DCFTracker(), frames, boxes)
    assert ious.mean() > 0.8 and ious.min() > 0.6
    width_ratio = (out[-1].box[2] - out[-1].box[0]) / (boxes[0, 2] - boxes[0, 0])
    assert 1.2 < width_ratio < 1.4
    # without scale estimation the box keeps its size, and the overlap at the end suffers
    out0, ious0 = _track(DCFTracker(n_scales=0), frames, boxes)
    np.testing.assert_allclose(out0[-1].box[2] - out0[-1].box[0], 40, atol=1e-3)
    assert ious[-5:].mean() > ious0[-5:].mean() + 0.1


def test_a_large_target_is_tracked_on_the_same_small_template():
    frames, boxes = _sequence(n=20, zoom=1.2)
    big = [cv2.resize(f, None, fx=4, fy=4, interpolation=cv2.INTER_LINEAR) for f in frames]
    small_trk, big_trk = DCFTracker(), DCFTracker()
    _, ious_small = _track(small_trk, frames, boxes)
    _, ious_big = _track(big_trk, big, boxes * 4)
    assert big_trk.response.shape == small_trk.response.shape  # cost independent of target size
    assert ious_big.min() > 0.85 and abs(ious_big.mean() - ious_small.mean()) < 0.05


def test_survives_a_brief_occluder():
    frames, boxes = _sequence(n=40, occlude=True)
    out, ious = _track(DCFTracker(), frames, boxes)
    assert ious[-10:].min() > 0.85, ious
    assert ious.mean() > 0.85


def test_reports_lost_when_the_target_vanishes():
    frames, boxes = _sequence(n=12)
    trk = DCFTracker()
    trk.init(frames[0], boxes[0])
    for f in frames[1:10]:
        assert trk.update(f).ok
    last = trk.update(frames[10]).box
    # a uniform frame: no peak stands out of the sidelobes
    r = trk.update(np.full_like(frames[0], 100))
    assert not r.ok
    np.testing.assert_array_equal(r.box, last)


def test_gray_input_and_determinism():
    frames, boxes = _sequence(n=20)
    gray = [cv2.cvtColor(f, cv2.COLOR_BGR2GRAY) for f in frames]
    a, ious = _track(DCFTracker(), gray, boxes)
    b, _ = _track(DCFTracker(), gray, boxes)
    assert ious.mean() > 0.7
    np.testing.assert_array_equal(np.array([r.box for r in a]), np.array([r.box for r in b]))


@pytest.mark.parametrize(
    "kwargs, match",
    [
        ({"padding": -1}, "padding"),
        ({"template_size": 8}, "template_size"),
        ({"min_template_size": 128}, "min_template_size"),
        ({"learning_rate": 0}, "learning_rate"),
        ({"color_merge": 1.5}, "color_merge"),
        ({"hist_bins": 30}, "hist_bins"),
        ({"scale_step": 1.0}, "scale_step"),
        ({"n_scales": -2}, "n_scales"),
        ({"lost_peak_ratio": 1.0}, "lost_peak_ratio"),
        ({"color": "rgb"}, "color"),
    ],
)
def test_bad_parameters_raise(kwargs, match):
    with pytest.raises(ConfigError, match=match):
        DCFTracker(**kwargs)


def test_update_before_init_raises():
    with pytest.raises(ConfigError, match="init"):
        DCFTracker().update(np.zeros((50, 50, 3), np.uint8))


@pytest.mark.parametrize(
    "name, frames, floor",
    [
        ("otb/Crossing", 60, 0.7),
        ("vot2015/ball1", 40, 0.7),
        # the person passes behind a sign around frame 55 while the camera pans: the slow
        # default learning rates keep the person (0.71); KCF/Staple rates adopt the sign (0.43)
        ("otb/Human3_first199", 90, 0.55),
    ],
)
def test_real_data_floor(shared_data, name, frames, floor):
    seq = shared_data / "sot" / name
    if not seq.is_dir():
        pytest.skip(f"{seq} is absent")
    r = evaluate_sot(seq, DCFTracker(), max_frames=frames)
    assert r.mean_iou > floor, r.as_dict()
