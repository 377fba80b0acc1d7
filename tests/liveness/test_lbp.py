"""Tests of livetrack.liveness.lbp: circular LBP codes, u2 mapping, histograms, colour features."""

from __future__ import annotations

import math

import cv2
import numpy as np
import pytest

from livetrack.errors import ConfigError, ModelError
from livetrack.liveness.lbp import (
    feature_length,
    lbp_codes,
    lbp_features,
    lbp_histogram,
    n_bins,
    uniform_mapping,
)


def reference_lbp(image: np.ndarray, radius: int, points: int) -> np.ndarray:
    """Ojala et al. (TPAMI 2002) circular LBP, one pixel and one point at a time."""
    img = image.astype(np.float64)
    h, w = img.shape
    out = np.zeros((h - 2 * radius, w - 2 * radius), dtype=np.int64)
    for i in range(radius, h - radius):
        for j in range(radius, w - radius):
            centre = img[i, j]
            code = 0
            for p in range(points):
                y = i - radius * math.sin(2 * math.pi * p / points)
                x = j + radius * math.cos(2 * math.pi * p / points)
                y, x = round(y, 9), round(x, 9)
                y0, x0 = math.floor(y), math.floor(x)
                fy, fx = y - y0, x - x0
                value = ((1 - fy) * (1 - fx) * img[y0, x0]
                         + (1 - fy) * fx * img[y0, min(x0 + 1, w - 1)]
                         + fy * (1 - fx) * img[min(y0 + 1, h - 1), x0]
                         + fy * fx * img[min(y0 + 1, h - 1), min(x0 + 1, w - 1)])
                if value >= centre - 1e-9:
                    code |= 1 << p
            out[i - radius, j - radius] = code
    return out


def test_hand_computed_codes_on_a_ramp():
    # I = 5 + 3 dy + dx: neighbours east, south-west, south, south-east are >= the centre.
    ramp = np.arange(1, 10, dtype=np.uint8).reshape(3, 3)
    assert lbp_codes(ramp, 1, 4).tolist() == [[1 + 8]]  # east (6) and south (8)
    assert lbp_codes(ramp, 1, 8).tolist() == [[1 + 32 + 64 + 128]]


@pytest.mark.parametrize(("radius", "points"), [(1, 8), (2, 8), (1, 4), (2, 12), (1, 16)])
def test_codes_match_the_loop_reference(radius, points):
    rng = np.random.default_rng(radius * 100 + points)
    image = rng.integers(0, 256, (5, 5)).astype(np.uint8)
    image[1:3, 1:3] = image[2, 2]  # some ties: g_p == g_c sets the bit
    expected = reference_lbp(image, radius, points)
    got = lbp_codes(image, radius, points)
    assert got.shape == (5 - 2 * radius, 5 - 2 * radius)
    np.testing.assert_array_equal(got.astype(np.int64), expected)
    np.testing.assert_array_equal(lbp_codes(image.astype(np.float64), radius, points), got)


def test_constant_and_rotated_constant_images_give_all_ones():
    flat = np.full((9, 11), 117, np.uint8)
    for radius in (1, 2, 3):
        for image in (flat, np.rot90(flat), flat.astype(np.float32) / 255.0):
            assert np.all(lbp_codes(image, radius, 8) == 255)
    assert np.all(lbp_codes(flat, 2, 16) == 2 ** 16 - 1)


@pytest.mark.parametrize("radius", [1, 2])
def test_rotating_the_image_rotates_the_code_bits(radius):
    # 90 degrees counter-clockwise moves neighbour p to p + 2 (P = 8).
    image = np.random.default_rng(3).random((12, 12))
    codes = lbp_codes(image, radius, 8).astype(np.int64)
    rotated = lbp_codes(np.rot90(image), radius, 8).astype(np.int64)
    expected = ((np.rot90(codes) << 2) | (np.rot90(codes) >> 6)) & 0xFF
    np.testing.assert_array_equal(rotated, expected)


def test_uniform_mapping_p8():
    table = uniform_mapping(8)
    assert table.shape == (256,)
    assert n_bins(8) == 59 and int(table.max()) + 1 == 59
    uniform = [c for c in range(256)
               if sum(((c >> i) & 1) != ((c >> ((i + 1) % 8)) & 1) for i in range(8)) <= 2]
    assert len(uniform) == 58
    assert sorted(table[uniform].tolist()) == list(range(58))  # distinct bins
    others = np.setdiff1d(np.arange(256), uniform)
    assert np.all(table[others] == 58)
    assert table[0] == 0 and table[255] == 57 and table[0b00000101] == 58
    assert int(uniform_mapping(4).max()) + 1 == 4 * 3 + 3


def test_histograms_sum_to_one_per_cell():
    image = np.random.default_rng(1).integers(0, 256, (40, 33)).astype(np.uint8)
    hist = lbp_histogram(image, 1, 8)
    assert hist.shape == (59,)
    assert hist.sum() == pytest.approx(1.0)
    cells = lbp_histogram(image, 2, 8, grid=(3, 2))
    assert cells.shape == (6 * 59,)
    np.testing.assert_allclose(cells.reshape(6, 59).sum(axis=1), 1.0)
    # all cells pooled with their pixel counts give back the whole histogram
    codes = lbp_codes(image, 2, 8)
    whole = np.bincount(uniform_mapping(8)[codes].ravel(), minlength=59) / codes.size
    rows = np.bincount((np.arange(codes.shape[0]) * 3) // codes.shape[0])
    cols = np.bincount((np.arange(codes.shape[1]) * 2) // codes.shape[1])
    weights = (rows[:, None] * cols[None, :]).ravel() / codes.size
    np.testing.assert_allclose((cells.reshape(6, 59) * weights[:, None]).sum(0), whole)


def test_feature_length_formula():
    crop = np.random.default_rng(2).integers(0, 256, (90, 70, 3)).astype(np.uint8)
    assert feature_length() == 6 * 3 * 59 == 1062
    assert lbp_features(crop).shape == (1062,)
    f = lbp_features(crop, size=48, color_spaces=("gray", "lab"), radii=(1, 2), grid=(2, 2))
    assert f.shape == (feature_length(("gray", "lab"), (1, 2), 8, (2, 2)),) == (4 * 2 * 4 * 59,)
    np.testing.assert_allclose(f.reshape(-1, 59).sum(axis=1), 1.0)
    # order: channel -> radius -> bins; first block is gray at radius 1
    gray = cv2.cvtColor(cv2.resize(crop, (48, 48), interpolation=cv2.INTER_AREA),
                        cv2.COLOR_BGR2GRAY)
    np.testing.assert_allclose(f[:4 * 59], lbp_histogram(gray, 1, 8, grid=(2, 2)))
    np.testing.assert_allclose(f[4 * 59:8 * 59], lbp_histogram(gray, 2, 8, grid=(2, 2)))


def test_sharp_and_blurred_textures_differ():
    rng = np.random.default_rng(5)
    sharp = rng.integers(0, 256, (64, 64, 3)).astype(np.uint8)
    blurred = cv2.GaussianBlur(sharp, (0, 0), 2.0)
    a, b = lbp_features(sharp), lbp_features(blurred)
    hists = 18
    # mean L1 distance per histogram (max 2): noise vs smooth blobs is far apart
    assert np.abs(a - b).sum() / hists > 0.5
    # blurring removes micro-texture: fewer non-uniform (noisy) patterns in every histogram
    other = uniform_mapping(8)[0b00000101]
    assert np.all(b.reshape(hists, 59)[:, other] < a.reshape(hists, 59)[:, other])


def test_bad_inputs_raise():
    with pytest.raises(ConfigError, match="radius"):
        lbp_codes(np.zeros((5, 5)), 0, 8)
    with pytest.raises(ConfigError, match="points"):
        lbp_codes(np.zeros((5, 5)), 1, 40)
    with pytest.raises(ModelError, match="too small"):
        lbp_codes(np.zeros((4, 4)), 2, 8)
    with pytest.raises(ModelError, match="single-channel"):
        lbp_codes(np.zeros((5, 5, 3)), 1, 8)
    crop = np.zeros((20, 20, 3), np.uint8)
    with pytest.raises(ConfigError, match="colour space"):
        lbp_features(crop, color_spaces=("xyz",))
    with pytest.raises(ModelError, match="uint8"):
        lbp_features(crop.astype(np.float32))
    with pytest.raises(ConfigError, match="too small"):
        lbp_features(crop, size=6)
