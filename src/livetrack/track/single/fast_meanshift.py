"""Fast mean-shift mode seeking on a motion (difference) image with integral images.

One job: follow a target as the nearest mode of a weight image, following

- C. Beleznai, B. Fruehstueck, H. Bischof, "Human tracking by fast mean shift mode
  seeking", Journal of Multimedia 1(1), 2006 (the seed thesis, section 4.2).

The weight image is the absolute frame difference (or the difference to a running
average background), clipped to ``[0, 1]``.  With a *rectangular* (uniform) kernel the
mean-shift step is the centroid of the weights inside the window,
``y1 = (M10 / M00, M01 / M00)``, and the zeroth and first moments of any axis-aligned
window are four look-ups each in the integral images of ``w``, ``x w`` and ``y w``
(``cv2.integral``), so a step costs O(1) whatever the window size.  As in the paper, a
sample set of starting points is taken from the local maxima of the window-averaged
weight (plus the predicted target position), all samples climb simultaneously
(vectorised over samples), converged modes closer than ``link_fraction`` of the window
are linked into one, and the target follows the mode nearest to its predicted position
(nearness tempered by the mode's density).  The window is sized by the expected object
scale, which here is the initial box (the paper takes it from a calibrated human-size
model); this tracker does not estimate scale.

Colour cue (our addition, documented): a pure motion image is empty where the target
stands still, so the mode would vanish.  The weight image is therefore
``(1 - color_weight) * motion + color_weight * colour``, where ``colour`` back-projects
the target-versus-surround likelihood ``q_u / (q_u + o_u)`` of the colour histograms of
the first box (``q``) and of the ring around it (``o``, the background-weighted histogram
neighbourhood of Comaniciu et al., TPAMI 2003).  Moving targets are pulled by both cues,
static ones by colour alone.
"""

from __future__ import annotations

import cv2
import numpy as np

from livetrack.errors import ConfigError, ModelError
from livetrack.track.single.base import SingleTracker, TrackResult
from livetrack.track.single.histograms import n_bins, quantize, ring_histogram, weighted_histogram

__all__ = ["FastMeanShiftTracker", "integral_moments", "link_modes", "seek_modes", "window_moments"]

_MOTIONS = ("frame_difference", "background_difference")


def integral_moments(weight: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Integral images of ``w``, ``x w`` and ``y w`` for a float weight image.

    Pixel ``(row y, column x)`` contributes at its centre ``(x + 0.5, y + 0.5)``.  Each
    output is ``(H + 1) x (W + 1)`` float64 with a zero first row and column
    (``cv2.integral``), so the sum over rows ``y0 .. y1 - 1`` and columns ``x0 .. x1 - 1`` is
    ``S[y1, x1] - S[y0, x1] - S[y1, x0] + S[y0, x0]``.
    """
    w = np.asarray(weight, np.float64)
    if w.ndim != 2:
        raise ConfigError(f"integral_moments: expected a 2-D weight image, got shape {w.shape}")
    h, wd = w.shape
    xs = np.arange(wd, dtype=np.float64)[None, :] + 0.5
    ys = np.arange(h, dtype=np.float64)[:, None] + 0.5
    return (
        cv2.integral(w, sdepth=cv2.CV_64F),
        cv2.integral(w * xs, sdepth=cv2.CV_64F),
        cv2.integral(w * ys, sdepth=cv2.CV_64F),
    )


def _window_bounds(
    shape: tuple[int, int], cx: np.ndarray, cy: np.ndarray, ax: float, ay: float
) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    h, w = shape
    x0 = np.clip(np.rint(cx - ax), 0, w).astype(np.intp)
    x1 = np.clip(np.rint(cx + ax), 0, w).astype(np.intp)
    y0 = np.clip(np.rint(cy - ay), 0, h).astype(np.intp)
    y1 = np.clip(np.rint(cy + ay), 0, h).astype(np.intp)
    return x0, y0, x1, y1


def window_moments(
    integrals: tuple[np.ndarray, np.ndarray, np.ndarray],
    cx: np.ndarray | float,
    cy: np.ndarray | float,
    ax: float,
    ay: float,
) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """Moments ``M00, M10, M01`` and pixel area of rectangular windows, in O(1) each.

    Parameters
    ----------
    integrals : tuple of np.ndarray
        The three integral images of :func:`integral_moments`.
    cx, cy : float or np.ndarray
        Window centres (any broadcastable shape).
    ax, ay : float
        Window half-sizes; the window covers the pixels whose index lies in
        ``[rint(cx - ax), rint(cx + ax))`` x ``[rint(cy - ay), rint(cy + ay))``, clipped to
        the image.

    Returns
    -------
    tuple of np.ndarray
        ``(m00, m10, m01, area)`` for every centre.
    """
    s, sx, sy = integrals
    cx, cy = np.broadcast_arrays(np.asarray(cx, np.float64), np.asarray(cy, np.float64))
    x0, y0, x1, y1 = _window_bounds((s.shape[0] - 1, s.shape[1] - 1), cx, cy, ax, ay)

    def box(ii: np.ndarray) -> np.ndarray:
        return ii[y1, x1] - ii[y0, x1] - ii[y1, x0] + ii[y0, x0]

    area = ((x1 - x0) * (y1 - y0)).astype(np.float64)
    return box(s), box(sx), box(sy), area


def seek_modes(
    integrals: tuple[np.ndarray, np.ndarray, np.ndarray],
    cx: np.ndarray,
    cy: np.ndarray,
    ax: float,
    ay: float,
    *,
    max_iter: int = 20,
    eps: float = 0.5,
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Run rectangular-kernel mean shift from every start point at once.

    Each step moves every unconverged centre to the centroid ``(M10 / M00, M01 / M00)``
    of its window; a window without weight stays.  Returns the converged centres and
    their densities ``M00 / area`` (the mean weight inside the window).
    """
    cx = np.asarray(cx, np.float64).copy()
    cy = np.asarray(cy, np.float64).copy()
    active = np.ones(cx.shape, bool)
    for _ in range(max_iter):
        m00, m10, m01, _ = window_moments(integrals, cx[active], cy[active], ax, ay)
        ok = m00 > 1e-12
        nx = np.where(ok, m10 / np.where(ok, m00, 1), cx[active])
        ny = np.where(ok, m01 / np.where(ok, m00, 1), cy[active])
        moved = np.hypot(nx - cx[active], ny - cy[active])
        cx[active], cy[active] = nx, ny
        idx = np.flatnonzero(active)
        active[idx[(moved < eps) | ~ok]] = False
        if not active.any():
            break
    m00, _, _, area = window_moments(integrals, cx, cy, ax, ay)
    density = np.where(area > 0, m00 / np.maximum(area, 1), 0.0)
    return cx, cy, density


def link_modes(
    cx: np.ndarray, cy: np.ndarray, density: np.ndarray, dx: float, dy: float
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Merge modes closer than ``(dx, dy)`` (normalised elliptical distance < 1).

    Modes are visited from the densest; each absorbs the weaker modes near it and keeps
    its own position and density.  Returns the surviving modes, densest first.
    """
    order = np.argsort(-density, kind="stable")
    cx, cy, density = cx[order], cy[order], density[order]
    d2 = ((cx[:, None] - cx[None, :]) / dx) ** 2 + ((cy[:, None] - cy[None, :]) / dy) ** 2
    keep = np.ones(cx.size, bool)
    for i in range(cx.size):  # a handful of modes, not pixels
        if keep[i]:
            near = d2[i] < 1.0
            near[: i + 1] = False
            keep &= ~near
    return cx[keep], cy[keep], density[keep]


class FastMeanShiftTracker(SingleTracker):
    """Fast mean-shift mode seeking on a difference image (Beleznai et al., J. Multimedia 2006).

    Parameters
    ----------
    motion : str
        ``"frame_difference"`` (``|I_t - I_{t-1}|``, the default) or
        ``"background_difference"`` (``|I_t - B_t|`` against a running-average background).
    background_rate : float
        Learning rate of the running-average background.
    noise_level : float
        Gray-level difference treated as noise (weight 0).
    motion_scale : float
        Gray-level difference above ``noise_level`` at which the motion weight reaches 1.
    color_weight : float
        Share of the colour cue in the weight image (0 = pure motion as in the paper;
        keeps a static target from being lost when > 0).
    bins : int
        Colour-histogram levels per channel for the colour cue.
    window_scale : float
        Rectangular window size relative to the target box (the expected object scale).
    search_factor : float
        Side of the region, in units of the box side, in which samples are drawn and modes
        are sought around the predicted position.
    n_samples : int
        Number of local maxima of the window-averaged weight used as start points.
    link_fraction : float
        Modes closer than this fraction of the window size are linked into one.
    distance_sigma : float
        Nearness of a mode is ``exp(-d^2 / 2 sigma^2)`` with ``sigma`` this many window
        sizes; the target follows the mode of largest ``density * nearness``.
    min_density : float
        Below this mean weight in the window the target is reported lost (``ok=False``) and
        the last good box is kept.
    velocity_damping : float
        Fraction of the last displacement used to predict the position.
    max_iter : int
        Largest number of mean-shift steps.
    eps : float
        Convergence threshold on the step length, in pixels.
    """

    name = "fast_meanshift"
    param_ranges = {**SingleTracker.param_ranges, "motion_scale": (1e-3, 1e4), "window_scale": (0.1, 10.0),
                    "search_factor": (1.0, 10.0), "n_samples": (1, 64),
                    "link_fraction": (0.01, 1.0), "distance_sigma": (1e-3, 100.0)}

    def __init__(
        self,
        motion: str = "frame_difference",
        background_rate: float = 0.05,
        noise_level: float = 8.0,
        motion_scale: float = 40.0,
        color_weight: float = 0.6,
        bins: int = 16,
        window_scale: float = 1.0,
        search_factor: float = 3.0,
        n_samples: int = 8,
        link_fraction: float = 0.5,
        distance_sigma: float = 0.5,
        min_density: float = 0.02,
        velocity_damping: float = 0.5,
        max_iter: int = 20,
        eps: float = 0.5,
    ) -> None:
        super().__init__()
        if motion not in _MOTIONS:
            raise ConfigError(
                f"fast_meanshift: motion must be one of {', '.join(_MOTIONS)}, got {motion!r}"
            )
        for label, value in (
            ("background_rate", background_rate),
            ("color_weight", color_weight),
            ("link_fraction", link_fraction),
            ("min_density", min_density),
            ("velocity_damping", velocity_damping),
        ):
            if not 0 <= value <= 1:
                raise ConfigError(f"fast_meanshift: {label} must be in [0, 1], got {value}")
        if noise_level < 0 or motion_scale <= 0:
            raise ConfigError(
                f"fast_meanshift: need noise_level >= 0 and motion_scale > 0, got {noise_level}, "
                f"{motion_scale}"
            )
        if window_scale <= 0 or search_factor < 1 or distance_sigma <= 0:
            raise ConfigError(
                "fast_meanshift: need window_scale > 0, search_factor >= 1, distance_sigma > 0"
            )
        if n_samples < 1 or max_iter < 1 or eps <= 0 or not 2 <= bins <= 64:
            raise ConfigError(
                "fast_meanshift: need n_samples >= 1, max_iter >= 1, eps > 0 and bins in 2..64"
            )
        self.motion = motion
        self.background_rate = background_rate
        self.noise_level = noise_level
        self.motion_scale = motion_scale
        self.color_weight = color_weight
        self.bins = bins
        self.window_scale = window_scale
        self.search_factor = search_factor
        self.n_samples = n_samples
        self.link_fraction = link_fraction
        self.distance_sigma = distance_sigma
        self.min_density = min_density
        self.velocity_damping = velocity_damping
        self.max_iter = max_iter
        self.eps = eps
        #: the last frame's converged, linked modes in image coordinates ``(N, 3)``: x, y, density
        self.modes = np.zeros((0, 3))

    # ------------------------------------------------------------------ helpers
    @staticmethod
    def _gray(image: np.ndarray) -> np.ndarray:
        return image if image.ndim == 2 else cv2.cvtColor(image, cv2.COLOR_BGR2GRAY)

    def _roi(self, shape: tuple[int, ...], cx: float, cy: float) -> tuple[int, int, int, int]:
        h, w = shape[:2]
        rx = self.search_factor * self._bw / 2 + self._ax
        ry = self.search_factor * self._bh / 2 + self._ay
        return (
            int(max(0, np.floor(cx - rx))),
            int(max(0, np.floor(cy - ry))),
            int(min(w, np.ceil(cx + rx))),
            int(min(h, np.ceil(cy + ry))),
        )

    def weight_image(self, image: np.ndarray, roi: tuple[int, int, int, int]) -> np.ndarray:
        """The combined motion + colour weight image of ``roi`` (x0, y0, x1, y1), in ``[0, 1]``.

        Uses the stored previous frame (or background); does not update it.
        """
        x0, y0, x1, y1 = roi
        gray = self._gray(image)[y0:y1, x0:x1].astype(np.float32)
        ref = self._reference[y0:y1, x0:x1]
        diff = cv2.GaussianBlur(cv2.absdiff(gray, ref), (3, 3), 0)
        weight = np.clip((diff - self.noise_level) / self.motion_scale, 0.0, 1.0)
        if self.color_weight > 0:
            colour = self._likelihood[quantize(image[y0:y1, x0:x1], self.bins)]
            weight = (1 - self.color_weight) * weight + self.color_weight * colour
        return weight.astype(np.float64)

    def _box(self) -> np.ndarray:
        return np.array(
            [
                self._cx - self._bw / 2,
                self._cy - self._bh / 2,
                self._cx + self._bw / 2,
                self._cy + self._bh / 2,
            ],
            np.float32,
        )

    # ------------------------------------------------------------------ interface
    def _init(self, image: np.ndarray, box: np.ndarray) -> None:
        x1, y1, x2, y2 = (float(t) for t in box)
        self._cx, self._cy = (x1 + x2) / 2, (y1 + y2) / 2
        self._bw, self._bh = x2 - x1, y2 - y1
        self._ax = max(1.0, self.window_scale * self._bw / 2)
        self._ay = max(1.0, self.window_scale * self._bh / 2)
        self._vx = self._vy = 0.0
        self._reference = self._gray(image).astype(np.float32)
        size = n_bins(self.bins, image)
        bins = quantize(image, self.bins)
        ix0, iy0 = int(max(0, round(x1))), int(max(0, round(y1)))
        ix1, iy1 = int(min(image.shape[1], round(x2))), int(min(image.shape[0], round(y2)))
        q = weighted_histogram(bins[iy0:iy1, ix0:ix1], None, size)
        o = ring_histogram(bins, bins.shape, (x1, y1, x2, y2), float(np.sqrt(3.0)), size)
        with np.errstate(divide="ignore", invalid="ignore"):
            self._likelihood = np.where(q > 0, q / (q + o), 0.0)
        self.modes = np.zeros((0, 3))

    def _update(self, image: np.ndarray) -> TrackResult:
        if image.shape[:2] != self._reference.shape[:2]:
            raise ModelError(
                f"fast_meanshift: frame size changed from {self._reference.shape[:2]} to "
                f"{image.shape[:2]}; call init(image, box) again when the source changes"
            )
        px = self._cx + self.velocity_damping * self._vx
        py = self._cy + self.velocity_damping * self._vy
        roi = self._roi(image.shape, px, py)
        x0, y0, x1, y1 = roi
        weight = self.weight_image(image, roi)
        self._advance_reference(image)
        if weight.size == 0:
            return TrackResult(self._box(), 0.0, False)
        integrals = integral_moments(weight)
        # Sample set: local maxima of the window-averaged weight, plus the prediction.
        kw = max(1, int(round(2 * self._ax)))
        kh = max(1, int(round(2 * self._ay)))
        density = cv2.boxFilter(weight, cv2.CV_64F, (kw, kh), borderType=cv2.BORDER_CONSTANT)
        peaks = cv2.dilate(density, np.ones((max(3, kh // 2) | 1, max(3, kw // 2) | 1), np.uint8))
        ys, xs = np.nonzero((density >= peaks) & (density > self.min_density))
        if ys.size > self.n_samples:
            top = np.argpartition(-density[ys, xs], self.n_samples - 1)[: self.n_samples]
            ys, xs = ys[top], xs[top]
        sx = np.concatenate([[px - x0], xs + 0.5])
        sy = np.concatenate([[py - y0], ys + 0.5])
        mx, my, dens = seek_modes(
            integrals, sx, sy, self._ax, self._ay, max_iter=self.max_iter, eps=self.eps
        )
        mx, my, dens = link_modes(
            mx, my, dens, self.link_fraction * 2 * self._ax, self.link_fraction * 2 * self._ay
        )
        self.modes = np.stack([mx + x0, my + y0, dens], axis=1)
        sig_x = self.distance_sigma * 2 * self._ax
        sig_y = self.distance_sigma * 2 * self._ay
        near = np.exp(-0.5 * (((mx + x0 - px) / sig_x) ** 2 + ((my + y0 - py) / sig_y) ** 2))
        best = int(np.argmax(dens * near))
        score = float(dens[best])
        if score < self.min_density:
            self._vx = self._vy = 0.0
            return TrackResult(self._box(), score, False)
        nx, ny = float(mx[best] + x0), float(my[best] + y0)
        self._vx, self._vy = nx - self._cx, ny - self._cy
        self._cx, self._cy = nx, ny
        return TrackResult(self._box(), min(1.0, score), True)

    def _advance_reference(self, image: np.ndarray) -> None:
        gray = self._gray(image).astype(np.float32)
        if self.motion == "frame_difference":
            self._reference = gray
        else:
            cv2.accumulateWeighted(gray, self._reference, self.background_rate)
