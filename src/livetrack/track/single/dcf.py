"""Discriminative correlation-filter tracking with DSST scale estimation.

One job: follow one target with a kernelised correlation filter (KCF) on
FHOG + colour features, blended with a colour-histogram response, and its size
with a separate one-dimensional scale filter.

Translation follows Henriques, Caseiro, Martins & Batista, "High-speed tracking
with kernelized correlation filters", IEEE TPAMI 37(3), 2015: a window
``(1 + padding)`` times the target is resampled to a fixed template, described
by cell features, weighted by a cosine window and regressed onto a Gaussian
label over *all* its cyclic shifts, which the circulant structure turns into an
element-wise ridge regression in the Fourier domain (Gaussian kernel, eq. 17 and
31 of the paper).  The model (dual coefficients and template) is a running
linear interpolation with a learning rate.  Confidence is the response peak and
its peak-to-sidelobe ratio (PSR) of Bolme et al., "Visual object tracking using
adaptive correlation filters", CVPR 2010; below an optional threshold the model
is not updated (occlusion), and at a lower PSR, or a peak far below its running
mean, the target is reported lost.

Features are Felzenszwalb et al.'s HOG variant ("Object detection with
discriminatively trained part-based models", TPAMI 32(9), 2010: 18 signed + 9
unsigned orientation bins under four block normalisations and 4 texture-energy
sums, 31 channels per cell), computed vectorised with one ``np.bincount``, plus
the gray cell mean and the cell means of 11 colour-name probabilities (the
colour attributes of Danelljan et al., "Adaptive color attributes for real-time
visual tracking", CVPR 2014, here from a soft prototype table since the learned
one is not shipped) and/or of CIE-Lab.

The correlation response is blended with the object likelihood of running
foreground / background colour histograms averaged over target-sized windows,
as in Staple (Bertinetto et al., CVPR 2016).

Scale follows Danelljan, Häger, Khan & Felsberg, "Accurate scale estimation for
robust visual tracking", BMVC 2014 (DSST): at the new position, patches at
``n_scales`` geometrically spaced sizes are resampled to one small size, their
FHOG vectors form a ``d x S`` sample, and a 1-D multi-channel correlation filter
(closed-form MOSSE-style numerator / denominator, eq. 4-6) is learned over the
scale axis; its peak, refined by a parabola, gives the scale change.
"""

from __future__ import annotations

import functools
import math

import cv2
import numpy as np

from livetrack.errors import ConfigError
from livetrack.track.single.base import SingleTracker, TrackResult

__all__ = ["DCFTracker", "fhog"]

_COLOR_FEATURES = ("lab+cn", "lab", "cn", "gray")
_N_ORIENT = 9  # unsigned orientation bins; signed ones are twice as many
_FHOG_CHANNELS = 3 * _N_ORIENT + 4


@functools.lru_cache(maxsize=16)
def _cell_base(n: int, h: int, w: int, cell: int) -> np.ndarray:
    """Flat index of the first signed-orientation bin of every pixel's cell, ``(n*h*w,)``."""
    ch, cw = h // cell, w // cell
    rows = np.arange(h, dtype=np.int32) // cell
    cols = np.arange(w, dtype=np.int32) // cell
    cell_idx = (rows[:, None] * cw + cols[None, :]).reshape(-1)
    idx = (np.arange(n, dtype=np.int32)[:, None] * (ch * cw) + cell_idx[None, :]).reshape(-1)
    out = idx * (2 * _N_ORIENT)
    out.flags.writeable = False
    return out


def fhog(images: np.ndarray, cell: int = 4) -> np.ndarray:
    """Felzenszwalb HOG features (31 channels) for one or a batch of gray patches.

    Gradients are central differences; each pixel votes its magnitude into the
    two nearest of 18 signed orientation bins of its cell (linear interpolation in
    angle).  Each cell histogram is normalised by the gradient energy of each of
    the four 2 x 2-cell blocks that contain it and truncated at 0.2; the 18 signed
    and 9 unsigned sums over the four normalisations and the 4 sums over
    orientations give 31 values (Felzenszwalb et al., TPAMI 2010, section 6).

    Parameters
    ----------
    images : np.ndarray
        ``(H, W)`` or ``(N, H, W)`` float32 gray patches (any range; scale-free
        after normalisation).  ``H`` and ``W`` must be multiples of ``cell``.
    cell : int
        Cell side in pixels.

    Returns
    -------
    np.ndarray
        ``(H / cell, W / cell, 31)`` or ``(N, H / cell, W / cell, 31)`` float32.

    Examples
    --------
    >>> fhog(np.zeros((16, 24), np.float32)).shape
    (4, 6, 31)
    """
    single = images.ndim == 2
    img = np.asarray(images, dtype=np.float32)
    if single:
        img = img[None]
    n, h, w = img.shape
    if h % cell or w % cell or h < 2 * cell or w < 2 * cell:
        raise ConfigError(f"fhog: patch size {h}x{w} must be a multiple of the cell size {cell} (>= 2 cells)")
    ch, cw = h // cell, w // cell
    gx = np.zeros_like(img)
    gy = np.zeros_like(img)
    np.subtract(img[:, :, 2:], img[:, :, :-2], out=gx[:, :, 1:-1])
    np.subtract(img[:, 2:, :], img[:, :-2, :], out=gy[:, 1:-1, :])
    mag, ang = cv2.cartToPolar(gx.reshape(n * h, w), gy.reshape(n * h, w))
    pos = ang.reshape(-1) * np.float32(_N_ORIENT / math.pi)
    b0 = pos.astype(np.int32)
    frac = pos - b0
    b0 %= 2 * _N_ORIENT
    b1 = b0 + 1
    b1[b1 == 2 * _N_ORIENT] = 0
    m = mag.reshape(-1)
    base = _cell_base(n, h, w, cell)
    w1 = m * frac
    hist = np.bincount(np.concatenate([base + b0, base + b1]), weights=np.concatenate([m - w1, w1]),
                       minlength=n * ch * cw * 2 * _N_ORIENT)
    h18 = hist.reshape(n, ch, cw, 2 * _N_ORIENT).astype(np.float32)
    h9 = h18[..., :_N_ORIENT] + h18[..., _N_ORIENT:]
    energy = np.einsum("nijk,nijk->nij", h9, h9)
    # gradient energy of the 2 x 2-cell blocks (edge cells replicated)
    ep = np.empty((n, ch + 2, cw + 2), np.float32)
    ep[:, 1:-1, 1:-1] = energy
    ep[:, 0, 1:-1] = energy[:, 0]
    ep[:, -1, 1:-1] = energy[:, -1]
    ep[:, :, 0] = ep[:, :, 1]
    ep[:, :, -1] = ep[:, :, -2]
    blocks = ep[:, :-1, :-1] + ep[:, 1:, :-1] + ep[:, :-1, 1:] + ep[:, 1:, 1:]  # (n, ch+1, cw+1)
    out = np.zeros((n, ch, cw, _FHOG_CHANNELS), np.float32)
    o18 = out[..., : 2 * _N_ORIENT]
    o9 = out[..., 2 * _N_ORIENT : 3 * _N_ORIENT]
    for k, (a, b) in enumerate(((0, 0), (0, 1), (1, 0), (1, 1))):
        inv = (1.0 / np.sqrt(blocks[:, a : a + ch, b : b + cw] + np.float32(1e-4)))[..., None]
        t18 = np.minimum(h18 * inv, np.float32(0.2))
        o18 += t18
        out[..., 3 * _N_ORIENT + k] = t18.sum(axis=3)
        o9 += np.minimum(h9 * inv, np.float32(0.2))
    out[..., : 3 * _N_ORIENT] *= np.float32(0.5)
    out[..., 3 * _N_ORIENT :] *= np.float32(0.2357)
    return out[0] if single else out


#: prototype colours (RGB) of the 11 basic colour terms of Berlin & Kay, in the order of
#: van de Weijer et al., "Learning color names for real-world applications", TIP 2009
_COLOR_NAMES_RGB = np.array(
    [[20, 20, 20], [40, 70, 170], [125, 80, 40], [128, 128, 128], [60, 140, 60], [240, 140, 30],
     [240, 150, 190], [130, 50, 150], [200, 30, 30], [245, 245, 245], [235, 225, 60]],
    dtype=np.uint8,
)


@functools.lru_cache(maxsize=4)
def color_name_table(bins: int = 32, sigma: float = 20.0) -> np.ndarray:
    """Soft colour-name assignment of every quantised BGR colour.

    A colour-names-like mapping: each of ``bins**3`` BGR cells (index
    ``(b * bins + g) * bins + r``) gets a probability over the 11 basic colour terms
    (black, blue, brown, grey, green, orange, pink, purple, red, white, yellow), a
    Gaussian soft-max of its CIE-Lab distance to a prototype of each term.  It stands
    in for the learned table of van de Weijer et al. (TIP 2009) used by the
    colour-names trackers (Danelljan et al., CVPR 2014), which is not shipped here.

    Parameters
    ----------
    bins : int
        Quantisation levels per channel (a power of two).
    sigma : float
        Softness in Lab units.

    Returns
    -------
    np.ndarray
        ``(bins**3, 11)`` float32 rows summing to one.
    """
    step = 256 // bins
    levels = (np.arange(bins) * step + step // 2).astype(np.uint8)
    b, g, r = np.meshgrid(levels, levels, levels, indexing="ij")
    bgr = np.stack([b.ravel(), g.ravel(), r.ravel()], axis=1)[:, None, :]
    lab = cv2.cvtColor(np.ascontiguousarray(bgr), cv2.COLOR_BGR2Lab).reshape(-1, 3).astype(np.float32)
    proto = cv2.cvtColor(_COLOR_NAMES_RGB[:, None, ::-1].copy(), cv2.COLOR_BGR2Lab)
    proto = proto.reshape(-1, 3).astype(np.float32)
    d2 = ((lab[:, None, :] - proto[None, :, :]) ** 2).sum(axis=2)
    logits = -0.5 * d2 / (sigma * sigma)
    logits -= logits.max(axis=1, keepdims=True)
    p = np.exp(logits)
    p /= p.sum(axis=1, keepdims=True)
    return p.astype(np.float32)


def _hann(n: int) -> np.ndarray:
    """Hann window of length ``n`` (MATLAB ``hann``: zero at both ends excluded)."""
    return (0.5 - 0.5 * np.cos(2 * math.pi * np.arange(1, n + 1) / (n + 1))).astype(np.float32)


def _gaussian_correlation(xf: np.ndarray, yf: np.ndarray, xx: float, yy: float, sigma: float,
                          shape: tuple[int, int]) -> np.ndarray:
    """Gaussian kernel correlation of all cyclic shifts (Henriques et al., eq. 31).

    ``xf``, ``yf`` are ``(C, h, w//2+1)`` rfft2 spectra; ``xx``, ``yy`` the squared
    norms of the spatial signals.  Returns the rfft2 of the kernel map.
    """
    h, w = shape
    n = h * w * xf.shape[0]
    cross = np.fft.irfft2(np.einsum("chw,chw->hw", xf, np.conj(yf)), s=shape)
    d = np.maximum((xx + yy - 2.0 * cross) / n, 0.0)
    return np.fft.rfft2(np.exp(-d / (sigma * sigma)))


def _parabola(rm: float, r0: float, rp: float) -> float:
    """Sub-sample offset of a peak from its value and its two neighbours."""
    den = rm - 2.0 * r0 + rp
    if den >= 0:
        return 0.0
    return float(np.clip(0.5 * (rm - rp) / den, -0.5, 0.5))


def _affine(center: np.ndarray, window: np.ndarray, out_size: tuple[int, int]) -> np.ndarray:
    """2 x 3 map taking the ``window`` (w, h) around ``center`` (x, y) onto ``out_size`` (w, h)."""
    sx = out_size[0] / window[0]
    sy = out_size[1] / window[1]
    # pixel i covers [i, i + 1): out + 0.5 = s * (in + 0.5 - (center - window / 2))
    return np.array(
        [[sx, 0.0, (out_size[0] / 2.0 - 0.5) - sx * (center[0] - 0.5)],
         [0.0, sy, (out_size[1] / 2.0 - 0.5) - sy * (center[1] - 0.5)]],
    )


def _sample(image: np.ndarray, center: np.ndarray, window: np.ndarray,
            out_size: tuple[int, int]) -> np.ndarray:
    """Resample the ``window`` around ``center`` to ``out_size`` (bilinear, replicated border).

    A downscale by more than 2 first averages a cropped region by an integer factor
    (``cv2.INTER_AREA``) so that the bilinear resampling does not alias.
    """
    mat = _affine(center, window, out_size)
    f = int(min(window[0] / out_size[0], window[1] / out_size[1]) / 1.5)
    if f >= 2:
        h, w = image.shape[:2]
        x0 = int(max(0, math.floor(center[0] - window[0] / 2) - f))
        y0 = int(max(0, math.floor(center[1] - window[1] / 2) - f))
        x1 = int(min(w, math.ceil(center[0] + window[0] / 2) + f))
        y1 = int(min(h, math.ceil(center[1] + window[1] / 2) + f))
        if x1 - x0 >= 2 * f and y1 - y0 >= 2 * f:
            rw, rh = (x1 - x0) // f, (y1 - y0) // f
            roi = cv2.resize(image[y0 : y0 + rh * f, x0 : x0 + rw * f], (rw, rh),
                             interpolation=cv2.INTER_AREA)
            # reduced index r <-> image index x0 + (r + 0.5) * f - 0.5
            up = np.array([[f, 0.0, x0 + 0.5 * f - 0.5], [0.0, f, y0 + 0.5 * f - 0.5], [0, 0, 1]])
            return cv2.warpAffine(roi, mat @ up, out_size, flags=cv2.INTER_LINEAR,
                                  borderMode=cv2.BORDER_REPLICATE)
    return cv2.warpAffine(image, mat, out_size, flags=cv2.INTER_LINEAR,
                          borderMode=cv2.BORDER_REPLICATE)


class DCFTracker(SingleTracker):
    """Kernelised correlation filter (KCF) on FHOG + colour, with a colour-histogram cue and DSST scale.

    The translation response of the correlation filter is blended with a
    colour-histogram response, as in Staple (Bertinetto et al., "Staple:
    Complementary learners for real-time tracking", CVPR 2016): per-pixel object
    likelihood ``P(O | bin) = h_O / (h_O + h_B)`` from running foreground and
    background histograms, averaged over target-sized windows with an integral
    image.  The histograms tolerate deformation and motion blur that the
    template-like filter does not.

    The defaults were chosen on OTB Crossing, Football1, Human3 (first 199 frames)
    and VOT2015 ball1 (``benchmarks/dcf_sweep.py``).  They learn slowly (translation
    0.004, histograms 0.005, against KCF's 0.02 and Staple's 0.04): on Human3 the
    person walks behind a sign while the camera pans, and faster-learning models
    adopt the sign.  That survival is fragile: some single changes (``padding`` 1.0
    or 1.5, ``color_merge`` 0.5, ``output_sigma_factor`` 0.08) lose Human3 there.

    Parameters
    ----------
    padding : float
        Extra search area around the target: the window is ``1 + padding`` times the
        target in each dimension (KCF: 1.5).  Larger finds faster targets but sees
        more background.
    template_size : int
        Side in pixels of a square of the same area as the resampled window; a larger
        window is resampled down to this fixed size whatever the target size, so the
        cost per frame is bounded.
    min_template_size : int
        A window smaller than ``template_size`` is not upsampled beyond its own size
        unless it is smaller than this (small targets cost less).
    cell_size : int
        FHOG cell side in template pixels (the filter has ``template_size /
        cell_size`` cells per side for a square window).
    color : str
        Channels added to the 31 FHOG channels: ``"lab"`` the cell means of CIE-Lab,
        ``"cn"`` gray plus the 11 colour-name probabilities of
        :func:`color_name_table`, ``"lab+cn"`` both, ``"gray"`` the gray cell mean
        only (what a gray input always gets).
    kernel_sigma : float
        Bandwidth of the Gaussian kernel (KCF: 0.5 for HOG).
    lambda_ : float
        Ridge-regression regulariser of the translation filter.
    output_sigma_factor : float
        Spatial bandwidth of the Gaussian label, relative to the target size.
    learning_rate : float
        Interpolation factor of the translation model.
    color_merge : float
        Weight of the colour-histogram response in the blended response (Staple:
        0.3); 0 disables the histograms (a plain KCF + DSST).
    hist_bins : int
        Histogram bins per colour channel (32 -> 32^3 bins for BGR).
    hist_learning_rate : float
        Interpolation factor of the colour histograms.
    n_scales : int
        Number of scales of the DSST scale filter (0 or 1 disables scale estimation).
    scale_step : float
        Ratio between neighbouring scales.
    scale_learning_rate : float
        Interpolation factor of the scale filter.
    scale_sigma_factor : float
        Bandwidth of the scale filter's Gaussian label, in scales, over ``sqrt(n_scales)``.
    scale_lambda : float
        Regulariser of the scale filter.
    scale_model_area : int
        Maximum area in pixels of the patches of the scale filter.
    update_psr : float
        Below this PSR of the filter response the models are not updated (a likely
        occlusion).
    lost_psr : float
        Below this PSR the target is reported lost (``ok=False``, the last box is
        returned) and the position and models are kept.
    lost_peak_ratio : float
        The target is also reported lost when the filter's peak falls below this
        fraction of its running mean (the high-confidence test of Wang et al.,
        "Large margin object tracking with circulant feature maps", CVPR 2017); it
        catches a vanished target whose flat response still has a moderate PSR.
    """

    name = "dcf"
    param_ranges = {**SingleTracker.param_ranges, "kernel_sigma": (1e-3, 100.0), "output_sigma_factor": (1e-3, 10.0),
                    "scale_sigma_factor": (1e-3, 10.0), "n_scales": (1, 65),
                    "scale_model_area": (16, 10**6), "template_size": (8, 1024),
                    "min_template_size": (8, 1024), "cell_size": (1, 16),
                    "hist_bins": (2, 256)}

    def __init__(
        self,
        *,
        padding: float = 1.25,
        template_size: int = 96,
        min_template_size: int = 64,
        cell_size: int = 4,
        color: str = "cn",
        kernel_sigma: float = 0.5,
        lambda_: float = 1e-4,
        output_sigma_factor: float = 0.06,
        learning_rate: float = 0.004,
        color_merge: float = 0.4,
        hist_bins: int = 32,
        hist_learning_rate: float = 0.005,
        n_scales: int = 17,
        scale_step: float = 1.02,
        scale_learning_rate: float = 0.025,
        scale_sigma_factor: float = 0.25,
        scale_lambda: float = 1e-2,
        scale_model_area: int = 512,
        update_psr: float = 0.0,
        lost_psr: float = 3.0,
        lost_peak_ratio: float = 0.25,
    ) -> None:
        super().__init__()
        if padding < 0:
            raise ConfigError(f"dcf: padding must be >= 0, got {padding}")
        if color not in _COLOR_FEATURES:
            raise ConfigError(f"dcf: color must be one of {', '.join(_COLOR_FEATURES)}; got {color!r}")
        if cell_size < 1 or min(template_size, min_template_size) < 4 * cell_size:
            raise ConfigError(
                f"dcf: template_size ({template_size}) and min_template_size ({min_template_size}) "
                f"must be at least 4 cells of cell_size ({cell_size})"
            )
        if min_template_size > template_size:
            raise ConfigError(
                f"dcf: min_template_size ({min_template_size}) must not exceed template_size ({template_size})"
            )
        for nm, v in (("learning_rate", learning_rate), ("scale_learning_rate", scale_learning_rate),
                      ("hist_learning_rate", hist_learning_rate)):
            if not 0 < v <= 1:
                raise ConfigError(f"dcf: {nm} must be in (0, 1], got {v}")
        if not 0 <= color_merge <= 1:
            raise ConfigError(f"dcf: color_merge must be in [0, 1], got {color_merge}")
        if hist_bins not in (2, 4, 8, 16, 32, 64, 128, 256):
            raise ConfigError(f"dcf: hist_bins must be a power of two in 2..256, got {hist_bins}")
        if scale_step <= 1:
            raise ConfigError(f"dcf: scale_step must be > 1, got {scale_step}")
        if n_scales < 0:
            raise ConfigError(f"dcf: n_scales must be >= 0, got {n_scales}")
        if not 0 <= lost_peak_ratio < 1:
            raise ConfigError(f"dcf: lost_peak_ratio must be in [0, 1), got {lost_peak_ratio}")
        self.padding = float(padding)
        self.template_size = int(template_size)
        self.min_template_size = int(min_template_size)
        self.cell_size = int(cell_size)
        self.color = color
        self.kernel_sigma = float(kernel_sigma)
        self.lambda_ = float(lambda_)
        self.output_sigma_factor = float(output_sigma_factor)
        self.learning_rate = float(learning_rate)
        self.color_merge = float(color_merge)
        self.hist_bins = int(hist_bins)
        self.hist_learning_rate = float(hist_learning_rate)
        self.n_scales = int(n_scales)
        self.scale_step = float(scale_step)
        self.scale_learning_rate = float(scale_learning_rate)
        self.scale_sigma_factor = float(scale_sigma_factor)
        self.scale_lambda = float(scale_lambda)
        self.scale_model_area = int(scale_model_area)
        self.update_psr = float(update_psr)
        self.lost_psr = float(lost_psr)
        self.lost_peak_ratio = float(lost_peak_ratio)
        #: last filter response, cells, centred (index ``(gh // 2, gw // 2)`` = no shift)
        self.response: np.ndarray | None = None
        #: last blended response (filter and colour), same layout
        self.blended: np.ndarray | None = None
        #: PSR of the last filter response
        self.psr: float = 0.0

    # ------------------------------------------------------------------ features
    def _features(self, patch: np.ndarray) -> np.ndarray:
        """Cell features ``(C, ch, cw)`` of a template patch, cosine-windowed."""
        gray = cv2.cvtColor(patch, cv2.COLOR_BGR2GRAY) if patch.ndim == 3 else patch
        f = fhog(gray.astype(np.float32), self.cell_size)
        ch, cw = self._grid
        parts = [f]
        if self._use_color and "lab" in self.color:
            src = cv2.cvtColor(patch, cv2.COLOR_BGR2Lab)
        else:
            src = gray
        cells = cv2.resize(src, (cw, ch), interpolation=cv2.INTER_AREA).astype(np.float32)
        parts.append((cells.reshape(ch, cw, -1) - np.float32(128.0)) * np.float32(1 / 255.0))
        if self._use_color and "cn" in self.color:
            cn = self._cn_table[self._bin_image(patch, 32)]
            parts.append(cv2.resize(cn, (cw, ch), interpolation=cv2.INTER_AREA))
        feat = np.concatenate(parts, axis=2).transpose(2, 0, 1)
        return feat * self._cos_window

    def _bin_image(self, patch: np.ndarray, bins: int | None = None) -> np.ndarray:
        """Histogram bin index of every pixel of a template patch."""
        nb = bins or self.hist_bins
        shift = 8 - int(math.log2(nb))
        q = (patch >> shift).astype(np.int32)
        if q.ndim == 2:
            return q
        return (q[..., 0] * nb + q[..., 1]) * nb + q[..., 2]

    def _train_hist(self, patch: np.ndarray, rate: float) -> None:
        bins = self._bin_image(patch)
        nb = self.hist_bins ** (3 if patch.ndim == 3 else 1)
        fg = np.bincount(bins[self._fg_mask], minlength=nb).astype(np.float64)
        bg = np.bincount(bins[self._bg_mask], minlength=nb).astype(np.float64)
        fg /= max(fg.sum(), 1.0)
        bg /= max(bg.sum(), 1.0)
        if rate >= 1.0:
            self._hist_fg, self._hist_bg = fg, bg
        else:
            self._hist_fg = (1 - rate) * self._hist_fg + rate * fg
            self._hist_bg = (1 - rate) * self._hist_bg + rate * bg

    def _color_response(self, patch: np.ndarray) -> np.ndarray:
        """Mean object likelihood of target-sized windows at every cell shift (centred)."""
        bins = self._bin_image(patch)
        pf = self._hist_fg[bins]
        pb = self._hist_bg[bins]
        like = (pf / (pf + pb + 1e-12)).astype(np.float32)
        integral = cv2.integral(like, sdepth=cv2.CV_64F)
        y0, y1, x0, x1 = self._win_idx
        s = (integral[y1[:, None], x1[None, :]] - integral[y0[:, None], x1[None, :]]
             - integral[y1[:, None], x0[None, :]] + integral[y0[:, None], x0[None, :]])
        return s * self._win_inv_area

    def _scale_sample(self, image: np.ndarray) -> np.ndarray:
        """DSST sample ``(d, S)``: flattened FHOG of each scaled patch, Hann-weighted over scales."""
        mw, mh = self._scale_model_sz
        largest = self._base_target * (self._scale * self._scale_factors[0]) + 4.0
        h, w = image.shape[:2]
        x0 = int(np.clip(math.floor(self._pos[0] - largest[0] / 2), 0, w - 1))
        y0 = int(np.clip(math.floor(self._pos[1] - largest[1] / 2), 0, h - 1))
        x1 = int(np.clip(math.ceil(self._pos[0] + largest[0] / 2) + 1, x0 + 1, w))
        y1 = int(np.clip(math.ceil(self._pos[1] + largest[1] / 2) + 1, y0 + 1, h))
        roi = image[y0:y1, x0:x1]
        gray = roi if roi.ndim == 2 else cv2.cvtColor(roi, cv2.COLOR_BGR2GRAY)
        center = self._pos - np.array([x0, y0])
        patches = np.empty((self.n_scales, mh, mw), np.float32)
        for i, f in enumerate(self._scale_factors):
            win = np.maximum(self._base_target * (self._scale * f), 2.0)
            patches[i] = _sample(gray, center, win, (mw, mh))
        feats = fhog(patches, self.cell_size).reshape(self.n_scales, -1)
        return (feats * self._scale_window[:, None]).T

    # ------------------------------------------------------------------ learning
    def _train(self, feat: np.ndarray, rate: float) -> None:
        xf = np.fft.rfft2(feat)
        xx = float(np.vdot(feat, feat))
        kf = _gaussian_correlation(xf, xf, xx, xx, self.kernel_sigma, self._grid)
        alphaf = self._yf / (kf + self.lambda_)
        if rate >= 1.0:
            self._model_xf, self._model_alphaf, self._model_xx = xf, alphaf, xx
        else:
            self._model_xf = (1 - rate) * self._model_xf + rate * xf
            self._model_alphaf = (1 - rate) * self._model_alphaf + rate * alphaf
            self._model_xx = (1 - rate) * self._model_xx + rate * xx

    def _train_scale(self, xs: np.ndarray, rate: float, xsf: np.ndarray | None = None) -> None:
        if xsf is None:
            xsf = np.fft.fft(xs, axis=1)
        num = self._ysf[None, :] * np.conj(xsf)
        den = np.einsum("ds,ds->s", xsf, np.conj(xsf)).real
        if rate >= 1.0:
            self._sf_num, self._sf_den = num, den
        else:
            self._sf_num = (1 - rate) * self._sf_num + rate * num
            self._sf_den = (1 - rate) * self._sf_den + rate * den

    def _init(self, image: np.ndarray, box: np.ndarray) -> None:
        b = box.astype(np.float64)
        self._use_color = self.color != "gray" and image.ndim == 3
        if self._use_color and "cn" in self.color:
            self._cn_table = color_name_table(32)
        self._pos = np.array([(b[0] + b[2]) / 2, (b[1] + b[3]) / 2])
        self._base_target = np.array([b[2] - b[0], b[3] - b[1]])
        self._scale = 1.0
        window = self._base_target * (1 + self.padding)
        c = self.cell_size
        side = math.sqrt(window[0] * window[1])
        k = min(max(side, self.min_template_size), self.template_size) / side
        grid_w = max(4, int(round(window[0] * k / c)))
        grid_h = max(4, int(round(window[1] * k / c)))
        grid_w += grid_w % 2
        grid_h += grid_h % 2
        self._grid = (grid_h, grid_w)
        tw, th = grid_w * c, grid_h * c
        self._tmpl_sz = (tw, th)
        self._base_window = window
        self._cos_window = np.outer(_hann(grid_h), _hann(grid_w)).astype(np.float32)
        # target size in template pixels
        ttw = self._base_target[0] * tw / window[0]
        tth = self._base_target[1] * th / window[1]
        # Gaussian label centred on the cyclic origin
        sigma = math.sqrt(ttw * tth) / c * self.output_sigma_factor
        ys = np.fft.ifftshift(np.arange(grid_h) - grid_h // 2)
        xs = np.fft.ifftshift(np.arange(grid_w) - grid_w // 2)
        y = np.exp(-0.5 * (ys[:, None] ** 2 + xs[None, :] ** 2) / (sigma * sigma))
        self._yf = np.fft.rfft2(y)
        patch = _sample(image, self._pos, window, self._tmpl_sz)
        self._train(self._features(patch), 1.0)
        # colour histograms: foreground = target, background = window outside the target
        self._color_on = self.color_merge > 0
        if self._color_on:
            yy, xx = np.mgrid[0:th, 0:tw]
            dx = np.abs(xx + 0.5 - tw / 2)
            dy = np.abs(yy + 0.5 - th / 2)
            self._fg_mask = (dx < ttw / 2) & (dy < tth / 2)
            self._bg_mask = ~self._fg_mask
            # target-sized windows centred at template position (tw/2, th/2) + c * shift
            hw = max(1, int(round(ttw / 2)))
            hh = max(1, int(round(tth / 2)))
            cy = th // 2 + c * (np.arange(grid_h) - grid_h // 2)
            cx = tw // 2 + c * (np.arange(grid_w) - grid_w // 2)
            self._win_idx = (np.clip(cy - hh, 0, th), np.clip(cy + hh, 0, th),
                             np.clip(cx - hw, 0, tw), np.clip(cx + hw, 0, tw))
            self._win_inv_area = 1.0 / (4.0 * hw * hh)
            self._train_hist(patch, 1.0)
        # scale filter
        self._scale_on = self.n_scales > 1
        if self._scale_on:
            s = self.n_scales
            ss = np.arange(s) - (s - 1) / 2
            self._scale_factors = self.scale_step ** (-ss)  # largest first
            scale_sigma = self.scale_sigma_factor * math.sqrt(s)
            # the label peaks at the middle sample, so response index i <-> scale factor i
            self._ysf = np.fft.fft(np.exp(-0.5 * ss**2 / scale_sigma**2))
            self._scale_window = _hann(s)
            area = self._base_target[0] * self._base_target[1]
            f = min(1.0, math.sqrt(self.scale_model_area / area))
            mw = max(2 * c, int(round(self._base_target[0] * f / c)) * c)
            mh = max(2 * c, int(round(self._base_target[1] * f / c)) * c)
            self._scale_model_sz = (mw, mh)
            self._min_scale = min(1.0, 4.0 / float(min(self._base_target)))
            self._max_scale = max(1.0, min(image.shape[1] / self._base_target[0],
                                           image.shape[0] / self._base_target[1]))
            self._train_scale(self._scale_sample(image), 1.0)
        self._last_box = self._box()
        self._peak_mean = 0.0

    # ------------------------------------------------------------------ tracking
    def _box(self) -> np.ndarray:
        sz = self._base_target * self._scale
        return np.array([self._pos[0] - sz[0] / 2, self._pos[1] - sz[1] / 2,
                         self._pos[0] + sz[0] / 2, self._pos[1] + sz[1] / 2], np.float32)

    def _update(self, image: np.ndarray) -> TrackResult:
        window = self._base_window * self._scale
        patch = _sample(image, self._pos, window, self._tmpl_sz)
        z = self._features(patch)
        zf = np.fft.rfft2(z)
        zz = float(np.vdot(z, z))
        kzf = _gaussian_correlation(zf, self._model_xf, zz, self._model_xx, self.kernel_sigma,
                                    self._grid)
        resp = np.fft.fftshift(np.fft.irfft2(self._model_alphaf * kzf, s=self._grid))
        self.response = resp
        gh, gw = self._grid
        iy, ix = np.unravel_index(int(np.argmax(resp)), resp.shape)
        psr = self._psr(resp, iy, ix)
        self.psr = psr
        peak = float(resp[iy, ix])
        score = float(np.clip(peak, 0.0, 1.0))
        if psr < self.lost_psr or peak < self.lost_peak_ratio * self._peak_mean:
            return TrackResult(box=self._last_box.copy(), score=score, ok=False)
        self._peak_mean = peak if self._peak_mean <= 0 else 0.9 * self._peak_mean + 0.1 * peak
        if self._color_on:
            resp = (1 - self.color_merge) * resp + self.color_merge * self._color_response(patch)
            iy, ix = np.unravel_index(int(np.argmax(resp)), resp.shape)
        self.blended = resp
        peak = resp[iy, ix]
        dy = _parabola(resp[iy - 1, ix], peak, resp[iy + 1, ix]) if 0 < iy < gh - 1 else 0.0
        dx = _parabola(resp[iy, ix - 1], peak, resp[iy, ix + 1]) if 0 < ix < gw - 1 else 0.0
        # cells -> image pixels
        c = self.cell_size
        self._pos = self._pos + np.array([(ix + dx - gw // 2) * c * window[0] / self._tmpl_sz[0],
                                          (iy + dy - gh // 2) * c * window[1] / self._tmpl_sz[1]])
        self._pos[0] = float(np.clip(self._pos[0], 0, image.shape[1] - 1))
        self._pos[1] = float(np.clip(self._pos[1], 0, image.shape[0] - 1))
        update = psr >= self.update_psr
        if self._scale_on:
            xs = self._scale_sample(image)
            xsf = np.fft.fft(xs, axis=1)
            sresp = np.fft.ifft(np.einsum("ds,ds->s", self._sf_num, xsf)
                                / (self._sf_den + self.scale_lambda)).real
            i = int(np.argmax(sresp))
            s = self.n_scales
            off = _parabola(sresp[i - 1], sresp[i], sresp[i + 1]) if 0 < i < s - 1 else 0.0
            steps = i + off - (s - 1) / 2
            factor = self.scale_step ** (-steps)
            self._scale = float(np.clip(self._scale * factor, self._min_scale, self._max_scale))
            if update:
                # a sample at the new scale differs from the test sample by the scale change;
                # under half a step apart they are nearly the same, and the test one is reused
                if abs(steps) >= 0.5:
                    xs = self._scale_sample(image)
                    xsf = None
                self._train_scale(xs, self.scale_learning_rate, xsf)
        if update:
            window = self._base_window * self._scale
            patch = _sample(image, self._pos, window, self._tmpl_sz)
            self._train(self._features(patch), self.learning_rate)
            if self._color_on:
                self._train_hist(patch, self.hist_learning_rate)
        self._last_box = self._box()
        return TrackResult(box=self._last_box.copy(), score=score, ok=True)

    @staticmethod
    def _psr(resp: np.ndarray, iy: int, ix: int) -> float:
        """Peak-to-sidelobe ratio (Bolme et al. 2010); the sidelobe excludes 5 x 5 cells at the peak."""
        mask = np.ones(resp.shape, bool)
        mask[max(0, iy - 2) : iy + 3, max(0, ix - 2) : ix + 3] = False
        side = resp[mask]
        return float((resp[iy, ix] - side.mean()) / (side.std() + 1e-9))
