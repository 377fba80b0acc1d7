"""Tests of livetrack.motion.running_gaussian (Pfinder running Gaussian, colour confidence map)."""

from __future__ import annotations

import numpy as np
import pytest

from livetrack.errors import ConfigError, ModelError
from livetrack.eval.synthetic import pixel_precision_recall
from livetrack.motion.base import FOREGROUND
from livetrack.motion.registry import MODELS
from livetrack.motion.running_gaussian import RunningGaussian, confidence_map, ramp_confidence
from livetrack.synth import SyntheticScene

_precision_recall = pixel_precision_recall


# -- the confidence ramp, hand-computed ------------------------------------------


def test_ramp_is_zero_below_m_linear_between_and_100_above_M():
    d = np.array([0.0, 1.0, 2.0, 2.5, 3.0, 3.5, 4.0, 7.0], np.float32)
    # m = 2, M = 4: 100 * (d - 2) / 2 clipped to [0, 100]
    expected = [0.0, 0.0, 0.0, 25.0, 50.0, 75.0, 100.0, 100.0]
    np.testing.assert_allclose(ramp_confidence(d, 2.0, 4.0), expected, atol=1e-5)


def test_confidence_map_normalises_per_channel_and_takes_the_maximum():
    mean = np.full((1, 3, 3), 100.0, np.float32)
    std = np.array([[[10.0, 5.0, 20.0]] * 3], np.float32)
    image = np.array(
        [
            [
                [125, 115, 100],  # d = 2.5, 3.0, 0.0 -> 25, 50, 0 -> 50
                [100, 100, 190],  # d = 0, 0, 4.5 -> 100
                [85, 108, 60],  # d = 1.5, 1.6, 2.0 -> 0, 0, 0
            ]
        ],
        np.uint8,
    )
    conf = confidence_map(image, mean, std, low=2.0, high=4.0)
    assert conf.dtype == np.float32 and conf.shape == (1, 3)
    np.testing.assert_allclose(conf[0], [50.0, 100.0, 0.0], atol=1e-4)


def test_confidence_map_with_other_ramp_ends():
    mean = np.zeros((1, 1), np.float32)
    std = np.full((1, 1), 4.0, np.float32)
    # d = 14 / 4 = 3.5 with m = 2.5, M = 5 -> 100 * 1.0 / 2.5 = 40
    conf = confidence_map(np.array([[14]], np.uint8), mean, std, low=2.5, high=5.0)
    assert conf[0, 0] == pytest.approx(40.0, abs=1e-4)


def test_confidence_map_rejects_bad_input():
    a = np.zeros((2, 2, 3), np.uint8)
    with pytest.raises(ValueError):
        confidence_map(a, np.zeros((2, 2), np.float32), np.ones((2, 2, 3), np.float32))
    with pytest.raises(ValueError):
        confidence_map(a, np.zeros(a.shape), np.ones(a.shape), low=3.0, high=3.0)


def test_model_confidence_map_uses_the_model_and_does_not_learn():
    model = RunningGaussian(init_sigma=10.0, min_sigma=1.0, low=2.0, high=4.0)
    bg = np.full((4, 4, 3), 100, np.uint8)
    model.apply(bg)  # mean 100, sigma 10
    probe = bg.copy()
    probe[0, 0] = (130, 100, 100)  # d = 3 -> 50
    before = model.mean.copy()
    conf = model.confidence_map(probe)
    assert conf[0, 0] == pytest.approx(50.0, abs=1e-4) and conf[1, 1] == 0.0
    np.testing.assert_array_equal(model.mean, before)
    with pytest.raises(ModelError):
        model.confidence_map(np.zeros((3, 3, 3), np.uint8))


# -- the model ------------------------------------------------------------


def test_running_mean_and_variance_follow_the_update_rule():
    model = RunningGaussian(alpha=0.1, warmup=0, init_sigma=20.0, min_sigma=0.5, median_size=0)
    model.apply(np.full((2, 2), 100, np.uint8))
    model.apply(np.full((2, 2), 110, np.uint8))  # n = 2: rate max(0.1, 1/2) = 0.5, background
    assert model.mean[0, 0] == pytest.approx(105.0)
    # var <- 400 + 0.5 * (10^2 - 400) = 250
    assert model.std[0, 0] ** 2 == pytest.approx(250.0, rel=1e-5)
    assert model.background()[0, 0] == 105


def test_selective_update_keeps_an_object_out_of_the_background():
    model = RunningGaussian(warmup=0)
    bg = np.full((40, 40, 3), 90, np.uint8)
    for _ in range(30):
        model.apply(bg)
    with_object = bg.copy()
    with_object[10:20, 10:20] = (20, 200, 230)
    for _ in range(20):
        mask = model.apply(with_object)
    assert np.all(mask[12:18, 12:18] == FOREGROUND)
    # Under the object the mean moved at foreground_rate times the rate max(alpha, 1/n) only.
    keep = np.prod([1 - 0.1 * max(0.01, 1 / n) for n in range(31, 51)])
    assert float(model.mean[15, 15, 1]) == pytest.approx(200 - 110 * keep, abs=0.01)
    assert float(model.mean[15, 15, 1]) < 96


def test_precision_and_recall_on_a_synthetic_scene():
    scene = SyntheticScene(n_frames=150, seed=0)
    p, r = _precision_recall(RunningGaussian(), scene, start=30)
    assert p >= 0.98  # measured 0.999
    assert r >= 0.97  # measured 0.988


def test_noisier_camera():
    scene = SyntheticScene(n_frames=150, seed=1, noise_sigma=4.0)
    p, r = _precision_recall(RunningGaussian(), scene, start=30)
    assert p >= 0.98  # measured 0.999
    assert r >= 0.97  # measured 0.989


def test_objects_present_from_the_first_frame_do_not_leave_ghosts():
    scene = SyntheticScene(n_frames=100, seed=8, empty_frames=0)
    p, r = _precision_recall(RunningGaussian(), scene, start=40)
    assert p >= 0.98  # measured 0.999
    assert r >= 0.97  # measured 0.993


def test_plain_model_fails_after_a_sudden_illumination_change():
    # The other side of the illumination tests: without compensation the whole frame is foreground.
    scene = SyntheticScene(n_frames=160, seed=3, illumination="sudden", illumination_frame=110)
    p, _ = _precision_recall(RunningGaussian(), scene, start=120)
    assert p < 0.05  # measured 0.003


def test_background_errors_and_reset():
    model = RunningGaussian()
    with pytest.raises(ModelError):
        model.background()
    model.apply(np.zeros((6, 6, 3), np.uint8))
    assert model.background().shape == (6, 6, 3)
    model.reset()
    assert model.mean is None
    model.apply(np.zeros((7, 7), np.uint8))
    assert model.background().shape == (7, 7)


@pytest.mark.parametrize(
    "kwargs",
    [
        dict(alpha=0.0),
        dict(low=4.0, high=2.0),
        dict(threshold=100.0),
        dict(min_sigma=0.0),
        dict(foreground_rate=2.0),
        dict(median_size=2),
    ],
)
def test_invalid_parameters_raise_config_error(kwargs):
    with pytest.raises(ConfigError):
        RunningGaussian(**kwargs)


def test_registered_name():
    model = MODELS.build("gaussian", alpha=0.02)
    assert isinstance(model, RunningGaussian) and model.alpha == 0.02
