"""Approximate temporal median background (McFarlane & Schofield, 1995).

The median of a pixel's recent values is a background that moving objects do
not bias as long as they cover the pixel less than half of the time.  Instead of
keeping a buffer, McFarlane & Schofield move the estimate one step towards each
new value: ``B <- B + step * sign(I - B)``.  The estimate converges to the
median of the pixel's distribution, costs one comparison per pixel and needs no
selective update, so ghosts and moved objects are absorbed at ``step`` grey
levels per frame.

Optionally the threshold is adapted per pixel in the same streaming way: the
median absolute deviation ``D`` of ``|I - B|`` is tracked with
``D <- D + mad_step * sign(|I - B| - D)`` (the estimator of the Sigma-Delta
filter, Manzanera & Richefeu 2004) and a pixel is foreground when
``|I - B| > max(threshold, k * 1.4826 * D)`` (1.4826 D estimates a Gaussian
sigma).

References
----------
McFarlane & Schofield, "Segmentation and tracking of piglets in images",
Machine Vision and Applications 8(3), 1995.

Manzanera & Richefeu, "A robust and computationally efficient motion detection
algorithm based on Sigma-Delta background estimation", ICVGIP 2004.
"""

from __future__ import annotations

import cv2
import numpy as np

from livetrack.errors import ConfigError
from livetrack.motion.base import BACKGROUND, FOREGROUND, BackgroundModel, to_uint8_image

#: ratio of a Gaussian's standard deviation to its median absolute deviation
MAD_TO_SIGMA = 1.4826


class ApproximateMedian(BackgroundModel):
    """Streaming approximate median background with an optional MAD-adapted threshold.

    A pixel is foreground when the largest channel difference ``|I - B|``
    exceeds its threshold.  All pixels are updated every frame (the median is
    robust to passing objects).

    Parameters
    ----------
    step : float
        Grey levels the background moves towards each frame (1 in the paper).
    threshold : float
        Difference above which a pixel is foreground; with ``adaptive`` the
        lower bound of the per-pixel threshold.
    adaptive : bool
        Adapt the threshold per pixel from a running median absolute deviation.
    k : float
        With ``adaptive``: the threshold is ``k`` robust standard deviations (``1.4826 * MAD``).
    mad_step : float
        Grey levels the MAD estimate moves each frame.
    median_size : int
        Odd size of the median filter that cleans the mask (0 or 1: none).
    """

    name = "median"
    param_ranges = {**BackgroundModel.param_ranges, "k": (0.01, 100.0)}

    def __init__(
        self,
        step: float = 1.0,
        threshold: float = 25.0,
        adaptive: bool = True,
        k: float = 3.0,
        mad_step: float = 0.25,
        median_size: int = 5,
    ) -> None:
        super().__init__()
        who = type(self).__name__
        if not 0 < step <= 64:
            raise ConfigError(f"{who}: step={step} must be in (0, 64]; use 1")
        if not 0 <= threshold < 255:
            raise ConfigError(f"{who}: threshold={threshold} must be in [0, 255)")
        if k <= 0 or mad_step <= 0:
            raise ConfigError(f"{who}: k={k} and mad_step={mad_step} must be positive")
        if median_size < 0 or (median_size > 1 and median_size % 2 == 0):
            raise ConfigError(f"{who}: median_size={median_size} must be 0, 1 or odd")
        self.step = float(step)
        self.threshold = float(threshold)
        self.adaptive = bool(adaptive)
        self.k = float(k)
        self.mad_step = float(mad_step)
        self.median_size = int(median_size)
        self._bg: np.ndarray | None = None
        self._mad: np.ndarray | None = None

    @property
    def mad(self) -> np.ndarray | None:
        """Running median absolute deviation per pixel and channel (float32), or ``None``."""
        return self._mad

    def thresholds(self) -> np.ndarray:
        """Current per-pixel, per-channel threshold (float32).

        Raises
        ------
        ModelError
            When no frame has been applied yet.
        """
        if self._bg is None or self._mad is None:
            raise self._not_learned()
        if not self.adaptive:
            return np.full(self._bg.shape, self.threshold, np.float32)
        return np.maximum(np.float32(self.k * MAD_TO_SIGMA) * self._mad, np.float32(self.threshold))

    def _apply(self, image: np.ndarray) -> np.ndarray:
        frame = image.astype(np.float32)
        if self._bg is None or self._mad is None:
            self._bg = frame
            self._mad = np.full(frame.shape, self.threshold / (self.k * MAD_TO_SIGMA), np.float32)
            return np.zeros(image.shape[:2], np.uint8)
        diff = frame - self._bg
        absdiff = np.abs(diff)
        over = absdiff > self.thresholds()
        if over.ndim == 3:
            over = over[:, :, 0] | over[:, :, 1] | over[:, :, 2]
        mask = np.where(over, FOREGROUND, BACKGROUND).astype(np.uint8)
        if self.median_size > 1:
            mask = cv2.medianBlur(mask, self.median_size)
        # McFarlane & Schofield: one step towards the new value, at every pixel.
        self._bg += np.float32(self.step) * np.sign(diff)
        if self.adaptive:
            step = np.sign(absdiff - self._mad) * np.float32(self.mad_step)
            step[over] = 0.0  # learn the deviation of the background only
            self._mad += step
            np.maximum(self._mad, 0.0, out=self._mad)
        return mask

    def _reset(self) -> None:
        self._bg = None
        self._mad = None

    def background(self) -> np.ndarray:
        """The median estimate as a uint8 image.

        Raises
        ------
        ModelError
            When no frame has been applied yet.
        """
        if self._bg is None:
            raise self._not_learned()
        return to_uint8_image(self._bg)
