"""Non-parametric kernel density background model (Elgammal, Harwood & Davis, ECCV 2000).

Each pixel keeps the ``N`` most recent *background* values ``x_1 .. x_N``.
The probability of a new value ``x_t`` is the kernel density estimate

    Pr(x_t) = 1/N sum_i prod_j 1/sqrt(2 pi sigma_j^2) exp(-(x_tj - x_ij)^2 / (2 sigma_j^2))

with a Gaussian kernel per channel ``j``.  The bandwidth is estimated per
pixel and channel from the median absolute deviation ``m`` of consecutive
samples: consecutive values differ by ``N(0, 2 sigma^2)``, whose absolute
median is ``0.68 sqrt(2) sigma``, hence ``sigma = m / (0.68 sqrt 2)``.
A pixel is foreground when ``Pr(x_t) < threshold``.

Selective update: the sample buffer is a ring of ``N`` slots shared by all
pixels; every ``sample_interval`` frames the next slot is overwritten, but
only at pixels classified as background, so a foreground pixel keeps its
older background samples and a moving object never enters the model.  The
first frame fills the whole buffer, and an optional blind training phase
(``training_frames``) writes every pixel, as in the paper.  A long-term rule
(``absorb_frames``) blindly writes pixels that stayed foreground that many
frames, so an object that stops for good, or the ghost of one present in the
first frame, is eventually absorbed; ``absorb_frames=0`` is pure selective
update.

Optional normalised chromaticity (``chromaticity=True``) replaces BGR by
``(r, g) = (R, G) / (R + G + B)`` scaled to 0..255, which the paper uses to
suppress shadows (a shadow changes brightness, not chromaticity).

Speed: samples are stored as uint8 planes, the kernel sum runs over the
first ``early_samples`` samples for all pixels and over the rest only for
pixels not yet above the threshold (the paper's partial evaluation), and
the bandwidth median is refreshed for a rotating slice of the image each
frame (the whole image every ``bandwidth_refresh`` frames).  A 3 x 3 median
filter cleans the returned mask (``post_median``).

Defaults tuned on CDnet 2014 highway (full sequence, F-measure): threshold
1e-8 gives 0.887, 1e-10 0.895; writing a sample every 2nd frame (the buffer
then spans 40 frames) 0.915; with the 3 x 3 median 0.947.
"""

from __future__ import annotations

import math

import cv2
import numpy as np

from livetrack.errors import ConfigError, ModelError
from livetrack.motion.base import FOREGROUND, BackgroundModel

_MAD_TO_SIGMA = 1.0 / (0.68 * math.sqrt(2.0))


def _channel_sum(d: np.ndarray) -> np.ndarray:
    """Sum of the C planes of a (C, n) array (faster than ``sum(axis=0)`` for small C)."""
    out = d[0].copy()
    for j in range(1, d.shape[0]):
        out += d[j]
    return out


class KernelDensity(BackgroundModel):
    """Elgammal et al. kernel density estimation with selective update.

    Elgammal, Harwood & Davis, "Non-parametric model for background
    subtraction", ECCV 2000.

    Parameters
    ----------
    n_samples : int
        ``N``, background samples kept per pixel.
    threshold : float
        Probability density (per grey level^channels) below which a pixel is
        foreground.
    sample_interval : int
        Write a new sample every this many frames (the buffer then spans
        ``N * sample_interval`` frames).
    min_sigma : float
        Floor on the kernel bandwidth in grey levels (a still pixel has a
        median deviation of 0).
    max_sigma : float
        Ceiling on the kernel bandwidth in grey levels.
    chromaticity : bool
        Use normalised chromaticity ``(r, g)`` instead of BGR (shadow
        insensitive, blind to changes of brightness alone).
    absorb_frames : int
        Blindly update pixels that stayed foreground for this many frames
        (0 switches the long-term rule off: pure selective update).  The
        default, 6 s at 25 fps, removes ghosts of objects present in the first
        frame and absorbs objects that stop for good.
    early_samples : int
        Samples evaluated for every pixel before the sum continues only for
        pixels still below the threshold.
    bandwidth_refresh : int
        Frames over which the bandwidth of the whole image is recomputed.
    post_median : int
        Size of a median filter applied to the returned mask (odd; 0 or 1 for
        none).  The model itself is updated from the unfiltered decision.
    training_frames : int
        Leading frames whose samples are written at every pixel (blind), the
        paper's training phase; afterwards only background pixels are written.
        The first frame always fills the whole buffer.

    Examples
    --------
    >>> model = KernelDensity(n_samples=10)
    >>> frame = np.full((4, 6, 3), 100, np.uint8)
    >>> for _ in range(12):
    ...     mask = model.apply(frame)
    >>> int(mask.max())
    0
    """

    name = "kde"

    def __init__(
        self,
        n_samples: int = 20,
        threshold: float = 1e-10,
        sample_interval: int = 2,
        min_sigma: float = 3.0,
        max_sigma: float = 40.0,
        chromaticity: bool = False,
        absorb_frames: int = 150,
        early_samples: int = 4,
        bandwidth_refresh: int = 16,
        post_median: int = 3,
        training_frames: int = 0,
    ) -> None:
        super().__init__()
        if n_samples < 3:
            raise ConfigError(f"kde: n_samples={n_samples} must be >= 3 (the median needs pairs)")
        if threshold <= 0:
            raise ConfigError(f"kde: threshold={threshold} must be a positive density, e.g. 1e-10")
        if sample_interval < 1 or bandwidth_refresh < 1 or early_samples < 1:
            raise ConfigError(
                f"kde: sample_interval={sample_interval}, early_samples={early_samples} and "
                f"bandwidth_refresh={bandwidth_refresh} must be >= 1"
            )
        if not 0 < min_sigma <= max_sigma:
            raise ConfigError(f"kde: need 0 < min_sigma ({min_sigma}) <= max_sigma ({max_sigma})")
        if post_median not in (0, 1) and (post_median < 3 or post_median % 2 == 0):
            raise ConfigError(f"kde: post_median={post_median} must be 0, 1 or an odd size >= 3")
        if training_frames < 0:
            raise ConfigError(f"kde: training_frames={training_frames} must be >= 0")
        if absorb_frames < 0:
            raise ConfigError(f"kde: absorb_frames={absorb_frames} must be >= 0 (0 = off)")
        self.n_samples = int(n_samples)
        self.threshold = float(threshold)
        self.sample_interval = int(sample_interval)
        self.min_sigma = float(min_sigma)
        self.max_sigma = float(max_sigma)
        self.chromaticity = bool(chromaticity)
        self.absorb_frames = int(absorb_frames)
        self.early_samples = min(int(early_samples), self.n_samples)
        self.bandwidth_refresh = int(bandwidth_refresh)
        self.post_median = int(post_median)
        self.training_frames = int(training_frames)
        self._reset()

    # ------------------------------------------------------------------ state
    def _reset(self) -> None:
        self._samples: np.ndarray | None = None  # (N, C, P) uint8
        self._inv2var: np.ndarray | None = None  # (C, P) 1 / (2 sigma^2)
        self._log_norm: np.ndarray | None = None  # (P,) log of N * thr * prod sqrt(2 pi) sigma
        self._bg: np.ndarray | None = None  # last background colour per pixel
        self._fg_run: np.ndarray | None = None  # consecutive foreground frames per pixel
        self._t = 0
        self._writes = 0
        self._slot = 0
        self._stripe = 0

    def _features(self, image: np.ndarray) -> np.ndarray:
        """(C, P) uint8 feature planes: BGR / gray, or scaled (r, g) chromaticity."""
        p = image.shape[0] * image.shape[1]
        flat = image.reshape(p, -1)
        if not self.chromaticity or flat.shape[1] == 1:
            return np.ascontiguousarray(flat.T)
        f = flat.astype(np.float32)
        total = f.sum(axis=1) + 1.0
        out = np.empty((2, p), np.uint8)
        out[0] = np.clip(255.0 * f[:, 2] / total + 0.5, 0, 255)  # r = R / (R + G + B)
        out[1] = np.clip(255.0 * f[:, 1] / total + 0.5, 0, 255)  # g = G / (R + G + B)
        return out

    def _refresh_bandwidth(self, start: int, stop: int) -> None:
        """sigma = median |x_i - x_{i+1}| / (0.68 sqrt 2) over consecutive slots, pixels start:stop.

        Slots are written in time order, so neighbouring slots hold consecutive
        samples except across the slot written last (one pair of N - 1) and
        where selective update skipped a write.
        """
        s = self._samples[:, :, start:stop].astype(np.int16)
        dev = np.abs(s[1:] - s[:-1]).astype(np.uint8)  # (N - 1, C, n)
        k = (dev.shape[0] - 1) // 2
        med = np.partition(dev, k, axis=0)[k].astype(np.float32)
        if dev.shape[0] % 2 == 0:
            med = 0.5 * (med + np.partition(dev, k + 1, axis=0)[k + 1])
        sigma = np.clip(med * _MAD_TO_SIGMA, self.min_sigma, self.max_sigma)
        self._inv2var[:, start:stop] = 0.5 / (sigma * sigma)
        c = sigma.shape[0]
        self._log_norm[start:stop] = (
            math.log(self.n_samples * self.threshold)
            + 0.5 * c * math.log(2.0 * math.pi)
            + np.log(sigma).sum(axis=0)
        )

    # ------------------------------------------------------------------ apply
    def _apply(self, image: np.ndarray) -> np.ndarray:
        h, w = image.shape[:2]
        p = h * w
        x = self._features(image)
        if self._samples is None:
            self._samples = np.repeat(x[None], self.n_samples, axis=0)
            self._inv2var = np.empty(x.shape, np.float32)
            self._log_norm = np.empty(p, np.float32)
            self._refresh_bandwidth(0, p)
            self._bg = image.copy()
            self._fg_run = np.zeros(p, np.int32)
            self._t = self._writes = 1
            self._slot = 1 % self.n_samples
            return np.zeros((h, w), np.uint8)
        self._t += 1

        background = self._classify(x)

        # Selective update of the sample ring (blind while the buffer is being filled).
        fg_run = self._fg_run
        fg_run[background] = 0
        fg_run[~background] += 1
        if self._t % self.sample_interval == 0:
            if self._t <= self.training_frames:
                write = None
            else:
                write = background
                if self.absorb_frames:
                    write = background | (fg_run >= self.absorb_frames)
            slot = self._samples[self._slot]
            if write is None:
                slot[...] = x
            else:
                np.copyto(slot, x, where=write[None])
            self._slot = (self._slot + 1) % self.n_samples
            self._writes += 1
        bg_img = self._bg.reshape(p, -1)
        bg_img[background] = image.reshape(p, -1)[background]

        # Rotating bandwidth refresh.
        n_stripes = self.bandwidth_refresh
        stripe = self._stripe % n_stripes
        self._refresh_bandwidth(stripe * p // n_stripes, (stripe + 1) * p // n_stripes)
        self._stripe += 1

        mask = np.where(background, np.uint8(0), np.uint8(FOREGROUND)).reshape(h, w)
        if self.post_median >= 3:
            mask = cv2.medianBlur(mask, self.post_median)
        return mask

    def _classify(self, x: np.ndarray) -> np.ndarray:
        """(P,) bool: Pr(x) >= threshold, summing kernels with early termination."""
        samples, inv2var = self._samples, self._inv2var
        # Pr >= thr  <=>  sum_i exp(-q_i) >= N thr prod sqrt(2 pi) sigma_j = limit.
        limit = np.exp(self._log_norm)
        xf = x.astype(np.float32)
        acc = np.zeros(x.shape[1], np.float32)
        for i in range(self.early_samples):
            d = xf - samples[i]
            d *= d
            d *= inv2var
            acc += np.exp(-_channel_sum(d))
        todo = np.flatnonzero(acc < limit)
        if todo.size and self.early_samples < self.n_samples:
            xs, ivs, part = xf[:, todo], inv2var[:, todo], acc[todo]
            for i in range(self.early_samples, self.n_samples):
                d = xs - samples[i][:, todo]
                d *= d
                d *= ivs
                part += np.exp(-_channel_sum(d))
            acc[todo] = part
        return acc >= limit

    def bandwidth(self) -> np.ndarray:
        """Kernel bandwidth ``sigma`` per pixel and feature channel, ``H x W x C`` float32.

        Raises
        ------
        ModelError
            When no frame has been applied yet.
        """
        if self._inv2var is None or self._shape is None:
            raise ModelError("kde: no bandwidth yet; call apply() with a frame first")
        sigma = np.sqrt(0.5 / self._inv2var)
        return np.ascontiguousarray(sigma.T).reshape(self._shape[0], self._shape[1], -1)

    def background(self) -> np.ndarray:
        """The colour each pixel last had while classified background.

        Raises
        ------
        ModelError
            When no frame has been applied yet.
        """
        if self._bg is None:
            raise self._not_learned()
        return self._bg.copy()
