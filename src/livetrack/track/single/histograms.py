"""Kernel-weighted colour histograms for the colour-based single-object trackers.

One job: turn image regions into the normalised, kernel-weighted colour
histograms of kernel mean shift and compare them.  The target model
``q_u = C sum_i k(||x_i||^2) delta[b(x_i) - u]`` with the Epanechnikov profile
``k(r) = 1 - r`` (``r <= 1``), the Bhattacharyya coefficient
``rho(p, q) = sum_u sqrt(p_u q_u)``, and the background weights
``v_u = min(o* / o_u, 1)`` of the background-weighted histogram follow

- D. Comaniciu, V. Ramesh, P. Meer, "Real-time tracking of non-rigid objects using
  mean shift", CVPR 2000, and "Kernel-based object tracking", IEEE TPAMI 25(5), 2003;
- J. Ning, L. Zhang, D. Zhang, C. Wu, "Robust mean-shift tracking with corrected
  background-weighted histogram", IET Computer Vision 6(1), 2012.

Bins are computed by integer arithmetic on the uint8 channels and histograms by
``np.bincount``; nothing loops over pixels.

Examples
--------
>>> import numpy as np
>>> img = np.zeros((20, 20, 3), np.uint8); img[5:15, 5:15] = (0, 0, 255)
>>> region = kernel_region(img.shape, 10.0, 10.0, 5.0, 5.0)
>>> q = weighted_histogram(quantize(img, 8)[region.rows, region.cols], region.kernel, 8 ** 3)
>>> round(float(q.sum()), 6), int(np.argmax(q)) == 7
(1.0, True)
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from livetrack.errors import ConfigError

__all__ = [
    "KernelRegion",
    "background_weights",
    "bhattacharyya",
    "kernel_region",
    "n_bins",
    "quantize",
    "ring_histogram",
    "weighted_histogram",
]


def n_bins(bins: int, image: np.ndarray) -> int:
    """Number of joint bins for ``bins`` levels per channel of ``image`` (gray or BGR)."""
    return bins if image.ndim == 2 else bins**3


def quantize(image: np.ndarray, bins: int) -> np.ndarray:
    """Joint colour-bin index of every pixel.

    Parameters
    ----------
    image : np.ndarray
        ``uint8`` gray (H x W) or BGR (H x W x 3) image or region.
    bins : int
        Levels per channel (2 .. 256); a BGR pixel gets ``b * bins^2 + g * bins + r``.

    Returns
    -------
    np.ndarray
        ``int32`` H x W array of bin indices in ``[0, n_bins(bins, image))``.
    """
    if not 2 <= bins <= 256:
        raise ConfigError(f"histogram bins per channel must be in 2..256, got {bins}")
    q = (image.astype(np.int32) * bins) >> 8
    if q.ndim == 2:
        return q
    return (q[..., 0] * bins + q[..., 1]) * bins + q[..., 2]


@dataclass(frozen=True, slots=True)
class KernelRegion:
    """The pixels under an elliptical kernel and their Epanechnikov weights.

    Attributes
    ----------
    rows, cols : slice
        The pixel block (clipped to the image) that bounds the ellipse.
    kernel : np.ndarray
        float64 block of ``k(r^2) = max(0, 1 - r^2)`` where ``r`` is the pixel centre's
        normalised distance from the kernel centre.
    dx, dy : np.ndarray
        Pixel-centre offsets from the kernel centre (columns, rows) in pixels, broadcastable
        to the block: ``dx`` is ``(1, w)`` and ``dy`` is ``(h, 1)``.
    """

    rows: slice
    cols: slice
    kernel: np.ndarray
    dx: np.ndarray
    dy: np.ndarray


def kernel_region(
    shape: tuple[int, ...], cx: float, cy: float, hx: float, hy: float
) -> KernelRegion:
    """Epanechnikov kernel of half-sizes ``hx`` x ``hy`` centred at ``(cx, cy)``.

    Pixel ``(row y, column x)`` is sampled at its centre ``(x + 0.5, y + 0.5)``; the
    block is clipped to the image, so a kernel at the border simply sees fewer pixels.
    An empty block (kernel entirely outside) has an all-zero kernel of shape ``(0, 0)``.
    """
    h, w = shape[:2]
    x0 = int(np.clip(np.floor(cx - hx), 0, w))
    x1 = int(np.clip(np.ceil(cx + hx), 0, w))
    y0 = int(np.clip(np.floor(cy - hy), 0, h))
    y1 = int(np.clip(np.ceil(cy + hy), 0, h))
    dx = (np.arange(x0, x1, dtype=np.float64) + 0.5 - cx)[None, :]
    dy = (np.arange(y0, y1, dtype=np.float64) + 0.5 - cy)[:, None]
    r2 = (dx / max(hx, 1e-6)) ** 2 + (dy / max(hy, 1e-6)) ** 2
    kernel = np.maximum(0.0, 1.0 - r2)
    return KernelRegion(slice(y0, y1), slice(x0, x1), kernel, dx, dy)


def weighted_histogram(bins: np.ndarray, weights: np.ndarray | None, size: int) -> np.ndarray:
    """Normalised histogram ``C sum_i weights_i delta[bins_i - u]`` of length ``size``.

    A region with zero total weight gives the all-zero histogram.
    """
    h = np.bincount(bins.ravel(), None if weights is None else weights.ravel(), minlength=size)
    h = h[:size].astype(np.float64)
    total = h.sum()
    return h / total if total > 0 else h


def ring_histogram(
    bins: np.ndarray,
    shape: tuple[int, ...],
    box: tuple[float, float, float, float],
    factor: float,
    size: int,
) -> np.ndarray:
    """Normalised histogram of the ring around ``box`` (its ``factor``-times-larger box minus it).

    ``bins`` is the full-image bin map; ``box`` is ``xyxy``.  This is the background
    neighbourhood of the background-weighted histogram (Comaniciu et al. 2003 use a
    region three times the target's area, ``factor = sqrt(3)``).
    """
    x1, y1, x2, y2 = box
    cx, cy, bw, bh = (x1 + x2) / 2, (y1 + y2) / 2, x2 - x1, y2 - y1
    h, w = shape[:2]
    ox0, ox1 = int(max(0, round(cx - factor * bw / 2))), int(min(w, round(cx + factor * bw / 2)))
    oy0, oy1 = int(max(0, round(cy - factor * bh / 2))), int(min(h, round(cy + factor * bh / 2)))
    block = bins[oy0:oy1, ox0:ox1]
    ring = np.ones(block.shape, bool)
    ix0, ix1 = int(max(ox0, round(x1))) - ox0, int(min(ox1, round(x2))) - ox0
    iy0, iy1 = int(max(oy0, round(y1))) - oy0, int(min(oy1, round(y2))) - oy0
    ring[max(iy0, 0) : max(iy1, 0), max(ix0, 0) : max(ix1, 0)] = False
    return weighted_histogram(block[ring], None, size)


def background_weights(background: np.ndarray) -> np.ndarray:
    """Background weights ``v_u = min(o* / o_u, 1)`` with ``o*`` the smallest non-zero ``o_u``.

    Bins absent from the background get weight 1, so colours that are frequent around
    the target are down-weighted in proportion to their frequency (Comaniciu et al.
    2003, section 6.2; Ning et al. 2012).
    """
    nz = background[background > 0]
    if nz.size == 0:
        return np.ones_like(background)
    o_star = nz.min()
    with np.errstate(divide="ignore"):
        v = np.where(background > 0, o_star / np.where(background > 0, background, 1.0), 1.0)
    return np.minimum(v, 1.0)


def bhattacharyya(p: np.ndarray, q: np.ndarray) -> float:
    """Bhattacharyya coefficient ``sum_u sqrt(p_u q_u)`` of two normalised histograms."""
    return float(np.sqrt(p * q).sum())
