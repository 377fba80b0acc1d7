"""Motion mask from dense optical flow (Farnebäck, SCIA 2003).

The dense flow between the previous and the current grey frame is computed
with ``cv2.calcOpticalFlowFarneback`` (polynomial expansion of each
neighbourhood, Farnebäck, "Two-frame motion estimation based on polynomial
expansion", SCIA 2003).  A pixel is foreground when its flow magnitude is at
least ``threshold`` pixels per frame.  Unlike a background model, flow needs
no learned background: it reacts from the second frame, is unaffected by
gradual illumination change, and marks only what moves now (an object that
stops disappears from the mask).  The flow can be computed on a downscaled
frame for speed; the mask is scaled back to full size.

``background()`` is a running mean of the frames, updated only at pixels
that do not move.
"""

from __future__ import annotations

import cv2
import numpy as np

from livetrack.errors import ConfigError
from livetrack.motion.base import FOREGROUND, BackgroundModel, to_uint8_image


class FarnebackFlow(BackgroundModel):
    """Foreground = pixels whose Farnebäck optical-flow magnitude exceeds a threshold.

    Farnebäck, "Two-frame motion estimation based on polynomial expansion",
    SCIA 2003 (OpenCV's ``calcOpticalFlowFarneback``).

    Parameters
    ----------
    threshold : float
        Flow magnitude, in full-resolution pixels per frame, at and above
        which a pixel is foreground.
    scale : float
        Downscale factor in (0, 1] applied before the flow (0.5 halves the
        width and height, about 4x faster).
    pyr_scale : float
        Image scale between pyramid levels (< 1).
    levels : int
        Number of pyramid levels (1 = only the original image).
    winsize : int
        Averaging window size; larger is more robust to noise, blurrier.
    iterations : int
        Iterations at each pyramid level.
    poly_n : int
        Neighbourhood size of the polynomial expansion (5 or 7).
    poly_sigma : float
        Gaussian sigma of the polynomial expansion (1.1 for poly_n 5, 1.5 for 7).
    post_median : int
        Size of the median filter applied to the mask (odd; 0 or 1 for none).
    background_rate : float
        Learning rate of the running-mean background at still pixels.

    Examples
    --------
    >>> model = FarnebackFlow()
    >>> frame = np.full((32, 32, 3), 80, np.uint8)
    >>> int(model.apply(frame).max()), int(model.apply(frame).max())
    (0, 0)
    """

    name = "flow"
    param_ranges = {**BackgroundModel.param_ranges, "winsize": (1, 99), "levels": (0, 10),
                    "iterations": (1, 100), "poly_n": (3, 15)}

    def __init__(
        self,
        threshold: float = 1.0,
        scale: float = 0.5,
        pyr_scale: float = 0.5,
        levels: int = 3,
        winsize: int = 5,
        iterations: int = 3,
        poly_n: int = 5,
        poly_sigma: float = 1.1,
        post_median: int = 3,
        background_rate: float = 0.05,
    ) -> None:
        super().__init__()
        if threshold <= 0:
            raise ConfigError(f"flow: threshold={threshold} must be > 0 pixels per frame, e.g. 1.0")
        if not 0.0 < scale <= 1.0:
            raise ConfigError(f"flow: scale={scale} must be in (0, 1], e.g. 0.5")
        if not 0.0 < pyr_scale < 1.0:
            raise ConfigError(f"flow: pyr_scale={pyr_scale} must be in (0, 1), e.g. 0.5")
        if levels < 1 or iterations < 1 or winsize < 3:
            raise ConfigError(
                f"flow: need levels ({levels}) >= 1, iterations ({iterations}) >= 1, winsize ({winsize}) >= 3"
            )
        if poly_n not in (5, 7):
            raise ConfigError(f"flow: poly_n={poly_n} must be 5 or 7")
        if not poly_sigma > 0:
            raise ConfigError(f"flow: poly_sigma={poly_sigma} must be > 0, e.g. 1.1 for poly_n 5")
        if post_median not in (0, 1) and (post_median < 3 or post_median % 2 == 0):
            raise ConfigError(f"flow: post_median={post_median} must be 0, 1 or an odd size >= 3")
        if not 0.0 < background_rate <= 1.0:
            raise ConfigError(f"flow: background_rate={background_rate} must be in (0, 1]")
        self.threshold = float(threshold)
        self.scale = float(scale)
        self.pyr_scale = float(pyr_scale)
        self.levels = int(levels)
        self.winsize = int(winsize)
        self.iterations = int(iterations)
        self.poly_n = int(poly_n)
        self.poly_sigma = float(poly_sigma)
        self.post_median = int(post_median)
        self.background_rate = float(background_rate)
        self._reset()

    def _reset(self) -> None:
        self._prev: np.ndarray | None = None
        self._mean: np.ndarray | None = None

    def _grey(self, image: np.ndarray) -> np.ndarray:
        grey = image if image.ndim == 2 else cv2.cvtColor(image, cv2.COLOR_BGR2GRAY)
        if self.scale < 1.0:
            h, w = grey.shape
            size = (max(8, round(w * self.scale)), max(8, round(h * self.scale)))
            grey = cv2.resize(grey, size, interpolation=cv2.INTER_AREA)
        return grey

    def _apply(self, image: np.ndarray) -> np.ndarray:
        h, w = image.shape[:2]
        grey = self._grey(image)
        if self._prev is None:
            self._prev = grey
            self._mean = image.astype(np.float32)
            return np.zeros((h, w), np.uint8)
        flow = cv2.calcOpticalFlowFarneback(
            self._prev, grey, None, self.pyr_scale, self.levels, self.winsize,
            self.iterations, self.poly_n, self.poly_sigma, 0,
        )
        self._prev = grey
        # Magnitude in full-resolution pixels: flow on a downscaled frame is smaller by `scale`.
        sx = w / grey.shape[1]
        sy = h / grey.shape[0]
        mag2 = (flow[..., 0] * sx) ** 2 + (flow[..., 1] * sy) ** 2
        small = np.where(mag2 >= self.threshold**2, np.uint8(FOREGROUND), np.uint8(0))
        mask = small if small.shape == (h, w) else cv2.resize(small, (w, h), interpolation=cv2.INTER_NEAREST)
        if self.post_median >= 3:
            mask = cv2.medianBlur(mask, self.post_median)
        still = mask == 0
        cv2.accumulateWeighted(image, self._mean, self.background_rate, mask=still.astype(np.uint8))
        return mask

    def background(self) -> np.ndarray:
        """Running mean of the frames at pixels that were not moving.

        Raises
        ------
        ModelError
            When no frame has been applied yet.
        """
        if self._mean is None:
            raise self._not_learned()
        return to_uint8_image(self._mean)
