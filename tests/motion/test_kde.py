"""Tests of livetrack.motion.kde (Elgammal et al. kernel density) on synthetic scenes."""

from __future__ import annotations

import numpy as np
import pytest

from livetrack.errors import ConfigError, ModelError
from livetrack.eval.synthetic import pixel_precision_recall
from livetrack.motion.base import FOREGROUND
from livetrack.motion.kde import KernelDensity
from livetrack.motion.registry import MODELS
from livetrack.synth import SyntheticScene

_precision_recall = pixel_precision_recall


def _stopping_object(model: KernelDensity, n: int = 120, start: int = 10) -> list[float]:
    """Fraction of a square flagged foreground per frame; the square appears at ``start`` and stays."""
    scene = SyntheticScene(n_objects=0, n_frames=n, seed=2)
    rows, cols = slice(100, 140), slice(150, 200)
    out = []
    for i in range(n):
        image = scene.render(i)[0].copy()
        if i >= start:
            image[rows, cols] = (40, 200, 230)
        out.append(float(np.mean(model.apply(image)[rows, cols] == FOREGROUND)))
    return out


def test_registry_builds_kde():
    model = MODELS.build("kde", n_samples=10)
    assert isinstance(model, KernelDensity) and model.n_samples == 10


def test_accuracy_on_synthetic_scene():
    scene = SyntheticScene(n_frames=100, seed=0)
    p, r = _precision_recall(KernelDensity(), scene, start=scene.config.empty_frames)
    # measured: P = 1.000, R = 0.999
    assert p >= 0.99
    assert r >= 0.98


def test_selective_update_keeps_a_stopped_object_foreground():
    # Pure selective update: the square never enters the sample buffer.
    kept = _stopping_object(KernelDensity(absorb_frames=0))
    assert min(kept[11:]) >= 0.95  # measured 0.998 on every frame
    # Blind update (training phase over the whole run) absorbs it within N * interval frames.
    blind = _stopping_object(KernelDensity(absorb_frames=0, training_frames=10**6))
    assert blind[11] >= 0.95 and max(blind[60:]) <= 0.02  # measured 0.998, then 0.0
    # The long-term rule absorbs it after absorb_frames frames of foreground, not before.
    absorbed = _stopping_object(KernelDensity(absorb_frames=40))
    assert min(absorbed[11:45]) >= 0.95
    assert max(absorbed[90:]) <= 0.02  # measured 0.0 from frame 80


def test_bandwidth_follows_the_median_absolute_deviation():
    # Static scene with Gaussian noise sigma = 4: sigma = m / (0.68 sqrt 2) should recover ~4.
    # Blind training fills the buffer with real noisy samples (with a floor of 0.5 and
    # selective update from frame 2, the copies of frame 1 would reject every later frame).
    scene = SyntheticScene(n_objects=0, n_frames=60, noise_sigma=4.0, seed=1)
    model = KernelDensity(min_sigma=0.5, training_frames=60)
    for i in range(len(scene)):
        model.apply(scene.render(i)[0])
    sigma = model.bandwidth()
    assert sigma.shape == (240, 320, 3)
    assert np.median(sigma) == pytest.approx(4.0, rel=0.15)  # measured 4.16


def test_chromaticity_suppresses_cast_shadows():
    def shadow_rate(model: KernelDensity) -> tuple[float, float]:
        scene = SyntheticScene(n_frames=80, shadows=True, seed=0)
        shadow = flagged = tp = pos = 0
        for i in range(len(scene)):
            image, truth = scene.render(i)
            fg = model.apply(image) == FOREGROUND
            if i >= 20:
                shadow += np.count_nonzero(truth.shadow)
                flagged += np.count_nonzero(fg & truth.shadow)
                tp += np.count_nonzero(fg & truth.mask)
                pos += np.count_nonzero(truth.mask)
        return flagged / shadow, tp / pos

    rgb_shadow, _ = shadow_rate(KernelDensity())
    chroma_shadow, chroma_recall = shadow_rate(KernelDensity(chromaticity=True))
    assert rgb_shadow >= 0.9  # measured 0.985: BGR sees a shadow as change
    assert chroma_shadow <= 0.01  # measured 0.0002
    assert chroma_recall >= 0.95  # measured 0.980


def test_gray_input_background_and_reset():
    scene = SyntheticScene(n_frames=30, n_objects=0, seed=4)
    model = KernelDensity(n_samples=8)
    for i in range(len(scene)):
        image, truth = scene.render(i)
        gray = image.mean(axis=2).astype(np.uint8)
        mask = model.apply(gray)
    assert mask.shape == gray.shape and mask.dtype == np.uint8
    assert np.count_nonzero(mask) == 0
    bg = model.background()
    assert bg.shape == gray.shape
    assert np.abs(bg.astype(float) - truth.background.mean(axis=2)).mean() < 4.0
    model.reset()
    with pytest.raises(ModelError):
        model.background()
    # After reset a new frame size is accepted.
    assert model.apply(np.zeros((10, 12, 3), np.uint8)).shape == (10, 12)


def test_first_frame_is_background_and_shape_change_is_refused():
    model = KernelDensity()
    frame = np.full((20, 30, 3), 90, np.uint8)
    assert np.count_nonzero(model.apply(frame)) == 0
    with pytest.raises(ModelError, match="reset"):
        model.apply(np.zeros((21, 30, 3), np.uint8))


@pytest.mark.parametrize(
    "params",
    [
        {"n_samples": 2},
        {"threshold": 0.0},
        {"sample_interval": 0},
        {"min_sigma": 5.0, "max_sigma": 2.0},
        {"absorb_frames": -1},
        {"post_median": 4},
        {"training_frames": -3},
    ],
)
def test_invalid_parameters_raise_config_error(params):
    with pytest.raises(ConfigError, match="kde"):
        KernelDensity(**params)
