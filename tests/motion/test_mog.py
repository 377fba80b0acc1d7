"""Tests of livetrack.motion.mog (Stauffer & Grimson mixture of Gaussians) on synthetic scenes."""

from __future__ import annotations

import numpy as np
import pytest

from livetrack.errors import ConfigError, ModelError
from livetrack.eval.synthetic import pixel_precision_recall
from livetrack.motion.base import FOREGROUND
from livetrack.motion.mog import MixtureOfGaussians
from livetrack.motion.registry import MODELS
from livetrack.synth import SyntheticScene

_precision_recall = pixel_precision_recall


def test_registry_builds_mog():
    model = MODELS.build("mog", n_components=4)
    assert isinstance(model, MixtureOfGaussians) and model.n_components == 4


def test_accuracy_on_synthetic_scene():
    scene = SyntheticScene(n_frames=100, seed=0)
    p, r = _precision_recall(MixtureOfGaussians(), scene, start=scene.config.empty_frames)
    # measured: P = 1.000, R = 0.975
    assert p >= 0.99
    assert r >= 0.95


def test_adapts_to_gradual_illumination_change():
    # Brightness ramps by 35 % over 200 frames while objects keep moving.
    scene = SyntheticScene(
        n_frames=300, illumination="gradual", illumination_frame=150, illumination_ramp=200,
        enter_leave=False, seed=1,
    )
    model = MixtureOfGaussians()
    false_rate, tp, pos = [], 0, 0
    for i in range(len(scene)):
        image, truth = scene.render(i)
        fg = model.apply(image) == FOREGROUND
        if i >= 30:
            false_rate.append(np.count_nonzero(fg & ~truth.mask) / np.count_nonzero(~truth.mask))
            tp += np.count_nonzero(fg & truth.mask)
            pos += np.count_nonzero(truth.mask)
    assert scene.gain(299) == pytest.approx(1.35, rel=0.01)
    # measured: worst false-positive rate 0.019 (during the ramp), 0.000 at the end, recall 0.951
    assert max(false_rate) <= 0.04
    assert np.mean(false_rate[-30:]) <= 0.005
    assert tp / pos >= 0.93


def test_multimodal_background_needs_several_components():
    # A pixel flickering between two grey levels is background for K = 3, not for K = 1.
    rng = np.random.default_rng(0)
    levels = (np.uint8(60), np.uint8(180))

    def fg_fraction(k: int) -> float:
        model = MixtureOfGaussians(n_components=k)
        out = []
        for _ in range(300):
            base = levels[int(rng.random() < 0.5)]
            image = np.clip(base + rng.normal(0.0, 2.0, (60, 80, 3)), 0, 255).astype(np.uint8)
            out.append(np.mean(model.apply(image) == FOREGROUND))
        return float(np.mean(out[200:]))

    assert fg_fraction(3) <= 0.01  # measured 0.0
    assert fg_fraction(1) >= 0.3  # measured 0.58: one Gaussian cannot hold both levels


def test_background_estimate_and_gray_input():
    scene = SyntheticScene(n_frames=60, seed=3)
    model = MixtureOfGaussians()
    gray_model = MixtureOfGaussians()
    for i in range(len(scene)):
        image, truth = scene.render(i)
        model.apply(image)
        gray_mask = gray_model.apply(image.mean(axis=2).astype(np.uint8))
    bg = model.background()
    assert bg.shape == image.shape and bg.dtype == np.uint8
    assert np.abs(bg.astype(float) - truth.background).mean() < 3.0
    assert gray_mask.shape == image.shape[:2]
    assert gray_model.background().shape == image.shape[:2]


def test_reset_and_errors():
    model = MixtureOfGaussians()
    with pytest.raises(ModelError, match="apply"):
        model.background()
    frame = np.full((20, 30, 3), 90, np.uint8)
    for _ in range(50):
        assert np.count_nonzero(model.apply(frame)) == 0
    # A sudden bright square is foreground, and stays so for a few frames.
    moved = frame.copy()
    moved[5:15, 5:15] = 250
    for _ in range(3):
        assert np.all(model.apply(moved)[7:13, 7:13] == FOREGROUND)
    with pytest.raises(ModelError, match="reset"):
        model.apply(np.zeros((21, 30, 3), np.uint8))
    model.reset()
    assert model.apply(np.zeros((21, 30, 3), np.uint8)).shape == (21, 30)


@pytest.mark.parametrize(
    "params",
    [
        {"n_components": 0},
        {"learning_rate": 0.0},
        {"background_ratio": 1.5},
        {"match_sigma": -1.0},
        {"initial_weight": 1.0},
        {"post_median": 2},
    ],
)
def test_invalid_parameters_raise_config_error(params):
    with pytest.raises(ConfigError, match="mog"):
        MixtureOfGaussians(**params)
