"""Tests of livetrack.motion.scene_change (Nagasaka & Tanaka cut detector, re-learning wrapper)."""

from __future__ import annotations

from functools import cache

import numpy as np
import pytest

from livetrack.errors import ConfigError
from livetrack.motion.base import FOREGROUND
from livetrack.motion.registry import build_model
from livetrack.motion.running_gaussian import RunningGaussian
from livetrack.motion.scene_change import (
    GlobalDifference,
    SceneCutReset,
    histogram_difference,
    pixel_difference,
    region_histograms,
)
from livetrack.synth import SyntheticScene

CUT = 100


@cache
def _frames(**kwargs) -> tuple:
    scene = SyntheticScene(n_frames=150, seed=7, **kwargs)
    return tuple(scene.render(i) for i in range(len(scene)))


def _cuts(detector: GlobalDifference, frames) -> list[int]:
    return [i for i, (image, _) in enumerate(frames) if detector.update(image)]


def test_region_histograms_count_every_pixel_of_each_region():
    image = np.zeros((8, 8, 3), np.uint8)
    image[:4, :4] = (255, 255, 255)  # top-left region: colour code 63 for bins=4
    h = region_histograms(image, grid=2, bins=4)
    assert h.shape == (4, 64) and np.all(h.sum(axis=1) == 16)
    assert h[0, 63] == 16 and h[1, 0] == 16


def test_histogram_difference_discards_the_most_changed_regions():
    a = np.full((40, 40, 3), 100, np.uint8)
    b = a.copy()
    b[:10, :10] = 250  # one region of 16 changes completely
    assert histogram_difference(a, a) == 0.0
    assert histogram_difference(a, b) == 0.0  # discarded as the largest half
    assert histogram_difference(a, b, keep=1.0) == pytest.approx(1 / 16)
    assert pixel_difference(a, b) == pytest.approx(100 / 1600)


@pytest.mark.parametrize("measure", ["histogram", "pixels"])
def test_cut_is_reported_at_the_cut_frame_only(measure):
    assert _cuts(GlobalDifference(measure), _frames(cut_frame=CUT)) == [CUT]


@pytest.mark.parametrize("measure", ["histogram", "pixels"])
def test_sudden_lighting_jump_is_reported_as_a_cut(measure):
    assert _cuts(
        GlobalDifference(measure), _frames(illumination="sudden", illumination_frame=CUT)
    ) == [CUT]


@pytest.mark.parametrize(
    "kwargs",
    [
        dict(n_objects=8, shadows=True),
        dict(illumination="gradual", illumination_frame=CUT),
        dict(jitter=1.0),
    ],
)
def test_no_cut_for_moving_objects_gradual_light_or_shake(kwargs):
    detector = GlobalDifference()
    scores = []
    for image, _ in _frames(**kwargs):
        assert not detector.update(image)
        scores.append(detector.last_score)
    # margin: normal frames score far below the threshold (the cut scores 0.53, lighting 0.62)
    assert max(scores) < 0.2 * detector.threshold  # measured at most 0.0025


def _false_positives(model, frames) -> list[int]:
    return [
        int(np.count_nonzero((model.apply(image) == FOREGROUND) & ~truth.mask))
        for image, truth in frames
    ]


def test_scene_cut_reset_recovers_a_clean_mask_after_the_cut():
    frames = _frames(cut_frame=CUT)
    model = SceneCutReset(RunningGaussian())
    masks = [model.apply(image) for image, _ in frames]
    assert model.cuts == [CUT]
    assert not masks[CUT].any()  # the cut frame itself: all background
    fp = [
        np.count_nonzero((m == FOREGROUND) & ~t.mask)
        for m, (_, t) in zip(masks, frames, strict=True)
    ]
    # measured: ~300 false-positive pixels (ghosts of the objects in the cut frame) for the
    # first 9 frames of the RunningGaussian warm-up, 0 from 11 frames after the cut on
    assert max(fp[CUT + 30 :]) < 0.001 * masks[0].size
    after = list(zip(masks[CUT + 30 :], frames[CUT + 30 :], strict=True))
    tp = sum(np.count_nonzero((m == FOREGROUND) & t.mask) for m, (_, t) in after)
    total = sum(np.count_nonzero(t.mask) for _, (_, t) in after)
    assert tp / total >= 0.95  # measured 0.968
    # Without the wrapper the model never recovers: the new scene is all foreground.
    plain = _false_positives(RunningGaussian(), frames)
    assert min(plain[CUT + 30 :]) > 0.5 * masks[0].size


def test_wrapper_plumbing():
    model = build_model("gaussian", scene_cut=True)
    assert isinstance(model, SceneCutReset) and isinstance(model.model, RunningGaussian)
    assert model.name == "gaussian+scene_cut"
    image = np.zeros((10, 10, 3), np.uint8)
    model.apply(image)
    np.testing.assert_array_equal(model.background(), image)
    model.reset()
    assert model.cuts == [] and model.model.mean is None


@pytest.mark.parametrize(
    "factory",
    [
        lambda: GlobalDifference(measure="edges"),
        lambda: GlobalDifference(threshold=1.5),
        lambda: GlobalDifference(bins=3),
        lambda: GlobalDifference(grid=0),
        lambda: SceneCutReset("gaussian"),
    ],
)
def test_invalid_parameters_raise_config_error(factory):
    with pytest.raises(ConfigError):
        factory()
