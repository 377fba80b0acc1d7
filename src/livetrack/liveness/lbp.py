"""Local binary patterns: circular LBP codes, uniform (u2) histograms, colour-texture features.

Circular LBP (Ojala, Pietikäinen & Mäenpää, "Multiresolution gray-scale and
rotation invariant texture classification with local binary patterns",
IEEE TPAMI 24(7), 2002).  For a centre pixel ``g_c`` and ``P`` neighbours
``g_p`` sampled on a circle of radius ``R``,

    LBP_{P,R} = sum_{p=0}^{P-1} s(g_p - g_c) 2^p,    s(x) = 1 if x >= 0 else 0.

Neighbour ``p`` sits at angle ``2 pi p / P`` counter-clockwise from the right
(east): row offset ``-R sin(2 pi p / P)``, column offset ``R cos(2 pi p / P)``
(the paper's and scikit-image's convention).  Points that fall between pixels
are bilinearly interpolated.  The difference ``g_p - g_c`` is computed as
``sum_k w_k (I_k - g_c)`` over the (up to four) bilinear taps, so a flat
region gives exactly 0 and therefore bit 1 (no rounding flips).

Border handling: codes are returned for the *valid interior* only, i.e. the
pixels whose whole circle lies inside the image; an ``H x W`` image gives an
``(H - 2b) x (W - 2b)`` code map with ``b = ceil(R)``.

Uniform patterns (``u2``): a code is uniform when its circular bit string has
at most two 0/1 transitions.  There are ``P (P - 1) + 2`` of them; each gets
its own bin and every non-uniform code shares one more bin, so a u2 histogram
has ``P (P - 1) + 3`` bins (59 for ``P = 8``).  This is the non-rotation-
invariant u2 mapping of the paper (``LBP^{u2}_{P,R}``), as used for faces.

Colour texture for face anti-spoofing (Boulkenafet, Komulainen & Hadid, "Face
anti-spoofing based on color texture analysis", ICIP 2015): the face crop is
converted to YCbCr and HSV and a u2 histogram is computed on every channel
(and here every radius), all concatenated.  A recaptured face (print or
screen replay) loses fine chroma texture and gains moiré / colour banding
that shows in the chroma channels' micro-texture.

Everything is vectorised numpy (whole-image slices per sampling point, one
``bincount`` per histogram stack); no Python loop runs over pixels.
"""

from __future__ import annotations

import functools
import math
from collections.abc import Sequence

import cv2
import numpy as np

from livetrack.errors import ConfigError, ModelError

#: Colour spaces :func:`lbp_features` understands -> (OpenCV conversion from BGR, channels).
COLOR_SPACES: dict[str, tuple[int | None, int]] = {
    "gray": (cv2.COLOR_BGR2GRAY, 1),
    "bgr": (None, 3),
    "ycrcb": (cv2.COLOR_BGR2YCrCb, 3),
    "hsv": (cv2.COLOR_BGR2HSV, 3),
    "lab": (cv2.COLOR_BGR2Lab, 3),
    "luv": (cv2.COLOR_BGR2Luv, 3),
}
MAX_POINTS = 16


def _check_params(radius: int, points: int) -> None:
    if not isinstance(radius, (int, np.integer)) or radius < 1:
        raise ConfigError(f"lbp: radius must be an integer >= 1, got {radius!r}")
    if not isinstance(points, (int, np.integer)) or not 2 <= points <= MAX_POINTS:
        raise ConfigError(f"lbp: points must be an integer in [2, {MAX_POINTS}], got {points!r}")


def _check_grid(grid: Sequence[int]) -> tuple[int, int]:
    try:
        gy, gx = (int(g) for g in grid)
    except (TypeError, ValueError):
        raise ConfigError(f"lbp: grid must be two integers (rows, cols), got {grid!r}") from None
    if gy < 1 or gx < 1:
        raise ConfigError(f"lbp: grid cells must be >= 1, got {grid!r}")
    return gy, gx


def _code_dtype(points: int) -> type:
    return np.uint8 if points <= 8 else np.uint16


@functools.lru_cache(maxsize=64)
def _taps(radius: int, points: int) -> tuple[tuple[tuple[int, int, float], ...], ...]:
    """Per sampling point, the bilinear taps ``(dy, dx, weight)`` with non-zero weight."""
    out = []
    for p in range(points):
        angle = 2.0 * math.pi * p / points
        # Round so that points on the pixel grid (cos/sin of multiples of pi/2) are exact.
        y = round(-radius * math.sin(angle), 9)
        x = round(radius * math.cos(angle), 9)
        y0, x0 = math.floor(y), math.floor(x)
        fy, fx = y - y0, x - x0
        taps = []
        for dy, wy in ((y0, 1.0 - fy), (y0 + 1, fy)):
            for dx, wx in ((x0, 1.0 - fx), (x0 + 1, fx)):
                w = wy * wx
                if w > 1e-12:
                    taps.append((dy, dx, w))
        out.append(tuple(taps))
    return tuple(out)


def _codes_stack(stack: np.ndarray, radius: int, points: int) -> np.ndarray:
    """LBP codes of a ``(C, H, W)`` float stack on its valid interior -> ``(C, H-2R, W-2R)``.

    The stack is processed as one flat, contiguous vector: a neighbour at
    ``(dy, dx)`` is the flat offset ``dy * W + dx``, so every sampling point
    costs a few whole-vector operations.  Positions whose circle crosses a
    row or channel edge get garbage codes and are cut off at the end.
    """
    b = radius  # integer radius: every tap lies within +-radius
    c, h, w = stack.shape
    if h <= 2 * b or w <= 2 * b:
        raise ModelError(f"lbp: image {h}x{w} is too small for radius {radius}; "
                         f"it needs at least {2 * b + 1} pixels per side")
    flat = np.ascontiguousarray(stack).reshape(-1)
    origin = b * w + b
    length = flat.size - 2 * origin
    centre = flat[origin:origin + length]
    dtype = _code_dtype(points)
    codes = np.zeros(flat.size, dtype=dtype)
    out = codes[origin:origin + length]
    for p, taps in enumerate(_taps(radius, points)):
        if len(taps) == 1:  # on the pixel grid: compare directly (exact)
            start = origin + taps[0][0] * w + taps[0][1]
            bit = flat[start:start + length] >= centre
        else:
            diff = None
            for dy, dx, wt in taps:
                start = origin + dy * w + dx
                term = flat[start:start + length] - centre
                term *= wt
                diff = term if diff is None else np.add(diff, term, out=diff)
            bit = diff >= 0
        out += bit.view(np.uint8).astype(dtype, copy=False) * dtype(1 << p)
    return codes.reshape(c, h, w)[:, b:h - b, b:w - b]


def _as_float_gray(gray: np.ndarray) -> np.ndarray:
    if not isinstance(gray, np.ndarray):
        raise ModelError(f"lbp: expected a numpy image, got {type(gray).__name__}")
    if gray.ndim != 2:
        raise ModelError(f"lbp: expected an H x W single-channel image, got shape {gray.shape}; "
                         "convert with cv2.cvtColor(image, cv2.COLOR_BGR2GRAY)")
    if not (np.issubdtype(gray.dtype, np.integer) or np.issubdtype(gray.dtype, np.floating)):
        raise ModelError(f"lbp: expected a uint8 or float image, got dtype {gray.dtype}")
    return gray.astype(np.float32 if gray.dtype.itemsize <= 2 else np.float64)[None]


def lbp_codes(gray: np.ndarray, radius: int = 1, points: int = 8) -> np.ndarray:
    """Circular LBP codes with bilinear interpolation (Ojala et al., TPAMI 2002).

    Parameters
    ----------
    gray : np.ndarray
        ``H x W`` image, ``uint8`` or float.
    radius : int
        Circle radius ``R`` in pixels (>= 1).
    points : int
        Number of sampling points ``P`` (2..16).

    Returns
    -------
    np.ndarray
        ``(H - 2R) x (W - 2R)`` codes on the valid interior (pixel ``[i, j]``
        of the output is input pixel ``[i + R, j + R]``); ``uint8`` for
        ``P <= 8``, else ``uint16``.  Bit ``p`` is ``g_p >= g_c`` for the
        neighbour at angle ``2 pi p / P`` counter-clockwise from the right.

    Raises
    ------
    ConfigError
        On a bad radius or number of points.
    ModelError
        When the image is not 2-D, not numeric, or smaller than ``2R + 1``.

    Examples
    --------
    >>> import numpy as np
    >>> int(lbp_codes(np.full((3, 3), 7, np.uint8))[0, 0])  # flat: every bit set
    255
    """
    _check_params(radius, points)
    return _codes_stack(_as_float_gray(gray), int(radius), int(points))[0]


@functools.lru_cache(maxsize=16)
def _uniform_mapping(points: int) -> np.ndarray:
    codes = np.arange(1 << points, dtype=np.int64)
    rotated = (codes >> 1) | ((codes & 1) << (points - 1))
    changed = codes ^ rotated
    transitions = np.zeros_like(codes)
    for bit in range(points):  # loop over the P bits, not over pixels
        transitions += (changed >> bit) & 1
    uniform = transitions <= 2
    table = np.full(codes.shape, points * (points - 1) + 2, dtype=np.intp)
    table[uniform] = np.arange(int(uniform.sum()))
    table.setflags(write=False)
    return table


def uniform_mapping(points: int) -> np.ndarray:
    """Lookup table code -> u2 bin (Ojala et al., TPAMI 2002, ``LBP^{u2}``).

    Parameters
    ----------
    points : int
        Number of sampling points ``P`` (2..16).

    Returns
    -------
    np.ndarray
        Read-only ``(2^P,)`` integer (``np.intp``) table.  The ``P (P - 1) + 2`` uniform codes
        (at most two circular 0/1 transitions) map to bins ``0 ..
        P (P - 1) + 1`` in increasing code order; every other code maps to the
        last bin ``P (P - 1) + 2``.  ``P (P - 1) + 3`` bins in all (59 for 8).
    """
    _check_params(1, points)
    return _uniform_mapping(int(points))


def n_bins(points: int) -> int:
    """Bins of a u2 histogram: ``P (P - 1) + 3`` (59 for ``P = 8``)."""
    return points * (points - 1) + 3


@functools.lru_cache(maxsize=64)
def _cell_layout(c: int, h: int, w: int, gy: int, gx: int,
                 nb: int) -> tuple[np.ndarray, np.ndarray]:
    """Per code position, the first histogram slot of its (channel, cell); and cell sizes."""
    row_cell = (np.arange(h) * gy) // h
    col_cell = (np.arange(w) * gx) // w
    cell = row_cell[:, None] * gx + col_cell[None, :]
    base = ((np.arange(c)[:, None, None] * (gy * gx) + cell[None]) * nb).astype(np.intp)
    counts = (np.bincount(row_cell, minlength=gy)[:, None]
              * np.bincount(col_cell, minlength=gx)[None, :]).ravel().astype(np.float64)
    base.setflags(write=False)
    counts.setflags(write=False)
    return base, counts


def _histograms(codes: np.ndarray, points: int, grid: tuple[int, int]) -> np.ndarray:
    """Normalised u2 histograms of a ``(C, h, w)`` code stack -> ``(C * gy * gx * bins,)``."""
    c, h, w = codes.shape
    gy, gx = grid
    if gy > h or gx > w:
        raise ModelError(f"lbp: grid {gy}x{gx} has more cells than the {h}x{w} code map; "
                         "use a smaller grid or a larger image")
    nb = n_bins(points)
    base, counts = _cell_layout(c, h, w, gy, gx, nb)
    index = base + _uniform_mapping(points)[codes]
    hist = np.bincount(index.ravel(), minlength=c * gy * gx * nb).astype(np.float64)
    hist = hist.reshape(c, gy * gx, nb) / counts[None, :, None]
    return hist.ravel()


def lbp_histogram(gray: np.ndarray, radius: int = 1, points: int = 8,
                  grid: Sequence[int] = (1, 1)) -> np.ndarray:
    """Normalised u2 LBP histogram, optionally one per grid cell, concatenated.

    Parameters
    ----------
    gray : np.ndarray
        ``H x W`` image, ``uint8`` or float.
    radius, points : int
        LBP radius ``R`` and sampling points ``P``, as in :func:`lbp_codes`.
    grid : (int, int)
        Cells (rows, cols) the valid-interior code map is split into (nearly
        equal parts); each cell's histogram sums to 1.

    Returns
    -------
    np.ndarray
        ``(rows * cols * (P (P - 1) + 3),)`` float64, cells in row-major order.
    """
    _check_params(radius, points)
    cells = _check_grid(grid)
    codes = _codes_stack(_as_float_gray(gray), int(radius), int(points))
    return _histograms(codes, int(points), cells)


def feature_length(color_spaces: Sequence[str] = ("ycrcb", "hsv"),
                   radii: Sequence[int] = (1, 2, 3), points: int = 8,
                   grid: Sequence[int] = (1, 1)) -> int:
    """Length of :func:`lbp_features`: channels x radii x cells x ``(P (P - 1) + 3)``.

    The default (YCrCb + HSV = 6 channels, radii 1, 2, 3, P = 8, one cell)
    gives ``6 * 3 * 1 * 59 = 1062``.
    """
    channels = sum(_color_space(name)[1] for name in color_spaces)
    gy, gx = _check_grid(grid)
    return channels * len(radii) * gy * gx * n_bins(points)


def _color_space(name: str) -> tuple[int | None, int]:
    try:
        return COLOR_SPACES[name]
    except (KeyError, TypeError):
        raise ConfigError(f"lbp: unknown colour space {name!r}; "
                          f"choose from {', '.join(COLOR_SPACES)}") from None


def lbp_features(bgr_crop: np.ndarray, *, size: int = 64,
                 color_spaces: Sequence[str] = ("ycrcb", "hsv"),
                 radii: Sequence[int] = (1, 2, 3), points: int = 8,
                 grid: Sequence[int] = (1, 1)) -> np.ndarray:
    """Colour-texture LBP descriptor of a face crop (Boulkenafet et al., ICIP 2015).

    The crop is resized to ``size x size`` (area interpolation when shrinking,
    bilinear when enlarging), converted to each colour space, and a u2
    histogram (:func:`lbp_histogram`) is computed for every channel and every
    radius; the histograms are concatenated in the order colour space ->
    channel -> radius -> grid cell -> bin.

    Parameters
    ----------
    bgr_crop : np.ndarray
        ``H x W x 3`` BGR ``uint8`` crop (an ``H x W`` gray crop is accepted
        and expanded to BGR).
    size : int
        Side of the square the crop is resized to (must exceed ``2 max(radii)``).
    color_spaces : sequence of str
        Any of ``gray``, ``bgr``, ``ycrcb``, ``hsv``, ``lab``, ``luv``.
    radii : sequence of int
        LBP radii; one histogram per radius and channel.
    points : int
        Sampling points ``P`` per radius.
    grid : (int, int)
        Cells per histogram, see :func:`lbp_histogram`.

    Returns
    -------
    np.ndarray
        ``(feature_length(color_spaces, radii, points, grid),)`` float64;
        1062 values with the defaults (6 channels x 3 radii x 59 bins).
        About 1.2 ms per ~150 x 210 crop on one core with the defaults
        (resize included).

    Raises
    ------
    ConfigError
        On an unknown colour space or bad LBP parameters.
    ModelError
        When the crop is not a BGR ``uint8`` image.
    """
    if not isinstance(bgr_crop, np.ndarray):
        raise ModelError(f"lbp_features: expected a numpy image, got {type(bgr_crop).__name__}")
    if bgr_crop.dtype != np.uint8:
        raise ModelError(f"lbp_features: expected a uint8 BGR crop, got dtype {bgr_crop.dtype}; "
                         "convert with np.clip(...).astype(np.uint8)")
    if bgr_crop.ndim == 2:
        bgr_crop = cv2.cvtColor(bgr_crop, cv2.COLOR_GRAY2BGR)
    if bgr_crop.ndim != 3 or bgr_crop.shape[2] != 3 or min(bgr_crop.shape[:2]) < 1:
        raise ModelError(f"lbp_features: expected an H x W x 3 BGR crop, got shape "
                         f"{bgr_crop.shape}")
    if not color_spaces or not radii:
        raise ConfigError("lbp_features: color_spaces and radii must not be empty")
    for r in radii:
        _check_params(r, points)
    cells = _check_grid(grid)
    size = int(size)
    if size <= 2 * max(radii) + max(cells) - 1:
        raise ConfigError(f"lbp_features: size {size} is too small for radii {tuple(radii)} "
                          f"and grid {tuple(grid)}; use a larger size")
    h, w = bgr_crop.shape[:2]
    interp = cv2.INTER_AREA if h >= size and w >= size else cv2.INTER_LINEAR
    img = cv2.resize(bgr_crop, (size, size), interpolation=interp)
    planes = []
    for name in color_spaces:
        code, channels = _color_space(name)
        conv = img if code is None else cv2.cvtColor(img, code)
        planes.append(conv.reshape(size, size, channels))
    stack = np.ascontiguousarray(np.concatenate(planes, axis=2).transpose(2, 0, 1),
                                 dtype=np.float32)
    hists = [_histograms(_codes_stack(stack, int(r), int(points)), int(points), cells)
             .reshape(stack.shape[0], -1) for r in radii]
    # (radius, channel, cells*bins) -> channel-major order: channel -> radius -> cell -> bin
    return np.stack(hists, axis=1).ravel()
