"""CamShift: continuously adaptive mean shift on a hue back-projection.

One job: follow a target's colour blob with size and orientation, following

- G. R. Bradski, "Computer vision face tracking for use in a perceptual user
  interface", Intel Technology Journal Q2, 1998.

The target's hue (or hue-saturation) histogram is taken on the first frame, pixels with
too little saturation or value being masked out because their hue is unreliable
(Bradski, section "Colour probability distributions").  Each frame is back-projected
(``cv2.calcBackProject``) and ``cv2.CamShift`` climbs the probability image, sets the
window size from its zeroth moment and the orientation and axes from its second
moments.  The reported box is the axis-aligned bounding box of that rotated rectangle.

Three additions, all documented parameters.  The histogram is by default a ratio
histogram, target over its surrounding ring (M. J. Swain, D. H. Ballard, "Color
indexing", IJCV 7(1), 1991), so that colours common around the target back-project
weakly.  The moment ellipse's extent is calibrated on the first frame: the ``+-2 sigma``
extents of a blob are not its bounding box, so later extents are rescaled by the ratio
of the given box to the first frame's own CamShift extent.  A guard rejects a window
that collapses or explodes (area outside ``[min_area, max_area]`` times the initial
area, a per-frame area change beyond ``max_area_change``, or too little probability
inside): the frame is reported lost (``ok=False``) and the previous box and window are
kept.
"""

from __future__ import annotations

import cv2
import numpy as np

from livetrack.errors import ConfigError
from livetrack.track.single.base import SingleTracker, TrackResult

__all__ = ["CamShiftTracker"]

_CHANNELS = ("h", "hs")
_BACKGROUNDS = ("ratio", "contrast", "none")


class CamShiftTracker(SingleTracker):
    """CamShift on a hue(-saturation) back-projection (Bradski 1998).

    Parameters
    ----------
    channels : str
        ``"hs"`` (hue-saturation histogram, the default) or ``"h"`` (hue only, as in
        Bradski 1998).
    hue_bins : int
        Hue histogram bins (OpenCV hue spans 0..179).
    saturation_bins : int
        Saturation bins for ``channels="hs"``.
    min_saturation : int
        Pixels less saturated than this are ignored (their hue is unreliable).
    min_value : int
        Pixels darker than this are ignored.
    max_value : int
        Pixels brighter than this are ignored.
    background : str
        ``"ratio"`` (default): the target histogram divided by that of its surrounding ring
        (Swain & Ballard's ratio histogram), ``"contrast"``: ``max(0, (q - o) / (q + o))``,
        which keeps only colours commoner on the target than around it, or ``"none"``
        (Bradski's plain target histogram).
    calibrate_size : bool
        Rescale the reported extent by the first frame's box-to-CamShift-extent ratio.
    min_area : float
        Smallest accepted box area relative to the initial box (collapse guard: below it
        the frame is reported lost and the previous box kept).
    max_area : float
        Largest accepted box area relative to the initial box (explosion guard).
    max_area_change : float
        Largest accepted area ratio between consecutive boxes (either direction).
    min_score : float
        Below this mean back-projection (in ``[0, 1]``) inside the box the frame is reported
        lost.
    max_iter : int
        Largest number of mean-shift iterations per frame.
    eps : float
        Convergence threshold of ``cv2.CamShift`` in pixels.
    """

    name = "camshift"

    def __init__(
        self,
        channels: str = "hs",
        hue_bins: int = 16,
        saturation_bins: int = 8,
        min_saturation: int = 30,
        min_value: int = 30,
        max_value: int = 255,
        background: str = "ratio",
        calibrate_size: bool = True,
        min_area: float = 0.2,
        max_area: float = 5.0,
        max_area_change: float = 2.0,
        min_score: float = 0.05,
        max_iter: int = 10,
        eps: float = 1.0,
    ) -> None:
        super().__init__()
        if channels not in _CHANNELS:
            raise ConfigError(f"camshift: channels must be 'h' or 'hs', got {channels!r}")
        if not 2 <= hue_bins <= 180 or not 2 <= saturation_bins <= 256:
            raise ConfigError(
                f"camshift: need hue_bins in 2..180 and saturation_bins in 2..256, got {hue_bins}, "
                f"{saturation_bins}"
            )
        if not (0 <= min_saturation <= 255 and 0 <= min_value <= max_value <= 255):
            raise ConfigError(
                "camshift: need 0 <= min_saturation <= 255 and 0 <= min_value <= max_value <= 255"
            )
        if background not in _BACKGROUNDS:
            raise ConfigError(
                f"camshift: background must be one of {', '.join(_BACKGROUNDS)}, got {background!r}"
            )
        if not 0 < min_area <= 1 <= max_area or max_area_change < 1:
            raise ConfigError(
                f"camshift: need 0 < min_area <= 1 <= max_area and max_area_change >= 1, got "
                f"{min_area}, {max_area}, {max_area_change}"
            )
        if not 0 <= min_score <= 1 or max_iter < 1 or eps <= 0:
            raise ConfigError("camshift: need min_score in [0, 1], max_iter >= 1 and eps > 0")
        self.channels = channels
        self.hue_bins = hue_bins
        self.saturation_bins = saturation_bins
        self.min_saturation = min_saturation
        self.min_value = min_value
        self.max_value = max_value
        self.background = background
        self.calibrate_size = calibrate_size
        self.min_area = min_area
        self.max_area = max_area
        self.max_area_change = max_area_change
        self.min_score = min_score
        self.max_iter = max_iter
        self.eps = eps
        #: the last accepted rotated rectangle ``((cx, cy), (w, h), angle)``
        self.rotated_rect: tuple = ((0.0, 0.0), (0.0, 0.0), 0.0)

    # ------------------------------------------------------------------ helpers
    def _hist_args(self) -> tuple[list[int], list[int], list[float]]:
        if self.channels == "h":
            return [0], [self.hue_bins], [0, 180]
        return [0, 1], [self.hue_bins, self.saturation_bins], [0, 180, 0, 256]

    def _hsv_mask(self, image: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        bgr = image if image.ndim == 3 else cv2.cvtColor(image, cv2.COLOR_GRAY2BGR)
        hsv = cv2.cvtColor(bgr, cv2.COLOR_BGR2HSV)
        mask = cv2.inRange(
            hsv, (0, self.min_saturation, self.min_value), (180, 256, self.max_value)
        )
        return hsv, mask

    def _histogram(self, hsv: np.ndarray, mask: np.ndarray) -> np.ndarray:
        ch, size, ranges = self._hist_args()
        return cv2.calcHist([hsv], ch, mask, size, ranges)

    def back_projection(self, image: np.ndarray) -> np.ndarray:
        """The target-probability image (uint8, 0..255) of ``image``, masked pixels 0."""
        hsv, mask = self._hsv_mask(image)
        ch, _, ranges = self._hist_args()
        prob = cv2.calcBackProject([hsv], ch, self._hist, ranges, 1)
        return cv2.bitwise_and(prob, mask)

    def _criteria(self) -> tuple[int, int, float]:
        return (cv2.TERM_CRITERIA_EPS | cv2.TERM_CRITERIA_COUNT, self.max_iter, self.eps)

    def _box(self) -> np.ndarray:
        return self._last.copy()

    # ------------------------------------------------------------------ interface
    def _init(self, image: np.ndarray, box: np.ndarray) -> None:
        h, w = image.shape[:2]
        x1, y1, x2, y2 = (float(t) for t in box)
        hsv, mask = self._hsv_mask(image)
        ix0, iy0 = int(max(0, np.floor(x1))), int(max(0, np.floor(y1)))
        ix1, iy1 = int(min(w, np.ceil(x2))), int(min(h, np.ceil(y2)))
        inner = np.zeros_like(mask)
        inner[iy0:iy1, ix0:ix1] = mask[iy0:iy1, ix0:ix1]
        hist = self._histogram(hsv, inner).astype(np.float64)
        if self.background != "none":
            bw, bh = x2 - x1, y2 - y1
            k = (np.sqrt(3.0) - 1) / 2  # a ring of twice the target's area (three in all)
            ox0, oy0 = int(max(0, np.floor(x1 - k * bw))), int(max(0, np.floor(y1 - k * bh)))
            ox1, oy1 = int(min(w, np.ceil(x2 + k * bw))), int(min(h, np.ceil(y2 + k * bh)))
            ring = np.zeros_like(mask)
            ring[oy0:oy1, ox0:ox1] = mask[oy0:oy1, ox0:ox1]
            ring[iy0:iy1, ix0:ix1] = 0
            surround = self._histogram(hsv, ring).astype(np.float64)
            q = hist / max(hist.sum(), 1.0)
            o = surround / max(surround.sum(), 1.0)
            with np.errstate(divide="ignore", invalid="ignore"):
                if self.background == "ratio":
                    hist = q / (o + 1e-3 * q.max())  # Swain & Ballard's ratio, smoothed
                else:  # "contrast": (q - o) / (q + o), only colours commoner on the target
                    hist = np.where(q > 0, np.clip((q - o) / (q + o), 0.0, 1.0), 0.0)
        peak = hist.max()
        self._hist = (hist * (255.0 / peak) if peak > 0 else hist).astype(np.float32)
        self._area0 = (x2 - x1) * (y2 - y1)
        self._last = np.asarray(box, np.float32).copy()
        self._window = (ix0, iy0, max(1, ix1 - ix0), max(1, iy1 - iy0))
        # Size calibration: the moment ellipse of the first frame's own back-projection
        # versus the given box.  The +-2 sigma extents of a blob are not its bounding box
        # (they also include scattered background probability), so later extents are
        # rescaled by this ratio.
        self._kx = self._ky = 1.0
        if self.calibrate_size:
            rect0, _ = cv2.CamShift(self.back_projection(image), self._window, self._criteria())
            pts = cv2.boxPoints(rect0)
            ext = pts.max(axis=0) - pts.min(axis=0)
            if ext[0] >= 1 and ext[1] >= 1:
                self._kx = float(np.clip((x2 - x1) / ext[0], 0.25, 4.0))
                self._ky = float(np.clip((y2 - y1) / ext[1], 0.25, 4.0))
        self.rotated_rect = (((x1 + x2) / 2, (y1 + y2) / 2), (x2 - x1, y2 - y1), 0.0)

    def _update(self, image: np.ndarray) -> TrackResult:
        prob = self.back_projection(image)
        rect, window = cv2.CamShift(prob, self._window, self._criteria())
        (cx, cy), (rw, rh), _ = rect
        if rw < 1 or rh < 1 or window[2] < 1 or window[3] < 1:
            return TrackResult(self._box(), 0.0, False)
        pts = cv2.boxPoints(rect)
        lo, hi = pts.min(axis=0), pts.max(axis=0)
        mid, half = (lo + hi) / 2, (hi - lo) / 2 * np.array([self._kx, self._ky])
        h, w = image.shape[:2]
        x1, y1 = np.clip(mid - half, 0, [w, h])
        x2, y2 = np.clip(mid + half, 0, [w, h])
        area = float((x2 - x1) * (y2 - y1))
        prev_area = float((self._last[2] - self._last[0]) * (self._last[3] - self._last[1]))
        ix0, iy0 = int(np.floor(x1)), int(np.floor(y1))
        ix1, iy1 = int(np.ceil(x2)), int(np.ceil(y2))
        patch = prob[iy0:iy1, ix0:ix1]
        score = float(patch.mean() / 255.0) if patch.size else 0.0
        change = area / max(prev_area, 1e-9)
        if (
            area < self.min_area * self._area0
            or area > self.max_area * self._area0
            or not 1 / self.max_area_change <= change <= self.max_area_change
            or score < self.min_score
        ):
            return TrackResult(self._box(), score, False)
        self._window = window
        self.rotated_rect = rect
        self._last = np.array([x1, y1, x2, y2], np.float32)
        return TrackResult(self._box(), min(1.0, score), True)
