"""Tests of livetrack.motion.illumination (global gain compensation in front of a model)."""

from __future__ import annotations

from functools import cache

import numpy as np
import pytest

from livetrack.errors import ConfigError
from livetrack.eval.synthetic import pixel_precision_recall
from livetrack.motion.illumination import IlluminationCompensation, estimate_gain
from livetrack.motion.registry import build_model
from livetrack.motion.running_gaussian import RunningGaussian
from livetrack.motion.temporal_median import ApproximateMedian
from livetrack.synth import SyntheticScene

CHANGE = 80


@cache
def _frames(illumination: str, gain: float) -> tuple:
    scene = SyntheticScene(
        n_frames=140,
        seed=3,
        illumination=illumination,
        illumination_frame=CHANGE,
        illumination_gain=gain,
    )
    return tuple(scene.render(i) for i in range(len(scene)))


def _precision_recall(model, frames, start: int = CHANGE - 10):
    return pixel_precision_recall(model, frames, start)


def test_estimate_gain_is_the_median_ratio_and_ignores_outliers():
    rng = np.random.default_rng(0)
    bg = rng.integers(40, 180, (50, 50, 3)).astype(np.uint8)
    img = np.clip(bg * 1.25, 0, 255).astype(np.uint8)
    img[:20] = 255  # 40 % of the pixels are an unrelated bright object
    valid = np.ones((50, 50), bool)
    valid[:10] = False
    assert estimate_gain(img, bg, valid, stride=1) == pytest.approx(1.25, abs=0.01)
    assert estimate_gain(bg, bg) == pytest.approx(1.0)
    # Too few usable pixels: no estimate, gain 1.
    dark = np.zeros((50, 50), np.uint8)
    assert estimate_gain(dark, dark) == 1.0


@pytest.mark.parametrize(
    ("illumination", "gain"), [("sudden", 1.35), ("gradual", 1.35), ("sudden", 0.7)]
)
def test_compensation_keeps_false_positives_low_where_the_plain_model_fails(illumination, gain):
    frames = _frames(illumination, gain)
    p_plain, _ = _precision_recall(RunningGaussian(), frames)
    compensated = IlluminationCompensation(RunningGaussian())
    p, r = _precision_recall(compensated, frames)
    assert p_plain < 0.05  # measured 0.010-0.011: every pixel changed
    assert p >= 0.98  # measured 1.000
    assert r >= 0.97  # measured 0.986
    assert compensated.gain == pytest.approx(gain, rel=0.03)


def test_compensation_works_for_another_model():
    p, r = _precision_recall(IlluminationCompensation(ApproximateMedian()), _frames("sudden", 1.35))
    assert p >= 0.98 and r >= 0.97  # measured 1.000, 0.986


def test_background_is_reported_at_the_current_brightness():
    model = IlluminationCompensation(RunningGaussian())
    frames = _frames("sudden", 1.35)
    for image, _ in frames[: CHANGE + 10]:
        model.apply(image)
    truth_bg = frames[CHANGE + 9][1].background.astype(float)
    reported = model.background().astype(float)
    inner = model.model.background().astype(float)
    ok = truth_bg < 240  # not saturated
    assert np.median(np.abs(reported - truth_bg)[ok]) < 3  # measured 0
    assert np.median(inner[ok] / np.maximum(truth_bg[ok], 1)) == pytest.approx(1 / 1.35, abs=0.03)


def test_frames_without_change_pass_unchanged():
    model = IlluminationCompensation(RunningGaussian())
    plain = RunningGaussian()
    for image, _ in _frames("sudden", 1.35)[:60]:
        np.testing.assert_array_equal(model.apply(image), plain.apply(image))
    assert abs(model.gain - 1.0) <= 0.01


def test_wrapper_plumbing():
    model = build_model("median", illumination=True)
    assert isinstance(model, IlluminationCompensation) and model.name == "median+illumination"
    model.apply(np.full((8, 8, 3), 100, np.uint8))
    model.reset()
    assert model.gain == 1.0 and model.model.mad is None


@pytest.mark.parametrize(
    "kwargs", [dict(min_value=200.0, max_value=100.0), dict(tolerance=1.5), dict(stride=0)]
)
def test_invalid_parameters_raise_config_error(kwargs):
    with pytest.raises(ConfigError):
        IlluminationCompensation(RunningGaussian(), **kwargs)
    with pytest.raises(ConfigError):
        IlluminationCompensation(None)
