"""Tests of livetrack.motion.frame_difference (two- and three-frame differencing)."""

from __future__ import annotations

from functools import cache

import cv2
import numpy as np
import pytest

from livetrack.errors import ConfigError, ModelError
from livetrack.motion.base import FOREGROUND
from livetrack.motion.frame_difference import FrameDifference, ThreeFrameDifference, abs_difference
from livetrack.motion.registry import MODELS
from livetrack.synth import SyntheticScene

START = 25  # objects enter after empty_frames=20


@cache
def _frames(seed: int = 0, noise_sigma: float = 2.0) -> tuple:
    scene = SyntheticScene(n_frames=150, seed=seed, noise_sigma=noise_sigma)
    return tuple(scene.render(i) for i in range(len(scene)))


def _run(model) -> list[np.ndarray]:
    return [model.apply(image) == FOREGROUND for image, _ in _frames()]


def _precision_against(masks: list[np.ndarray], lag: int) -> float:
    """Share of detected pixels on the objects of frame ``t - lag``."""
    frames = _frames()
    hit = total = 0
    for t in range(START, len(frames)):
        hit += np.count_nonzero(masks[t] & frames[t - lag][1].mask)
        total += np.count_nonzero(masks[t])
    return hit / max(total, 1)


def _inside_motion_share(masks: list[np.ndarray], span: int) -> float:
    """Share of detected pixels inside the (1-pixel dilated) objects of frames t-span .. t."""
    frames = _frames()
    inside = total = 0
    kernel = np.ones((3, 3), np.uint8)
    for t in range(START, len(frames)):
        union = np.zeros(masks[t].shape, bool)
        for k in range(span + 1):
            union |= frames[t - k][1].mask
        union = cv2.dilate(union.astype(np.uint8), kernel).astype(bool)
        inside += np.count_nonzero(masks[t] & union)
        total += np.count_nonzero(masks[t])
    return inside / max(total, 1)


def _object_hit_rate(masks: list[np.ndarray]) -> float:
    """Fraction of (object, frame) pairs, objects of >= 30 visible pixels, with a detected pixel."""
    frames = _frames()
    hits = n = 0
    for t in range(START, len(frames)):
        truth = frames[t][1]
        for oid in truth.ids:
            obj = truth.labels == oid
            if np.count_nonzero(obj) >= 30:
                n += 1
                hits += bool((masks[t] & obj).any())
    return hits / max(n, 1)


def test_abs_difference_takes_the_largest_channel():
    a = np.array([[[10, 50, 0], [0, 0, 0]]], np.uint8)
    b = np.array([[[20, 0, 0], [0, 0, 3]]], np.uint8)
    assert abs_difference(a, b).tolist() == [[50, 3]]
    assert abs_difference(a[:, :, 0], b[:, :, 0]).tolist() == [[10, 0]]


def test_two_frame_threshold_is_strict_and_first_frame_is_background():
    model = FrameDifference(threshold=10, median_size=0)
    first = np.full((8, 8, 3), 100, np.uint8)
    assert not model.apply(first).any()
    nxt = first.copy()
    nxt[0, 0, 1] = 110  # exactly the threshold: not foreground
    nxt[1, 1, 2] = 111  # above it
    mask = model.apply(nxt)
    assert mask[0, 0] == 0 and mask[1, 1] == FOREGROUND
    assert np.count_nonzero(mask) == 1
    np.testing.assert_array_equal(model.background(), nxt)


def test_two_frame_detects_every_object_and_only_motion():
    masks = _run(FrameDifference())
    assert _object_hit_rate(masks) >= 0.98  # measured 1.000
    # Detections lie on the object now or where it was one frame ago.
    assert _inside_motion_share(masks, span=1) >= 0.98  # measured 1.000


def test_three_frame_middle_is_aligned_to_the_previous_frame():
    masks = _run(ThreeFrameDifference(align="middle"))
    on_previous = _precision_against(masks, lag=1)
    on_current = _precision_against(masks, lag=0)
    assert on_previous >= 0.97  # measured 0.998
    assert on_previous > on_current + 0.1  # measured 0.998 vs 0.773
    assert _object_hit_rate(masks) >= 0.97  # measured 0.993 (of the current frame's objects)


def test_three_frame_current_is_aligned_to_the_current_frame():
    masks = _run(ThreeFrameDifference(align="current"))
    assert _precision_against(masks, lag=0) >= 0.75  # measured 0.792
    assert _inside_motion_share(masks, span=2) >= 0.98  # measured 1.000
    assert _object_hit_rate(masks) >= 0.98  # measured 1.000


def test_three_frame_needs_two_previous_frames():
    model = ThreeFrameDifference(median_size=0)
    a = np.zeros((6, 6), np.uint8)
    b = np.full((6, 6), 200, np.uint8)
    assert not model.apply(a).any()
    assert not model.apply(b).any()  # only one previous frame yet
    # Current differs from both previous frames only where neither had its value.
    c = np.full((6, 6), 200, np.uint8)
    c[2, 2] = 100
    mask = model.apply(c)
    assert mask[2, 2] == FOREGROUND and np.count_nonzero(mask) == 1


def test_static_noisy_background_gives_no_foreground():
    scene = SyntheticScene(n_objects=0, n_frames=30, seed=4, noise_sigma=3.0)
    for model in (FrameDifference(), ThreeFrameDifference()):
        fp = sum(np.count_nonzero(model.apply(scene.render(i)[0]) == FOREGROUND) for i in range(30))
        assert fp / (30 * 320 * 240) < 1e-3, type(model).__name__


def test_background_before_any_frame_raises_and_reset_forgets():
    model = ThreeFrameDifference()
    with pytest.raises(ModelError):
        model.background()
    model.apply(np.zeros((4, 4, 3), np.uint8))
    model.reset()
    with pytest.raises(ModelError):
        model.background()
    model.apply(np.zeros((5, 5), np.uint8))  # a new shape is accepted after reset


@pytest.mark.parametrize(
    "factory",
    [
        lambda: FrameDifference(threshold=-1),
        lambda: FrameDifference(median_size=4),
        lambda: ThreeFrameDifference(align="next"),
        lambda: ThreeFrameDifference(threshold=300),
    ],
)
def test_invalid_parameters_raise_config_error(factory):
    with pytest.raises(ConfigError):
        factory()


def test_registered_names():
    assert isinstance(MODELS.build("framediff"), FrameDifference)
    assert isinstance(MODELS.build("framediff3", align="middle"), ThreeFrameDifference)
