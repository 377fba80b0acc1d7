"""Tests of livetrack.motion.wiener (Wallflower pixel-level Wiener prediction)."""

from __future__ import annotations

import numpy as np
import pytest
from scipy.linalg import solve_toeplitz

from livetrack.errors import ConfigError, ModelError
from livetrack.eval.synthetic import pixel_precision_recall
from livetrack.motion.base import FOREGROUND
from livetrack.motion.registry import MODELS
from livetrack.motion.temporal_median import ApproximateMedian
from livetrack.motion.wiener import WienerPredictor, autocorrelation, levinson_durbin
from livetrack.synth import SyntheticScene

_precision_recall = pixel_precision_recall


def test_autocorrelation_matches_the_definition():
    rng = np.random.default_rng(0)
    x = rng.normal(size=(30, 4)).astype(np.float32)
    mean, r = autocorrelation(x, 3)
    xc = x - x.mean(axis=0)
    for k in range(4):
        expected = (xc[k:] * xc[: 30 - k]).sum(axis=0) / 30
        np.testing.assert_allclose(r[k], expected, rtol=1e-4, atol=1e-5)
    np.testing.assert_allclose(mean, x.mean(axis=0), rtol=1e-5)


def test_levinson_durbin_solves_the_toeplitz_normal_equations_for_every_signal():
    rng = np.random.default_rng(1)
    n, order, signals = 200, 5, 12
    e = rng.normal(size=(n, signals))
    x = np.zeros_like(e)
    for t in range(2, n):  # an AR(2) process per signal
        x[t] = 1.1 * x[t - 1] - 0.4 * x[t - 2] + e[t]
    _, r = autocorrelation(x, order)
    r = r.astype(np.float64)
    a, err = levinson_durbin(r, order)
    for s in range(signals):
        expected = solve_toeplitz(r[:order, s], r[1:, s])
        np.testing.assert_allclose(a[:, s], expected, rtol=1e-6, atol=1e-8)
        # The error power is R(0) - sum_j a_j R(j).
        assert err[s] == pytest.approx(r[0, s] - a[:, s] @ r[1:, s], rel=1e-8)


def _flicker(n: int, rng: np.random.Generator) -> list[np.ndarray]:
    """Pixels that oscillate with period 8 frames (amplitude 30) plus noise, phase varying in x."""
    phase = np.linspace(0, np.pi, 32)[None, :].repeat(24, 0)
    return [
        np.clip(
            120 + 30 * np.sin(2 * np.pi * t / 8 + phase) + rng.normal(0, 1, phase.shape), 0, 255
        ).astype(np.uint8)
        for t in range(n)
    ]


def test_periodic_background_is_predicted_while_a_threshold_model_fires():
    frames = _flicker(140, np.random.default_rng(2))
    wiener = WienerPredictor(median_size=0)
    median = ApproximateMedian(adaptive=False, median_size=0)
    fp_w = fp_m = 0
    for t, f in enumerate(frames[:120]):
        mw, mm = wiener.apply(f), median.apply(f)
        if t >= 80:
            fp_w += np.count_nonzero(mw)
            fp_m += np.count_nonzero(mm)
    pixels = 40 * frames[0].size
    assert fp_w / pixels < 0.01  # measured 0.000
    assert fp_m / pixels > 0.2  # measured 0.281: the oscillation exceeds a fixed threshold
    # An object on the flickering background is still found.
    hits = 0
    for f in frames[120:]:
        g = f.copy()
        g[8:16, 10:20] = 250
        hits += np.count_nonzero(wiener.apply(g)[8:16, 10:20] == FOREGROUND)
    assert hits / (20 * 80) > 0.9  # measured 1.000


def test_an_object_that_leaves_leaves_no_ghost():
    wiener = WienerPredictor(median_size=0)
    rng = np.random.default_rng(3)
    bg = lambda: np.clip(100 + rng.normal(0, 2, (30, 30)), 0, 255).astype(np.uint8)  # noqa: E731
    for _ in range(60):
        wiener.apply(bg())
    for _ in range(40):  # the object sits for 40 frames: its values never enter the history
        f = bg()
        f[10:20, 10:20] = 200
        assert np.all(wiener.apply(f)[11:19, 11:19] == FOREGROUND)
    masks = [wiener.apply(bg()) for _ in range(5)]
    assert not masks[-1].any()
    assert np.all(np.abs(wiener.background().astype(int) - 100) < 15)


def test_a_stopped_object_is_absorbed_after_absorb_frames():
    wiener = WienerPredictor(median_size=0, absorb_frames=20)
    base = np.full((20, 20), 90, np.uint8)
    for _ in range(60):
        wiener.apply(base)
    stopped = base.copy()
    stopped[5:15, 5:15] = 180
    masks = [wiener.apply(stopped) for _ in range(150)]
    assert np.all(masks[10][5:15, 5:15] == FOREGROUND)
    assert not masks[-1].any()  # part of the background by the end


def test_precision_and_recall_on_a_synthetic_scene():
    scene = SyntheticScene(n_frames=120, seed=0)
    p, r = _precision_recall(WienerPredictor(), scene, start=30)
    assert p >= 0.98  # measured 1.000
    assert r >= 0.97  # measured 0.990


def test_errors_and_reset():
    model = WienerPredictor()
    with pytest.raises(ModelError):
        model.background()
    with pytest.raises(ModelError):
        model.predict()
    model.apply(np.zeros((5, 5, 3), np.uint8))
    pred, sigma = model.predict()
    assert pred.shape == (5, 5, 3) and sigma.shape == (5, 5, 3)
    model.reset()
    with pytest.raises(ModelError):
        model.background()


@pytest.mark.parametrize(
    "kwargs",
    [
        dict(order=0),
        dict(order=10, window=20),
        dict(refresh=0),
        dict(k=0.0),
        dict(min_sigma=5.0, max_sigma=4.0),
        dict(absorb_frames=-1),
        dict(median_size=2),
    ],
)
def test_invalid_parameters_raise_config_error(kwargs):
    with pytest.raises(ConfigError):
        WienerPredictor(**kwargs)


def test_registered_name():
    assert isinstance(MODELS.build("wiener", order=4), WienerPredictor)
