"""Tests of livetrack.motion.blobs: masks rendered with cv2, boxes known exactly."""

from __future__ import annotations

import cv2
import numpy as np
import pytest

from livetrack.errors import ConfigError
from livetrack.motion.base import FOREGROUND, SHADOW
from livetrack.motion.blobs import BlobConfig, mask_to_detections


def _boxes(det) -> list[list[float]]:
    return det.xyxy.tolist()


def test_exact_boxes_of_rectangles_and_ellipse():
    m = np.zeros((120, 160), np.uint8)
    m[10:30, 20:60] = FOREGROUND  # rows 10..29, cols 20..59
    cv2.ellipse(m, (110, 80), (20, 12), 0, 0, 360, FOREGROUND, -1)
    det = mask_to_detections(m)
    assert _boxes(det) == [[20, 10, 60, 30], [90, 68, 131, 93]]
    assert det.class_id.tolist() == [0, 0]
    # fill ratio: a full rectangle is ~1, an ellipse about pi/4 of its box
    assert det.score[0] > 0.97
    assert 0.70 < det.score[1] < 0.85


def test_speckle_is_removed_and_min_area_applies():
    rng = np.random.default_rng(0)
    m = np.zeros((120, 160), np.uint8)
    # isolated single-pixel noise, 2% of pixels, far from the object
    noise = rng.random(m.shape) < 0.02
    noise[40:80, 60:100] = False
    m[noise] = FOREGROUND
    m[50:70, 70:90] = FOREGROUND
    det = mask_to_detections(m, merge_gap=0)
    assert _boxes(det) == [[70, 50, 90, 70]]
    # without opening, the speckle survives as many tiny blobs if min_area allows it
    raw = mask_to_detections(m, open_size=0, close_size=0, merge_gap=-1, min_area=1)
    assert len(raw) > 50
    # a small real blob below min_area is dropped, above it is kept
    m2 = np.zeros((60, 60), np.uint8)
    m2[5:11, 5:11] = FOREGROUND  # 36 px
    m2[30:45, 30:45] = FOREGROUND  # 225 px
    assert _boxes(mask_to_detections(m2, min_area=50)) == [[30, 30, 45, 45]]
    assert len(mask_to_detections(m2, min_area=30)) == 2


def test_fragments_of_one_object_are_merged():
    m = np.zeros((100, 100), np.uint8)
    # a person split at the waist by a 6-pixel gap (too wide for the closing)
    m[10:40, 30:50] = FOREGROUND
    m[46:80, 28:52] = FOREGROUND
    det = mask_to_detections(m, merge_gap=8)
    assert _boxes(det) == [[28, 10, 52, 80]]
    pieces = mask_to_detections(m, merge_gap=-1)
    assert len(pieces) == 2


def test_transitive_merge_and_overlap():
    m = np.zeros((60, 200), np.uint8)
    # a chain a-b-c with 5-px gaps; a and c are 40 px apart
    for x in (10, 35, 60):
        m[20:40, x : x + 20] = FOREGROUND
    assert _boxes(mask_to_detections(m, merge_gap=6)) == [[10, 20, 80, 40]]
    # a block inside the box of an L-shape, its pixels 10 px away from the L
    m = np.zeros((60, 60), np.uint8)
    m[5:50, 5:12] = FOREGROUND
    m[40:50, 5:55] = FOREGROUND
    m[10:30, 30:50] = FOREGROUND
    merged = mask_to_detections(m, merge_gap=0, close_size=0)
    assert _boxes(merged) == [[5, 5, 55, 50]]


def test_separate_objects_stay_apart():
    m = np.zeros((100, 200), np.uint8)
    m[20:60, 10:50] = FOREGROUND
    m[20:60, 70:110] = FOREGROUND  # 20 px gap
    cv2.circle(m, (160, 50), 15, FOREGROUND, -1)
    det = mask_to_detections(m, merge_gap=8)
    assert _boxes(det) == [[10, 20, 50, 60], [70, 20, 110, 60], [145, 35, 176, 66]]
    # with a large merge gap they become one
    assert len(mask_to_detections(m, merge_gap=36)) == 1


def test_shadow_excluded_by_default_and_included_on_request():
    m = np.zeros((80, 120), np.uint8)
    m[10:40, 20:50] = FOREGROUND
    m[40:60, 20:90] = SHADOW  # shadow cast to the right and below
    assert _boxes(mask_to_detections(m)) == [[20, 10, 50, 40]]
    assert _boxes(mask_to_detections(m, include_shadow=True)) == [[20, 10, 90, 60]]
    only_shadow = np.full((50, 50), SHADOW, np.uint8)
    assert len(mask_to_detections(only_shadow)) == 0


def test_holes_filled_and_masks_returned():
    m = np.zeros((80, 80), np.uint8)
    cv2.rectangle(m, (10, 10), (50, 50), FOREGROUND, 4)  # hollow square
    det = mask_to_detections(m, masks=True)
    assert _boxes(det) == [[8, 8, 53, 53]]
    assert det.mask is not None and det.mask.shape == (1, 80, 80)
    assert det.mask[0, 30, 30]  # interior filled
    assert det.score[0] > 0.95
    hollow = mask_to_detections(m, masks=True, fill_holes=False)
    assert not hollow.mask[0, 30, 30]
    assert hollow.score[0] < 0.5
    empty = mask_to_detections(np.zeros((30, 40), np.uint8), masks=True)
    assert len(empty) == 0 and empty.mask.shape == (0, 30, 40)


def test_mean_score_of_soft_mask_and_input_types():
    m = np.zeros((50, 50), np.float32)
    m[10:30, 10:30] = 0.8
    det = mask_to_detections(m, score="mean")
    assert _boxes(det) == [[10, 10, 30, 30]]
    assert det.score[0] == pytest.approx(0.8, abs=1e-5)
    b = m > 0.5
    assert _boxes(mask_to_detections(b)) == [[10, 10, 30, 30]]
    u = (m * 255).astype(np.uint8)  # 204 > 127 counts as foreground
    before = u.copy()
    assert mask_to_detections(u, score="mean").score[0] == pytest.approx(204 / 255, abs=1e-5)
    np.testing.assert_array_equal(u, before)  # input not modified


def test_config_and_errors():
    m = np.zeros((50, 50), np.uint8)
    m[10:40, 5:20] = FOREGROUND
    m[10:40, 26:40] = FOREGROUND  # 6-px gap: too wide for the closing, below merge_gap 8
    cfg = BlobConfig(merge_gap=2)
    assert len(cfg.apply(m)) == 2
    assert len(BlobConfig().apply(m)) == 1
    with pytest.raises(ConfigError, match="min_area"):
        BlobConfig(min_area=-1)
    with pytest.raises(ConfigError, match="score"):
        mask_to_detections(m, score="area")
    with pytest.raises(ConfigError, match="mask"):
        mask_to_detections(np.zeros((5, 5, 3), np.uint8))
    with pytest.raises(ConfigError, match="dtype"):
        mask_to_detections(np.zeros((5, 5), np.int64))


def test_many_components_are_merged_in_blocks():
    # more components than one gap-matrix block: a grid of 3x3 dots 6 px apart
    m = np.zeros((6 * 40, 6 * 40), np.uint8)
    m[::6, ::6] = FOREGROUND
    m = cv2.dilate(m, np.ones((3, 3), np.uint8))
    sep = mask_to_detections(m, open_size=0, close_size=0, merge_gap=-1, min_area=1)
    assert len(sep) == 1600
    one = mask_to_detections(m, open_size=0, close_size=0, merge_gap=4, min_area=1)
    assert _boxes(one) == [[0, 0, 236, 236]]
