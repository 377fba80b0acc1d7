"""livetrack.track.single.particle: colour particle filter (Pérez et al. 2002)."""

from __future__ import annotations

import cv2
import numpy as np
import pytest

from livetrack.errors import ConfigError
from livetrack.eval.sot import box_iou, evaluate_sot
from livetrack.track.single.particle import ParticleFilterTracker, systematic_resample
from livetrack.track.single.registry import SINGLE_TRACKERS


def _sequence(n: int = 40, zoom: float = 1.0, occlude: bool = False,
              seed: int = 0) -> tuple[list[np.ndarray], np.ndarray]:
    """A red/yellow textured target on a muted green-gray textured background; exact boxes.

    The target grows linearly to ``zoom`` times its size; with ``occlude`` a gray bar
    hides about half of it for five frames mid-way.
    """
    rng = np.random.default_rng(seed)
    h, w = 240, 320
    small = rng.integers(0, 40, (12, 16, 3)).astype(np.uint8) + np.array([70, 100, 80], np.uint8)
    bg = cv2.add(cv2.resize(small, (w, h), interpolation=cv2.INTER_CUBIC),
                 rng.integers(0, 15, (h, w, 3)).astype(np.uint8))
    palette = np.array([[30, 30, 220], [40, 200, 240], [20, 90, 200]], np.uint8)  # BGR
    target = cv2.resize(palette[rng.integers(0, 3, (6, 5))], (40, 48), interpolation=cv2.INTER_NEAREST)
    frames, boxes = [], []
    for t in range(n):
        s = 1.0 + (zoom - 1.0) * t / (n - 1)
        tw, th = int(round(40 * s)), int(round(48 * s))
        cx, cy = 100 + 3.0 * t, 120 + 15.0 * np.sin(t / 7.0)
        x0, y0 = int(round(cx - tw / 2)), int(round(cy - th / 2))
        img = bg.copy()
        img[y0 : y0 + th, x0 : x0 + tw] = cv2.resize(target, (tw, th), interpolation=cv2.INTER_NEAREST)
        if occlude and n // 2 <= t < n // 2 + 5:
            img[:, int(cx) - 12 : int(cx) + 12] = 128
        frames.append(img)
        boxes.append((x0, y0, x0 + tw, y0 + th))
    return frames, np.array(boxes, np.float64)


def _track(trk, frames, boxes):
    trk.init(frames[0], boxes[0])
    out = [trk.update(f) for f in frames[1:]]
    return out, box_iou(np.array([r.box for r in out], np.float64), boxes[1:])


def test_registry_builds_it_and_documents_every_parameter():
    assert SINGLE_TRACKERS.factory("particle") is ParticleFilterTracker
    params = SINGLE_TRACKERS.describe("particle")
    assert params and all(p.doc for p in params), [p.name for p in params if not p.doc]


def test_systematic_resampling_keeps_counts_within_one_of_n_times_weight():
    rng = np.random.default_rng(0)
    w = rng.random(50) ** 3
    idx = systematic_resample(w, rng)
    counts = np.bincount(idx, minlength=50)
    expected = 50 * w / w.sum()
    assert counts.sum() == 50 and np.all(np.abs(counts - expected) < 1.0 + 1e-9)
    assert np.all(np.diff(idx) >= 0)


def test_vectorised_histograms_match_a_direct_count():
    frames, boxes = _sequence(n=2)
    trk = ParticleFilterTracker(samples=8)
    trk.init(frames[0], boxes[0])
    states = np.array([[120.0, 120.0, 1.0, 0, 0], [60.5, 80.25, 1.3, 0, 0], [5.0, 5.0, 0.8, 0, 0]])
    hists, rings = trk._histograms(frames[0], states)
    bins = trk._bin_image(frames[0])
    for st, hist, ring in zip(states, hists, rings, strict=True):
        px = st[0] + 40 * st[2] * trk._gx
        py = st[1] + 48 * st[2] * trk._gy
        xi, yi = np.floor(px).astype(int), np.floor(py).astype(int)
        inside = (xi >= 0) & (xi < 320) & (yi >= 0) & (yi < 240)
        for part, got in ((trk._inner, hist), (~trk._inner, ring)):
            sel = inside & part
            direct = np.zeros(trk._nb)
            np.add.at(direct, bins[yi[sel], xi[sel]], trk._kernel[sel])
            np.testing.assert_allclose(got, direct / direct.sum(), atol=1e-12)
    assert trk._inner.sum() == 64


def test_follows_a_coloured_target_through_scale_change():
    frames, boxes = _sequence(n=40, zoom=1.3)
    out, ious = _track(ParticleFilterTracker(seed=1), frames, boxes)
    assert all(r.ok for r in out)
    assert ious.mean() > 0.8, ious
    ratio = (out[-1].box[2] - out[-1].box[0]) / 40
    assert 1.15 < ratio < 1.45
    # without the surround term a box shrunk inside the uniform-coloured target is as likely
    out0, ious0 = _track(ParticleFilterTracker(seed=1, ring_weight=0.0), frames, boxes)
    assert (out0[-1].box[2] - out0[-1].box[0]) / 40 < 1.1 and ious0.mean() < ious.mean() - 0.1


def test_same_seed_same_boxes_other_seed_other_boxes():
    frames, boxes = _sequence(n=15)
    a, _ = _track(ParticleFilterTracker(seed=3), frames, boxes)
    b, _ = _track(ParticleFilterTracker(seed=3), frames, boxes)
    c, ious_c = _track(ParticleFilterTracker(seed=4), frames, boxes)
    ba, bb, bc = (np.array([r.box for r in x]) for x in (a, b, c))
    np.testing.assert_array_equal(ba, bb)
    assert not np.array_equal(ba, bc)
    assert ious_c.mean() > 0.6


def test_survives_a_brief_occluder():
    frames, boxes = _sequence(n=40, occlude=True)
    out, ious = _track(ParticleFilterTracker(seed=0), frames, boxes)
    assert ious[-8:].mean() > 0.7, ious
    assert ious.mean() > 0.7


def test_reports_lost_when_the_colours_vanish():
    frames, boxes = _sequence(n=5)
    trk = ParticleFilterTracker()
    trk.init(frames[0], boxes[0])
    good = trk.update(frames[1])
    assert good.ok and good.score > 0.8
    gray = np.full_like(frames[0], 90)
    lost = trk.update(gray)
    assert not lost.ok and lost.score < trk.min_similarity
    np.testing.assert_array_equal(lost.box, good.box)


def test_gray_input():
    frames, boxes = _sequence(n=20)
    gray = [cv2.cvtColor(f, cv2.COLOR_BGR2GRAY) for f in frames]
    _, ious = _track(ParticleFilterTracker(), gray, boxes)
    assert ious.mean() > 0.5


@pytest.mark.parametrize(
    "kwargs, match",
    [({"n_particles": 1}, "n_particles"), ({"motion": "teleport"}, "motion"),
     ({"position_std": -1}, "position_std"), ({"lambda_": 0}, "lambda_"),
     ({"samples": 1}, "samples"), ({"learning_rate": 2}, "learning_rate"),
     ({"min_scale": 2.0}, "min_scale")],
)
def test_bad_parameters_raise(kwargs, match):
    with pytest.raises(ConfigError, match=match):
        ParticleFilterTracker(**kwargs)


def test_real_data_floor(shared_data):
    seq = shared_data / "sot" / "vot2015" / "ball1"
    if not seq.is_dir():
        pytest.skip(f"{seq} is absent")
    r = evaluate_sot(seq, ParticleFilterTracker(), max_frames=30)
    assert r.mean_iou > 0.6, r.as_dict()
