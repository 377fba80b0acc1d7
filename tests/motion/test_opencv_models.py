"""Tests of livetrack.motion.opencv_models: the OpenCV peer subtractors behind BackgroundModel."""

from __future__ import annotations

import cv2
import numpy as np
import pytest

from livetrack.errors import ConfigError, ModelError
from livetrack.motion.base import FOREGROUND, SHADOW
from livetrack.motion.opencv_models import OpenCVCNT, OpenCVGSOC, OpenCVKNN, OpenCVMOG2
from livetrack.motion.registry import MODELS
from livetrack.synth import SyntheticScene

PEERS = {"mog2": OpenCVMOG2, "knn": OpenCVKNN, "cnt": OpenCVCNT, "gsoc": OpenCVGSOC}

# Measured on SyntheticScene(n_frames=100, seed=0) from frame 20: (precision, recall).
#   mog2 (1.000, 0.932)  knn (1.000, 1.000)  cnt (0.998, 0.995)  gsoc (0.999, 0.997)
FLOORS = {"mog2": (0.99, 0.91), "knn": (0.99, 0.98), "cnt": (0.99, 0.98), "gsoc": (0.99, 0.98)}


@pytest.fixture(scope="module")
def scene_frames():
    scene = SyntheticScene(n_frames=100, seed=0)
    return [scene.render(i) for i in range(len(scene))], scene.config.empty_frames


@pytest.mark.parametrize("name", list(PEERS))
def test_registry_names(name):
    model = MODELS.build(name)
    assert isinstance(model, PEERS[name]) and model.name == name


@pytest.mark.parametrize("name", list(PEERS))
def test_accuracy_on_synthetic_scene(name, scene_frames):
    frames, start = scene_frames
    model = MODELS.build(name)
    tp = fp = fn = 0
    for i, (image, truth) in enumerate(frames):
        mask = model.apply(image)
        assert set(np.unique(mask)) <= {0, SHADOW, FOREGROUND}
        fg = mask == FOREGROUND
        if i >= start:
            tp += np.count_nonzero(fg & truth.mask)
            fp += np.count_nonzero(fg & ~truth.mask)
            fn += np.count_nonzero(~fg & truth.mask)
    p_floor, r_floor = FLOORS[name]
    assert tp / (tp + fp) >= p_floor
    assert tp / (tp + fn) >= r_floor


@pytest.mark.parametrize(
    ("wrapper", "raw"),
    [
        (OpenCVMOG2, cv2.createBackgroundSubtractorMOG2),
        (OpenCVKNN, cv2.createBackgroundSubtractorKNN),
        (OpenCVCNT, cv2.bgsegm.createBackgroundSubtractorCNT),
    ],
)
def test_defaults_reproduce_opencv_exactly(wrapper, raw, scene_frames):
    # Run one after the other from the same seed: KNN draws from OpenCV's global RNG.
    frames, _ = scene_frames
    images = [image for image, _truth in frames[:40]]
    cv2.setRNGSeed(7)
    ours = wrapper()
    a = [ours.apply(image) for image in images]
    cv2.setRNGSeed(7)
    theirs = raw()
    b = [theirs.apply(image) for image in images]
    np.testing.assert_array_equal(np.stack(a), np.stack(b))


def test_parameters_reach_opencv():
    mog2 = OpenCVMOG2(history=120, var_threshold=25.0, n_mixtures=3, detect_shadows=False)
    sub = mog2._subtractor
    assert (sub.getHistory(), sub.getVarThreshold(), sub.getNMixtures()) == (120, 25.0, 3)
    assert not sub.getDetectShadows() and sub.getShadowValue() == SHADOW
    knn = OpenCVKNN(history=80, dist2_threshold=300.0, knn_samples=3)
    assert (knn._subtractor.getHistory(), knn._subtractor.getkNNSamples()) == (80, 3)
    assert knn._subtractor.getDist2Threshold() == 300.0


def test_mog2_marks_cast_shadows_127():
    scene = SyntheticScene(n_frames=80, shadows=True, seed=0)
    counts = {}
    for detect in (True, False):
        model = OpenCVMOG2(detect_shadows=detect)
        marked = inside = 0
        for i in range(len(scene)):
            image, truth = scene.render(i)
            shadow = model.apply(image) == SHADOW
            if i >= 20:
                marked += np.count_nonzero(shadow)
                inside += np.count_nonzero(shadow & truth.shadow)
        counts[detect] = (marked, inside)
    marked, inside = counts[True]
    assert marked > 1000 and inside / marked >= 0.85  # measured: 93 % of 127-pixels are true shadow
    assert counts[False] == (0, 0)


@pytest.mark.parametrize("name", list(PEERS))
def test_background_matches_input_channels(name):
    scene = SyntheticScene(n_frames=12, n_objects=0, seed=5)
    colour, gray = MODELS.build(name), MODELS.build(name)
    with pytest.raises(ModelError, match="apply"):
        colour.background()
    for i in range(len(scene)):
        image = scene.render(i)[0]
        colour.apply(image)
        gray.apply(cv2.cvtColor(image, cv2.COLOR_BGR2GRAY))
    assert colour.background().shape == image.shape
    assert gray.background().shape == image.shape[:2]
    colour.reset()
    with pytest.raises(ModelError):
        colour.background()


@pytest.mark.parametrize(
    ("cls", "params"),
    [
        (OpenCVMOG2, {"history": 0}),
        (OpenCVMOG2, {"learning_rate": 2.0}),
        (OpenCVKNN, {"knn_samples": 9, "n_samples": 7}),
        (OpenCVCNT, {"min_pixel_stability": 0}),
        (OpenCVGSOC, {"replace_rate": 1.5}),
    ],
)
def test_invalid_parameters_raise_config_error(cls, params):
    with pytest.raises(ConfigError, match=cls.name):
        cls(**params)
