"""Pixel precision / recall pooling against hand-counted masks."""

import numpy as np
import pytest

from livetrack.eval.synthetic import pixel_precision_recall
from livetrack.motion.base import BackgroundModel


class Fixed(BackgroundModel):
    """Marks the left half of every frame foreground (127 in the top-right corner: shadow)."""

    name = "fixed"

    def _apply(self, image):
        m = np.zeros(image.shape[:2], np.uint8)
        m[:, :2] = 255
        m[0, 3] = 127
        return m

    def _reset(self):
        pass

    def background(self):
        return np.zeros((4, 4, 3), np.uint8)


def test_pooled_counts_from_start():
    truth = np.zeros((4, 4), bool)
    truth[:, 1:3] = True  # 8 true pixels; the model hits 4 of them and flags 4 false ones
    frames = [(np.zeros((4, 4, 3), np.uint8), truth)] * 3
    p, r = pixel_precision_recall(Fixed(), frames, start=1)
    assert p == pytest.approx(0.5) and r == pytest.approx(0.5)
    empty = np.zeros((4, 4), bool)
    p, r = pixel_precision_recall(Fixed(), [(frames[0][0], empty)] * 2 + frames, start=0, stop=2)
    assert p == 0.0 and r == 0.0  # only the first two (empty-truth) frames count
