"""Colour-based particle-filter tracking.

One job: follow a box with a sequential importance-resampling (SIR) particle
filter whose likelihood compares colour histograms, after Pérez, Hue, Vermaak &
Gangnet, "Color-based probabilistic tracking", ECCV 2002, with the kernel-weighted
histograms and reference-model update of Nummiaro, Koller-Meier & Van Gool, "An
adaptive color-based particle filter", Image and Vision Computing 21(1), 2003.

The state of each particle is the box centre and a scale factor of the initial
box (plus a velocity under the constant-velocity model).  Each frame the particles
are propagated by the motion model, weighted by ``exp(-lambda * d^2)`` with
``d^2 = 1 - rho`` and ``rho`` the Bhattacharyya coefficient between the reference
histogram and the particle's histogram, and the estimate is the weighted mean; the
set is then resampled systematically.  Because a box shrunk inside a uniformly
coloured target has the same histogram as the whole target, ``d^2`` also gets a
small penalty for the similarity of the box's surround to the reference (the
surround of a well-fitted box is background), which lets the scale follow.  Histograms are Pérez's HSV histograms
(``N_h x N_s`` hue-saturation bins for saturated, bright pixels and ``N_v`` value
bins for the rest).  They are computed for all particles at once: a bin-index
image is built once per frame over the region the particles cover, each particle
samples it on a fixed grid scaled to its box, and one ``np.bincount`` over
``particle * bins + bin`` gives every histogram, the samples weighted by an
Epanechnikov profile (Nummiaro et al.).
"""

from __future__ import annotations

import math

import cv2
import numpy as np

from livetrack.errors import ConfigError
from livetrack.track.single.base import SingleTracker, TrackResult

__all__ = ["ParticleFilterTracker", "systematic_resample"]

_MOTIONS = ("random_walk", "constant_velocity")


def systematic_resample(weights: np.ndarray, rng: np.random.Generator) -> np.ndarray:
    """Indices drawn by systematic resampling (one uniform offset, N evenly spaced pointers).

    Parameters
    ----------
    weights : np.ndarray
        ``(N,)`` non-negative weights (need not sum to one).
    rng : np.random.Generator
        Source of the single uniform offset.

    Returns
    -------
    np.ndarray
        ``(N,)`` int indices into ``weights``, non-decreasing.

    Examples
    --------
    >>> systematic_resample(np.array([0.0, 1.0, 0.0]), np.random.default_rng(0)).tolist()
    [1, 1, 1]
    """
    n = len(weights)
    c = np.cumsum(weights, dtype=np.float64)
    c /= c[-1]
    pointers = (rng.random() + np.arange(n)) / n
    return np.minimum(np.searchsorted(c, pointers, side="right"), n - 1)


class ParticleFilterTracker(SingleTracker):
    """Particle filter over (centre x, centre y, scale) with an HSV colour-histogram likelihood.

    Parameters
    ----------
    n_particles : int
        Number of particles.
    motion : str
        ``"random_walk"`` (position and scale diffuse) or ``"constant_velocity"``
        (each particle also carries a velocity that diffuses).
    position_std : float
        Standard deviation of the per-frame position noise, as a fraction of the
        current box width (x) and height (y).
    velocity_std : float
        Standard deviation of the velocity noise under ``constant_velocity``, as a
        fraction of the box size per frame.
    scale_std : float
        Standard deviation of the per-frame log-scale noise.
    lambda_ : float
        Sharpness of the likelihood ``exp(-lambda * (1 - rho))`` (Pérez et al.: 20).
    hue_bins : int
        Hue bins of the hue-saturation histogram.
    sat_bins : int
        Saturation bins of the hue-saturation histogram.
    val_bins : int
        Value bins for pixels too dark or too grey to have a reliable hue.
    min_saturation : float
        Saturation (0-1) below which a pixel counts in the value histogram.
    min_value : float
        Value (0-1) below which a pixel counts in the value histogram.
    samples : int
        Each particle's histogram samples a ``samples x samples`` grid over its box.
    ring : float
        The surround of a box, out to ``ring`` times its size, is sampled too; its
        similarity to the reference is penalised, which makes a box shrunk inside a
        uniformly coloured target (whose surround is still target) less likely.
        1 disables it.
    ring_weight : float
        Weight ``beta`` of the surround term: the likelihood is
        ``exp(-lambda * ((1 - rho_box) + beta * rho_surround))``.
    learning_rate : float
        Reference-histogram update rate toward the estimate's histogram when its
        Bhattacharyya coefficient exceeds ``update_threshold`` (Nummiaro et al.);
        0 keeps the first frame's histogram.
    update_threshold : float
        Bhattacharyya coefficient above which the reference is updated.
    min_similarity : float
        The target is reported lost (``ok=False``) when the best particle's
        Bhattacharyya coefficient is below this.
    min_scale : float
        Smallest scale factor relative to the initial box.
    max_scale : float
        Largest scale factor relative to the initial box.
    seed : int or None
        Seed of the random generator (same seed, same frames -> same boxes).
    """

    name = "particle"
    param_ranges = {**SingleTracker.param_ranges, "n_particles": (1, 10000), "scale_std": (0.0, 1.0),
                    **dict.fromkeys(("hue_bins", "sat_bins", "val_bins"), (1, 256)),
                    "samples": (1, 64), "ring": (0.0, 10.0)}

    def __init__(
        self,
        *,
        n_particles: int = 300,
        motion: str = "constant_velocity",
        position_std: float = 0.15,
        velocity_std: float = 0.05,
        scale_std: float = 0.03,
        lambda_: float = 20.0,
        hue_bins: int = 10,
        sat_bins: int = 10,
        val_bins: int = 10,
        min_saturation: float = 0.1,
        min_value: float = 0.2,
        samples: int = 12,
        ring: float = 1.5,
        ring_weight: float = 0.1,
        learning_rate: float = 0.05,
        update_threshold: float = 0.7,
        min_similarity: float = 0.5,
        min_scale: float = 0.2,
        max_scale: float = 5.0,
        seed: int | None = 0,
    ) -> None:
        super().__init__()
        if n_particles < 2:
            raise ConfigError(f"particle: n_particles must be >= 2, got {n_particles}")
        if motion not in _MOTIONS:
            raise ConfigError(f"particle: motion must be one of {', '.join(_MOTIONS)}; got {motion!r}")
        for nm, v in (("position_std", position_std), ("velocity_std", velocity_std),
                      ("scale_std", scale_std)):
            if v < 0:
                raise ConfigError(f"particle: {nm} must be >= 0, got {v}")
        if lambda_ <= 0:
            raise ConfigError(f"particle: lambda_ must be > 0, got {lambda_}")
        if min(hue_bins, sat_bins, val_bins) < 1:
            raise ConfigError("particle: hue_bins, sat_bins and val_bins must be >= 1")
        if samples < 2:
            raise ConfigError(f"particle: samples must be >= 2 per side, got {samples}")
        if ring < 1 or ring_weight < 0:
            raise ConfigError(f"particle: need ring >= 1 and ring_weight >= 0, got {ring}, {ring_weight}")
        if not 0 <= learning_rate <= 1:
            raise ConfigError(f"particle: learning_rate must be in [0, 1], got {learning_rate}")
        if not (0 <= min_saturation <= 1 and 0 <= min_value <= 1):
            raise ConfigError(
                f"particle: min_saturation and min_value must be in [0, 1], got {min_saturation}, "
                f"{min_value}"
            )
        if not 0 < min_scale <= 1 <= max_scale:
            raise ConfigError(f"particle: need 0 < min_scale <= 1 <= max_scale, got {min_scale}, {max_scale}")
        self.n_particles = int(n_particles)
        self.motion = motion
        self.position_std = float(position_std)
        self.velocity_std = float(velocity_std)
        self.scale_std = float(scale_std)
        self.lambda_ = float(lambda_)
        self.hue_bins = int(hue_bins)
        self.sat_bins = int(sat_bins)
        self.val_bins = int(val_bins)
        self.min_saturation = float(min_saturation)
        self.min_value = float(min_value)
        self.samples = int(samples)
        self.ring = float(ring)
        self.ring_weight = float(ring_weight)
        self.learning_rate = float(learning_rate)
        self.update_threshold = float(update_threshold)
        self.min_similarity = float(min_similarity)
        self.min_scale = float(min_scale)
        self.max_scale = float(max_scale)
        self.seed = seed
        #: particles of the last update: ``(N, 5)`` = cx, cy, scale, vx, vy (after resampling)
        self.particles: np.ndarray | None = None
        #: Bhattacharyya coefficient of every particle before resampling
        self.similarity: np.ndarray | None = None
        # sample grid on the box enlarged by ``ring`` (unit box = [-0.5, 0.5]^2), the inner
        # samples weighted by an Epanechnikov profile, the surround ones uniformly
        k = self.samples if self.ring == 1 else int(math.ceil(self.samples * self.ring))
        u = ((np.arange(k) + 0.5) / k - 0.5) * (self.ring if k != self.samples else 1.0)
        gx, gy = np.meshgrid(u, u)
        self._gx = gx.ravel()
        self._gy = gy.ravel()
        self._inner = (np.abs(self._gx) < 0.5) & (np.abs(self._gy) < 0.5)
        r2 = (2 * self._gx) ** 2 + (2 * self._gy) ** 2
        self._kernel = np.where(self._inner, np.maximum(1.0 - r2, 0.0) + 1e-3, 1.0)

    # ------------------------------------------------------------------ histograms
    def _n_bins(self, color: bool) -> int:
        return self.hue_bins * self.sat_bins + self.val_bins if color else self.val_bins

    def _bin_image(self, roi: np.ndarray) -> np.ndarray:
        """Bin index of every pixel: hue-saturation bins, then value bins (Pérez et al.)."""
        if roi.ndim == 2:
            return np.minimum(roi.astype(np.int32) * self.val_bins // 256, self.val_bins - 1)
        hsv = cv2.cvtColor(roi, cv2.COLOR_BGR2HSV)
        h = hsv[..., 0].astype(np.int32)  # 0..179
        s = hsv[..., 1].astype(np.int32)
        v = hsv[..., 2].astype(np.int32)
        hb = np.minimum(h * self.hue_bins // 180, self.hue_bins - 1)
        sb = np.minimum(s * self.sat_bins // 256, self.sat_bins - 1)
        vb = np.minimum(v * self.val_bins // 256, self.val_bins - 1)
        chromatic = (s >= self.min_saturation * 255) & (v >= self.min_value * 255)
        return np.where(chromatic, hb * self.sat_bins + sb, self.hue_bins * self.sat_bins + vb)

    def _histograms(self, image: np.ndarray, states: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Normalised histograms of the boxes of ``states`` and of their surrounds, ``(N, B)`` each."""
        h, w = image.shape[:2]
        bw = self._size[0] * states[:, 2]
        bh = self._size[1] * states[:, 2]
        # sample positions of every particle, (N, S)
        px = states[:, :1] + bw[:, None] * self._gx[None, :]
        py = states[:, 1:2] + bh[:, None] * self._gy[None, :]
        xi = np.floor(px).astype(np.int64)
        yi = np.floor(py).astype(np.int64)
        inside = (xi >= 0) & (xi < w) & (yi >= 0) & (yi < h)
        # one bin-index image over the region all samples fall in
        x0 = int(np.clip(xi.min(), 0, w - 1))
        x1 = int(np.clip(xi.max(), x0, w - 1)) + 1
        y0 = int(np.clip(yi.min(), 0, h - 1))
        y1 = int(np.clip(yi.max(), y0, h - 1)) + 1
        bins = self._bin_image(image[y0:y1, x0:x1])
        nb = self._nb
        lx = np.clip(xi - x0, 0, x1 - x0 - 1)
        ly = np.clip(yi - y0, 0, y1 - y0 - 1)
        # bins 0..nb-1: the box, nb..2nb-1: its surround
        b = bins[ly, lx] + np.where(self._inner, 0, nb)[None, :]
        n = len(states)
        idx = (np.arange(n)[:, None] * (2 * nb) + b).ravel()
        wts = (inside * self._kernel[None, :]).ravel()
        hist = np.bincount(idx, weights=wts, minlength=n * 2 * nb).reshape(n, 2, nb)
        hist /= np.maximum(hist.sum(axis=2, keepdims=True), 1e-12)
        return hist[:, 0], hist[:, 1]

    # ------------------------------------------------------------------ filter
    def _init(self, image: np.ndarray, box: np.ndarray) -> None:
        b = box.astype(np.float64)
        self._rng = np.random.default_rng(self.seed)
        self._size = np.array([b[2] - b[0], b[3] - b[1]])
        self._nb = self._n_bins(image.ndim == 3)
        state = np.array([(b[0] + b[2]) / 2, (b[1] + b[3]) / 2, 1.0, 0.0, 0.0])
        self._ref = self._histograms(image, state[None])[0][0]
        self.particles = np.repeat(state[None], self.n_particles, axis=0)
        self._state = state
        self._last_box = box.astype(np.float32)

    def _box_of(self, state: np.ndarray) -> np.ndarray:
        w, h = self._size * state[2]
        return np.array([state[0] - w / 2, state[1] - h / 2, state[0] + w / 2, state[1] + h / 2],
                        np.float32)

    def _update(self, image: np.ndarray) -> TrackResult:
        p = self.particles.copy()
        n = len(p)
        rng = self._rng
        bw = self._size[0] * p[:, 2]
        bh = self._size[1] * p[:, 2]
        if self.motion == "constant_velocity":
            p[:, 3] += rng.normal(0.0, self.velocity_std, n) * bw
            p[:, 4] += rng.normal(0.0, self.velocity_std, n) * bh
            p[:, 0] += p[:, 3]
            p[:, 1] += p[:, 4]
        p[:, 0] += rng.normal(0.0, self.position_std, n) * bw
        p[:, 1] += rng.normal(0.0, self.position_std, n) * bh
        p[:, 2] = np.clip(p[:, 2] * np.exp(rng.normal(0.0, self.scale_std, n)),
                          self.min_scale, self.max_scale)
        h, w = image.shape[:2]
        p[:, 0] = np.clip(p[:, 0], 0, w - 1)
        p[:, 1] = np.clip(p[:, 1], 0, h - 1)
        hists, rings = self._histograms(image, p)
        sq_ref = np.sqrt(self._ref)[None, :]
        rho = (np.sqrt(hists) * sq_ref).sum(axis=1)
        self.similarity = rho
        d2 = 1.0 - rho
        if self.ring > 1 and self.ring_weight > 0:
            d2 = d2 + self.ring_weight * (np.sqrt(rings) * sq_ref).sum(axis=1)
        logw = -self.lambda_ * d2
        wts = np.exp(logw - logw.max())
        wts /= wts.sum()
        best = float(rho.max())
        est = (wts[:, None] * p).sum(axis=0)
        ok = best >= self.min_similarity
        if ok:
            self._state = est
            if self.learning_rate > 0:
                est_hist = self._histograms(image, est[None])[0][0]
                if np.sqrt(est_hist * self._ref).sum() >= self.update_threshold:
                    self._ref = (1 - self.learning_rate) * self._ref + self.learning_rate * est_hist
            self._last_box = self._box_of(est)
        self.particles = p[systematic_resample(wts, rng)]
        return TrackResult(box=self._last_box.copy(), score=best, ok=ok)
