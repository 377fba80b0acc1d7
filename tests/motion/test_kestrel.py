"""Tests of livetrack.motion.kestrel on synthetic scenes with exact ground truth."""

from __future__ import annotations

import functools

import cv2
import numpy as np
import pytest

from livetrack.errors import ConfigError, LivetrackError, ModelError
from livetrack.motion.kestrel import Kestrel, KestrelBest, lbsp_codes
from livetrack.motion.registry import DEFAULT_MODEL, MODELS, build_model
from livetrack.synth import SyntheticScene

N_FRAMES = 150
START = 30  # frames before this are warm-up and are not scored


@functools.cache
def _scene(kind: str, seed: int = 0) -> tuple[tuple[np.ndarray, np.ndarray], ...]:
    """Rendered (image, truth mask) pairs of one synthetic scene, cached across tests."""
    options = {
        "plain": {},
        "waving": {"waving": True},
        "jitter": {"jitter": 2.0},
        "both": {"waving": True, "jitter": 0.7},
    }[kind]
    scene = SyntheticScene(n_frames=N_FRAMES, n_objects=5, seed=seed, **options)
    frames = []
    for i in range(len(scene)):
        image, truth = scene.render(i)
        frames.append((image, truth.mask))
    return tuple(frames)


@pytest.fixture(scope="module", autouse=True)
def _free_scenes():
    yield
    _scene.cache_clear()


def _precision_recall(model, kind: str, gray: bool = False) -> tuple[float, float]:
    tp = fp = fn = 0
    for i, (image, truth) in enumerate(_scene(kind)):
        if gray:
            image = cv2.cvtColor(image, cv2.COLOR_BGR2GRAY)
        mask = model.apply(image)
        assert mask.dtype == np.uint8 and mask.shape == truth.shape
        fg = mask == 255
        if i >= START:
            tp += np.count_nonzero(fg & truth)
            fp += np.count_nonzero(fg & ~truth)
            fn += np.count_nonzero(~fg & truth)
    return tp / max(tp + fp, 1), tp / max(tp + fn, 1)


# ---------------------------------------------------------------- accuracy floors


@pytest.mark.parametrize(
    ("factory", "p_floor", "r_floor"),
    [(Kestrel, 0.93, 0.96), (KestrelBest, 0.98, 0.95)],
)
def test_plain_scene_floors(factory, p_floor, r_floor):
    # measured (seed 0): Kestrel P 0.951 R 0.980; KestrelBest P 0.996 R 0.967
    p, r = _precision_recall(factory(), "plain")
    assert p >= p_floor and r >= r_floor, (p, r)


def test_gray_input_floors():
    # measured: P 0.997 R 0.967
    p, r = _precision_recall(KestrelBest(), "plain", gray=True)
    assert p >= 0.98 and r >= 0.95, (p, r)


def test_texture_option_floors():
    # measured: P 0.983 R 0.984
    p, r = _precision_recall(KestrelBest(texture=True), "plain")
    assert p >= 0.96 and r >= 0.96, (p, r)


def test_feedback_removes_waving_background():
    # measured: P 0.978 with feedback, 0.919 without; R 0.967 for both
    p_fb, r_fb = _precision_recall(KestrelBest(), "waving")
    p_off, _ = _precision_recall(KestrelBest(feedback=False), "waving")
    assert p_fb >= 0.96 and r_fb >= 0.95, (p_fb, r_fb)
    assert p_fb >= p_off + 0.03, (p_fb, p_off)


def test_feedback_absorbs_camera_jitter():
    # jitter of 2 px std. measured: P 0.949 with feedback, 0.818 without; R 0.968
    p_fb, r_fb = _precision_recall(KestrelBest(), "jitter")
    p_off, _ = _precision_recall(KestrelBest(feedback=False), "jitter")
    assert p_fb >= 0.93 and r_fb >= 0.95, (p_fb, r_fb)
    assert p_fb >= p_off + 0.06, (p_fb, p_off)


def test_default_preset_on_waving_and_jitter():
    # measured: P 0.928 with feedback, 0.894 without; R 0.980
    p_fb, r_fb = _precision_recall(Kestrel(), "both")
    p_off, _ = _precision_recall(Kestrel(feedback=False), "both")
    assert p_fb >= 0.91 and r_fb >= 0.96, (p_fb, r_fb)
    assert p_fb >= p_off + 0.02, (p_fb, p_off)


def test_feedback_raises_radius_only_on_dynamic_background():
    model = KestrelBest()
    for image, _ in _scene("waving"):
        model.apply(image)
    radius = model._R
    # The waving crown sits in the upper part of the frame; the ground below
    # (where objects move) must keep full sensitivity almost everywhere.
    # measured: 8.6 % of the top third above 1.1 (max 2.35); none of the bottom third
    h = radius.shape[0]
    top, bottom = radius[: h // 3], radius[2 * h // 3 :]
    assert np.mean(top > 1.1) > 0.04 and top.max() > 1.8
    assert np.mean(bottom > 1.1) < 0.002


def test_ghost_is_absorbed_by_spatial_propagation():
    rng = np.random.default_rng(0)
    bg = cv2.GaussianBlur(rng.integers(60, 200, (120, 160, 3), dtype=np.uint8), (0, 0), 3)
    first = bg.copy()
    first[40:80, 60:100] = (20, 220, 240)  # an object in the first frame leaves a ghost
    counts = {}
    for propagate in (True, False):
        model = Kestrel(propagate=propagate)
        model.apply(first)
        noise = np.random.default_rng(1)
        for t in range(300):
            frame = np.clip(bg + noise.normal(0, 2, bg.shape), 0, 255).astype(np.uint8)
            mask = model.apply(frame)
            if t == 0:
                start = np.count_nonzero(mask)
        counts[propagate] = (start, np.count_nonzero(mask))
    start, end = counts[True]
    assert start > 1000 and end < 0.2 * start, counts
    start, end = counts[False]
    assert end > 0.8 * start, counts  # without propagation the ghost stays


# ---------------------------------------------------------------- behaviour


def test_background_estimate():
    frames = _scene("plain")
    scene = SyntheticScene(n_frames=N_FRAMES, n_objects=5, seed=0)
    _, truth = scene.render(N_FRAMES - 1)
    for factory, max_err in ((Kestrel, 5.0), (KestrelBest, 3.0)):
        model = factory()
        with pytest.raises(ModelError, match="apply"):
            model.background()
        for image, _ in frames:
            model.apply(image)
        bg = model.background()
        assert bg.shape == truth.background.shape and bg.dtype == np.uint8
        err = np.abs(bg.astype(np.int16) - truth.background.astype(np.int16)).mean()
        assert err < max_err, (factory.__name__, err)  # measured 3.31 and 1.71


def test_background_of_gray_input_is_gray():
    model = Kestrel()
    gray = np.full((40, 60), 77, np.uint8)
    model.apply(gray)
    model.apply(gray)
    bg = model.background()
    assert bg.shape == (40, 60) and abs(int(bg[20, 30]) - 77) <= 1


def test_first_frame_is_background_and_mask_values():
    model = Kestrel()
    image = _scene("plain")[60][0]
    assert not model.apply(image).any()
    mask = model.apply(image)
    assert set(np.unique(mask)) <= {0, 255}


def test_reset_restarts_identically_and_accepts_new_size():
    frames = [image for image, _ in _scene("plain")[:60]]
    model = Kestrel(seed=3)
    first = [model.apply(f) for f in frames]
    model.reset()
    second = [model.apply(f) for f in frames]
    assert all(np.array_equal(a, b) for a, b in zip(first, second, strict=True))
    assert any(m.any() for m in first)
    model.reset()
    small = cv2.resize(frames[0], (100, 80))
    assert model.apply(small).shape == (80, 100)
    with pytest.raises(ModelError, match="reset"):
        model.apply(frames[0])


def test_seed_changes_the_random_update():
    frames = [image for image, _ in _scene("plain")[:80]]
    a, b = Kestrel(seed=0), Kestrel(seed=1)
    masks_a = [a.apply(f) for f in frames]
    masks_b = [b.apply(f) for f in frames]
    assert not all(np.array_equal(x, y) for x, y in zip(masks_a, masks_b, strict=True))


def test_input_is_not_modified():
    image = _scene("plain")[50][0]
    copy = image.copy()
    model = KestrelBest(texture=True)
    model.apply(image)
    model.apply(image)
    assert np.array_equal(image, copy)


def test_non_half_scale_and_no_postprocessing():
    image = _scene("plain")[70][0]
    for kwargs in ({"scale": 0.3}, {"scale": 0.5, "post_median": 0}, {"scale": 1.0, "post_median": 1}):
        model = Kestrel(**kwargs)
        model.apply(_scene("plain")[0][0])
        assert model.apply(image).shape == image.shape[:2]


# ---------------------------------------------------------------- LBSP


def test_lbsp_codes_flat_and_edge():
    flat = np.full((9, 9), 120, np.uint8)
    assert (lbsp_codes(flat) == 255).all()
    step = np.zeros((9, 9), np.uint8)
    step[:, 5:] = 200
    code = int(lbsp_codes(step, 0.3, offset=2)[4, 4])  # centre at 0, right neighbours at 200
    # ring order: up-left, up, up-right, right, down-right, down, down-left, left
    right_side = (1 << 2) | (1 << 3) | (1 << 4)
    assert code == 255 & ~right_side
    # relative threshold: a 10 % change is similar at threshold 0.3, not at 0.05
    bright = np.full((9, 9), 200, np.uint8)
    bright[4, 6] = 220
    assert lbsp_codes(bright, 0.3)[4, 4] == 255
    assert lbsp_codes(bright, 0.05)[4, 4] != 255


# ---------------------------------------------------------------- errors and registry


@pytest.mark.parametrize(
    "kwargs",
    [
        {"samples": 1},
        {"samples": 8.5},
        {"min_matches": 0},
        {"samples": 4, "min_matches": 5},
        {"color_radius": 0},
        {"scale": 0.0},
        {"scale": 1.5},
        {"post_median": 4},
        {"update_period": 4, "min_update_period": 8},
        {"texture_radius": 9},
        {"lbsp_threshold": 0.0},
        {"max_radius_scale": 0.5},
        {"feedback": "yes"},
    ],
)
def test_bad_parameters_raise_config_error(kwargs):
    with pytest.raises(ConfigError, match="kestrel"):
        Kestrel(**kwargs)


def test_registry_builds_presets_and_reports_bad_names():
    assert DEFAULT_MODEL == "kestrel"
    assert isinstance(build_model("kestrel"), Kestrel)
    best = build_model("kestrel_best", samples=16)
    assert isinstance(best, KestrelBest) and best.samples == 16 and best.scale == 1.0
    docs = {p.name: p.doc for p in MODELS.describe("kestrel_best")}
    assert docs["samples"] and docs["feedback"]
    with pytest.raises(ConfigError, match="no parameter"):
        build_model("kestrel", radius=3)
    with pytest.raises(ConfigError):
        build_model("kestrel", samples=0)


@pytest.mark.parametrize(
    "image",
    [
        np.zeros((20, 30, 3), np.float32),
        np.zeros((20, 30, 4), np.uint8),
        np.zeros((20,), np.uint8),
        [[0, 1], [2, 3]],
    ],
)
def test_bad_input_raises_model_error(image):
    with pytest.raises(ModelError):
        Kestrel().apply(image)


def test_errors_are_livetrack_errors_with_one_line_messages():
    with pytest.raises(LivetrackError) as info:
        Kestrel(scale=2)
    assert "\n" not in str(info.value) and "scale" in str(info.value)
