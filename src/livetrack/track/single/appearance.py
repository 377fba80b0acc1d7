"""A target's stored appearance for verification and re-detection: :class:`Appearance`.

One job: keep a masked BGR template and colour histogram of a target, score how
much a box of a later frame looks like it (masked zero-mean normalised
cross-correlation, Lewis, "Fast normalized cross-correlation", Vision Interface
1995, combined with the Bhattacharyya coefficient of colour histograms,
Comaniciu, Ramesh & Meer, "Kernel-based object tracking", IEEE TPAMI 25(5),
2003), blend in new views, and search a region for the best-matching places.
:class:`~livetrack.track.single.kalman_assist.KalmanAssisted` verifies
re-acquisitions with it and :class:`~livetrack.track.target.TargetTracker`
re-detects its target with it.
"""

from __future__ import annotations

import cv2
import numpy as np

from livetrack.errors import ConfigError
from livetrack.track.single.base import clip_box, clip_region

__all__ = ["Appearance"]

_HIST_BINS = 8  # per BGR channel
_BLUR = 1.0  # Gaussian sigma (pixels) applied before every appearance comparison
_TEMPLATE_MAX = 48  # stored template: longer side at most this many pixels
_CORE = 0.7  # the search template is the central 70 % of the box (inside an ellipse)
_PEAKS = 3  # candidates taken from each correlation map


def _ellipse_mask(w: int, h: int) -> np.ndarray:
    yy, xx = np.mgrid[0:h, 0:w].astype(np.float32)
    u = (xx + 0.5) / w * 2.0 - 1.0
    v = (yy + 0.5) / h * 2.0 - 1.0
    return ((u * u + v * v) <= 1.0).astype(np.uint8) * 255


def _bgr(image: np.ndarray) -> np.ndarray:
    return image if image.ndim == 3 else cv2.cvtColor(image, cv2.COLOR_GRAY2BGR)


def _smooth(image: np.ndarray, region: tuple[int, int, int, int]) -> np.ndarray:
    """BGR crop ``x1, y1, x2, y2`` of ``image`` after a Gaussian blur of ``_BLUR`` pixels.

    The blur makes the correlation tolerant of the sub-pixel misalignment between integer
    boxes and a moving target: on the synthetic scenes it raises the worst same-object
    similarity from about 0.4 to 0.75 while different objects stay below 0.35.
    """
    x1, y1, x2, y2 = region
    h, w = image.shape[:2]
    m = int(np.ceil(3 * _BLUR))
    X1, Y1, X2, Y2 = max(0, x1 - m), max(0, y1 - m), min(w, x2 + m), min(h, y2 + m)
    sub = cv2.GaussianBlur(_bgr(image[Y1:Y2, X1:X2]), (0, 0), _BLUR)
    return sub[y1 - Y1:y2 - Y1, x1 - X1:x2 - X1]


class Appearance:
    """A target's stored appearance: a BGR template with an elliptic mask and a colour histogram.

    :meth:`similarity` is the geometric mean of the masked zero-mean normalised
    cross-correlation with the template (Lewis, "Fast normalized cross-correlation",
    Vision Interface 1995) and the Bhattacharyya coefficient of the masked colour histograms
    (Comaniciu, Ramesh & Meer 2003), both after a 1-pixel Gaussian blur: the template
    separates objects of different shape and texture, the histogram objects of different
    colour, and the blur tolerates the sub-pixel misalignment of integer boxes.

    Parameters
    ----------
    image : np.ndarray
        Frame (BGR or gray uint8).
    box : np.ndarray
        ``xyxy`` box of the target in it (at least 3 x 3 pixels inside the image).

    Raises
    ------
    ConfigError
        When the box holds fewer than 3 x 3 pixels of the image.
    """

    def __init__(self, image: np.ndarray, box: np.ndarray) -> None:
        patch = self._patch(image, box)
        if patch is None:
            raise ConfigError(
                f"Appearance: box {np.asarray(box).tolist()} holds under 3x3 pixels of the image; "
                "give a larger box"
            )
        h, w = patch.shape[:2]
        s = min(1.0, _TEMPLATE_MAX / max(h, w))
        self.size = (max(3, round(w * s)), max(3, round(h * s)))
        self.mask = _ellipse_mask(*self.size)
        self.template = cv2.resize(patch, self.size, interpolation=cv2.INTER_AREA).astype(np.float32)
        self.hist = self._hist(self.template)

    @staticmethod
    def _patch(image: np.ndarray, box: np.ndarray) -> np.ndarray | None:
        """The BGR pixels inside ``box``, smoothed (see :func:`_smooth`)."""
        x1, y1, x2, y2 = clip_region(box, image.shape)
        if x2 - x1 < 3 or y2 - y1 < 3:
            return None
        return _smooth(image, (x1, y1, x2, y2))

    def _hist(self, patch: np.ndarray) -> np.ndarray:
        hist = cv2.calcHist([patch.astype(np.float32)], [0, 1, 2], self.mask,
                            [_HIST_BINS] * 3, [0, 256] * 3)
        return hist / max(float(hist.sum()), 1e-9)

    def similarity(self, image: np.ndarray, box: np.ndarray) -> tuple[float, float, float]:
        """``(score, ncc, bhattacharyya)`` of the image inside ``box`` against the model.

        The part of ``box`` outside the image counts as a mismatch (the score is scaled by
        the fraction of the box inside the image).
        """
        b = np.asarray(box, np.float64)
        area = max((b[2] - b[0]) * (b[3] - b[1]), 1e-9)
        c = clip_box(b, image.shape)
        inside = max(0.0, (c[2] - c[0])) * max(0.0, (c[3] - c[1])) / area
        patch = self._patch(image, b)
        if patch is None or inside <= 0:
            return 0.0, 0.0, 0.0
        patch = cv2.resize(patch, self.size, interpolation=cv2.INTER_AREA).astype(np.float32)
        r = cv2.matchTemplate(patch, self.template, cv2.TM_CCOEFF_NORMED, mask=self.mask)
        ncc = float(np.nan_to_num(r[0, 0], nan=0.0, posinf=0.0, neginf=0.0))
        bc = 1.0 - cv2.compareHist(self._hist(patch), self.hist, cv2.HISTCMP_BHATTACHARYYA) ** 2
        score = float(np.sqrt(max(ncc, 0.0) * max(bc, 0.0)) * min(1.0, inside))
        return score, ncc, float(bc)

    def blend(self, image: np.ndarray, box: np.ndarray, rate: float) -> None:
        """Running-average update of the template and the histogram."""
        patch = self._patch(image, box)
        if patch is None or rate <= 0:
            return
        patch = cv2.resize(patch, self.size, interpolation=cv2.INTER_AREA).astype(np.float32)
        cv2.addWeighted(self.template, 1.0 - rate, patch, rate, 0.0, dst=self.template)
        self.hist = (1.0 - rate) * self.hist + rate * self._hist(patch)

    def search(self, image: np.ndarray, region: np.ndarray, size: tuple[float, float],
               scale: float) -> list[np.ndarray]:
        """Boxes of size ``size`` at the best correlation peaks of the core template in
        ``region`` (``xyxy``), searched at ``scale`` times the image resolution."""
        x1, y1, x2, y2 = clip_region(region, image.shape)
        w, h = size
        cw, ch = max(3, round(_CORE * w * scale)), max(3, round(_CORE * h * scale))
        rw, rh = round((x2 - x1) * scale), round((y2 - y1) * scale)
        if rw < cw + 1 or rh < ch + 1:
            return []
        sub = _smooth(image, (x1, y1, x2, y2))
        if scale != 1.0:
            sub = cv2.resize(sub, (rw, rh), interpolation=cv2.INTER_AREA)
        tw, th = self.size
        m0, m1 = round(tw * (1 - _CORE) / 2), round(th * (1 - _CORE) / 2)
        core = self.template[m1:th - m1, m0:tw - m0]
        core = cv2.resize(core, (cw, ch), interpolation=cv2.INTER_AREA)
        resp = cv2.matchTemplate(sub.astype(np.float32), core, cv2.TM_CCOEFF_NORMED)
        resp = np.nan_to_num(resp, nan=-1.0, posinf=-1.0, neginf=-1.0)
        k = max(3, (min(cw, ch) // 2) | 1)
        peak = (resp >= cv2.dilate(resp, np.ones((k, k), np.uint8))) & (resp > 0.2)
        ys, xs = np.nonzero(peak)
        if not len(ys):
            return []
        order = np.argsort(resp[ys, xs])[::-1][:_PEAKS]
        cx = x1 + (xs[order] + cw / 2.0) / scale
        cy = y1 + (ys[order] + ch / 2.0) / scale
        return [np.array([x - w / 2, y - h / 2, x + w / 2, y + h / 2]) for x, y in zip(cx, cy,
                                                                                   strict=True)]
