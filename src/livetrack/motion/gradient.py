"""Gradient background model and its fusion with colour (Javed, Shafique & Shah, 2002).

``GradientModel`` keeps, per pixel, the running mean and variance of the Sobel
gradient ``(g_x, g_y)`` of the grey image.  A frame's gradient is compared
with the background gradient in two ways, each turned into a 0-100 confidence
with the ramp of the colour confidence map (0 below ``low`` standard
deviations, 100 above ``high``):

- magnitude: ``| |g| - |mu_g| | / sigma_g``;
- orientation: the angle between ``g`` and ``mu_g``, ramped from
  ``angle_low`` to ``angle_high`` degrees, counted only where both gradients
  are clearly above the noise (``min_magnitude`` standard deviations), since
  the orientation of a weak gradient is noise.

The gradient confidence is the larger of the two.  By default the gradient is
taken of the logarithm of the grey level (``log_domain``): a global gain ``k``
adds ``log k`` to the log image and leaves its gradient unchanged, so the
model is insensitive to a global brightness change; new or moved edges
(object boundaries and texture) still change it.

``ColorGradientFusion`` follows the hierarchy of Javed et al.: the colour
confidence map (:mod:`livetrack.motion.running_gaussian`) proposes foreground
regions; a region is kept when enough of its boundary is supported by gradient
change (a real object brings its outline with it, a brightness change does
not), and inside a rejected region only the areas outlined by gradient
change remain foreground.  Both models learn from the fused mask, so a region
rejected as a lighting change is re-learned by the colour model.

References
----------
Javed, Shafique & Shah, "A hierarchical approach to robust background
subtraction using color and gradient information", IEEE Workshop on Motion and
Video Computing (WMVC), 2002.
"""

from __future__ import annotations

import cv2
import numpy as np

from livetrack.errors import ConfigError
from livetrack.motion.base import BACKGROUND, FOREGROUND, BackgroundModel, to_uint8_image
from livetrack.motion.running_gaussian import RunningGaussian, ramp_confidence

_LOG_SCALE = np.float32(100.0)  # 100 * ln(I + 10): slope ~1 grey level per level near I = 90
_LOG_OFFSET = np.float32(10.0)


def sobel_gradient(
    image: np.ndarray, smooth: float = 0.0, log_domain: bool = True
) -> tuple[np.ndarray, np.ndarray]:
    """Sobel gradient ``(g_x, g_y)`` of the grey (optionally log) image, float32.

    Parameters
    ----------
    image : np.ndarray
        ``H x W`` or ``H x W x 3`` uint8.
    smooth : float
        Standard deviation of the Gaussian pre-filter in pixels (0: none).
    log_domain : bool
        Differentiate ``100 ln(I + 10)`` instead of ``I``: invariant to a global gain.

    Returns
    -------
    tuple of np.ndarray
        ``H x W`` float32 ``g_x`` and ``g_y``, in (log) grey levels per pixel.
    """
    grey = cv2.cvtColor(image, cv2.COLOR_BGR2GRAY) if image.ndim == 3 else image
    g = grey.astype(np.float32)
    if log_domain:
        g = _LOG_SCALE * np.log(g + _LOG_OFFSET)
    if smooth > 0:
        g = cv2.GaussianBlur(g, (0, 0), smooth)
    gx = cv2.Sobel(g, cv2.CV_32F, 1, 0, ksize=3, scale=0.125)
    gy = cv2.Sobel(g, cv2.CV_32F, 0, 1, ksize=3, scale=0.125)
    return gx, gy


def gradient_confidence(
    gx: np.ndarray,
    gy: np.ndarray,
    mean_x: np.ndarray,
    mean_y: np.ndarray,
    sigma: np.ndarray,
    low: float = 2.0,
    high: float = 4.0,
    angle_low: float = 30.0,
    angle_high: float = 60.0,
    min_magnitude: float = 3.0,
) -> np.ndarray:
    """Gradient confidence (0-100) from magnitude and orientation differences (Javed et al.).

    Parameters
    ----------
    gx, gy : np.ndarray
        Current gradient.
    mean_x, mean_y : np.ndarray
        Background gradient mean.
    sigma : np.ndarray
        Background gradient standard deviation (positive).
    low, high : float
        Magnitude ramp ends in standard deviations.
    angle_low, angle_high : float
        Orientation ramp ends in degrees.
    min_magnitude : float
        Both gradients must exceed this many standard deviations for the orientation to count.

    Returns
    -------
    np.ndarray
        float32 confidence in ``[0, 100]``, the maximum of the two cues.

    Examples
    --------
    Same direction, magnitude 10 vs 4 with sigma 1 (6 sigma): magnitude cue 100.
    Same magnitude, rotated by 90 degrees: orientation cue 100.

    >>> one = np.ones((1, 1), np.float32)
    >>> float(gradient_confidence(10 * one, 0 * one, 4 * one, 0 * one, one)[0, 0])
    100.0
    >>> float(gradient_confidence(0 * one, 10 * one, 10 * one, 0 * one, one)[0, 0])
    100.0
    >>> float(gradient_confidence(10 * one, 0 * one, 10 * one, 0 * one, one)[0, 0])
    0.0
    """
    mag = np.sqrt(gx * gx + gy * gy)
    mag_b = np.sqrt(mean_x * mean_x + mean_y * mean_y)
    conf = ramp_confidence(np.abs(mag - mag_b) / sigma, low, high)
    strong = (mag > min_magnitude * sigma) & (mag_b > min_magnitude * sigma)
    if strong.any():
        cos = (gx * mean_x + gy * mean_y) / np.maximum(mag * mag_b, np.float32(1e-12))
        angle = np.degrees(np.arccos(np.clip(cos, -1.0, 1.0)))
        conf_dir = ramp_confidence(angle, angle_low, angle_high)
        conf = np.where(strong, np.maximum(conf, conf_dir), conf)
    return conf.astype(np.float32, copy=False)


def _fill_holes(mask: np.ndarray) -> np.ndarray:
    """``mask`` (uint8 0/1) with every background area not connected to the border filled."""
    h, w = mask.shape
    padded = np.zeros((h + 2, w + 2), np.uint8)
    padded[1:-1, 1:-1] = mask
    flood = padded.copy()
    cv2.floodFill(flood, np.zeros((h + 4, w + 4), np.uint8), (0, 0), 1)
    return (padded[1:-1, 1:-1] | (1 - flood[1:-1, 1:-1])).astype(np.uint8)


def _check_mask_size(who: str, name: str, size: int) -> None:
    if size < 0 or (size > 1 and size % 2 == 0):
        raise ConfigError(f"{who}: {name}={size} must be 0, 1 or odd")


class GradientModel(BackgroundModel):
    """Running Gaussian model of the Sobel gradient; foreground where the gradient changed.

    Only edges and texture can change the gradient, so the mask covers object
    outlines and textured parts, not uniform interiors; it ignores global
    brightness changes (with ``log_domain``).  See the module docstring.

    Parameters
    ----------
    alpha : float
        Learning rate of the gradient mean and variance at background pixels.
    low : float
        Magnitude difference (standard deviations) below which confidence is 0.
    high : float
        Magnitude difference at which confidence reaches 100.
    angle_low : float
        Orientation difference (degrees) below which confidence is 0.
    angle_high : float
        Orientation difference at which confidence reaches 100.
    min_magnitude : float
        Orientation counts only where both gradients exceed this many standard deviations.
    threshold : float
        Confidence (0-100) above which a pixel is foreground.
    smooth : float
        Gaussian pre-filter standard deviation in pixels.
    log_domain : bool
        Take the gradient of the log grey level (invariant to a global gain).
    init_sigma : float
        Gradient standard deviation given to every pixel by the first frame.
    min_sigma : float
        Lower bound of the gradient standard deviation.
    max_sigma : float
        Upper bound of the gradient standard deviation.
    foreground_rate : float
        Fraction of ``alpha`` at which foreground pixels update their mean.
    median_size : int
        Odd size of the median filter that cleans the mask (0 or 1: none).
    close_size : int
        Odd size of the morphological closing that fills the mask between edges (0 or 1: none).
    fill_holes : bool
        Fill the areas the (closed) mask encloses: the uniform interior of an outlined object.
    """

    name = "gradient"
    param_ranges = {**BackgroundModel.param_ranges, "smooth": (0.0, 50.0)}

    def __init__(
        self,
        alpha: float = 0.01,
        low: float = 2.0,
        high: float = 4.0,
        angle_low: float = 30.0,
        angle_high: float = 60.0,
        min_magnitude: float = 3.0,
        threshold: float = 30.0,
        smooth: float = 0.0,
        log_domain: bool = True,
        init_sigma: float = 4.0,
        min_sigma: float = 1.0,
        max_sigma: float = 20.0,
        foreground_rate: float = 0.1,
        median_size: int = 3,
        close_size: int = 5,
        fill_holes: bool = True,
    ) -> None:
        super().__init__()
        who = type(self).__name__
        if not 0 < alpha <= 1:
            raise ConfigError(f"{who}: alpha={alpha} must be in (0, 1]; use e.g. 0.01")
        if not 0 <= low < high or not 0 <= angle_low < angle_high <= 180:
            raise ConfigError(f"{who}: need 0 <= low < high and 0 <= angle_low < angle_high <= 180")
        if not 0 <= threshold < 100:
            raise ConfigError(f"{who}: threshold={threshold} must be in [0, 100)")
        if not 0 < min_sigma <= max_sigma or smooth < 0 or min_magnitude < 0:
            raise ConfigError(
                f"{who}: need 0 < min_sigma <= max_sigma, smooth >= 0 and min_magnitude >= 0"
            )
        if not 0 <= foreground_rate <= 1:
            raise ConfigError(f"{who}: foreground_rate={foreground_rate} must be in [0, 1]")
        _check_mask_size(who, "median_size", median_size)
        _check_mask_size(who, "close_size", close_size)
        if not init_sigma > 0:
            raise ConfigError(f"{who}: init_sigma={init_sigma} must be > 0, e.g. 4")
        self.alpha = float(alpha)
        self.low = float(low)
        self.high = float(high)
        self.angle_low = float(angle_low)
        self.angle_high = float(angle_high)
        self.min_magnitude = float(min_magnitude)
        self.threshold = float(threshold)
        self.smooth = float(smooth)
        self.log_domain = bool(log_domain)
        self.init_sigma = float(init_sigma)
        self.min_sigma = float(min_sigma)
        self.max_sigma = float(max_sigma)
        self.foreground_rate = float(foreground_rate)
        self.median_size = int(median_size)
        self.close_size = int(close_size)
        self.fill_holes = bool(fill_holes)
        self._reset()

    def _reset(self) -> None:
        self._mx: np.ndarray | None = None
        self._my: np.ndarray | None = None
        self._var: np.ndarray | None = None  # mean of the x and y variances
        self._image_mean: np.ndarray | None = None
        self._n = 0

    # -- pieces shared with ColorGradientFusion --------------------------------------------------
    def gradients(self, image: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Sobel gradient of ``image`` with this model's settings."""
        return sobel_gradient(image, self.smooth, self.log_domain)

    def _confidence(self, gx: np.ndarray, gy: np.ndarray) -> np.ndarray:
        assert self._mx is not None and self._my is not None and self._var is not None
        return gradient_confidence(
            gx,
            gy,
            self._mx,
            self._my,
            np.sqrt(self._var),
            self.low,
            self.high,
            self.angle_low,
            self.angle_high,
            self.min_magnitude,
        )

    def confidence_map(self, image: np.ndarray) -> np.ndarray:
        """Gradient confidence (0-100, float32 ``H x W``) of ``image``; the model is not updated.

        Raises
        ------
        ModelError
            When no frame has been applied yet.
        """
        if self._mx is None:
            raise self._not_learned()
        return self._confidence(*self.gradients(image))

    def _learn(
        self, image: np.ndarray, gx: np.ndarray, gy: np.ndarray, foreground: np.ndarray
    ) -> None:
        if self._mx is None or self._my is None or self._var is None or self._image_mean is None:
            self._mx, self._my = gx.copy(), gy.copy()
            self._var = np.full(gx.shape, self.init_sigma**2, np.float32)
            self._image_mean = image.astype(np.float32)
            self._n = 1
            return
        self._n += 1
        base = max(self.alpha, 1.0 / self._n)
        rate = np.where(foreground, np.float32(base * self.foreground_rate), np.float32(base))
        dx = gx - self._mx
        dy = gy - self._my
        self._mx += rate * dx
        self._my += rate * dy
        vrate = np.where(foreground, np.float32(0.0), np.float32(base))
        self._var += vrate * (np.float32(0.5) * (dx * dx + dy * dy) - self._var)
        np.clip(self._var, self.min_sigma**2, self.max_sigma**2, out=self._var)
        irate = rate[:, :, None] if image.ndim == 3 else rate
        self._image_mean += irate * (image.astype(np.float32) - self._image_mean)

    def _clean(self, mask: np.ndarray) -> np.ndarray:
        if self.median_size > 1:
            mask = cv2.medianBlur(mask, self.median_size)
        if self.close_size > 1:
            kernel = cv2.getStructuringElement(
                cv2.MORPH_ELLIPSE, (self.close_size, self.close_size)
            )
            mask = cv2.morphologyEx(mask, cv2.MORPH_CLOSE, kernel)
        if self.fill_holes:
            mask = _fill_holes(mask // FOREGROUND) * np.uint8(FOREGROUND)
        return mask

    def _apply(self, image: np.ndarray) -> np.ndarray:
        gx, gy = self.gradients(image)
        if self._mx is None:
            self._learn(image, gx, gy, np.zeros(image.shape[:2], bool))
            return np.zeros(image.shape[:2], np.uint8)
        conf = self._confidence(gx, gy)
        mask = self._clean(np.where(conf > self.threshold, FOREGROUND, BACKGROUND).astype(np.uint8))
        self._learn(image, gx, gy, mask == FOREGROUND)
        return mask

    def background(self) -> np.ndarray:
        """Running mean of the input image (learned with the gradient mask), uint8.

        Raises
        ------
        ModelError
            When no frame has been applied yet.
        """
        if self._image_mean is None:
            raise self._not_learned()
        return to_uint8_image(self._image_mean)


class ColorGradientFusion(BackgroundModel):
    """Colour confidence fused with gradient confidence, region by region (Javed et al., 2002).

    1. Colour foreground ``F_c``: the colour confidence map of a
       :class:`~livetrack.motion.running_gaussian.RunningGaussian` above its threshold.
    2. Gradient support ``F_g``: gradient confidence above ``gradient_threshold``,
       dilated by ``support_radius`` pixels.
    3. Each connected region of ``F_c`` is kept when at least ``min_support`` of
       its boundary pixels lie in ``F_g``.  In a rejected region (typically an
       object merged with a lighting change) only the changed edges, closed
       and with their enclosed holes filled, stay foreground.
    4. Both models learn with the fused mask; the other pixels of rejected
       regions update the colour model at ``relearn_alpha`` so a lighting
       change is absorbed quickly.

    Parameters
    ----------
    alpha : float
        Learning rate of the colour and gradient models at background pixels.
    color_threshold : float
        Colour confidence (0-100) that proposes foreground.
    gradient_threshold : float
        Gradient confidence (0-100) that supports it.
    min_support : float
        Fraction of a region's boundary that must show gradient change.
    support_radius : int
        Dilation radius (pixels) of the gradient support.
    relearn_alpha : float
        Colour learning rate of pixels in rejected regions (lighting changes).
    min_sigma : float
        Lower bound of the colour standard deviation (grey levels).
    median_size : int
        Odd size of the median filter applied to the colour mask (0 or 1: none).
    """

    name = "gaussian_gradient"
    param_ranges = {**BackgroundModel.param_ranges, "support_radius": (0, 15)}

    def __init__(
        self,
        alpha: float = 0.01,
        color_threshold: float = 30.0,
        gradient_threshold: float = 30.0,
        min_support: float = 0.7,
        support_radius: int = 2,
        relearn_alpha: float = 0.1,
        min_sigma: float = 5.0,
        median_size: int = 5,
    ) -> None:
        super().__init__()
        who = type(self).__name__
        if not 0 <= min_support <= 1 or support_radius < 0:
            raise ConfigError(
                f"{who}: min_support={min_support} must be in [0, 1] and support_radius >= 0"
            )
        if not 0 < relearn_alpha <= 1:
            raise ConfigError(f"{who}: relearn_alpha={relearn_alpha} must be in (0, 1]")
        if not 0 <= gradient_threshold < 100:
            raise ConfigError(f"{who}: gradient_threshold={gradient_threshold} must be in [0, 100)")
        self.color = RunningGaussian(
            alpha=alpha, threshold=color_threshold, min_sigma=min_sigma, median_size=median_size
        )
        self.gradient = GradientModel(
            alpha=alpha, threshold=gradient_threshold, median_size=0, close_size=0, fill_holes=False
        )
        self.alpha = float(alpha)
        self.gradient_threshold = float(gradient_threshold)
        self.min_support = float(min_support)
        self.support_radius = int(support_radius)
        self.relearn_alpha = float(relearn_alpha)
        r = self.support_radius
        self._kernel = cv2.getStructuringElement(cv2.MORPH_ELLIPSE, (2 * r + 1, 2 * r + 1))
        self._ring = cv2.getStructuringElement(cv2.MORPH_RECT, (3, 3))
        self._close = cv2.getStructuringElement(cv2.MORPH_ELLIPSE, (5, 5))
        #: fraction of the colour foreground rejected as a lighting change in the last frame
        self.rejected_fraction = 0.0

    def _reset(self) -> None:
        self.color.reset()
        self.gradient.reset()
        self.rejected_fraction = 0.0

    def fuse(
        self, color_mask: np.ndarray, gradient_conf: np.ndarray
    ) -> tuple[np.ndarray, np.ndarray]:
        """Fused foreground and the rejected (lighting-change) pixels, both bool ``H x W``.

        Parameters
        ----------
        color_mask : np.ndarray
            Colour foreground, uint8 0 / 255.
        gradient_conf : np.ndarray
            Gradient confidence map (0-100).
        """
        edges = (gradient_conf > self.gradient_threshold).astype(np.uint8)
        support = cv2.dilate(edges, self._kernel) if self.support_radius > 0 else edges
        support_b = support.astype(bool)
        n, labels = cv2.connectedComponents(color_mask, connectivity=8)
        if n <= 1:
            empty = np.zeros(color_mask.shape, bool)
            return empty, empty
        boundary = (color_mask > 0) & ~cv2.erode(color_mask, self._ring).astype(bool)
        lab_b = labels[boundary]
        total = np.bincount(lab_b, minlength=n)
        hits = np.bincount(lab_b, weights=support_b[boundary], minlength=n)
        accept = hits >= self.min_support * np.maximum(total, 1)
        accept[0] = False
        kept = accept[labels]
        rejected_region = (labels > 0) & ~kept
        # Inside a rejected region: the changed edges, closed and with their holes filled.
        inner = (rejected_region & edges.astype(bool)).astype(np.uint8)
        inner = _fill_holes(cv2.morphologyEx(inner, cv2.MORPH_CLOSE, self._close))
        inner_b = inner.astype(bool) & rejected_region
        fused = kept | inner_b
        return fused, rejected_region & ~inner_b & ~support_b

    def _apply(self, image: np.ndarray) -> np.ndarray:
        gx, gy = self.gradient.gradients(image)
        if self.color.mean is None or self.gradient._mx is None:
            self.color.update(image, np.zeros(image.shape[:2], bool))
            self.gradient._learn(image, gx, gy, np.zeros(image.shape[:2], bool))
            return np.zeros(image.shape[:2], np.uint8)
        conf, d = self.color._confidence_and_difference(image)
        color_mask = self.color.classify(conf)
        fused, rejected = self.fuse(color_mask, self.gradient._confidence(gx, gy))
        n_colour = np.count_nonzero(color_mask)
        self.rejected_fraction = float(np.count_nonzero(rejected)) / n_colour if n_colour else 0.0
        mask = np.where(fused, FOREGROUND, BACKGROUND).astype(np.uint8)
        self.color._learn(d, fused)
        if rejected.any():
            self._relearn(d, rejected)
        self.gradient._learn(image, gx, gy, fused)
        return mask

    def _relearn(self, d: np.ndarray, rejected: np.ndarray) -> None:
        """Pull the colour mean of rejected pixels towards the frame, up to ``relearn_alpha``.

        ``d = I - mu`` from before this frame's regular update (which moved
        background pixels by ``alpha * d`` already).
        """
        mean = self.color.mean
        assert mean is not None
        extra = np.float32(max(self.relearn_alpha - self.alpha, 0.0))
        rate = np.where(rejected, extra, np.float32(0.0))
        if d.ndim == 3:
            rate = rate[:, :, None]
        mean += rate * d

    def background(self) -> np.ndarray:
        """The colour model's running mean, uint8.

        Raises
        ------
        ModelError
            When no frame has been applied yet.
        """
        return self.color.background()
