"""Tests of livetrack.track.single.base: the box checks and clipping helpers."""

from __future__ import annotations

import numpy as np
import pytest

from livetrack.errors import ConfigError
from livetrack.track.single.base import check_box, clip_box, clip_region


def test_check_box():
    assert check_box([1, 2, 11, 12], (20, 30), "t").dtype == np.float32
    for bad, match in (([1, 2, 3], "4 finite"), ([5, 5, 5, 9], "empty"), ([40, 1, 50, 9], "outside")):
        with pytest.raises(ConfigError, match=match):
            check_box(bad, (20, 30), "t")


def test_clip_box_and_region():
    box = np.array([-3.5, 2.2, 31.0, 18.6])
    assert clip_box(box, (20, 30, 3)).tolist() == [0.0, 2.2, 30.0, 18.6]
    assert clip_region(box, (20, 30)) == (0, 2, 30, 19)
    assert clip_region(np.array([40.0, 1.0, 50.0, 9.0]), (20, 30)) == (40, 1, 30, 9)  # empty
