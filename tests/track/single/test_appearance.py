"""Tests of livetrack.track.single.appearance: similarity, blending and search of a stored look."""

from __future__ import annotations

import numpy as np
import pytest

from livetrack.errors import ConfigError
from livetrack.track.single.appearance import Appearance


def _scene(seed: int = 0, at: tuple[int, int] = (40, 30)) -> tuple[np.ndarray, np.ndarray]:
    """A grey-noise frame with a textured coloured object pasted at ``at`` (x, y)."""
    rng = np.random.default_rng(seed)
    image = rng.integers(90, 110, (120, 160, 3), dtype=np.uint8)
    obj = np.random.default_rng(7).integers(0, 256, (24, 16, 3), dtype=np.uint8)
    obj[..., 2] = 230  # red-ish
    x, y = at
    image[y:y + 24, x:x + 16] = obj
    return image, np.array([x, y, x + 16, y + 24], np.float64)


def test_the_same_object_is_similar_and_background_is_not():
    image, box = _scene()
    look = Appearance(image, box)
    moved, moved_box = _scene(seed=1, at=(90, 60))
    same, ncc, bc = look.similarity(moved, moved_box)
    assert same > 0.8 and ncc > 0.8 and bc > 0.8
    other, _, _ = look.similarity(moved, np.array([10.0, 70.0, 26.0, 94.0]))
    assert other < 0.4


def test_a_box_partly_outside_the_image_scores_lower():
    image, box = _scene(at=(0, 30))
    look = Appearance(image, box)
    inside = look.similarity(image, box)[0]
    half_out = look.similarity(image, box - np.array([8.0, 0.0, 8.0, 0.0]))[0]
    assert half_out < inside
    assert look.similarity(image, np.array([-40.0, 0.0, -20.0, 10.0])) == (0.0, 0.0, 0.0)


def test_search_finds_the_object_in_a_region():
    image, box = _scene()
    look = Appearance(image, box)
    moved, moved_box = _scene(seed=2, at=(70, 50))
    found = look.search(moved, np.array([40.0, 20.0, 130.0, 110.0]), (16.0, 24.0), 1.0)
    assert found and np.abs(found[0] - moved_box).max() <= 2


def test_blend_moves_the_template_towards_the_new_view():
    image, box = _scene()
    look = Appearance(image, box)
    before = look.template.copy()
    look.blend(np.zeros_like(image), box, 0.5)
    assert np.allclose(look.template, 0.5 * before, atol=1.0)
    look.blend(image, box, 0.0)  # rate 0: unchanged
    assert np.allclose(look.template, 0.5 * before, atol=1.0)


def test_a_box_under_3x3_pixels_is_a_config_error():
    image, _ = _scene()
    with pytest.raises(ConfigError, match="under 3x3 pixels"):
        Appearance(image, np.array([10.0, 10.0, 12.0, 30.0]))
