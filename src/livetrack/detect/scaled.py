"""Detection at a working resolution: run any detector on a downscaled frame.

Camera systems detect motion on a small copy of the frame (motion rarely needs
more than ~320 pixels across) and keep tracking and recording at full
resolution.  :class:`ScaledDetector` wraps a detector: it resizes each frame to
the working size with area averaging, which also low-pass filters the noise a
background model would otherwise see (:func:`downscale`), runs the detector,
and maps the boxes (and keypoints) back to full-resolution pixels.
The detector's mask stays at the working size; consumers resize it when they
draw or write it (:meth:`livetrack.types.FrameResult.full_mask`).  This module
implements no paper.
"""

from __future__ import annotations

from typing import Any

import cv2
import numpy as np

from livetrack.errors import ConfigError
from livetrack.types import Detections, Frame

#: a working size: ``(width, height)``, or a height (the width follows the aspect ratio)
DetectSize = tuple[int, int] | int

#: smallest working side accepted
MIN_SIDE = 16


def parse_detect_size(text: str | int | tuple[int, int] | None) -> DetectSize | None:
    """``"320x180"`` -> ``(320, 180)``, ``"240"`` -> ``240`` (a height), ``None`` -> ``None``.

    Raises
    ------
    ConfigError
        For anything else, or a side below 16 pixels.

    Examples
    --------
    >>> parse_detect_size("320x180"), parse_detect_size("240"), parse_detect_size(None)
    ((320, 180), 240, None)
    """
    if text is None:
        return None
    if isinstance(text, tuple):
        w, h = (int(v) for v in text)
        value: DetectSize = (w, h)
        sides = [w, h]
    elif isinstance(text, int) and not isinstance(text, bool):
        value = int(text)
        sides = [value]
    else:
        s = str(text).strip().lower()
        try:
            if "x" in s:
                w, h = (int(v) for v in s.split("x"))
                value, sides = (w, h), [w, h]
            else:
                value = int(s)
                sides = [value]
        except ValueError:
            raise ConfigError(
                f"--detect-size {text!r}: expected WIDTHxHEIGHT (e.g. 320x180) or a height "
                "(e.g. 240)"
            ) from None
    if min(sides) < MIN_SIDE:
        raise ConfigError(f"--detect-size {text!r}: sides must be at least {MIN_SIDE} pixels")
    return value


def working_size(frame_size: tuple[int, int], size: DetectSize) -> tuple[int, int]:
    """The ``(width, height)`` to detect at for a frame of ``frame_size``; never larger.

    Examples
    --------
    >>> working_size((1920, 1080), 180), working_size((320, 240), (640, 480))
    ((320, 180), (320, 240))
    """
    fw, fh = frame_size
    if isinstance(size, tuple):
        w, h = size
    else:
        h = int(size)
        w = max(MIN_SIDE, int(round(fw * h / fh)))
    if w >= fw and h >= fh:
        return fw, fh
    return min(w, fw), min(h, fh)


def downscale(image: np.ndarray, size: tuple[int, int]) -> np.ndarray:
    """``image`` reduced to ``size`` with area averaging, cheaply for large factors.

    ``cv2.INTER_AREA`` averages every source pixel but costs ~4 ms for
    1920x1080 -> 320x180 on one core, as much as decoding the frame.  For
    factors of 3 and more, the frame is first resampled bilinearly to twice the
    working size and then area-averaged by 2 (~1.3 ms): each output pixel still
    averages 16 source pixels spread over its footprint, enough to suppress the
    aliasing and noise a background model would otherwise see.

    Examples
    --------
    >>> downscale(np.full((1080, 1920, 3), 7, np.uint8), (320, 180)).shape
    (180, 320, 3)
    """
    h, w = image.shape[:2]
    tw, th = size
    if min(w / tw, h / th) >= 3.0:
        image = cv2.resize(image, (2 * tw, 2 * th), interpolation=cv2.INTER_LINEAR)
    return cv2.resize(image, (tw, th), interpolation=cv2.INTER_AREA)


class ScaledDetector:
    """Run ``detector`` on frames resized to ``size``; boxes come back in frame pixels.

    Parameters
    ----------
    detector : object
        Anything with ``detect(image) -> Detections`` (and optionally ``last_mask``
        and ``reset()``).
    size : (int, int) or int
        The working size, or its height.  A frame already no larger is passed
        through unchanged.

    Examples
    --------
    >>> from livetrack.detect.motion import MotionDetector
    >>> det = ScaledDetector(MotionDetector("framediff"), 60)
    >>> boxes = det.detect(np.zeros((240, 320, 3), np.uint8))
    >>> det.last_mask.shape, det.scale
    ((60, 80), (4.0, 4.0))
    """

    def __init__(self, detector: Any, size: DetectSize) -> None:
        if not callable(getattr(detector, "detect", None)):
            raise ConfigError(
                f"ScaledDetector: {type(detector).__name__} has no detect(image) method"
            )
        self.detector = detector
        self.size = parse_detect_size(size)
        self.scale = (1.0, 1.0)
        self._frame_size: tuple[int, int] | None = None
        self._work: tuple[int, int] = (0, 0)

    @property
    def last_mask(self) -> np.ndarray | None:
        """The wrapped detector's last mask, at the working size (or None)."""
        return getattr(self.detector, "last_mask", None)

    def detect(self, image: np.ndarray | Frame) -> Detections:
        """Detect on the downscaled ``image``; boxes in ``image``'s pixels."""
        if isinstance(image, Frame):
            image = image.image
        h, w = image.shape[:2]
        if self._frame_size != (w, h):
            self._frame_size = (w, h)
            self._work = working_size((w, h), self.size)
            self.scale = (w / self._work[0], h / self._work[1])
        if self._work == (w, h):
            return self.detector.detect(image)
        small = downscale(image, self._work)
        d = self.detector.detect(small)
        if not len(d):
            return d
        sx, sy = self.scale
        masks = None
        if d.mask is not None:
            masks = np.stack([cv2.resize(m.astype(np.uint8), (w, h),
                                         interpolation=cv2.INTER_NEAREST) > 0 for m in d.mask])
        keypoints = None if d.keypoints is None else d.keypoints * np.float32([sx, sy])
        return Detections(d.xyxy * np.float32([sx, sy, sx, sy]), d.score, d.class_id, masks,
                          keypoints)

    def reset(self) -> None:
        """Reset the wrapped detector (when it can be)."""
        reset = getattr(self.detector, "reset", None)
        if callable(reset):
            reset()
