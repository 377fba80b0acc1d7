"""Tests of livetrack.synth: determinism, exact ground truth and every nuisance option."""

from __future__ import annotations

import cv2
import numpy as np
import pytest

from livetrack.errors import ConfigError
from livetrack.synth import FrameTruth, SceneConfig, SyntheticScene
from livetrack.types import Frame

LUMA = np.array([0.114, 0.587, 0.299])  # BGR -> luminance


def _render_all(scene: SyntheticScene) -> list[tuple[np.ndarray, FrameTruth]]:
    return [scene.render(i) for i in range(len(scene))]


def _in_view(truth: FrameTruth, object_id: int) -> bool:
    return bool(np.isin(object_id, truth.ids) or np.isin(object_id, truth.hidden_ids))


def _full_box(truth: FrameTruth, object_id: int) -> np.ndarray:
    where = np.flatnonzero(truth.ids == object_id)
    if where.size:
        return truth.full_boxes[where[0]]
    return truth.hidden_boxes[np.flatnonzero(truth.hidden_ids == object_id)[0]]


def _touches_border(box: np.ndarray, width: int, height: int) -> bool:
    return bool(box[0] <= 0 or box[1] <= 0 or box[2] >= width or box[3] >= height)


@pytest.fixture(scope="module")
def default_frames() -> tuple[SyntheticScene, list]:
    scene = SyntheticScene()
    return scene, _render_all(scene)


@pytest.fixture(scope="module")
def busy_frames() -> tuple[SyntheticScene, list]:
    scene = SyntheticScene(n_objects=6, seed=5, shadows=True, occluder=True, waving=True,
                           jitter=1.0, reenter=True, illumination="gradual", cut_frame=150)
    return scene, _render_all(scene)


def test_defaults_match_the_published_api() -> None:
    c = SceneConfig()
    assert (c.width, c.height, c.n_frames, c.n_objects, c.seed, c.empty_frames) == (
        320, 240, 200, 4, 0, 20)
    assert (c.noise_sigma, c.illumination, c.illumination_frame, c.illumination_gain) == (
        2.0, "none", 120, 1.35)
    assert (c.shadows, c.jitter, c.waving, c.occluder, c.enter_leave, c.cut_frame) == (
        False, 0.0, False, False, True, None)
    assert SyntheticScene(n_objects=6, seed=3).config == SceneConfig(n_objects=6, seed=3)
    assert SyntheticScene(SceneConfig(seed=3), n_frames=7).config.n_frames == 7


def test_length_iteration_and_frame_types() -> None:
    scene = SyntheticScene(n_frames=30, width=160, height=120, empty_frames=3)
    items = list(scene)
    assert len(scene) == len(items) == 30
    for i, (frame, truth) in enumerate(items):
        assert isinstance(frame, Frame) and frame.index == i == truth.index
        assert frame.timestamp == pytest.approx(i / 25.0)
        assert frame.image.shape == (120, 160, 3) and frame.image.dtype == np.uint8
        assert truth.mask.shape == truth.shadow.shape == (120, 160)
        assert truth.mask.dtype == truth.shadow.dtype == bool
        assert truth.background.shape == (120, 160, 3) and truth.background.dtype == np.uint8
        assert truth.boxes.dtype == np.float32 and truth.boxes.shape == (len(truth.ids), 4)
        assert truth.ids.dtype == np.int32
    assert len(list(scene.frames())) == 30


def test_render_is_deterministic_and_random_access() -> None:
    cfg = SceneConfig(n_frames=60, empty_frames=5, shadows=True, jitter=0.8, waving=True,
                      occluder=True, illumination="sudden", illumination_frame=30, seed=11)
    a, b = SyntheticScene(cfg), SyntheticScene(cfg)
    forward = [a.render(i) for i in range(60)]
    for i in (59, 3, 40, 17, 0, 40):  # any order, twice
        image, truth = b.render(i)
        np.testing.assert_array_equal(image, forward[i][0])
        np.testing.assert_array_equal(truth.mask, forward[i][1].mask)
        np.testing.assert_array_equal(truth.shadow, forward[i][1].shadow)
        np.testing.assert_array_equal(truth.boxes, forward[i][1].boxes)
        np.testing.assert_array_equal(truth.ids, forward[i][1].ids)
        np.testing.assert_array_equal(truth.background, forward[i][1].background)
    for (f1, _), (f2, _) in zip(a, a, strict=True):
        np.testing.assert_array_equal(f1.image, f2.image)
    other = SyntheticScene(cfg, seed=12).render(45)[0]
    assert np.abs(other.astype(int) - forward[45][0].astype(int)).mean() > 5


@pytest.mark.parametrize("which", ["default_frames", "busy_frames"])
def test_boxes_tightly_bound_the_mask_of_each_object(which: str, request) -> None:
    scene, frames = request.getfixturevalue(which)
    H, W = scene.config.height, scene.config.width
    n_boxes = 0
    for _, truth in frames:
        np.testing.assert_array_equal(truth.mask, truth.labels >= 0)
        assert not (truth.mask & truth.shadow).any()
        assert len(set(truth.ids.tolist())) == len(truth.ids)
        assert not np.isin(truth.hidden_ids, truth.ids).any()
        assert set(np.unique(truth.labels[truth.mask]).tolist()) == set(truth.ids.tolist())
        for k, box, full, frac in zip(truth.ids, truth.boxes, truth.full_boxes,
                                      truth.visible_fraction, strict=True):
            ys, xs = np.nonzero(truth.labels == k)
            assert xs.size > 0
            np.testing.assert_array_equal(box, [xs.min(), ys.min(), xs.max() + 1, ys.max() + 1])
            assert (box[:2] >= full[:2]).all() and (box[2:] <= full[2:]).all()
            assert 0 <= full[0] < full[2] <= W and 0 <= full[1] < full[3] <= H
            assert 0 < frac <= 1
            n_boxes += 1
    assert n_boxes > 200


def test_empty_frames_have_no_objects(default_frames) -> None:
    scene, frames = default_frames
    for _, truth in frames[: scene.config.empty_frames]:
        assert truth.ids.size == 0 and not truth.mask.any() and truth.hidden_ids.size == 0
    assert any(t.ids.size for _, t in frames[scene.config.empty_frames:])


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_objects_enter_and_leave_through_the_borders(seed: int) -> None:
    scene = SyntheticScene(seed=seed, noise_sigma=0.0)
    H, W = scene.config.height, scene.config.width
    truths = [t for _, t in _render_all(scene)]
    entered = left = 0
    for k in range(scene.config.n_objects):
        view = np.array([_in_view(t, k) for t in truths])
        assert view.any(), f"object {k} never appears"
        first, last = np.flatnonzero(view)[[0, -1]]
        assert first > scene.config.empty_frames - 1
        assert _touches_border(_full_box(truths[first], k), W, H)  # enters through a border
        entered += 1
        if last < len(truths) - 1:
            assert _touches_border(_full_box(truths[last], k), W, H)  # leaves through one
            left += 1
        assert view[first:last + 1].all()  # one pass, no gaps
    assert entered == scene.config.n_objects and left >= 2


def test_without_enter_leave_objects_stay_inside() -> None:
    scene = SyntheticScene(enter_leave=False, n_objects=5, seed=4, n_frames=120)
    H, W = scene.config.height, scene.config.width
    for i in range(scene.config.empty_frames, 120):
        truth = scene.render(i)[1]
        in_view = np.concatenate([truth.ids, truth.hidden_ids])
        assert sorted(in_view.tolist()) == list(range(5))
        for k in range(5):
            assert not _touches_border(_full_box(truth, k), W, H)


@pytest.mark.parametrize("enter_leave", [True, False])
def test_reentering_object_keeps_its_id(enter_leave: bool) -> None:
    scene = SyntheticScene(reenter=True, enter_leave=enter_leave, seed=3)
    H, W = scene.config.height, scene.config.width
    truths = [t for _, t in _render_all(scene)]
    view = np.array([_in_view(t, 0) for t in truths])
    starts = np.flatnonzero(np.diff(view.astype(int)) == 1) + 1
    ends = np.flatnonzero(np.diff(view.astype(int)) == -1) + 1
    assert len(starts) >= 2 and len(ends) >= 1
    gap = starts[1] - ends[0]
    assert gap >= 10  # out of the field of view for a while, then back with id 0
    assert _touches_border(_full_box(truths[ends[0] - 1], 0), W, H)
    assert _touches_border(_full_box(truths[starts[1]], 0), W, H)
    assert scene.objects[0].role == "reenter"


@pytest.mark.parametrize("seed", [0, 1, 2, 3])
def test_occluder_hides_an_object_for_several_frames(seed: int) -> None:
    scene = SyntheticScene(occluder=True, seed=seed, noise_sigma=0.0)
    truths = [t for _, t in _render_all(scene)]
    hider = next(o.id for o in scene.objects if o.role == "hider")
    hidden = np.array([np.isin(hider, t.hidden_ids) for t in truths])
    runs = np.diff(np.flatnonzero(np.diff(np.r_[0, hidden.astype(int), 0]) != 0))[::2]
    assert runs.size and runs.max() >= 5
    # While hidden it is behind the pillar, whose pixels are never foreground.
    x0, x1 = scene.pillar
    for t in (t for t, h in zip(truths, hidden, strict=True) if h):
        box = _full_box(t, hider)
        assert x0 <= box[0] and box[2] <= x1
    pillar_cols = np.zeros(scene.config.width, bool)
    pillar_cols[x0:x1] = True
    assert not any(t.mask[:, pillar_cols].any() for t in truths)
    # The pillar is background: static in the clean background.
    np.testing.assert_array_equal(truths[0].background[:, x0:x1], truths[-1].background[:, x0:x1])


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_objects_cross_and_the_nearer_one_occludes(seed: int) -> None:
    scene = SyntheticScene(seed=seed)
    H, W = scene.config.height, scene.config.width
    occluded = 0
    for _, t in _render_all(scene):
        for box, full, frac in zip(t.boxes, t.full_boxes, t.visible_fraction, strict=True):
            if frac < 0.8 and not _touches_border(full, W, H):
                occluded += 1
                assert (box[2] - box[0]) * (box[3] - box[1]) <= (full[2] - full[0]) * (
                    full[3] - full[1])
    assert occluded >= 3


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_objects_differ_from_background_in_brightness_and_colour(seed: int) -> None:
    scene = SyntheticScene(seed=seed, n_objects=6, noise_sigma=0.0)
    for i in range(scene.config.empty_frames, len(scene), 4):
        image, t = scene.render(i)
        for k in t.ids:
            sel = t.labels == k
            if sel.sum() < 40:
                continue
            obj, bg = image[sel].mean(0), t.background[sel].astype(float).mean(0)
            assert abs(obj @ LUMA - bg @ LUMA) > 25
            assert np.abs(obj / obj.sum() - bg / bg.sum()).max() > 0.05


def test_sudden_and_gradual_illumination_change_the_brightness() -> None:
    g = 1.35
    sudden = SyntheticScene(illumination="sudden", illumination_frame=100, n_objects=0)
    before = sudden.render(99)[1].background.astype(float).mean()
    after = sudden.render(100)[1].background.astype(float).mean()
    assert after / before == pytest.approx(g, rel=0.03)
    assert sudden.render(100)[0].mean() / sudden.render(99)[0].mean() == pytest.approx(g, rel=0.03)
    assert sudden.render(99)[1].gain == 1.0 and sudden.render(100)[1].gain == g

    gradual = SyntheticScene(illumination="gradual", illumination_frame=100,
                             illumination_ramp=60, n_objects=0)
    means = np.array([gradual.render(i)[1].background.mean() for i in range(0, 200, 5)])
    assert (np.diff(means) >= -0.01).all()  # monotone ramp
    assert np.abs(np.diff(means)).max() < 0.1 * means[0]  # no jump
    assert means[-1] / means[0] == pytest.approx(g, rel=0.03)
    assert gradual.gain(100) == pytest.approx((1 + g) / 2)
    steady = SyntheticScene(n_objects=0)
    assert steady.render(199)[1].background.mean() == pytest.approx(
        steady.render(0)[1].background.mean())


def test_dimming_gain_below_one() -> None:
    scene = SyntheticScene(illumination="sudden", illumination_gain=0.6, illumination_frame=50)
    ratio = scene.render(50)[1].background.mean() / scene.render(49)[1].background.mean()
    assert ratio == pytest.approx(0.6, rel=0.03)


def test_shadows_are_darker_same_chroma_and_not_foreground() -> None:
    scene = SyntheticScene(shadows=True, noise_sigma=0.0, seed=2)
    without = SyntheticScene(shadows=False, noise_sigma=0.0, seed=2)
    n_shadow = 0
    for i in range(scene.config.empty_frames, len(scene), 3):
        image, t = scene.render(i)
        assert not (t.shadow & t.mask).any()
        free = ~t.mask & ~t.shadow
        # Outside objects and shadows the image is the clean background (noise is off),
        # apart from the faint penumbra rim below the shadow threshold.
        diff = np.abs(image.astype(int) - t.background.astype(int)).max(2)
        assert (diff[free] <= 0.25 * 0.4 * 255).all()
        if not t.shadow.any():
            continue
        n_shadow += int(t.shadow.sum())
        img = image[t.shadow].astype(float) + 0.5
        bg = t.background[t.shadow].astype(float) + 0.5
        ratio = img / bg
        assert np.median(ratio, axis=0) == pytest.approx([0.6] * 3, abs=0.05)
        assert (ratio < 0.93).all()  # every shadow pixel is clearly darker
        chroma = np.abs(img / img.sum(1, keepdims=True) - bg / bg.sum(1, keepdims=True))
        assert np.median(chroma) < 0.01
        np.testing.assert_array_equal(t.mask, without.render(i)[1].mask)
    assert n_shadow > 1000
    assert not any(without.render(i)[1].shadow.any() for i in range(0, 200, 10))


def test_jitter_shifts_image_and_truth() -> None:
    steady = SyntheticScene(noise_sigma=0.0, seed=6)
    shaky = SyntheticScene(noise_sigma=0.0, seed=6, jitter=1.5)
    offsets = np.array([shaky.offset(i) for i in range(len(shaky))])
    assert offsets.std(0) == pytest.approx([1.5, 1.5], rel=0.25)
    assert (np.array([steady.offset(i) for i in range(len(steady))]) == 0).all()
    W, H = 320, 240
    n_compared = 0
    for i in range(40, 200, 10):
        (_, t0), (image, t1) = steady.render(i), shaky.render(i)
        dx, dy = t1.offset
        assert (dx, dy) == tuple(offsets[i])
        np.testing.assert_array_equal(image[~t1.mask], t1.background[~t1.mask])
        # Background: the shaky frame is the steady one shifted by the offset.
        M = np.float32([[1, 0, dx], [0, 1, dy]])
        warped = cv2.warpAffine(t0.background, M, (W, H),
                                flags=cv2.INTER_LINEAR | cv2.WARP_INVERSE_MAP)
        inner = (slice(8, H - 8), slice(8, W - 8))
        err_shifted = np.abs(warped[inner].astype(int) - t1.background[inner].astype(int)).mean()
        err_raw = np.abs(t0.background[inner].astype(int) - t1.background[inner].astype(int)).mean()
        assert err_shifted < 2.0
        if abs(dx) + abs(dy) > 1:
            assert err_raw > 2 * err_shifted
        # Boxes move by -offset.
        for k, full in zip(t1.ids, t1.full_boxes, strict=True):
            if k in t0.ids:
                ref = t0.full_boxes[list(t0.ids).index(k)]
                if not (_touches_border(full, W, H) or _touches_border(ref, W, H)):
                    centre_shift = (full[:2] + full[2:] - ref[:2] - ref[2:]) / 2
                    np.testing.assert_allclose(centre_shift, [-dx, -dy], atol=1.0)
                    n_compared += 1
    assert n_compared > 10


def test_waving_patch_moves_but_is_background() -> None:
    scene = SyntheticScene(waving=True, n_objects=0, noise_sigma=0.0)
    plain = SyntheticScene(n_objects=0, noise_sigma=0.0)
    b0, b1 = scene.render(30)[1].background, scene.render(34)[1].background
    changed = np.abs(b0.astype(int) - b1.astype(int)).max(2) > 10
    assert 0.01 < changed.mean() < 0.2  # a patch, not the whole frame
    for i in (30, 34):
        image, t = scene.render(i)
        assert not t.mask.any() and t.ids.size == 0
        np.testing.assert_array_equal(image, t.background)
    np.testing.assert_array_equal(plain.render(30)[1].background, plain.render(34)[1].background)
    # The objects are unchanged by the waving patch.
    a = SyntheticScene(waving=True, seed=1).render(100)[1]
    b = SyntheticScene(seed=1).render(100)[1]
    np.testing.assert_array_equal(a.boxes, b.boxes)


def test_scene_cut_switches_background() -> None:
    scene = SyntheticScene(cut_frame=100, n_objects=2)
    bg = [scene.render(i)[1].background.astype(int) for i in (50, 99, 100, 150)]
    np.testing.assert_array_equal(bg[0], bg[1])
    np.testing.assert_array_equal(bg[2], bg[3])
    assert np.abs(bg[1] - bg[2]).mean() > 15
    no_cut = SyntheticScene(n_objects=2)
    np.testing.assert_array_equal(no_cut.render(99)[1].background, bg[1])
    np.testing.assert_array_equal(no_cut.render(100)[1].background, bg[1])


@pytest.mark.parametrize("kwargs", [
    dict(n_objects=0),
    dict(width=32, height=32, n_objects=3, shadows=True, occluder=True, waving=True,
         jitter=1.0, reenter=True, cut_frame=10, n_frames=40, empty_frames=2),
    dict(width=640, height=360, n_objects=12, n_frames=20, enter_leave=False),
])
def test_extreme_sizes_render(kwargs: dict) -> None:
    scene = SyntheticScene(**kwargs)
    for i in range(0, len(scene), 5):
        image, truth = scene.render(i)
        assert image.shape == (scene.config.height, scene.config.width, 3)
        if scene.config.n_objects == 0:
            assert not truth.mask.any()


@pytest.mark.parametrize("kwargs, word", [
    (dict(width=31), "width"),
    (dict(height=8), "height"),
    (dict(n_objects=-1), "n_objects"),
    (dict(n_frames=0), "n_frames"),
    (dict(illumination="flicker"), "illumination"),
    (dict(illumination_gain=0.0), "illumination_gain"),
    (dict(noise_sigma=-1.0), "noise_sigma"),
    (dict(jitter=-0.5), "jitter"),
    (dict(empty_frames=-1), "empty_frames"),
    (dict(cut_frame=200), "cut_frame"),
    (dict(shadow_strength=1.5), "shadow_strength"),
    (dict(width=320.5), "width"),
    (dict(shadows="yes"), "shadows"),
])
def test_invalid_config_raises_config_error(kwargs: dict, word: str) -> None:
    with pytest.raises(ConfigError, match=word):
        SceneConfig(**kwargs)
    with pytest.raises(ConfigError, match=word):
        SyntheticScene(**kwargs)


def test_bad_scene_arguments_raise_config_error() -> None:
    with pytest.raises(ConfigError, match="n_objetcs"):
        SyntheticScene(n_objetcs=3)
    scene = SyntheticScene(n_frames=10, n_objects=1)
    for bad in (-1, 10):
        with pytest.raises(ConfigError, match="index"):
            scene.render(bad)
    with pytest.raises(ConfigError, match="object_id"):
        scene.trajectory(5)


def test_noise_has_the_configured_sigma_and_changes_every_frame() -> None:
    scene = SyntheticScene(n_objects=0, noise_sigma=4.0)
    (a, ta), (b, _) = scene.render(10), scene.render(11)
    resid = a.astype(float) - ta.background
    assert resid.std() == pytest.approx(4.0, rel=0.1)
    assert abs(resid.mean()) < 0.2
    corr = np.corrcoef(resid.ravel(), (b.astype(float) - ta.background).ravel())[0, 1]
    assert abs(corr) < 0.05
