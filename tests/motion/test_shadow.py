"""Tests of livetrack.motion.shadow (Cucchiara et al. HSV shadow suppression)."""

from __future__ import annotations

from functools import cache

import numpy as np
import pytest

from livetrack.errors import ConfigError
from livetrack.motion.base import BACKGROUND, FOREGROUND, SHADOW, BackgroundModel
from livetrack.motion.registry import build_model
from livetrack.motion.running_gaussian import RunningGaussian
from livetrack.motion.shadow import ShadowSuppression, shadow_mask
from livetrack.synth import SyntheticScene

START = 40


@cache
def _frames(seed: int, n_objects: int) -> tuple:
    scene = SyntheticScene(n_frames=120, seed=seed, n_objects=n_objects, shadows=True)
    return tuple(scene.render(i) for i in range(len(scene)))


def _shadow_scores(model, seed: int, n_objects: int) -> dict[str, float]:
    marked = shadows = tp = fn = fp = 0
    for i, (image, truth) in enumerate(_frames(seed, n_objects)):
        mask = model.apply(image)
        if i < START:
            continue
        marked += np.count_nonzero((mask == SHADOW) & truth.shadow)
        shadows += np.count_nonzero(truth.shadow)
        fg = mask == FOREGROUND
        tp += np.count_nonzero(fg & truth.mask)
        fn += np.count_nonzero(~fg & truth.mask)
        fp += np.count_nonzero(fg & ~truth.mask)
    return {"shadow": marked / shadows, "recall": tp / (tp + fn), "precision": tp / (tp + fp)}


def test_shadow_rule_on_hand_made_pixels():
    bg = np.full((1, 5, 3), (60, 120, 100), np.uint8)
    img = bg.copy()
    img[0, 0] = (36, 72, 60)  # V ratio 0.6, same hue and saturation: shadow
    img[0, 1] = (200, 40, 40)  # another colour: not a shadow
    img[0, 2] = (12, 24, 20)  # ratio 0.2: too dark for alpha = 0.5
    img[0, 3] = (58, 116, 97)  # ratio 0.97: above beta = 0.93, just noise
    img[0, 4] = (60, 72, 60)  # ratio 0.6 but saturation dropped by 0.33
    assert shadow_mask(img, bg).tolist() == [[True, False, False, False, False]]


def test_hue_difference_wraps_around_the_circle():
    # Hues 350 and 10 degrees (both reds) are 20 degrees apart, not 340.
    bg = np.array([[[43, 0, 255]]], np.uint8)  # hue ~350
    img = np.array([[[0, 25, 150]]], np.uint8)  # hue ~10, darker
    assert shadow_mask(img, bg, tau_h=25.0, tau_s=0.2)[0, 0]
    assert not shadow_mask(img, bg, tau_h=5.0, tau_s=0.2)[0, 0]


def test_only_foreground_pixels_become_shadow():
    class Fixed(BackgroundModel):
        name = "fixed"

        def _apply(self, image):
            mask = np.zeros(image.shape[:2], np.uint8)
            mask[:, :2] = FOREGROUND
            return mask

        def _reset(self):
            pass

        def background(self):
            return np.full((2, 4, 3), (60, 120, 100), np.uint8)

    image = np.full((2, 4, 3), (36, 72, 60), np.uint8)  # a shadow everywhere
    mask = ShadowSuppression(Fixed()).apply(image)
    assert np.all(mask[:, :2] == SHADOW) and np.all(mask[:, 2:] == BACKGROUND)


@pytest.mark.parametrize(("seed", "n_objects"), [(5, 4), (6, 6)])
def test_marks_most_cast_shadows_and_keeps_the_objects(seed, n_objects):
    plain = _shadow_scores(RunningGaussian(), seed, n_objects)
    wrapped = _shadow_scores(ShadowSuppression(RunningGaussian()), seed, n_objects)
    assert plain["shadow"] == 0.0
    assert plain["precision"] < 0.8  # measured 0.733, 0.751: the shadows count as foreground
    assert wrapped["shadow"] >= 0.9  # measured 0.939, 0.950
    assert wrapped["recall"] >= plain["recall"] - 0.01  # measured 0.993 vs 0.993, 0.995 vs 0.995
    assert wrapped["precision"] >= 0.97  # measured 0.983, 0.988


def test_wrapper_plumbing():
    model = build_model("gaussian", shadows=True)
    assert isinstance(model, ShadowSuppression) and model.name == "gaussian+shadows"
    image = np.full((6, 6, 3), 90, np.uint8)
    assert not model.apply(image).any()  # first frame: no background yet, passes through
    np.testing.assert_array_equal(model.background(), image)
    model.reset()
    assert model.model.mean is None


@pytest.mark.parametrize(
    "kwargs", [dict(alpha=0.9, beta=0.8), dict(beta=1.2), dict(tau_s=2.0), dict(tau_h=200.0)]
)
def test_invalid_parameters_raise_config_error(kwargs):
    with pytest.raises(ConfigError):
        ShadowSuppression(RunningGaussian(), **kwargs)
    with pytest.raises(ConfigError):
        ShadowSuppression("gaussian")
