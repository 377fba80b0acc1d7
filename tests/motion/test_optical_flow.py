"""Tests of livetrack.motion.optical_flow (Farneback flow-magnitude mask) on synthetic scenes."""

from __future__ import annotations

import cv2
import numpy as np
import pytest

from livetrack.errors import ConfigError, ModelError
from livetrack.motion.base import FOREGROUND
from livetrack.motion.optical_flow import FarnebackFlow
from livetrack.motion.registry import MODELS
from livetrack.synth import SyntheticScene

STATIC = (slice(20, 60), slice(130, 190))  # rows, cols of a textured patch that never moves


def _static_texture() -> np.ndarray:
    rng = np.random.default_rng(11)
    return rng.integers(0, 256, (40, 60, 3), dtype=np.uint8)


def test_registry_builds_flow():
    model = MODELS.build("flow", threshold=2.0)
    assert isinstance(model, FarnebackFlow) and model.threshold == 2.0


def test_detects_moving_objects_not_a_static_one():
    scene = SyntheticScene(n_frames=80, seed=0)
    texture = _static_texture()
    model = FarnebackFlow()
    tp = fp = fn = 0
    static_flagged = []
    for i in range(len(scene)):
        image, truth = scene.render(i)
        image = image.copy()
        truth_mask = truth.mask.copy()
        image[STATIC] = texture  # a static, strongly textured object pasted on every frame
        truth_mask[STATIC] = False
        fg = model.apply(image) == FOREGROUND
        if i >= scene.config.empty_frames:
            static_flagged.append(np.mean(fg[STATIC]))
            tp += np.count_nonzero(fg & truth_mask)
            fp += np.count_nonzero(fg & ~truth_mask)
            fn += np.count_nonzero(~fg & truth_mask)
    # measured: recall 0.986, precision 0.264 (flow bleeds beyond the object over flat
    # background), static patch 0.000 flagged
    assert tp / (tp + fn) >= 0.95
    assert tp / (tp + fp) >= 0.2
    assert np.mean(static_flagged) <= 0.01


def test_threshold_is_in_full_resolution_pixels():
    # A texture shifted by 3 px per frame: foreground with threshold 1.5, not with 6,
    # whatever the downscale factor.
    rng = np.random.default_rng(2)
    texture = cv2.GaussianBlur(rng.integers(0, 256, (120, 400, 3), dtype=np.uint8), (0, 0), 2.0)
    for scale in (1.0, 0.5):
        low, high = FarnebackFlow(threshold=1.5, scale=scale), FarnebackFlow(threshold=6.0, scale=scale)
        for k in range(6):
            frame = np.ascontiguousarray(texture[:, 3 * k : 3 * k + 160])
            m_low, m_high = low.apply(frame), high.apply(frame)
        centre = (slice(30, 90), slice(40, 120))
        assert np.mean(m_low[centre] == FOREGROUND) >= 0.9, scale
        assert np.mean(m_high[centre] == FOREGROUND) <= 0.1, scale


def test_background_is_running_mean_of_still_pixels():
    scene = SyntheticScene(n_frames=60, n_objects=0, seed=3)
    model = FarnebackFlow(background_rate=0.2)
    with pytest.raises(ModelError, match="apply"):
        model.background()
    first = model.apply(scene.render(0)[0])
    assert np.count_nonzero(first) == 0  # no flow before a second frame
    for i in range(1, len(scene)):
        image, truth = scene.render(i)
        model.apply(image)
    bg = model.background()
    assert bg.shape == image.shape and bg.dtype == np.uint8
    assert np.abs(bg.astype(float) - truth.background).mean() < 2.0


def test_gray_input_and_reset():
    model = FarnebackFlow()
    frame = np.full((48, 64), 100, np.uint8)
    assert model.apply(frame).shape == (48, 64)
    assert model.background().shape == (48, 64)
    model.reset()
    assert model.apply(np.zeros((30, 40, 3), np.uint8)).shape == (30, 40)


@pytest.mark.parametrize(
    "params",
    [{"threshold": 0.0}, {"scale": 0.0}, {"scale": 1.5}, {"poly_n": 6}, {"levels": 0}, {"post_median": 2}],
)
def test_invalid_parameters_raise_config_error(params):
    with pytest.raises(ConfigError, match="flow"):
        FarnebackFlow(**params)
