"""Kernel mean-shift tracking on colour histograms.

One job: follow a target by climbing the Bhattacharyya similarity between a
kernel-weighted colour histogram of the target (the model ``q``) and that of the
candidate window (``p(y)``), as in

- D. Comaniciu, V. Ramesh, P. Meer, "Real-time tracking of non-rigid objects using
  mean shift", CVPR 2000, and "Kernel-based object tracking", IEEE TPAMI 25(5), 2003.

With the Epanechnikov profile the kernel's derivative is constant, so one mean-shift
step moves the centre to the weighted mean ``y1 = sum_i x_i w_i / sum_i w_i`` of the
pixels inside the ellipse with ``w_i = sqrt(q_u / p_u(y0))`` for the bin ``u`` of pixel
``i`` (PAMI 2003, eq. 26); a step that lowers the Bhattacharyya coefficient is halved
(Algorithm of section 4.2).  Background colours are suppressed with the
background-weighted histogram (PAMI 2003, section 6.2) or, by default, with its
corrected form CBWH (J. Ning, L. Zhang, D. Zhang, C. Wu, "Robust mean-shift tracking
with corrected background-weighted histogram", IET Computer Vision 6(1), 2012), which
weights only the target model and refreshes the background histogram when it changes.
Scale follows the ``+-10 %`` rule of CVPR 2000 (section 4.1): the search is repeated
with the window ``(1 - s)``, ``1`` and ``(1 + s)`` times the current size, the best
candidate wins, and the size is smoothed ``h = gamma h_opt + (1 - gamma) h_prev``.  The
paper ranks the candidates by Bhattacharyya coefficient, which favours windows that
shrink inside the target (a part of the target has nearly the target's histogram); the
default ``scale_criterion="contrast"`` ranks them instead by the mean target likelihood
``q_u / (q_u + o_u)`` inside the window minus that of the ring around it, which peaks
when the window fits the target (on the four benchmark sequences of the project this
gave a higher success AUC than both the Bhattacharyya rule and a fixed size).

Only a region of interest around the target is quantised each frame; histograms are
``np.bincount`` over integer bin indices.
"""

from __future__ import annotations

import numpy as np

from livetrack.errors import ConfigError
from livetrack.track.single.base import SingleTracker, TrackResult
from livetrack.track.single.histograms import (
    background_weights,
    bhattacharyya,
    kernel_region,
    n_bins,
    quantize,
    ring_histogram,
    weighted_histogram,
)

__all__ = ["MeanShiftTracker", "mean_shift"]

_WEIGHTINGS = ("none", "bwh", "cbwh")
_RING = float(np.sqrt(3.0))  # background region: three times the target's area (PAMI 2003, 6.2)


def _candidate(
    bins: np.ndarray,
    cx: float,
    cy: float,
    hx: float,
    hy: float,
    size: int,
    v: np.ndarray | None,
) -> tuple[np.ndarray, np.ndarray, object]:
    region = kernel_region(bins.shape, cx, cy, hx, hy)
    b = bins[region.rows, region.cols]
    p = weighted_histogram(b, region.kernel, size)
    if v is not None:  # original BWH: the candidate is background-weighted too
        p = p * v
        total = p.sum()
        p = p / total if total > 0 else p
    return p, b, region


def mean_shift(
    bins: np.ndarray,
    q: np.ndarray,
    cx: float,
    cy: float,
    hx: float,
    hy: float,
    *,
    v: np.ndarray | None = None,
    max_iter: int = 20,
    eps: float = 0.5,
) -> tuple[float, float, float, int]:
    """Climb the Bhattacharyya coefficient from ``(cx, cy)`` (Comaniciu et al. 2003, 4.2).

    Parameters
    ----------
    bins : np.ndarray
        ``int32`` bin map of the image (see :func:`histograms.quantize`).
    q : np.ndarray
        Normalised target model of ``len(q)`` bins.
    cx, cy : float
        Start centre in the coordinates of ``bins`` (pixel centres at ``+0.5``).
    hx, hy : float
        Kernel half-sizes (the bandwidth) in pixels.
    v : np.ndarray or None
        Background weights applied to the candidate histogram as well (original BWH);
        None for plain and corrected (CBWH) weighting.
    max_iter : int
        Largest number of mean-shift steps.
    eps : float
        Stop when a step moves the centre by less than this many pixels.

    Returns
    -------
    tuple
        ``(cx, cy, rho, iterations)``: the converged centre, its Bhattacharyya
        coefficient and the number of steps taken.
    """
    size = q.size
    p, b, region = _candidate(bins, cx, cy, hx, hy, size, v)
    rho = bhattacharyya(p, q)
    it = 0
    while it < max_iter:
        it += 1
        inside = region.kernel > 0
        with np.errstate(divide="ignore", invalid="ignore"):
            ratio = np.where(p > 0, np.sqrt(q / np.where(p > 0, p, 1.0)), 0.0)
        w = ratio[b] * inside
        total = w.sum()
        if total <= 0:
            break
        nx = cx + float((w * region.dx).sum() / total)
        ny = cy + float((w * region.dy).sum() / total)
        p1, b1, region1 = _candidate(bins, nx, ny, hx, hy, size, v)
        rho1 = bhattacharyya(p1, q)
        halvings = 0
        while rho1 < rho and halvings < 4 and (abs(nx - cx) + abs(ny - cy)) > eps:
            nx, ny = 0.5 * (cx + nx), 0.5 * (cy + ny)
            p1, b1, region1 = _candidate(bins, nx, ny, hx, hy, size, v)
            rho1 = bhattacharyya(p1, q)
            halvings += 1
        step = float(np.hypot(nx - cx, ny - cy))
        cx, cy, p, b, region, rho = nx, ny, p1, b1, region1, rho1
        if step < eps:
            break
    return cx, cy, rho, it


def _contrast(lik: np.ndarray, cx: float, cy: float, hx: float, hy: float) -> float:
    """Mean target likelihood inside the box minus that of its surrounding ring."""
    h, w = lik.shape

    def block(kx: float, ky: float) -> tuple[float, int]:
        x0, x1 = int(max(0, round(cx - kx))), int(min(w, round(cx + kx)))
        y0, y1 = int(max(0, round(cy - ky))), int(min(h, round(cy + ky)))
        if x1 <= x0 or y1 <= y0:
            return 0.0, 0
        return float(lik[y0:y1, x0:x1].sum()), (x1 - x0) * (y1 - y0)

    s_in, n_in = block(hx, hy)
    s_out, n_out = block(1.5 * hx, 1.5 * hy)
    if n_in == 0:
        return -1.0
    ring = (s_out - s_in) / max(n_out - n_in, 1)
    return s_in / n_in - ring


class MeanShiftTracker(SingleTracker):
    """Kernel mean-shift tracker (Comaniciu, Ramesh & Meer, CVPR 2000 / TPAMI 2003).

    Parameters
    ----------
    bins : int
        Histogram levels per colour channel (``bins^3`` joint BGR bins; gray images use
        ``bins`` bins).
    background_weighting : str
        ``"cbwh"`` (corrected background-weighted histogram of Ning et al. 2012, the
        default), ``"bwh"`` (the original of Comaniciu et al. 2003, which also weights the
        candidate) or ``"none"``.
    background_update : float
        CBWH only: the background histogram and its weights are recomputed when the
        Bhattacharyya coefficient between the new and the stored background histograms
        falls below this value (Ning et al. 2012, section 3.2); 0 never refreshes.
    scale_step : float
        Relative size change tried each frame (windows ``1 - s``, ``1`` and ``1 + s`` times
        the current one); 0 keeps the initial size.
    scale_smoothing : float
        ``gamma`` in ``h = gamma h_opt + (1 - gamma) h_prev``.
    scale_bias : float
        Multiplies the ranking score of the non-unit scales so that the size changes only
        when the evidence is clear (1 = no bias).
    scale_criterion : str
        How the scales are ranked: ``"contrast"`` (target likelihood inside the window minus
        that of the surrounding ring, the default) or ``"bhattacharyya"`` (the paper's rule).
    velocity_damping : float
        Fraction of the last frame's displacement added to the start position (a damped
        constant-velocity prediction; 0 starts at the last position as in the paper).
    learning_rate : float
        Blend of the converged candidate histogram into the target model on confident
        frames (0 keeps the first frame's model, as in the paper).
    min_score : float
        Below this Bhattacharyya coefficient the target is reported lost (``ok=False``),
        the last good box is kept and the model is not updated.
    max_iter : int
        Largest number of mean-shift steps per scale and frame.
    eps : float
        Convergence threshold on the step length, in pixels.
    """

    name = "meanshift"

    def __init__(
        self,
        bins: int = 16,
        background_weighting: str = "cbwh",
        background_update: float = 0.5,
        scale_step: float = 0.05,
        scale_smoothing: float = 0.1,
        scale_bias: float = 0.99,
        scale_criterion: str = "contrast",
        velocity_damping: float = 0.0,
        learning_rate: float = 0.0,
        min_score: float = 0.2,
        max_iter: int = 20,
        eps: float = 0.5,
    ) -> None:
        super().__init__()
        if not 2 <= bins <= 64:
            raise ConfigError(f"meanshift: bins must be in 2..64 per channel, got {bins}")
        if background_weighting not in _WEIGHTINGS:
            raise ConfigError(
                f"meanshift: background_weighting must be one of {', '.join(_WEIGHTINGS)}, "
                f"got {background_weighting!r}"
            )
        if not 0 <= scale_step < 0.5:
            raise ConfigError(f"meanshift: scale_step must be in [0, 0.5), got {scale_step}")
        for label, value in (
            ("scale_smoothing", scale_smoothing),
            ("learning_rate", learning_rate),
            ("background_update", background_update),
            ("min_score", min_score),
            ("velocity_damping", velocity_damping),
        ):
            if not 0 <= value <= 1:
                raise ConfigError(f"meanshift: {label} must be in [0, 1], got {value}")
        if scale_criterion not in ("contrast", "bhattacharyya"):
            raise ConfigError(
                "meanshift: scale_criterion must be 'contrast' or 'bhattacharyya', "
                f"got {scale_criterion!r}"
            )
        if scale_bias <= 0 or scale_bias > 1:
            raise ConfigError(f"meanshift: scale_bias must be in (0, 1], got {scale_bias}")
        if max_iter < 1 or eps <= 0:
            raise ConfigError(f"meanshift: need max_iter >= 1 and eps > 0, got {max_iter}, {eps}")
        self.bins = bins
        self.background_weighting = background_weighting
        self.background_update = background_update
        self.scale_step = scale_step
        self.scale_smoothing = scale_smoothing
        self.scale_bias = scale_bias
        self.scale_criterion = scale_criterion
        self.velocity_damping = velocity_damping
        self.learning_rate = learning_rate
        self.min_score = min_score
        self.max_iter = max_iter
        self.eps = eps

    # ------------------------------------------------------------------ helpers
    def _roi(self, shape: tuple[int, ...], cx: float, cy: float) -> tuple[int, int, int, int]:
        """Image block that holds every window and background ring of this frame."""
        h, w = shape[:2]
        reach = 2.0 * (1 + self.scale_step)
        x0 = int(max(0, np.floor(cx - reach * self._hx - 2)))
        x1 = int(min(w, np.ceil(cx + reach * self._hx + 2)))
        y0 = int(max(0, np.floor(cy - reach * self._hy - 2)))
        y1 = int(min(h, np.ceil(cy + reach * self._hy + 2)))
        return x0, y0, x1, y1

    def _box(self) -> np.ndarray:
        return np.array(
            [self._cx - self._hx, self._cy - self._hy, self._cx + self._hx, self._cy + self._hy],
            np.float32,
        )

    def _set_background(self, bins: np.ndarray, box: tuple[float, float, float, float]) -> None:
        self._o = ring_histogram(bins, bins.shape, box, _RING, self._size)
        self._v = background_weights(self._o)
        self._weight_model()

    def _weight_model(self) -> None:
        if self.background_weighting == "none":
            self._q = self._q_raw
            return
        qw = self._q_raw * self._v
        total = qw.sum()
        self._q = qw / total if total > 0 else self._q_raw

    # ------------------------------------------------------------------ interface
    def _init(self, image: np.ndarray, box: np.ndarray) -> None:
        x1, y1, x2, y2 = (float(t) for t in box)
        self._cx, self._cy = (x1 + x2) / 2, (y1 + y2) / 2
        self._hx, self._hy = max((x2 - x1) / 2, 1.0), max((y2 - y1) / 2, 1.0)
        self._h0 = (self._hx, self._hy)
        self._size = n_bins(self.bins, image)
        self._vx = self._vy = 0.0
        x0, y0, xe, ye = self._roi(image.shape, self._cx, self._cy)
        bins = quantize(image[y0:ye, x0:xe], self.bins)
        region = kernel_region(bins.shape, self._cx - x0, self._cy - y0, self._hx, self._hy)
        self._q_raw = weighted_histogram(bins[region.rows, region.cols], region.kernel, self._size)
        self._v = np.ones(self._size)
        self._set_background(bins, (x1 - x0, y1 - y0, x2 - x0, y2 - y0))

    def _update(self, image: np.ndarray) -> TrackResult:
        px = self._cx + self.velocity_damping * self._vx
        py = self._cy + self.velocity_damping * self._vy
        x0, y0, xe, ye = self._roi(image.shape, px, py)
        bins = quantize(image[y0:ye, x0:xe], self.bins)
        v = self._v if self.background_weighting == "bwh" else None
        scales = (
            (1.0,) if self.scale_step == 0 else (1.0, 1.0 - self.scale_step, 1.0 + self.scale_step)
        )
        best = None
        lik = None
        if self.scale_criterion == "contrast" and len(scales) > 1:
            with np.errstate(divide="ignore", invalid="ignore"):
                lut = np.where(self._q_raw > 0, self._q_raw / (self._q_raw + self._o), 0.0)
            lik = lut[bins]
        for s in scales:
            cx, cy, rho, _ = mean_shift(
                bins,
                self._q,
                px - x0,
                py - y0,
                s * self._hx,
                s * self._hy,
                v=v,
                max_iter=self.max_iter,
                eps=self.eps,
            )
            key = rho if lik is None else _contrast(lik, cx, cy, s * self._hx, s * self._hy)
            key = key * (1.0 if s == 1.0 else self.scale_bias)
            if best is None or key > best[0]:
                best = (key, cx, cy, rho, s)
        _, cx, cy, rho, s = best
        if rho < self.min_score:
            self._vx = self._vy = 0.0
            return TrackResult(self._box(), float(rho), False)
        g = self.scale_smoothing
        hx = g * s * self._hx + (1 - g) * self._hx
        hy = g * s * self._hy + (1 - g) * self._hy
        nx, ny = cx + x0, cy + y0
        self._vx, self._vy = nx - self._cx, ny - self._cy
        self._cx, self._cy, self._hx, self._hy = nx, ny, hx, hy
        if self.learning_rate > 0:
            region = kernel_region(bins.shape, cx, cy, hx, hy)
            p = weighted_histogram(bins[region.rows, region.cols], region.kernel, self._size)
            self._q_raw = (1 - self.learning_rate) * self._q_raw + self.learning_rate * p
            self._weight_model()
        if self.background_weighting == "cbwh" and self.background_update > 0:
            box = (cx - hx, cy - hy, cx + hx, cy + hy)
            o = ring_histogram(bins, bins.shape, box, _RING, self._size)
            if bhattacharyya(o, self._o) < self.background_update:
                self._o = o
                self._v = background_weights(o)
                self._weight_model()
        return TrackResult(self._box(), float(rho), True)
