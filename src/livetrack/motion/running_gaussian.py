"""Running Gaussian average background with the colour confidence map.

Each pixel (and colour channel) keeps a running mean ``mu`` and variance
``sigma**2`` updated with learning rate ``alpha`` (Wren et al.'s Pfinder,
1997).  Only pixels classified as background are updated at the full rate
("selective update"); foreground pixels move their mean at a much smaller
rate so that a stopped object or a ghost is slowly absorbed.

Classification uses the colour confidence map of Javed, Shafique & Shah
(2002): for each channel, with ``d = |I - mu| / sigma``, the confidence is 0
for ``d <= m``, rises linearly to 100 at ``d = M`` and stays 100 above; the
pixel's confidence is the maximum over channels and the pixel is foreground
when it exceeds ``threshold``.

References
----------
Wren, Azarbayejani, Darrell & Pentland, "Pfinder: real-time tracking of the
human body", IEEE TPAMI 19(7), 1997.

Javed, Shafique & Shah, "A hierarchical approach to robust background
subtraction using color and gradient information", IEEE Workshop on Motion and
Video Computing, 2002.
"""

from __future__ import annotations

import cv2
import numpy as np

from livetrack.errors import ConfigError, ModelError
from livetrack.motion.base import BACKGROUND, FOREGROUND, BackgroundModel, to_uint8_image


def ramp_confidence(distance: np.ndarray, low: float, high: float) -> np.ndarray:
    """The Javed et al. ramp: 0 below ``low``, 100 above ``high``, linear in between.

    Parameters
    ----------
    distance : np.ndarray
        Normalised distances (``|I - mu| / sigma``), any shape.
    low, high : float
        Ramp ends ``m < M``.

    Returns
    -------
    np.ndarray
        float32 confidences in ``[0, 100]``, same shape as ``distance``.

    Examples
    --------
    >>> ramp_confidence(np.array([1.0, 2.0, 3.0, 4.5, 9.0]), 2.0, 4.0).tolist()
    [0.0, 0.0, 50.0, 100.0, 100.0]
    """
    scale = np.float32(100.0 / (high - low))
    out = (np.asarray(distance, np.float32) - np.float32(low)) * scale
    return np.clip(out, 0.0, 100.0, out=out)


def confidence_map(
    image: np.ndarray,
    mean: np.ndarray,
    std: np.ndarray,
    low: float = 2.5,
    high: float = 5.0,
) -> np.ndarray:
    """Colour confidence map of Javed, Shafique & Shah (2002).

    For each channel ``c`` the normalised distance ``d_c = |I_c - mu_c| / sigma_c``
    gives a confidence of 0 when ``d_c <= low``, ``100 (d_c - low) / (high - low)``
    in between and 100 when ``d_c >= high``; the map is the maximum over channels.

    Parameters
    ----------
    image : np.ndarray
        ``H x W`` or ``H x W x C`` frame (any numeric dtype).
    mean, std : np.ndarray
        Background mean and standard deviation, same shape as ``image``;
        ``std`` must be positive.
    low, high : float
        The ramp ends ``m`` and ``M`` in standard deviations (``0 <= low < high``).

    Returns
    -------
    np.ndarray
        ``H x W`` float32 confidence in ``[0, 100]``.

    Raises
    ------
    ValueError
        When the shapes differ or ``low >= high``.

    Examples
    --------
    >>> img = np.array([[[130, 100, 100]]], np.uint8)
    >>> mu = np.full((1, 1, 3), 100.0); sd = np.full((1, 1, 3), 10.0)
    >>> float(confidence_map(img, mu, sd, low=2.0, high=4.0)[0, 0])
    50.0
    """
    if not 0 <= low < high:
        raise ValueError(f"confidence_map: need 0 <= low < high, got low={low}, high={high}")
    if image.shape != mean.shape or image.shape != std.shape:
        raise ValueError(
            f"confidence_map: image {image.shape}, mean {mean.shape} and std {std.shape} "
            "must have one shape"
        )
    d = np.abs(image.astype(np.float32) - mean.astype(np.float32, copy=False))
    d /= std.astype(np.float32, copy=False)
    conf = ramp_confidence(d, low, high)
    if conf.ndim == 3:
        conf = np.maximum.reduce([conf[:, :, c] for c in range(conf.shape[2])])
    return conf


class RunningGaussian(BackgroundModel):
    """Per-pixel running Gaussian (Pfinder) classified with the colour confidence map.

    Update, per channel, with ``a = max(alpha, 1 / n)`` (``n`` frames seen)::

        mu    <- mu + a (I - mu)              at background pixels
        mu    <- mu + a * foreground_rate (I - mu)   at foreground pixels
        var   <- var + a ((I - mu)^2 - var)   at background pixels only,
                 clipped to [min_sigma^2, max_sigma^2]

    During the first ``warmup`` frames every pixel is updated at the full rate
    (a cumulative average), so a model started with objects in view does not
    keep them as lasting ghosts.

    Parameters
    ----------
    alpha : float
        Learning rate of mean and variance at background pixels, in ``(0, 1]``.
    low : float
        ``m``: distance (in standard deviations) below which colour confidence is 0.
    high : float
        ``M``: distance at which colour confidence reaches 100.
    threshold : float
        Confidence (0-100) above which a pixel is foreground (30 with m=2, M=4 means
        ``|I - mu| > 2.6 sigma``).
    init_sigma : float
        Standard deviation given to every pixel by the first frame (grey levels).
    min_sigma : float
        Lower bound of the standard deviation (keeps flat, noise-free pixels from
        becoming hypersensitive).
    max_sigma : float
        Upper bound of the standard deviation.
    foreground_rate : float
        Fraction of the rate at which foreground pixels update their mean (0: strictly selective),
        so that stopped objects and ghosts are slowly absorbed.
    median_size : int
        Odd size of the median filter that cleans the mask (0 or 1: none).
    warmup : int
        Frames after the first (or after ``reset()``) during which every pixel learns at full rate.
    """

    name = "gaussian"

    def __init__(
        self,
        alpha: float = 0.01,
        low: float = 2.0,
        high: float = 4.0,
        threshold: float = 30.0,
        init_sigma: float = 15.0,
        min_sigma: float = 5.0,
        max_sigma: float = 40.0,
        foreground_rate: float = 0.1,
        median_size: int = 5,
        warmup: int = 25,
    ) -> None:
        super().__init__()
        who = type(self).__name__
        if not 0 < alpha <= 1:
            raise ConfigError(f"{who}: alpha={alpha} must be in (0, 1]; use e.g. 0.01")
        if not 0 <= low < high:
            raise ConfigError(f"{who}: need 0 <= low < high, got low={low}, high={high}")
        if not 0 <= threshold < 100:
            raise ConfigError(f"{who}: threshold={threshold} must be in [0, 100)")
        if not 0 < min_sigma <= max_sigma:
            raise ConfigError(
                f"{who}: need 0 < min_sigma <= max_sigma, got {min_sigma}, {max_sigma}"
            )
        if not 0 <= foreground_rate <= 1:
            raise ConfigError(f"{who}: foreground_rate={foreground_rate} must be in [0, 1]")
        if median_size < 0 or (median_size > 1 and median_size % 2 == 0):
            raise ConfigError(f"{who}: median_size={median_size} must be 0, 1 or odd")
        if not init_sigma > 0:
            raise ConfigError(f"{who}: init_sigma={init_sigma} must be > 0 grey levels, e.g. 15")
        if warmup < 0:
            raise ConfigError(f"{who}: warmup={warmup} must be >= 0 frames")
        self.alpha = float(alpha)
        self.low = float(low)
        self.high = float(high)
        self.threshold = float(threshold)
        self.init_sigma = float(init_sigma)
        self.min_sigma = float(min_sigma)
        self.max_sigma = float(max_sigma)
        self.foreground_rate = float(foreground_rate)
        self.median_size = int(median_size)
        self.warmup = int(warmup)
        self._mean: np.ndarray | None = None
        self._var: np.ndarray | None = None
        self._n = 0

    # -- state ---------------------------------------------------------------------------------
    @property
    def mean(self) -> np.ndarray | None:
        """Background mean, float32 of the input's shape (``None`` before the first frame)."""
        return self._mean

    @property
    def std(self) -> np.ndarray | None:
        """Background standard deviation, float32 of the input's shape."""
        return None if self._var is None else np.sqrt(self._var)

    def _init_state(self, image: np.ndarray) -> None:
        self._mean = image.astype(np.float32)
        self._var = np.full(image.shape, self.init_sigma**2, np.float32)
        self._n = 1

    # -- classification ------------------------------------------------------------------------
    def confidence_map(self, image: np.ndarray) -> np.ndarray:
        """Colour confidence (0-100, float32 ``H x W``) of ``image`` against the current model.

        Pure: the model is not updated.  See :func:`confidence_map`.

        Raises
        ------
        ModelError
            When no frame has been applied yet or ``image`` has another shape.
        """
        if self._mean is None or self._var is None:
            raise self._not_learned()
        if image.shape != self._mean.shape:
            raise ModelError(
                f"{self.name}: image shape {image.shape} differs from the model's "
                f"{self._mean.shape}"
            )
        return confidence_map(image, self._mean, np.sqrt(self._var), self.low, self.high)

    def classify(self, confidence: np.ndarray) -> np.ndarray:
        """Foreground mask (0 / 255 uint8) from a confidence map, median-filtered."""
        mask = np.where(confidence > self.threshold, FOREGROUND, BACKGROUND).astype(np.uint8)
        if self.median_size > 1:
            mask = cv2.medianBlur(mask, self.median_size)
        return mask

    def update(self, image: np.ndarray, foreground: np.ndarray) -> None:
        """Blend ``image`` into the model; ``foreground`` (bool ``H x W``) pixels learn slowly.

        Used by :meth:`apply` and by models that fuse this one with other cues
        (:class:`livetrack.motion.gradient.ColorGradientFusion`).
        """
        if self._mean is None or self._var is None:
            self._init_state(image)
            return
        self._learn(image.astype(np.float32) - self._mean, foreground)

    def _learn(self, d: np.ndarray, foreground: np.ndarray) -> None:
        """The update given ``d = I - mu`` (float32, the input's shape)."""
        assert self._mean is not None and self._var is not None
        self._n += 1
        base = np.float32(max(self.alpha, 1.0 / self._n))
        if self._n <= self.warmup:  # start-up: cumulative average everywhere
            rate = vrate = base
        else:
            rate = np.where(foreground, base * np.float32(self.foreground_rate), base)
            vrate = np.where(
                foreground, np.float32(0.0), base
            )  # no variance learning under objects
            if d.ndim == 3:
                rate, vrate = rate[:, :, None], vrate[:, :, None]
        self._mean += rate * d
        self._var += vrate * (d * d - self._var)
        np.clip(self._var, self.min_sigma**2, self.max_sigma**2, out=self._var)

    def _apply(self, image: np.ndarray) -> np.ndarray:
        if self._mean is None or self._var is None:
            self._init_state(image)
            return np.zeros(image.shape[:2], np.uint8)
        conf, d = self._confidence_and_difference(image)
        mask = self.classify(conf)
        self._learn(d, mask == FOREGROUND)
        return mask

    def _confidence_and_difference(self, image: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Confidence map and ``d = I - mu`` (reused by the update)."""
        assert self._mean is not None and self._var is not None
        d = image.astype(np.float32) - self._mean
        conf = ramp_confidence(np.abs(d) / np.sqrt(self._var), self.low, self.high)
        if conf.ndim == 3:
            conf = np.maximum.reduce([conf[:, :, c] for c in range(conf.shape[2])])
        return conf, d

    def _reset(self) -> None:
        self._mean = None
        self._var = None
        self._n = 0

    def background(self) -> np.ndarray:
        """The running mean as a uint8 image.

        Raises
        ------
        ModelError
            When no frame has been applied yet.
        """
        if self._mean is None:
            raise self._not_learned()
        return to_uint8_image(self._mean)
