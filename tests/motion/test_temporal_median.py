"""Tests of livetrack.motion.temporal_median (McFarlane & Schofield approximate median)."""

from __future__ import annotations

import numpy as np
import pytest

from livetrack.errors import ConfigError, ModelError
from livetrack.eval.synthetic import pixel_precision_recall
from livetrack.motion.base import FOREGROUND
from livetrack.motion.registry import MODELS
from livetrack.motion.temporal_median import ApproximateMedian
from livetrack.synth import SyntheticScene

_precision_recall = pixel_precision_recall


def test_background_moves_one_step_per_frame():
    model = ApproximateMedian(step=1.0, adaptive=False, median_size=0)
    model.apply(np.full((3, 3), 100, np.uint8))
    for _ in range(10):
        model.apply(np.full((3, 3), 140, np.uint8))
    assert np.all(model.background() == 110)
    model.apply(np.full((3, 3), 0, np.uint8))
    assert np.all(model.background() == 109)


def test_estimate_converges_to_the_median_not_the_mean():
    rng = np.random.default_rng(0)
    model = ApproximateMedian(adaptive=False, median_size=0)
    model.apply(np.full((2, 2), 120, np.uint8))
    for _ in range(400):
        value = 200 if rng.random() < 0.3 else 50  # median 50, mean 95
        model.apply(np.full((2, 2), value, np.uint8))
    assert np.all((model.background() >= 50) & (model.background() <= 53))


def test_ghost_is_absorbed_at_step_grey_levels_per_frame():
    model = ApproximateMedian(threshold=25, adaptive=False, median_size=0)
    first = np.full((20, 20), 100, np.uint8)
    first[5:10, 5:10] = 160  # an object in the first frame
    model.apply(first)
    bg = np.full((20, 20), 100, np.uint8)
    masks = [model.apply(bg) for _ in range(40)]
    # After n frames B = 160 - n: still foreground while 60 - n > 25, i.e. up to frame 34.
    assert np.all(masks[33][5:10, 5:10] == FOREGROUND)
    assert not masks[35].any()


def test_threshold_adapts_to_noisy_pixels():
    rng = np.random.default_rng(1)
    sigma = np.ones((40, 80), np.float32) * 2.0
    sigma[:, 40:] = 12.0  # the right half is a noisy (dynamic) region

    def frame() -> np.ndarray:
        return np.clip(100 + rng.normal(size=sigma.shape) * sigma, 0, 255).astype(np.uint8)

    adaptive = ApproximateMedian(median_size=0)
    fixed = ApproximateMedian(adaptive=False, median_size=0)
    fp_adaptive = fp_fixed = 0
    for i in range(300):
        f = frame()
        a, b = adaptive.apply(f), fixed.apply(f)
        if i >= 200:
            fp_adaptive += np.count_nonzero(a[:, 40:])
            fp_fixed += np.count_nonzero(b[:, 40:])
    thr = adaptive.thresholds()
    assert np.median(thr[:, :40]) == pytest.approx(25.0)  # the floor where it is quiet
    # k * 1.4826 * MAD = 3 * 1.4826 * 0.674 * 12 = 36 for Gaussian noise of sigma 12
    assert np.median(thr[:, 40:]) > 32.0  # measured 36.1
    assert fp_adaptive < 0.25 * fp_fixed  # measured 917 vs 6008 false positives


def test_precision_and_recall_on_a_synthetic_scene():
    scene = SyntheticScene(n_frames=150, seed=0)
    p, r = _precision_recall(ApproximateMedian(), scene, start=30)
    assert p >= 0.98  # measured 0.999
    assert r >= 0.97  # measured 0.988


def test_background_errors_and_reset():
    model = ApproximateMedian()
    with pytest.raises(ModelError):
        model.background()
    with pytest.raises(ModelError):
        model.thresholds()
    model.apply(np.zeros((4, 4, 3), np.uint8))
    assert model.background().shape == (4, 4, 3) and model.mad.shape == (4, 4, 3)
    model.reset()
    assert model.mad is None


@pytest.mark.parametrize(
    "kwargs",
    [dict(step=0.0), dict(threshold=300.0), dict(k=0.0), dict(mad_step=-1.0), dict(median_size=4)],
)
def test_invalid_parameters_raise_config_error(kwargs):
    with pytest.raises(ConfigError):
        ApproximateMedian(**kwargs)


def test_registered_name():
    assert isinstance(MODELS.build("median", step=2.0), ApproximateMedian)
