"""Median-flow tracking: KLT point tracks filtered by their forward-backward error.

One job: follow a box by the robust median motion of a grid of points tracked
with pyramidal Lucas-Kanade, after Kalal, Mikolajczyk & Matas,
"Forward-backward error: automatic detection of tracking failures", ICPR 2010.

Each frame, a regular grid of points inside the box is tracked forward to the new
frame and back again (``cv2.calcOpticalFlowPyrLK``, Bouguet's pyramidal
implementation of Lucas & Kanade).  A point whose backward track does not return
near its start (large forward-backward error), or whose patch changed appearance
(low normalised cross-correlation between its patch in the two frames), is
unreliable; both are cut at their median.  The box moves by the median
displacement of the survivors and is scaled by the median ratio of their pairwise
distances.  A large median forward-backward error, or too few survivors, means
the tracks are not trustworthy: the target is reported lost.
"""

from __future__ import annotations

import math

import cv2
import numpy as np

from livetrack.errors import ConfigError
from livetrack.track.single.base import SingleTracker, TrackResult

__all__ = ["MedianFlowTracker", "patch_ncc"]


def patch_ncc(img0: np.ndarray, pts0: np.ndarray, img1: np.ndarray, pts1: np.ndarray,
              size: int) -> np.ndarray:
    """Normalised cross-correlation of ``size x size`` patches around point pairs.

    Patches are sampled bilinearly (one ``cv2.remap`` per image for all points).

    Parameters
    ----------
    img0, img1 : np.ndarray
        Gray uint8 or float32 images.
    pts0, pts1 : np.ndarray
        ``(N, 2)`` float ``(x, y)`` pixel-index coordinates of the patch centres.
    size : int
        Patch side in pixels.

    Returns
    -------
    np.ndarray
        ``(N,)`` float32 NCC in ``[-1, 1]`` (0 for flat patches).
    """
    off = np.arange(size, dtype=np.float32) - (size - 1) / 2.0
    ox, oy = np.meshgrid(off, off)
    ox = ox.ravel()[None, :]
    oy = oy.ravel()[None, :]

    def grab(img: np.ndarray, p: np.ndarray) -> np.ndarray:
        mx = (p[:, :1].astype(np.float32) + ox).astype(np.float32)
        my = (p[:, 1:2].astype(np.float32) + oy).astype(np.float32)
        return cv2.remap(img.astype(np.float32), mx, my, cv2.INTER_LINEAR,
                         borderMode=cv2.BORDER_REPLICATE)

    a = grab(img0, pts0)
    b = grab(img1, pts1)
    a = a - a.mean(axis=1, keepdims=True)
    b = b - b.mean(axis=1, keepdims=True)
    den = np.sqrt((a * a).sum(axis=1) * (b * b).sum(axis=1))
    num = (a * b).sum(axis=1)
    return np.where(den > 1e-6, num / np.maximum(den, 1e-6), 0.0).astype(np.float32)


class MedianFlowTracker(SingleTracker):
    """Median flow: grid of KLT points with forward-backward and NCC filtering.

    Parameters
    ----------
    grid : int
        Points per side of the regular grid placed in the box (``grid**2`` points).
    win_size : int
        Side of the Lucas-Kanade integration window in pixels.
    max_level : int
        Number of pyramid levels above the full resolution.
    ncc_size : int
        Side of the patches compared by normalised cross-correlation.
    use_ncc : bool
        Also drop points whose NCC is below the median.
    max_fb_error : float
        Median forward-backward error (pixels) above which the target is reported
        lost.
    min_points : int
        Fewest surviving points for a valid update.
    margin : float
        Search margin around the box, as a fraction of its size, for the region of
        the frame the flow is computed on (a crop keeps large frames fast).
    """

    name = "klt"
    param_ranges = {**SingleTracker.param_ranges, "grid": (2, 50), "win_size": (3, 99), "max_level": (0, 10),
                    "ncc_size": (3, 99)}

    def __init__(
        self,
        *,
        grid: int = 10,
        win_size: int = 11,
        max_level: int = 3,
        ncc_size: int = 10,
        use_ncc: bool = True,
        max_fb_error: float = 10.0,
        min_points: int = 6,
        margin: float = 1.0,
    ) -> None:
        super().__init__()
        if grid < 2:
            raise ConfigError(f"klt: grid must be >= 2 points per side, got {grid}")
        if win_size < 3:
            raise ConfigError(f"klt: win_size must be >= 3 pixels, got {win_size}")
        if max_level < 0:
            raise ConfigError(f"klt: max_level must be >= 0, got {max_level}")
        if ncc_size < 2:
            raise ConfigError(f"klt: ncc_size must be >= 2 pixels, got {ncc_size}")
        if max_fb_error <= 0:
            raise ConfigError(f"klt: max_fb_error must be > 0 pixels, got {max_fb_error}")
        if min_points < 2:
            raise ConfigError(f"klt: min_points must be >= 2, got {min_points}")
        if margin < 0:
            raise ConfigError(f"klt: margin must be >= 0, got {margin}")
        self.grid = int(grid)
        self.win_size = int(win_size)
        self.max_level = int(max_level)
        self.ncc_size = int(ncc_size)
        self.use_ncc = bool(use_ncc)
        self.max_fb_error = float(max_fb_error)
        self.min_points = int(min_points)
        self.margin = float(margin)
        self._criteria = (cv2.TERM_CRITERIA_COUNT | cv2.TERM_CRITERIA_EPS, 20, 0.03)
        #: points of the last update: start, end, and the mask of the survivors
        self.points0: np.ndarray | None = None
        self.points1: np.ndarray | None = None
        self.inliers: np.ndarray | None = None
        #: median forward-backward error of the last update (pixels)
        self.fb_error: float = 0.0

    @staticmethod
    def _gray(image: np.ndarray) -> np.ndarray:
        return cv2.cvtColor(image, cv2.COLOR_BGR2GRAY) if image.ndim == 3 else image

    def _init(self, image: np.ndarray, box: np.ndarray) -> None:
        self._prev = self._gray(image)
        self._box = box.astype(np.float64)

    def _grid_points(self) -> np.ndarray:
        x1, y1, x2, y2 = self._box
        # points at the centres of a grid x grid partition of the box
        fx = (np.arange(self.grid) + 0.5) / self.grid
        xs = x1 + fx * (x2 - x1) - 0.5
        ys = y1 + fx * (y2 - y1) - 0.5
        gx, gy = np.meshgrid(xs, ys)
        return np.stack([gx.ravel(), gy.ravel()], axis=1)

    def _lost(self, gray: np.ndarray, score: float) -> TrackResult:
        self._prev = gray
        return TrackResult(box=self._box.astype(np.float32), score=score, ok=False)

    def _update(self, image: np.ndarray) -> TrackResult:
        gray = self._gray(image)
        h, w = gray.shape
        x1, y1, x2, y2 = self._box
        bw, bh = x2 - x1, y2 - y1
        pad = self.win_size * (2 ** self.max_level) // 2
        rx0 = int(max(0, math.floor(x1 - self.margin * bw) - pad))
        ry0 = int(max(0, math.floor(y1 - self.margin * bh) - pad))
        rx1 = int(min(w, math.ceil(x2 + self.margin * bw) + pad))
        ry1 = int(min(h, math.ceil(y2 + self.margin * bh) + pad))
        if rx1 - rx0 < 4 or ry1 - ry0 < 4:
            return self._lost(gray, 0.0)
        prev = self._prev[ry0:ry1, rx0:rx1]
        cur = gray[ry0:ry1, rx0:rx1]
        origin = np.array([rx0, ry0], np.float64)
        p0 = (self._grid_points() - origin).astype(np.float32).reshape(-1, 1, 2)
        lk = dict(winSize=(self.win_size, self.win_size), maxLevel=self.max_level,
                  criteria=self._criteria)
        p1, st1, _ = cv2.calcOpticalFlowPyrLK(prev, cur, p0, None, **lk)
        p0b, st2, _ = cv2.calcOpticalFlowPyrLK(cur, prev, p1, None, **lk)
        p0 = p0.reshape(-1, 2)
        p1 = p1.reshape(-1, 2)
        fb = np.linalg.norm(p0 - p0b.reshape(-1, 2), axis=1)
        valid = (st1.ravel() == 1) & (st2.ravel() == 1) & np.isfinite(fb)
        self.points0 = p0 + origin
        self.points1 = p1 + origin
        if valid.sum() < self.min_points:
            self.inliers = valid
            self.fb_error = float("inf")
            return self._lost(gray, 0.0)
        med_fb = float(np.median(fb[valid]))
        self.fb_error = med_fb
        keep = valid & (fb <= med_fb)
        if self.use_ncc:
            ncc = patch_ncc(prev, p0, cur, p1, self.ncc_size)
            keep &= ncc >= np.median(ncc[valid])
        self.inliers = keep
        score = float(max(0.0, 1.0 - med_fb / self.max_fb_error))
        if med_fb > self.max_fb_error or keep.sum() < self.min_points:
            return self._lost(gray, score)
        a, b = p0[keep].astype(np.float64), p1[keep].astype(np.float64)
        d = np.median(b - a, axis=0)
        i, j = np.triu_indices(len(a), k=1)
        d0 = np.linalg.norm(a[i] - a[j], axis=1)
        d1 = np.linalg.norm(b[i] - b[j], axis=1)
        ok_pairs = d0 > 1e-6
        s = float(np.median(d1[ok_pairs] / d0[ok_pairs])) if ok_pairs.any() else 1.0
        cx, cy = (x1 + x2) / 2 + d[0], (y1 + y2) / 2 + d[1]
        nw, nh = bw * s, bh * s
        new = np.array([cx - nw / 2, cy - nh / 2, cx + nw / 2, cy + nh / 2])
        if nw < 1 or nh < 1 or new[2] <= 0 or new[3] <= 0 or new[0] >= w or new[1] >= h:
            return self._lost(gray, 0.0)
        self._box = new
        self._prev = gray
        return TrackResult(box=new.astype(np.float32), score=score, ok=True)
