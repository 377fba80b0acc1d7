"""Kestrel: livetrack's own sample-based background model with pixel-level feedback.

One job: an online background subtractor, vectorised over whole frames, that is
both accurate and fast on one CPU core.  It combines three published ideas,
re-derived here for numpy/OpenCV whole-frame arithmetic (no code is taken from
their implementations):

- a *sample-based* model with random conservative update and spatial
  propagation (ViBe: Barnich & Van Droogenbroeck, "ViBe: A universal background
  subtraction algorithm for video sequences", IEEE TIP 20(6), 2011);
- optional *local binary similarity pattern* texture codes beside colour
  (LBSP: Bilodeau, Jodoin & Saunier, "Change detection in feature space using
  local binary similarity patterns", CRV 2013);
- *pixel-level feedback* of the decision radius and the update rate from the
  distance of the frame to the model and from how much the segmentation blinks
  (SuBSENSE: St-Charles, Bilodeau & Bergevin, "SuBSENSE: A Universal Change
  Detection Method With Local Adaptive Sensitivity", IEEE TIP 24(1), 2015; and
  PAWCS, St-Charles, Bilodeau & Bergevin, WACV 2015).

Algorithm
---------
Each frame is first reduced by ``scale`` (``cv2.INTER_AREA``, which also
averages sensor noise); everything below runs at that processing resolution
``h x w`` and only the final mask is brought back to the input size.

*Model.*  Each pixel ``x`` keeps ``N = samples`` past colour values
``s_1(x) .. s_N(x)`` (uint8, stored plane by plane, so that one OpenCV call
compares a channel of the frame with all ``N`` samples) and, with
``texture=True``, the 8-bit LBSP code of each sample (:func:`lbsp_codes`).  The
first frame fills the samples with random 8-neighbours of each pixel (ViBe's
one-frame initialisation) and is returned as all background.

*Classification.*  Sample ``i`` matches when the L1 colour distance
``dist_i(x) = sum_c |I_c(x) - s_ic(x)|`` is at most
``C * color_radius * R(x)`` (``C`` = 1 or 3 channels) and, with
``texture=True``, the Hamming distance of the LBSP codes is at most
``min(8, texture_radius * R(x))``.  The pixel is background when at least
``min_matches`` of its ``N`` samples match, otherwise foreground: the raw mask
``F_raw``.

*Post-processing.*  A ``post_median`` x ``post_median`` majority vote (the
median filter of a binary mask, computed as a box-filter score ``m(x)``
thresholded at one half) removes speckle and fills pinholes; an elliptic
closing (``post_close``) and the filling of background regions enclosed by
foreground (``fill_holes``) are optional.  When ``scale < 1`` the *score*
``m`` is enlarged bilinearly and thresholded at the input size, which places
blob boundaries between processing pixels instead of in ``1 / scale`` steps.
The result is the output mask ``F`` (0 / 255).

*Conservative random update.*  Only pixels that ``F`` calls background learn.
Each writes its current value (and code) into its sample slot ``k`` with
probability ``1 / T(x)``; a second, independent draw with the same
probability writes it into slot ``k'`` of its neighbour ``x + o`` (spatial
propagation: a ghost is eaten from its border, small camera motion is
absorbed).  ``k``, ``k'`` and the 8-neighbour offset ``o`` are drawn once per
frame; because every frame draws them anew and independently, each pixel still
replaces a uniformly random sample -- ViBe's memoryless sample lifetime --
while one masked copy per channel performs the whole update.  The per-pixel
draws are read from a precomputed table of random bytes at a random offset
each frame.

Pixel-level feedback (``feedback=True``)
-----------------------------------------
Three per-pixel maps at the processing resolution drive the radius factor
``R(x)`` and the update period ``T(x)``:

``D(x)``, background dynamics
    Exponential moving average (rate 0.02 per frame, about 50 frames) of the
    minimum distance ``d_min(x) = min_i dist_i(x)``, updated only where ``F`` is
    background, so that passing objects do not inflate it.  A static pixel
    has ``D`` at the noise level; a waving leaf or a shaking edge a large one.

``v(x)``, blinking
    ``v <- v + 1`` where the raw mask changed since the previous frame
    (``F_raw xor F_raw,prev``) at a pixel that ``F`` calls background -- flicker
    the post-processing had to remove -- and ``v <- v - 0.1`` elsewhere,
    clipped to ``[0, 50]``.  An object blinks a pixel only when it arrives and
    leaves, and mostly inside ``F``, so ``v`` stays near 0 on a road; dynamic
    background blinks every few frames and ``v`` climbs.

``R(x) >= 1``, radius factor (scales the colour and the texture radius)
    ``R <- R + 0.03 v`` while ``R < (1 + 2 D / (255 C))^2``, else
    ``R <- R - 0.02 / (1 + v)``; clipped to ``[1, max_radius_scale]``.  The
    bound grows with the measured dynamics ``D``, the speed of growth with the
    blinking ``v``: ``R`` rises only where the background is both variable and
    unstable, and relaxes to 1 (full sensitivity) once it calms down.

``T(x)``, update period
    ``T(x) = max(update_period / (1 + v(x)), min_update_period)``: a blinking
    background is re-sampled faster, so that its samples cover all its
    states; a stable one keeps ``update_period``.  Foreground pixels are never
    updated from their own value, so objects are absorbed only from their
    border, by propagation, at the ViBe rate.

The rules follow SuBSENSE in spirit (a distance average and a blink counter
drive the radius and the update rate) with simpler closed forms that cost
about a dozen whole-frame OpenCV calls; the exact forms and constants are this
module's own, chosen on CDnet 2014 highway and on the synthetic waving-tree
and camera-jitter scenes of :mod:`livetrack.synth`.

Parameters and their effect
---------------------------
``samples``, ``min_matches`` and ``color_radius`` set the sensitivity: more
samples or a wider radius make a match likelier (fewer false positives on
dynamic background, more misses on camouflaged objects); a larger
``min_matches`` works the other way.  ``scale`` trades detail for speed: 0.5
does a quarter of the per-sample work and, on 320 x 240 CDnet video, loses no
accuracy (the reduction averages noise), but blobs narrower than about
``post_median / scale`` pixels are lost.  ``update_period`` is the adaptation
time constant (frames); ``post_median`` removes blobs smaller than about half
its area at the processing resolution.  ``texture`` adds LBSP codes: on CDnet
highway it raises recall slightly (F +0.001) for a third of the speed, but the
codes of waving foliage change from frame to frame, and on the synthetic
waving-tree scene precision falls from 0.98 to 0.79 (``"kestrel_best"``), so
both presets leave it off.

Presets
-------
:class:`Kestrel` defaults are the real-time preset (registry ``"kestrel"``,
livetrack's default model): half resolution, 12 samples.  :class:`KestrelBest`
(registry ``"kestrel_best"``) works at full resolution with 20 samples, a
larger majority filter, closing and hole filling: it is kinder to small
objects and strongly dynamic backgrounds at about a quarter of the speed.  On
CDnet 2014 baseline/highway (320 x 240, one core) ``"kestrel"`` gives
F = 0.960 at about 3.5 times OpenCV MOG2's frame rate (~2,200 fps) and
``"kestrel_best"`` F = 0.962 at about 0.8 times MOG2's (~500 fps);
``benchmarks/kestrel_sweep.py`` prints the table.  About 93 % of the remaining
false positives there are pixels the ground truth labels *shadow*: the nearly
black contact shadows under the cars, as dark as the cars' own dark parts, so
no colour or texture rule separates them.
"""

from __future__ import annotations

import cv2
import numpy as np

from livetrack.errors import ConfigError
from livetrack.motion.base import BackgroundModel

__all__ = ["Kestrel", "KestrelBest", "lbsp_codes"]

#: number of set bits of every byte value (Hamming distance of LBSP codes through cv2.LUT)
_POPCOUNT = np.array([bin(i).count("1") for i in range(256)], np.uint8)

#: the 8-neighbourhood used for spatial propagation, (dy, dx)
_NEIGHBOURS = ((-1, -1), (-1, 0), (-1, 1), (0, -1), (0, 1), (1, -1), (1, 0), (1, 1))

# Feedback constants (see the module docstring).
_D_RATE = 0.02  # moving-average rate of d_min
_V_UP = 1.0  # blink increment
_V_DOWN = 0.1  # blink decay per frame
_V_MAX = 50.0
_R_UP = 0.03  # radius growth per unit of v
_R_DOWN = 0.02  # radius decay (divided by 1 + v)
_R_GAIN = 2.0  # bound (1 + _R_GAIN * D / (255 C))^2

_TABLE = 1024  # precomputed per-frame random scalars (slots, offsets, directions)


def lbsp_codes(gray: np.ndarray, threshold: float = 0.3, offset: int = 2) -> np.ndarray:
    """8-bit local binary similarity pattern of every pixel of ``gray``.

    Bit ``j`` is set when neighbour ``j`` on the square ring at ``offset``
    pixels (four axis and four diagonal points) differs from the centre by at
    most ``max(2, threshold * centre)`` grey levels: the similarity (not sign)
    binary pattern of Bilodeau et al. (CRV 2013) with the relative threshold
    of St-Charles et al. (TIP 2015).  A flat patch gives 255; an edge clears
    the bits that cross it.  Borders replicate the edge pixels.

    Parameters
    ----------
    gray : np.ndarray
        H x W uint8 image.
    threshold : float
        Relative similarity threshold (fraction of the centre intensity).
    offset : int
        Ring distance in pixels (>= 1).

    Returns
    -------
    np.ndarray
        H x W uint8 codes.

    Examples
    --------
    >>> flat = np.full((5, 5), 100, np.uint8)
    >>> int(lbsp_codes(flat)[2, 2])
    255
    """
    h, w = gray.shape
    o = int(offset)
    pad = cv2.copyMakeBorder(gray, o, o, o, o, cv2.BORDER_REPLICATE)
    tol = cv2.max(cv2.multiply(gray, float(threshold), dtype=cv2.CV_8U), 2)
    code = np.zeros((h, w), np.uint8)
    bit = np.empty((h, w), np.uint8)
    ring = ((-o, -o), (-o, 0), (-o, o), (0, o), (o, o), (o, 0), (o, -o), (0, -o))
    for j, (dy, dx) in enumerate(ring):
        nb = pad[o + dy : o + dy + h, o + dx : o + dx + w]
        cv2.compare(cv2.absdiff(nb, gray), tol, cv2.CMP_LE, dst=bit)
        cv2.bitwise_or(code, cv2.bitwise_and(bit, 1 << j), dst=code)
    return code


def _fill_holes(mask: np.ndarray) -> np.ndarray:
    """``mask`` with every background region that does not touch the border set to 255."""
    h, w = mask.shape
    flood = cv2.copyMakeBorder(mask, 1, 1, 1, 1, cv2.BORDER_CONSTANT, value=0)
    cv2.floodFill(flood, np.zeros((h + 4, w + 4), np.uint8), (0, 0), 255)
    return cv2.bitwise_or(mask, cv2.bitwise_not(flood[1:-1, 1:-1]))


def _slices(d: int, n: int) -> tuple[slice, slice]:
    """Source and destination slices of a shift by ``d`` along an axis of length ``n``."""
    return (slice(0, n - d), slice(d, n)) if d >= 0 else (slice(-d, n), slice(0, n + d))


class Kestrel(BackgroundModel):
    """Sample-based background model with LBSP texture and pixel-level feedback.

    The real-time preset (livetrack's default model): half resolution, 12
    samples, feedback on.  The algorithm and the feedback rules are described
    in the module docstring; in short, a pixel is background when
    ``min_matches`` of its ``samples`` stored values lie within an adaptive
    L1 radius ``C * R(x) * color_radius``, and background pixels refresh a
    random sample (and a neighbour's) with probability ``1 / T(x)``.
    References: Barnich & Van Droogenbroeck, TIP 2011 (ViBe); St-Charles,
    Bilodeau & Bergevin, TIP 2015 (SuBSENSE); Bilodeau et al., CRV 2013 (LBSP).

    Parameters
    ----------
    samples : int
        Number N of background samples per pixel (2 to 64). More samples model
        multimodal backgrounds better but match objects more easily.
    min_matches : int
        Matching samples needed to call a pixel background (1 to ``samples``).
        Higher values raise sensitivity (recall) and false positives.
    color_radius : int
        Base colour radius in grey levels per channel; the L1 distance over the
        C channels must be at most ``C * color_radius * R(x)``.
    texture : bool
        Also require the 8-bit LBSP texture codes to match (Hamming distance at
        most ``texture_radius * R(x)``). Finds slightly more of camouflaged
        objects, costs about a third of the speed and many false positives on
        waving foliage.
    texture_radius : int
        Base Hamming radius of the 8-bit LBSP codes (0 to 8).
    lbsp_threshold : float
        Relative intensity similarity of an LBSP bit, in (0, 1].
    scale : float
        Processing resolution relative to the input, in (0, 1]; the mask is
        returned at the input size. 0.5 does about a quarter of the work.
    update_period : int
        Base update period T0 (a background pixel refreshes a sample with
        probability 1 / T0): the adaptation time constant, in frames.
    min_update_period : int
        Lower bound of the feedback update period T(x) (1 to ``update_period``).
    feedback : bool
        Adapt the radius factor R(x) and the update period T(x) per pixel from
        the background dynamics and the blinking of the mask (SuBSENSE-style).
        Off: R = 1 and T = ``update_period`` everywhere.
    max_radius_scale : float
        Upper bound of the radius factor R(x) (>= 1).
    propagate : bool
        Spatial propagation: a background pixel also refreshes a neighbour's
        sample (ViBe), which absorbs ghosts and tolerates camera jitter.
    post_median : int
        Size of the binary majority (median) filter at the processing
        resolution; odd, 0 or 1 switches it off.
    post_close : int
        Size of an elliptic morphological closing after the majority filter;
        0 or 1 switches it off.
    fill_holes : bool
        Fill background holes enclosed by foreground.
    seed : int
        Seed of the random update; equal seeds give identical masks.

    Raises
    ------
    ConfigError
        On an out-of-range parameter.

    Examples
    --------
    >>> model = Kestrel()
    >>> frame = np.full((48, 64, 3), 90, np.uint8)
    >>> for _ in range(5):
    ...     mask = model.apply(frame)
    >>> frame[10:30, 20:40] = 230
    >>> mask = model.apply(frame)
    >>> mask.shape, int(mask[20, 30]), int(mask[40, 5])
    ((48, 64), 255, 0)
    """

    name = "kestrel"

    def __init__(
        self,
        samples: int = 12,
        min_matches: int = 2,
        color_radius: int = 8,
        texture: bool = False,
        texture_radius: int = 3,
        lbsp_threshold: float = 0.3,
        scale: float = 0.5,
        update_period: int = 8,
        min_update_period: int = 2,
        feedback: bool = True,
        max_radius_scale: float = 4.0,
        propagate: bool = True,
        post_median: int = 5,
        post_close: int = 0,
        fill_holes: bool = False,
        seed: int = 0,
    ) -> None:
        super().__init__()
        who = self.name
        _check_int(who, "samples", samples, 2, 64)
        _check_int(who, "min_matches", min_matches, 1, samples)
        _check_int(who, "color_radius", color_radius, 1, 85)
        _check_int(who, "texture_radius", texture_radius, 0, 8)
        _check_int(who, "update_period", update_period, 1, 256)
        _check_int(who, "min_update_period", min_update_period, 1, update_period)
        _check_int(who, "post_median", post_median, 0, 31)
        _check_int(who, "post_close", post_close, 0, 31)
        for flag, value in (
            ("texture", texture),
            ("feedback", feedback),
            ("propagate", propagate),
            ("fill_holes", fill_holes),
        ):
            if not isinstance(value, bool | np.bool_):
                raise ConfigError(f"{who}: {flag}={value!r} must be True or False")
        if post_median > 1 and post_median % 2 == 0:
            raise ConfigError(f"{who}: post_median={post_median} must be odd (or 0 to disable)")
        if not (isinstance(scale, int | float) and 0.0 < scale <= 1.0):
            raise ConfigError(f"{who}: scale={scale!r} must be in (0, 1]; use 1 for full resolution")
        if not (isinstance(lbsp_threshold, int | float) and 0.0 < lbsp_threshold <= 1.0):
            raise ConfigError(f"{who}: lbsp_threshold={lbsp_threshold!r} must be in (0, 1]")
        if not (isinstance(max_radius_scale, int | float) and max_radius_scale >= 1.0):
            raise ConfigError(f"{who}: max_radius_scale={max_radius_scale!r} must be >= 1")
        if isinstance(seed, bool) or not isinstance(seed, int | np.integer) or seed < 0:
            raise ConfigError(f"{who}: seed={seed!r} must be an integer >= 0")
        self.samples = int(samples)
        self.min_matches = int(min_matches)
        self.color_radius = int(color_radius)
        self.texture = bool(texture)
        self.texture_radius = int(texture_radius)
        self.lbsp_threshold = float(lbsp_threshold)
        self.scale = float(scale)
        self.update_period = int(update_period)
        self.min_update_period = int(min_update_period)
        self.feedback = bool(feedback)
        self.max_radius_scale = float(max_radius_scale)
        self.propagate = bool(propagate)
        self.post_median = int(post_median)
        self.post_close = int(post_close)
        self.fill_holes = bool(fill_holes)
        self.seed = int(seed)
        self._reset()

    # ------------------------------------------------------------------ state
    def _reset(self) -> None:
        self._rng = np.random.default_rng(self.seed)
        self._samples: np.ndarray | None = None
        self._frame = 0

    def _init_state(self, planes: list[np.ndarray], gray: np.ndarray | None) -> None:
        n, c = self.samples, len(planes)
        h, w = planes[0].shape
        self._h, self._w, self._c = h, w, c
        rng = self._rng
        samples = np.empty((c, n, h, w), np.uint8)
        pads = [cv2.copyMakeBorder(p, 1, 1, 1, 1, cv2.BORDER_REPLICATE) for p in planes]
        for i, (dy, dx) in enumerate(rng.integers(-1, 2, (n, 2))):
            for ch in range(c):
                samples[ch, i] = pads[ch][1 + dy : 1 + dy + h, 1 + dx : 1 + dx + w]
        self._samples = samples
        if self.texture:
            self._lbsp_offset = max(1, round(2 * self.scale))
            code = lbsp_codes(gray, self.lbsp_threshold, self._lbsp_offset)
            self._codes = np.repeat(code[None], n, axis=0)
        self._tile = np.empty((n * h, w), np.uint8)
        self._dist = np.empty((n * h, w), np.uint8)
        self._diff = np.empty((n * h, w), np.uint8)
        self._bits = rng.integers(0, 256, 4 * h * w, dtype=np.uint8)
        self._draws = self._new_draws()
        self._prev_raw = np.zeros((h, w), np.uint8)
        self._D = np.zeros((h, w), np.float32)
        self._v = np.zeros((h, w), np.float32)
        self._R = np.ones((h, w), np.float32)

    def _new_draws(self) -> np.ndarray:
        """The next ``_TABLE`` frames' random scalars: slots k, k', direction, two offsets."""
        rng, n, span = self._rng, self.samples, 3 * self._h * self._w
        cols = (n, n, len(_NEIGHBOURS), span, span)
        return np.stack([rng.integers(0, hi, _TABLE) for hi in cols], axis=1)

    # ------------------------------------------------------------------ apply
    def _apply(self, image: np.ndarray) -> np.ndarray:
        H, W = image.shape[:2]
        if self.scale != 1.0:
            # at least 2 x 2 working pixels (any scale): OpenCV treats a 1 x 1 plane as a vector
            size = (max(2, round(W * self.scale)), max(2, round(H * self.scale)))
            small = cv2.resize(image, size, interpolation=cv2.INTER_AREA)
        else:
            small = image
        planes = list(cv2.split(small)) if small.ndim == 3 else [small]
        gray = None
        if self.texture:
            gray = cv2.cvtColor(small, cv2.COLOR_BGR2GRAY) if small.ndim == 3 else small
        if self._samples is None:
            self._init_state(planes, gray)
            return np.zeros((H, W), np.uint8)
        n, h, w, c = self.samples, self._h, self._w, self._c
        nh = n * h
        samples = self._samples
        tile, dist, diff = self._tile, self._dist, self._diff
        tile3 = tile.reshape(n, h, w)

        # -- distance of the frame to every sample (all N samples per call)
        for ch in range(c):
            np.copyto(tile3, planes[ch])
            cv2.absdiff(samples[ch].reshape(nh, w), tile, dst=dist if ch == 0 else diff)
            if ch:
                cv2.add(dist, diff, dst=dist)
        dist3 = dist.reshape(n, h, w)
        base = c * self.color_radius
        if self.feedback:
            thr = cv2.convertScaleAbs(self._R, alpha=base)
        else:
            thr = np.uint8(min(base, 255))
        match = dist3 <= thr
        if self.texture:
            code = lbsp_codes(gray, self.lbsp_threshold, self._lbsp_offset)
            np.bitwise_xor(self._codes, code, out=tile3)
            ham = cv2.LUT(tile, _POPCOUNT).reshape(n, h, w)
            if self.feedback:
                tthr = np.minimum(self._R * self.texture_radius, 8.0).astype(np.uint8)
            else:
                tthr = np.uint8(self.texture_radius)
            match &= ham <= tthr
        count = match.sum(axis=0, dtype=np.uint8)
        raw = cv2.compare(count, self.min_matches, cv2.CMP_LT)

        # -- post-processing: majority vote (score), closing, hole filling
        score = None
        post = raw
        if self.post_median > 1:
            k = self.post_median
            score = cv2.blur(raw, (k, k))
            post = cv2.compare(score, 127, cv2.CMP_GT)
        if self.post_close > 1 or self.fill_holes:
            before = post
            if self.post_close > 1:
                k = self.post_close
                ker = cv2.getStructuringElement(cv2.MORPH_ELLIPSE, (k, k))
                post = cv2.morphologyEx(post, cv2.MORPH_CLOSE, ker)
            if self.fill_holes:
                post = _fill_holes(post)
            if score is not None:
                score = cv2.max(score, cv2.bitwise_and(post, cv2.bitwise_not(before)))
        bg = cv2.bitwise_not(post)

        # -- pixel-level feedback: D, v, R and the update probability 256 / T
        if self._frame % _TABLE == 0 and self._frame:
            self._draws = self._new_draws()
        draws = self._draws[self._frame % _TABLE]
        self._frame += 1
        if self.feedback:
            D, v, R = self._D, self._v, self._R
            cv2.accumulateWeighted(dist3.min(axis=0), D, _D_RATE, mask=bg)
            blink = cv2.bitwise_and(cv2.bitwise_xor(raw, self._prev_raw), bg)
            cv2.subtract(v, _V_DOWN, dst=v)
            cv2.add(v, _V_UP + _V_DOWN, dst=v, mask=blink)
            np.clip(v, 0.0, _V_MAX, out=v)
            bound = cv2.multiply(D, _R_GAIN / (255.0 * c))
            cv2.add(bound, 1.0, dst=bound)
            grow = cv2.compare(R, cv2.multiply(bound, bound), cv2.CMP_LT)
            cv2.add(R, cv2.multiply(v, _R_UP), dst=R, mask=grow)
            cv2.subtract(R, _R_DOWN / (v + 1.0), dst=R, mask=cv2.bitwise_not(grow))
            np.clip(R, 1.0, self.max_radius_scale, out=R)
            t0 = self.update_period
            prob = cv2.convertScaleAbs(v, alpha=256.0 / t0, beta=256.0 / t0)
            prob = cv2.min(prob, 256 // self.min_update_period)
        else:
            prob = min(255, 256 // self.update_period)
        self._prev_raw = raw

        # -- conservative random update (slot k) and spatial propagation (slot k2)
        hw = h * w
        o1, o2 = int(draws[3]), int(draws[4])
        upd = cv2.compare(self._bits[o1 : o1 + hw].reshape(h, w), prob, cv2.CMP_LT)
        cv2.bitwise_and(upd, bg, dst=upd)
        k = int(draws[0])
        for ch in range(c):
            cv2.copyTo(planes[ch], upd, samples[ch, k])
        if self.texture:
            cv2.copyTo(code, upd, self._codes[k])
        if self.propagate:
            upd2 = cv2.compare(self._bits[o2 : o2 + hw].reshape(h, w), prob, cv2.CMP_LT)
            cv2.bitwise_and(upd2, bg, dst=upd2)
            dy, dx = _NEIGHBOURS[int(draws[2])]
            k2 = int(draws[1])
            (ys, yd), (xs, xd) = _slices(dy, h), _slices(dx, w)
            m2 = upd2[ys, xs]
            for ch in range(c):
                cv2.copyTo(planes[ch][ys, xs], m2, samples[ch, k2][yd, xd])
            if self.texture:
                cv2.copyTo(code[ys, xs], m2, self._codes[k2][yd, xd])

        # -- output at the input size
        if (h, w) == (H, W):
            return post
        if score is not None:
            up = cv2.resize(score, (W, H), interpolation=cv2.INTER_LINEAR)
            return cv2.compare(up, 127, cv2.CMP_GT)
        return cv2.resize(post, (W, H), interpolation=cv2.INTER_NEAREST)

    def background(self) -> np.ndarray:
        """Per-pixel mean of the samples, at the input size and number of channels.

        The samples of a pixel are all values that matched its background, so
        their mean is its background colour (the median would be a little more
        robust near edges but costs 30 to 100 times more; wrappers such as the
        illumination compensation call this every frame).

        Raises
        ------
        ModelError
            When no frame has been applied yet.
        """
        if self._samples is None or self._shape is None:
            raise self._not_learned()
        c, n, h, w = self._samples.shape
        planes = [
            cv2.reduce(self._samples[ch].reshape(n, h * w), 0, cv2.REDUCE_AVG, dtype=cv2.CV_32F)
            .reshape(h, w)
            for ch in range(c)
        ]
        img = cv2.convertScaleAbs(planes[0] if c == 1 else cv2.merge(planes))
        H, W = self._shape[:2]
        if img.shape[:2] != (H, W):
            img = cv2.resize(img, (W, H), interpolation=cv2.INTER_LINEAR)
        return img


class KestrelBest(Kestrel):
    """Kestrel's accurate preset: full resolution, 20 samples, 7 x 7 majority, closing, hole filling.

    Same algorithm and parameters as :class:`Kestrel` (see the module
    docstring); only the defaults differ.  It keeps blobs a few pixels wide,
    copes better with strongly dynamic backgrounds (waving trees plus camera
    shake) and runs at about a quarter of the real-time preset's speed.
    """

    name = "kestrel_best"

    def __init__(
        self,
        samples: int = 20,
        min_matches: int = 3,
        color_radius: int = 10,
        texture: bool = False,
        texture_radius: int = 3,
        lbsp_threshold: float = 0.3,
        scale: float = 1.0,
        update_period: int = 8,
        min_update_period: int = 2,
        feedback: bool = True,
        max_radius_scale: float = 4.0,
        propagate: bool = True,
        post_median: int = 7,
        post_close: int = 5,
        fill_holes: bool = True,
        seed: int = 0,
    ) -> None:
        super().__init__(
            samples=samples,
            min_matches=min_matches,
            color_radius=color_radius,
            texture=texture,
            texture_radius=texture_radius,
            lbsp_threshold=lbsp_threshold,
            scale=scale,
            update_period=update_period,
            min_update_period=min_update_period,
            feedback=feedback,
            max_radius_scale=max_radius_scale,
            propagate=propagate,
            post_median=post_median,
            post_close=post_close,
            fill_holes=fill_holes,
            seed=seed,
        )


def _parameters_section(doc: str) -> str:
    """The ``Parameters`` .. ``Raises`` sections of a class docstring (indentation kept)."""
    start = doc.index("    Parameters\n")
    end = doc.index("    Examples\n")
    return doc[start:end].rstrip() + "\n    "


# ``livetrack methods`` reads the Parameters section of each factory's docstring:
# the preset documents the same parameters as Kestrel, from one source.
KestrelBest.__doc__ = (KestrelBest.__doc__ or "").rstrip() + "\n\n" + _parameters_section(
    Kestrel.__doc__ or ""
)


def _check_int(who: str, name: str, value: object, lo: int, hi: int) -> None:
    if isinstance(value, bool) or not isinstance(value, int | np.integer) or not lo <= value <= hi:
        raise ConfigError(f"{who}: {name}={value!r} must be an integer in [{lo}, {hi}]")
