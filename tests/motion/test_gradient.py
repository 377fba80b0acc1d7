"""Tests of livetrack.motion.gradient: gradient model and colour-gradient fusion (Javed 2002)."""

from __future__ import annotations

from functools import cache

import numpy as np
import pytest

from livetrack.errors import ConfigError, ModelError
from livetrack.motion.base import FOREGROUND
from livetrack.motion.gradient import (
    ColorGradientFusion,
    GradientModel,
    gradient_confidence,
    sobel_gradient,
)
from livetrack.motion.registry import MODELS
from livetrack.motion.running_gaussian import RunningGaussian
from livetrack.synth import SyntheticScene

CHANGE = 80  # frame of the illumination change


@cache
def _frames(illumination: str) -> tuple:
    scene = SyntheticScene(
        n_frames=140, seed=3, illumination=illumination, illumination_frame=CHANGE
    )
    return tuple(scene.render(i) for i in range(len(scene)))


def _scores(model, illumination: str, start: int = CHANGE - 10) -> dict[str, float]:
    tp = fp = fn = 0
    for i, (image, truth) in enumerate(_frames(illumination)):
        fg = model.apply(image) == FOREGROUND
        if i >= start:
            tp += np.count_nonzero(fg & truth.mask)
            fp += np.count_nonzero(fg & ~truth.mask)
            fn += np.count_nonzero(~fg & truth.mask)
    p, r = tp / max(tp + fp, 1), tp / max(tp + fn, 1)
    return {"precision": p, "recall": r, "f": 2 * p * r / max(p + r, 1e-12)}


# -- pure functions ------------------------------------------------------------


def test_gradient_confidence_magnitude_and_orientation_ramps():
    one = np.ones((1, 1), np.float32)
    # |7 - 4| / 1 = 3 sigma, ramp 2..4 -> 50
    assert gradient_confidence(7 * one, 0 * one, 4 * one, 0 * one, one)[0, 0] == pytest.approx(50.0)
    # same magnitude 10, rotated by 45 degrees, ramp 30..60 -> 50
    c, s = 10 * np.cos(np.pi / 4), 10 * np.sin(np.pi / 4)
    assert gradient_confidence(c * one, s * one, 10 * one, 0 * one, one)[0, 0] == pytest.approx(
        50.0, abs=1e-3
    )
    # a weak gradient (below min_magnitude sigmas) has no orientation: rotation does not count
    assert gradient_confidence(0 * one, 2 * one, 2 * one, 0 * one, one)[0, 0] == 0.0


def test_sobel_gradient_of_a_ramp_in_grey_levels_per_pixel():
    x = np.arange(40, dtype=np.float32)
    image = np.tile(50 + 2 * x, (30, 1)).astype(np.uint8)
    gx, gy = sobel_gradient(image, smooth=0.0, log_domain=False)
    np.testing.assert_allclose(gx[5:-5, 5:-5], 2.0, atol=1e-4)
    np.testing.assert_allclose(gy[5:-5, 5:-5], 0.0, atol=1e-4)


def test_log_domain_gradient_ignores_a_global_gain():
    rng = np.random.default_rng(0)
    image = np.clip(rng.normal(120, 30, (40, 40)), 60, 180).astype(np.uint8)
    bright = np.clip(image * 1.3, 0, 255).astype(np.uint8)
    strong = np.hypot(*sobel_gradient(image, log_domain=False)) > 10
    ratio_log = np.hypot(*sobel_gradient(bright)) / np.maximum(
        np.hypot(*sobel_gradient(image)), 1e-6
    )
    ratio_lin = np.hypot(*sobel_gradient(bright, log_domain=False)) / np.maximum(
        np.hypot(*sobel_gradient(image, log_domain=False)), 1e-6
    )
    assert np.median(ratio_log[strong]) == pytest.approx(1.0, abs=0.05)  # measured 1.02
    assert np.median(ratio_lin[strong]) == pytest.approx(1.3, abs=0.03)


def test_fuse_keeps_regions_outlined_by_gradient_change_and_rejects_the_rest():
    model = ColorGradientFusion(support_radius=1)
    colour = np.zeros((60, 60), np.uint8)
    colour[10:20, 10:20] = 255  # an object: its outline shows gradient change
    colour[35:55, 30:55] = 255  # a lighting change: no gradient change
    grad = np.zeros((60, 60), np.float32)
    grad[9:21, 9:21] = 100.0
    grad[12:18, 12:18] = 0.0  # only the outline ring changed
    fused, rejected = model.fuse(colour, grad)
    assert fused[10:20, 10:20].all() and not fused[35:55, 30:55].any()
    assert rejected[35:55, 30:55].all() and not rejected[10:20, 10:20].any()


# -- GradientModel ------------------------------------------------------------


def test_gradient_model_on_a_plain_scene():
    s = _scores(GradientModel(), "none")
    assert s["precision"] >= 0.78  # measured 0.810 (edges spread one pixel outside objects)
    assert s["recall"] >= 0.94  # measured 0.971 (outlines closed and filled)


@pytest.mark.parametrize("illumination", ["sudden", "gradual"])
def test_gradient_model_is_insensitive_to_global_illumination_change(illumination):
    s = _scores(GradientModel(), illumination)
    assert s["precision"] >= 0.78  # measured 0.810 (sudden), 0.807 (gradual)
    assert s["recall"] >= 0.93  # measured 0.967, 0.954
    linear = _scores(GradientModel(log_domain=False), illumination)
    assert linear["precision"] < 0.45  # measured 0.20 (sudden), 0.34 (gradual)


# -- ColorGradientFusion ------------------------------------------------------


def test_fusion_on_a_plain_scene_is_as_good_as_colour_alone():
    s = _scores(ColorGradientFusion(), "none")
    assert s["f"] >= 0.98  # measured 0.993
    assert s["f"] >= _scores(RunningGaussian(), "none")["f"] - 0.01


@pytest.mark.parametrize(
    ("illumination", "f_floor", "recall_floor"),
    [("sudden", 0.94, 0.95), ("gradual", 0.88, 0.93)],  # measured F 0.970, 0.907; R 0.983, 0.954
)
def test_fusion_survives_illumination_change_where_colour_alone_fails(
    illumination, f_floor, recall_floor
):
    fusion = _scores(ColorGradientFusion(), illumination)
    colour = _scores(RunningGaussian(), illumination)
    assert fusion["f"] >= f_floor
    assert fusion["recall"] >= recall_floor
    assert colour["precision"] < 0.05  # measured 0.011, 0.010: the whole frame turns foreground


def test_fusion_relearns_the_lighting_change():
    model = ColorGradientFusion()
    frames = _frames("sudden")
    fp = []
    for image, truth in frames:
        fg = model.apply(image) == FOREGROUND
        fp.append(np.count_nonzero(fg & ~truth.mask))
    # measured: 297 false-positive pixels at the change, 29 twelve frames later, 0 from 20 on
    assert max(fp[CHANGE + 30 :]) < 50  # measured 0
    assert model.rejected_fraction < 0.5


def test_background_errors_and_reset():
    for model in (GradientModel(), ColorGradientFusion()):
        with pytest.raises(ModelError):
            model.background()
        model.apply(np.zeros((8, 8, 3), np.uint8))
        assert model.background().shape == (8, 8, 3)
        model.reset()
        with pytest.raises(ModelError):
            model.background()
    with pytest.raises(ModelError):
        GradientModel().confidence_map(np.zeros((8, 8), np.uint8))


@pytest.mark.parametrize(
    "factory",
    [
        lambda: GradientModel(alpha=0.0),
        lambda: GradientModel(angle_low=70.0, angle_high=60.0),
        lambda: GradientModel(close_size=4),
        lambda: ColorGradientFusion(min_support=1.5),
        lambda: ColorGradientFusion(relearn_alpha=0.0),
    ],
)
def test_invalid_parameters_raise_config_error(factory):
    with pytest.raises(ConfigError):
        factory()


def test_registered_names():
    assert isinstance(MODELS.build("gradient"), GradientModel)
    assert isinstance(MODELS.build("gaussian_gradient", min_support=0.5), ColorGradientFusion)
