"""Frame differencing: the simplest motion detectors, two-frame and three-frame.

``FrameDifference`` thresholds the absolute difference of consecutive frames,
``|I_t - I_{t-1}| > T``.  It needs no learning period and adapts instantly to
lighting, but it only sees the leading and trailing edges of an object that is
uniform inside, and it marks the object's previous position as well.

``ThreeFrameDifference`` is the three-successive-frames method of Kameda &
Minoh: a pixel moves when it differs from *both* neighbouring frames, which
removes the "trail" that two-frame differencing leaves behind.

References
----------
Jain & Nagel, "On the analysis of accumulative difference pictures from image
sequences of real world scenes", IEEE TPAMI 1(2), 1979.

Kameda & Minoh, "A human motion estimation method using 3-successive video
frames", Proc. Int. Conf. on Virtual Systems and Multimedia (VSMM), 1996.
"""

from __future__ import annotations

import cv2
import numpy as np

from livetrack.errors import ConfigError
from livetrack.motion.base import BACKGROUND, FOREGROUND, BackgroundModel


def abs_difference(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Per-pixel absolute difference of two uint8 images, maximum over colour channels.

    Parameters
    ----------
    a, b : np.ndarray
        Images of the same shape, ``H x W`` or ``H x W x 3`` uint8.

    Returns
    -------
    np.ndarray
        ``H x W`` uint8 difference.

    Examples
    --------
    >>> a = np.array([[[10, 50, 0]]], np.uint8); b = np.array([[[20, 0, 0]]], np.uint8)
    >>> int(abs_difference(a, b)[0, 0])
    50
    """
    d = cv2.absdiff(a, b)
    if d.ndim == 3:
        d = np.maximum(np.maximum(d[:, :, 0], d[:, :, 1]), d[:, :, 2])
    return d


def _check_common(who: str, threshold: float, median_size: int) -> None:
    if not 0 <= threshold < 255:
        raise ConfigError(f"{who}: threshold={threshold} is outside [0, 255); use e.g. 20")
    if median_size < 0 or (median_size > 1 and median_size % 2 == 0):
        raise ConfigError(
            f"{who}: median_size={median_size} must be 0, 1 or an odd size such as 3 or 5"
        )


def _clean(mask: np.ndarray, median_size: int) -> np.ndarray:
    return cv2.medianBlur(mask, median_size) if median_size > 1 else mask


class FrameDifference(BackgroundModel):
    """Two-frame differencing: foreground where ``|I_t - I_{t-1}| > threshold``.

    The difference is taken per colour channel and the largest channel
    difference is thresholded (Jain & Nagel, 1979).  The first frame gives an
    all-background mask.  The "background" is the previous frame.

    Parameters
    ----------
    threshold : float
        Grey-level difference above which a pixel is foreground.
    median_size : int
        Odd size of the median filter that cleans the mask (0 or 1: none).
    """

    name = "framediff"

    def __init__(self, threshold: float = 10.0, median_size: int = 5) -> None:
        super().__init__()
        _check_common(type(self).__name__, threshold, median_size)
        self.threshold = float(threshold)
        self.median_size = int(median_size)
        self._previous: np.ndarray | None = None

    def _apply(self, image: np.ndarray) -> np.ndarray:
        if self._previous is None:
            mask = np.zeros(image.shape[:2], np.uint8)
        else:
            d = abs_difference(image, self._previous)
            mask = np.where(d > self.threshold, FOREGROUND, BACKGROUND).astype(np.uint8)
            mask = _clean(mask, self.median_size)
        self._previous = image.copy()
        return mask

    def _reset(self) -> None:
        self._previous = None

    def background(self) -> np.ndarray:
        """The previous frame.

        Raises
        ------
        ModelError
            When no frame has been applied yet.
        """
        if self._previous is None:
            raise self._not_learned()
        return self._previous.copy()


class ThreeFrameDifference(BackgroundModel):
    """Three-frame differencing (Kameda & Minoh, 1996).

    With ``D(a, b) = |a - b| > threshold`` (largest channel difference):

    - ``align="current"`` (default): ``D(I_t, I_{t-1}) AND D(I_t, I_{t-2})``.
      A pixel is foreground when the *current* frame differs from both earlier
      frames, so the mask returned by ``apply(I_t)`` shows the objects where
      they are in ``I_t``, with no latency.
    - ``align="middle"``: the paper's form ``D(I_t, I_{t-1}) AND
      D(I_{t-1}, I_{t-2})``.  The two differences overlap at the object's
      position in the *middle* frame, so the mask returned by ``apply(I_t)``
      describes ``I_{t-1}`` (one frame of latency).

    The first two frames give all-background masks.  The "background" is the
    previous frame.

    Parameters
    ----------
    threshold : float
        Grey-level difference above which a pixel differs.
    align : str
        ``"current"`` (mask of ``I_t``) or ``"middle"`` (Kameda & Minoh's mask of ``I_{t-1}``).
    median_size : int
        Odd size of the median filter that cleans the mask (0 or 1: none).
    """

    name = "framediff3"

    def __init__(
        self, threshold: float = 8.0, align: str = "current", median_size: int = 5
    ) -> None:
        super().__init__()
        _check_common(type(self).__name__, threshold, median_size)
        if align not in ("current", "middle"):
            raise ConfigError(
                f"{type(self).__name__}: align={align!r} is unknown; use 'current' or 'middle'"
            )
        self.threshold = float(threshold)
        self.align = align
        self.median_size = int(median_size)
        self._prev1: np.ndarray | None = None  # I_{t-1}
        self._prev2: np.ndarray | None = None  # I_{t-2}

    def _apply(self, image: np.ndarray) -> np.ndarray:
        if self._prev1 is None or self._prev2 is None:
            mask = np.zeros(image.shape[:2], np.uint8)
        else:
            d1 = abs_difference(image, self._prev1) > self.threshold
            if self.align == "current":
                d2 = abs_difference(image, self._prev2) > self.threshold
            else:
                d2 = abs_difference(self._prev1, self._prev2) > self.threshold
            mask = np.where(d1 & d2, FOREGROUND, BACKGROUND).astype(np.uint8)
            mask = _clean(mask, self.median_size)
        self._prev2 = self._prev1
        self._prev1 = image.copy()
        return mask

    def _reset(self) -> None:
        self._prev1 = None
        self._prev2 = None

    def background(self) -> np.ndarray:
        """The previous frame.

        Raises
        ------
        ModelError
            When no frame has been applied yet.
        """
        if self._prev1 is None:
            raise self._not_learned()
        return self._prev1.copy()
