"""Offline pass: gap interpolation and short-track removal."""

from __future__ import annotations

import numpy as np
import pytest

from livetrack.errors import ConfigError
from livetrack.track.offline import drop_short_tracks, interpolate_gaps, postprocess


def rows(*r):
    return np.array(r, np.float64)


def test_linear_interpolation_of_a_recovered_gap():
    r = rows([1, 7, 0, 0, 10, 20, 0.9], [5, 7, 40, 8, 14, 20, 0.5], [3, 2, 100, 100, 5, 5, 1.0])
    out = interpolate_gaps(r)
    t7 = out[out[:, 1] == 7]
    assert t7[:, 0].tolist() == [1, 2, 3, 4, 5]
    assert np.allclose(t7[:, 2], [0, 10, 20, 30, 40])
    assert np.allclose(t7[:, 3], [0, 2, 4, 6, 8])
    assert np.allclose(t7[:, 4], [10, 11, 12, 13, 14])
    assert np.allclose(t7[:, 6], [0.9, 0.8, 0.7, 0.6, 0.5])
    assert len(out[out[:, 1] == 2]) == 1  # a single-row track has no gap
    assert np.all(np.diff(out[:, 0]) >= 0)  # sorted by frame


def test_gaps_longer_than_max_gap_and_extra_columns():
    r = rows([1, 1, 0, 0, 1, 1, 1, -1, -1, -1], [10, 1, 9, 0, 1, 1, 1, -1, -1, -1])
    assert len(interpolate_gaps(r, max_gap=7)) == 2
    out = interpolate_gaps(r, max_gap=8)
    assert len(out) == 10 and out.shape[1] == 10 and np.all(out[:, 7:] == -1)
    assert np.allclose(out[:, 2], np.arange(10))


def test_drop_short_tracks_counts_frames_after_filling():
    r = rows([1, 1, 0, 0, 1, 1, 1], [4, 1, 3, 0, 1, 1, 1], [1, 2, 0, 0, 1, 1, 1], [2, 2, 0, 0, 1, 1, 1])
    assert set(drop_short_tracks(r, 3)[:, 1]) == set()
    assert set(postprocess(r, max_gap=5, min_length=3)[:, 1]) == {1}  # 2 rows + 2 filled
    assert set(postprocess(r, max_gap=5, min_length=2)[:, 1]) == {1, 2}


def test_empty_and_bad_input():
    assert postprocess(np.zeros((0, 7))).shape[0] == 0
    with pytest.raises(ConfigError, match="rows"):
        interpolate_gaps(np.zeros((3, 4)))
    with pytest.raises(ConfigError, match="max_gap"):
        interpolate_gaps(rows([1, 1, 0, 0, 1, 1]), max_gap=-1)
    with pytest.raises(ConfigError, match="min_length"):
        drop_short_tracks(rows([1, 1, 0, 0, 1, 1]), min_length=0)
    with pytest.raises(ConfigError, match="NaN"):
        postprocess(rows([1, 1, np.nan, 0, 1, 1]))
