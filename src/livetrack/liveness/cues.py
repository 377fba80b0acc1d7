"""Motion cues of liveness on one face track, and their fusion with a classifier score.

One job: from consecutive grey frames and the face box of one track, measure
how the face moves and changes, accumulate that over a short window, and fuse
it with the per-frame P(real) of a crop classifier into one decision per track.
No face detector or landmark model lives here: callers pass the frame, the box
and (optionally) the eye aspect ratio.

The cues
--------
Planarity (:func:`planar_flow`, :func:`homography_residual`).
    A photo or a phone screen is a plane.  Every motion of a plane, seen by a
    pinhole camera, maps one image onto the next by a homography (Hartley &
    Zisserman, *Multiple View Geometry*, 2nd ed., 2004, sec. 13.1), so the
    optical flow of a flat spoof is explained by one 3x3 matrix up to tracking
    noise.  A real face is a 3-D surface: when it turns, points at different
    depths move differently (parallax) and when it talks or smiles it deforms;
    neither is explained by a homography.  This is the optical-flow cue of Bao,
    Li, Li & Jiang, "A liveness detection method for face recognition based on
    optical flow field", IASP 2009, measured here as the median reprojection
    residual of the best planar fit.  When the face barely moves both a plane
    and a face give residuals near zero, so the flow magnitude is recorded too
    and frames with too little motion are left out of the summary.
Frame variation (:func:`frame_variation`).
    How much the brightness-normalised face region changes from one frame to the
    next.  A photo on a stand changes only by sensor noise; a live face blinks,
    talks and sways.  Motion cues of this kind go back to Pan, Sun, Wu & Lao,
    "Eyeblink-based anti-spoofing in face recognition from a generic webcamera",
    ICCV 2007, and Kollreider, Fronthaler & Bigun, "Non-intrusive liveness
    detection by face images", Image and Vision Computing 27(3), 2009.  A
    hand-held photo or phone moves too, so low variation is evidence of a spoof
    but high variation is no evidence of life.
Blinks (:func:`count_blinks`).
    Dips of the eye aspect ratio (EAR) below a running baseline that recover
    within a blink's duration (Soukupová & Čech, "Real-time eye blink detection
    using facial landmarks", CVWW 2016).  A replayed video shows blinks too, so
    a blink is only mild evidence of life.

Fusion (:func:`fuse`) adds the cues' log-likelihood ratios to the log-odds of
the classifier's mean P(real), naive-Bayes style (each cue treated as
independent evidence), with bounded, documented weights (:class:`FusionParams`).
"""

from __future__ import annotations

import math
from collections import deque
from collections.abc import Sequence
from dataclasses import dataclass, field

import cv2
import numpy as np
from scipy.ndimage import percentile_filter

from livetrack.errors import ConfigError

__all__ = [
    "CueSummary",
    "FusionParams",
    "LivenessDecision",
    "PlanarFlow",
    "TrackCues",
    "count_blinks",
    "frame_variation",
    "fuse",
    "homography_residual",
    "planar_flow",
]

_LK_CRITERIA = (cv2.TERM_CRITERIA_COUNT | cv2.TERM_CRITERIA_EPS, 30, 0.01)


# --------------------------------------------------------------------------- helpers
def _as_gray(image: np.ndarray, name: str) -> np.ndarray:
    """``image`` as a 2-D uint8 grey image (BGR is converted)."""
    image = np.asarray(image)
    if image.ndim == 3 and image.shape[2] == 3:
        image = cv2.cvtColor(image, cv2.COLOR_BGR2GRAY)
    elif image.ndim == 3 and image.shape[2] == 1:
        image = image[:, :, 0]
    if image.ndim != 2 or image.size == 0:
        raise ConfigError(f"{name} has shape {image.shape}; pass a non-empty HxW grey or "
                          "HxWx3 BGR image")
    if image.dtype != np.uint8:
        raise ConfigError(f"{name} has dtype {image.dtype}; pass a uint8 image")
    return np.ascontiguousarray(image)


def _as_box(box: np.ndarray, name: str = "box") -> np.ndarray:
    b = np.asarray(box, dtype=np.float64).reshape(-1)
    if b.size < 4 or not np.all(np.isfinite(b[:4])):
        raise ConfigError(f"{name}={box!r} is not a finite (x0, y0, x1, y1) box; pass xyxy pixels")
    return b[:4]


def _clip_rect(x0: float, y0: float, x1: float, y1: float,
               shape: tuple[int, ...]) -> tuple[int, int, int, int]:
    """Integer rectangle ``[x0, x1) x [y0, y1)`` clipped to an image of ``shape``."""
    h, w = shape[:2]
    ix0 = int(np.clip(math.floor(x0), 0, w))
    iy0 = int(np.clip(math.floor(y0), 0, h))
    ix1 = int(np.clip(math.ceil(x1), 0, w))
    iy1 = int(np.clip(math.ceil(y1), 0, h))
    return ix0, iy0, ix1, iy1


def _crop(image: np.ndarray, box: np.ndarray) -> np.ndarray:
    x0, y0, x1, y1 = _clip_rect(*box, image.shape)
    return image[y0:y1, x0:x1]


# --------------------------------------------------------------------------- planarity
@dataclass(frozen=True)
class PlanarFlow:
    """Optical flow of a face box between two frames and how planar it is.

    Attributes
    ----------
    residual : float
        Median reprojection residual of the best homography, divided by the
        box diagonal (scale-free); ``nan`` when fewer than ``min_points``
        points were tracked.
    affine_residual : float
        The same for the best affine map (a plane under weak perspective).
    n_points : int
        Points that passed the forward-backward check and were fitted.
    flow : float
        Median displacement of those points in pixels (``nan`` if none).
    fb_error : float
        Median forward-backward error of those points in pixels.  It checks
        consistency, not accuracy: Lucas-Kanade retraces its own bias, so it
        is far below the tracking noise (0.01-0.02 px on webcam video whose
        planar residual floor is about 0.2 px).
    diagonal : float
        The box diagonal in pixels used for the normalisation.
    residual_q75_px : float
        75th percentile of the homography residuals in pixels.
    flow_q90 : float
        90th percentile of the point displacements in pixels: how far the
        fastest-moving tenth of the region moved.
    """

    residual: float
    affine_residual: float
    n_points: int
    flow: float
    fb_error: float
    diagonal: float
    residual_q75_px: float = math.nan
    flow_q90: float = math.nan

    @property
    def parallax(self) -> float:
        """Share of the motion the best plane leaves unexplained:
        ``residual_q75_px / flow_q90`` (``nan`` without motion).

        Over a region holding the face *and its surroundings* this is the
        context cue: a photo or a phone moves as one plane with its border and
        the hand-held frame around it, so one homography explains nearly all the
        flow (the ratio is tracking noise over the motion), while a live head
        moves against a static background and turns in depth, which no single
        homography explains (the ratio is a sizeable share of the motion).  The
        75th percentile of the residuals sees a second motion that covers a
        quarter of the points or more, where the median of a robust fit would
        follow the larger group only; the motion scale is the 90th percentile of
        the displacements, so a moving head over a larger still background still
        counts as motion.
        """
        if not (self.flow_q90 > 0):
            return math.nan
        return self.residual_q75_px / self.flow_q90


def _residuals(model: np.ndarray | None, p0: np.ndarray, p1: np.ndarray,
               projective: bool) -> np.ndarray | None:
    if model is None or not np.all(np.isfinite(model)):
        return None
    if projective:
        q = cv2.perspectiveTransform(p0.reshape(-1, 1, 2), model).reshape(-1, 2)
    else:
        q = p0 @ model[:, :2].T + model[:, 2]
    return np.linalg.norm(q - p1, axis=1)


def _median_residual(model: np.ndarray | None, p0: np.ndarray, p1: np.ndarray,
                     projective: bool) -> float:
    r = _residuals(model, p0, p1, projective)
    return math.nan if r is None else float(np.median(r))


def planar_flow(prev_gray: np.ndarray, gray: np.ndarray, box: np.ndarray, *,
                max_corners: int = 80, quality: float = 0.01, min_distance: float = 4,
                expand: float = 0.05, search: float = 0.3, win_size: int = 15,
                max_level: int = 3, fb_max: float = 1.0, min_points: int = 8) -> PlanarFlow:
    """Track corners of a face box between two frames and measure how planar their flow is.

    Shi-Tomasi corners (``cv2.goodFeaturesToTrack``) are taken in ``prev_gray``
    inside ``box`` grown by ``expand`` of its size on each side, tracked to
    ``gray`` with pyramidal Lucas-Kanade (``cv2.calcOpticalFlowPyrLK``) and back;
    a point whose backward track ends more than ``fb_max`` pixels from its start
    is dropped (Kalal, Mikolajczyk & Matas, ICPR 2010).  Both frames are cut to
    the same search region (the box grown by ``search`` of its larger side on
    each side) first, so the cost does not depend on the frame size.

    The planar fit is ``cv2.findHomography`` with least median of squares
    (``cv2.LMEDS``, Rousseeuw 1984): it minimises the median squared
    reprojection error, which is exactly the statistic reported, so the
    residual is that of the *best* planar explanation of the flow, not of an
    inlier subset chosen with a pixel threshold (RANSAC would need a threshold
    of the size of the parallax we want to measure).  Its 50% breakdown point
    also keeps a few wrong tracks that survived the forward-backward check
    from making a flat spoof look non-planar.  The residual is the median over
    all fitted points of ``|H p0 - p1|`` divided by the box diagonal.  The same
    is done with an affine map (``cv2.estimateAffine2D``, LMedS), the exact
    motion of a plane under weak perspective.

    Parameters
    ----------
    prev_gray, gray : np.ndarray
        Consecutive frames, uint8 grey (or BGR, converted), same size.
    box : np.ndarray
        Face box ``(x0, y0, x1, y1)`` in ``prev_gray`` (the corners are taken there).
    max_corners, quality, min_distance : int, float, float
        ``cv2.goodFeaturesToTrack`` parameters.
    expand : float
        Growth of the corner region on each side, as a fraction of the box
        size.  Keep it small: background points behind a face move with a
        different depth and would add parallax of their own.
    search : float
        Growth of the region both frames are cut to, as a fraction of the
        box's larger side on each side; it bounds the motion that can be tracked.
    win_size, max_level : int
        Lucas-Kanade window side and pyramid levels.
    fb_max : float
        Largest accepted forward-backward error in pixels.
    min_points : int
        Fewest surviving points for a fit (a homography has 8 degrees of
        freedom); fewer gives ``nan`` residuals.

    Returns
    -------
    PlanarFlow
        Residuals, point count, flow magnitude and forward-backward error.

    References
    ----------
    Bao, Li, Li & Jiang, "A liveness detection method for face recognition
    based on optical flow field", IASP 2009.  Hartley & Zisserman, *Multiple
    View Geometry in Computer Vision*, 2nd ed., 2004 (sec. 4.1, 13.1).
    """
    prev_gray = _as_gray(prev_gray, "prev_gray")
    gray = _as_gray(gray, "gray")
    if prev_gray.shape != gray.shape:
        raise ConfigError(f"prev_gray {prev_gray.shape} and gray {gray.shape} differ in size; "
                          "pass two frames of the same video")
    if min_points < 4:
        raise ConfigError(f"min_points={min_points} is below 4; a homography needs at least 4")
    x0, y0, x1, y1 = _as_box(box)
    bw, bh = x1 - x0, y1 - y0
    diag = math.hypot(bw, bh)
    nan_result = PlanarFlow(math.nan, math.nan, 0, math.nan, math.nan, diag)
    if bw < 2 or bh < 2:
        return nan_result

    grow = search * max(bw, bh)
    rx0, ry0, rx1, ry1 = _clip_rect(x0 - grow, y0 - grow, x1 + grow, y1 + grow, gray.shape)
    if rx1 - rx0 < 2 or ry1 - ry0 < 2:
        return nan_result
    a = prev_gray[ry0:ry1, rx0:rx1]
    b = gray[ry0:ry1, rx0:rx1]
    cx0, cy0, cx1, cy1 = _clip_rect(x0 - expand * bw - rx0, y0 - expand * bh - ry0,
                                    x1 + expand * bw - rx0, y1 + expand * bh - ry0, a.shape)
    if cx1 - cx0 < 3 or cy1 - cy0 < 3:
        return nan_result
    p0 = cv2.goodFeaturesToTrack(a[cy0:cy1, cx0:cx1], maxCorners=int(max_corners),
                                 qualityLevel=float(quality), minDistance=float(min_distance),
                                 blockSize=3)
    if p0 is None or len(p0) == 0:
        return nan_result
    p0 = (p0.reshape(-1, 2) + np.array([cx0, cy0], np.float32)).astype(np.float32).reshape(-1, 1, 2)
    lk = dict(winSize=(int(win_size), int(win_size)), maxLevel=int(max_level),
              criteria=_LK_CRITERIA)
    p1, st1, _ = cv2.calcOpticalFlowPyrLK(a, b, p0, None, **lk)
    p0b, st0, _ = cv2.calcOpticalFlowPyrLK(b, a, p1, None, **lk)
    fb = np.linalg.norm((p0b - p0).reshape(-1, 2), axis=1)
    q1 = p1.reshape(-1, 2)
    hh, ww = a.shape
    inside = (q1[:, 0] >= 0) & (q1[:, 0] <= ww - 1) & (q1[:, 1] >= 0) & (q1[:, 1] <= hh - 1)
    good = (st1.ravel() == 1) & (st0.ravel() == 1) & np.isfinite(fb) & (fb <= fb_max) & inside
    n = int(good.sum())
    if n == 0:
        return nan_result
    g0 = p0.reshape(-1, 2)[good].astype(np.float64)
    g1 = q1[good].astype(np.float64)
    disp = np.linalg.norm(g1 - g0, axis=1)
    flow = float(np.median(disp))
    flow_q90 = float(np.percentile(disp, 90))
    fbe = float(np.median(fb[good]))
    if n < min_points:
        return PlanarFlow(math.nan, math.nan, n, flow, fbe, diag, math.nan, flow_q90)
    hom, _ = cv2.findHomography(g0, g1, cv2.LMEDS)
    aff, _ = cv2.estimateAffine2D(g0, g1, method=cv2.LMEDS)
    r_h = _residuals(hom, g0, g1, projective=True)
    res_h = math.nan if r_h is None else float(np.median(r_h))
    q75_h = math.nan if r_h is None else float(np.percentile(r_h, 75))
    res_a = _median_residual(aff, g0, g1, projective=False)
    return PlanarFlow(res_h / diag, res_a / diag, n, flow, fbe, diag, q75_h, flow_q90)


def homography_residual(prev_gray: np.ndarray, gray: np.ndarray, box: np.ndarray, *,
                        max_corners: int = 80, quality: float = 0.01,
                        min_distance: float = 4) -> tuple[float, int]:
    """Median residual of the best homography between two frames' flow in a face box.

    A thin wrapper of :func:`planar_flow` (see there for the method): a flat
    photo or screen gives a residual at the tracking-noise level, a 3-D face
    turning or talking leaves parallax the homography cannot explain (Bao et
    al., IASP 2009).  Check the flow magnitude (:func:`planar_flow`) before
    reading the residual: without motion a face gives a small residual too.

    Parameters
    ----------
    prev_gray, gray : np.ndarray
        Consecutive uint8 grey (or BGR) frames of the same size.
    box : np.ndarray
        Face box ``(x0, y0, x1, y1)`` in ``prev_gray``.
    max_corners, quality, min_distance : int, float, float
        ``cv2.goodFeaturesToTrack`` parameters.

    Returns
    -------
    tuple of (float, int)
        Median reprojection residual divided by the box diagonal (``nan``
        when fewer than 8 points survived tracking), and the number of points.

    Examples
    --------
    >>> rng = np.random.default_rng(0)
    >>> img = cv2.GaussianBlur(rng.integers(0, 256, (120, 120), dtype=np.uint8), (0, 0), 2)
    >>> shifted = np.roll(img, 2, axis=1)
    >>> res, n = homography_residual(img, shifted, np.array([30, 30, 90, 90]))
    >>> bool(res < 1e-3) and n >= 8
    True
    """
    r = planar_flow(prev_gray, gray, box, max_corners=max_corners, quality=quality,
                    min_distance=min_distance)
    return r.residual, r.n_points


# --------------------------------------------------------------------------- variation
def frame_variation(prev_crop: np.ndarray, crop: np.ndarray, size: int = 64) -> float:
    """Mean absolute change of a brightness-normalised face region between two frames.

    Both crops are converted to grey, resized to ``size x size`` with pixel-area
    averaging (``cv2.INTER_AREA``, which also averages sensor noise down) and
    standardised to zero mean and unit standard deviation, so a global change
    of exposure or gain is no variation and the result is in units of the
    crop's own contrast.  The result is the mean absolute difference of the two
    standardised images: 0 for identical regions, about ``0.8 * sigma / s`` for
    pure noise of ``sigma`` grey levels on a crop of contrast ``s``, and of
    order 1 for unrelated images.  A still photo changes little between frames;
    a live face (blinks, speech, sway) changes more (Pan et al., ICCV 2007;
    Kollreider et al., IVC 2009).

    Parameters
    ----------
    prev_crop, crop : np.ndarray
        The face region in two consecutive frames (uint8 grey or BGR; any sizes).
        Cut both at the same box so that a jittering detector adds no change.
    size : int
        Side of the common resolution.

    Returns
    -------
    float
        Mean absolute difference of the standardised crops.
    """
    if size < 2:
        raise ConfigError(f"size={size} is below 2; pass the side of the resized crop in pixels")
    out = []
    for name, img in (("prev_crop", prev_crop), ("crop", crop)):
        g = cv2.resize(_as_gray(img, name), (int(size), int(size)),
                       interpolation=cv2.INTER_AREA).astype(np.float32)
        g -= g.mean()
        out.append(g / max(float(g.std()), 1e-6))
    return float(np.mean(np.abs(out[0] - out[1])))


# --------------------------------------------------------------------------- blinks
def count_blinks(ear: np.ndarray, fps: float, *, drop: float = 0.2, min_frames: int = 1,
                 max_seconds: float = 0.5, baseline_seconds: float = 2.0) -> int:
    """Count blinks in an eye-aspect-ratio series.

    After Soukupová & Čech, "Real-time eye blink detection using facial
    landmarks", CVWW 2016: the EAR is roughly constant while the eye is open
    and falls towards zero while it closes.  Here the open-eye level is a
    running median of the series over ``baseline_seconds`` (centred; a median
    ignores blinks as long as they fill under half the window), so slow drifts
    (head pose, distance) move the baseline with them.  A blink is a run of
    consecutive frames with ``ear < (1 - drop) * baseline`` lasting
    ``min_frames`` to ``max_seconds * fps`` frames that both starts and ends
    inside the series: a run cut by the series' ends or by a missing value
    (``nan``, no landmarks) is not counted, since the eye was not seen to close
    and reopen.  A longer run is not a blink (eyes closed, looking down).

    Parameters
    ----------
    ear : np.ndarray
        ``(T,)`` eye aspect ratio per frame; ``nan`` where it is unknown.
    fps : float
        Frame rate of the series.
    drop : float
        Relative fall below the baseline that counts as closed, in ``(0, 1)``.
    min_frames : int
        Shortest blink in frames.
    max_seconds : float
        Longest blink in seconds (human blinks last about 0.1-0.4 s).
    baseline_seconds : float
        Length of the running-median window.

    Returns
    -------
    int
        Number of blinks.

    Examples
    --------
    >>> ear = np.full(60, 0.3)
    >>> ear[20:23] = 0.1
    >>> count_blinks(ear, fps=15.0)
    1
    """
    if not fps > 0:
        raise ConfigError(f"fps={fps} is not positive; pass the frame rate of the EAR series")
    if not 0 < drop < 1:
        raise ConfigError(f"drop={drop} is outside (0, 1); pass the relative fall of a blink")
    if min_frames < 1:
        raise ConfigError(f"min_frames={min_frames} is below 1")
    x = np.asarray(ear, dtype=np.float64).reshape(-1)
    finite = np.isfinite(x)
    if finite.sum() < 3:
        return 0
    idx = np.arange(x.size)
    filled = np.interp(idx, idx[finite], x[finite])
    win = max(3, int(round(baseline_seconds * fps)) | 1)
    win = min(win, max(3, (x.size // 2) * 2 - 1))
    base = percentile_filter(filled, 50, size=win, mode="nearest")
    below = finite & (x < (1.0 - drop) * base)
    # Runs of `below` with their neighbours: a counted run has an observed open frame on each side.
    b = np.concatenate(([False], below, [False])).astype(np.int8)
    d = np.diff(b)
    starts = np.flatnonzero(d == 1)
    ends = np.flatnonzero(d == -1)  # exclusive
    lengths = ends - starts
    max_frames = max_seconds * fps
    ok = (lengths >= min_frames) & (lengths <= max_frames) & (starts > 0) & (ends < x.size)
    ok &= finite[np.maximum(starts - 1, 0)] & finite[np.minimum(ends, x.size - 1)]
    return int(ok.sum())


# --------------------------------------------------------------------------- accumulator
@dataclass(frozen=True)
class CueSummary:
    """Motion cues of one track over its window.

    Attributes
    ----------
    frames : int
        Frames in the window.
    planarity : float
        Median homography residual (box-diagonal units) over the moving frames;
        ``nan`` if there are none.
    moving_frames : int
        Frame pairs with a residual and a median flow of at least ``min_flow`` pixels.
    variation : float
        Median :func:`frame_variation` over the frame pairs (``nan`` if none).
    blinks : int
        :func:`count_blinks` over the window's EAR series.
    ear_frames : int
        Frames with a known EAR.
    flow : float
        Median flow magnitude in pixels over the frame pairs (``nan`` if none).
    affine_planarity : float
        Median affine residual over the moving frames (``nan`` if none).
    planarity_px : float
        Median homography residual in pixels over the moving frames, to
        compare with the tracking noise of the camera (``nan`` if none).
    parallax : float
        Median :attr:`PlanarFlow.parallax` of the face box with its
        surroundings (the context region) over the frame pairs whose fastest
        tenth moved at least ``min_parallax_flow`` pixels (``nan`` if none).
    parallax_frames : int
        Those frame pairs.
    """

    frames: int
    planarity: float
    moving_frames: int
    variation: float
    blinks: int
    ear_frames: int
    flow: float = math.nan
    affine_planarity: float = math.nan
    planarity_px: float = math.nan
    parallax: float = math.nan
    parallax_frames: int = 0


def _nanmedian(values: np.ndarray) -> float:
    v = values[np.isfinite(values)]
    return float(np.median(v)) if v.size else math.nan


class TrackCues:
    """Accumulate motion cues of one face track over a sliding window of frames.

    Each :meth:`update` compares the new frame with the previous one: the
    planar flow (:func:`planar_flow`, corners taken in the previous box), the
    frame variation (:func:`frame_variation`, both frames cut at the *current*
    box, so detector jitter adds no change) and the EAR go into deques of
    ``window`` frames; :meth:`summary` reduces them.  Call :meth:`reset` when
    the track is lost: the next frame then starts a new pair.

    Parameters
    ----------
    window : int
        Frames kept (at 15 fps the default is 3 s, about one blink interval).
    fps : float
        Frame rate, for the blink durations.
    min_flow : float
        Median displacement in pixels below which a frame pair is too still
        for the planarity cue (a still face is as planar as a photo).
    max_corners : int
        Corners tracked per frame pair.
    size : int
        Side of the crops compared by :func:`frame_variation`.
    drop, max_blink_seconds : float
        :func:`count_blinks` parameters.
    context : float
        The parallax cue's region: the face box grown by this fraction of its
        size on every side (0.6: the head, some shoulder and background, and for
        a spoof the photo's or phone's border).
    min_parallax_flow : float
        Pixels the fastest tenth of the context region must move for a frame
        pair to count in the parallax cue.
    """

    def __init__(self, window: int = 45, fps: float = 15.0, *, min_flow: float = 0.5,
                 max_corners: int = 80, size: int = 64, drop: float = 0.2,
                 max_blink_seconds: float = 0.5, context: float = 0.6,
                 min_parallax_flow: float = 1.0) -> None:
        if window < 2:
            raise ConfigError(f"window={window} is below 2; pass the number of frames to keep")
        if not fps > 0:
            raise ConfigError(f"fps={fps} is not positive; pass the video frame rate")
        self.window = int(window)
        self.fps = float(fps)
        self.min_flow = float(min_flow)
        self.max_corners = int(max_corners)
        self.size = int(size)
        self.drop = float(drop)
        self.max_blink_seconds = float(max_blink_seconds)
        self.context = float(context)
        self.min_parallax_flow = float(min_parallax_flow)
        self._keys = ("residual", "residual_px", "affine", "n_points", "flow", "variation", "ear",
                      "parallax", "context_flow")
        self._values: dict[str, deque[float]] = {k: deque(maxlen=self.window) for k in self._keys}
        self._prev: np.ndarray | None = None
        self._prev_box: np.ndarray | None = None

    def reset(self) -> None:
        """Forget the window and the previous frame."""
        for d in self._values.values():
            d.clear()
        self._prev = None
        self._prev_box = None

    def __len__(self) -> int:
        return len(self._values["ear"])

    def values(self) -> dict[str, np.ndarray]:
        """Per-frame values in the window, oldest first (``nan`` where not measured)."""
        return {k: np.asarray(d, dtype=np.float64) for k, d in self._values.items()}

    def update(self, gray_frame: np.ndarray, box: np.ndarray, ear: float | None = None) -> None:
        """Add one frame of the track.

        Parameters
        ----------
        gray_frame : np.ndarray
            The whole frame, uint8 grey (or BGR, converted).
        box : np.ndarray
            The face box ``(x0, y0, x1, y1)`` in this frame.
        ear : float, optional
            Eye aspect ratio in this frame, if landmarks were found.
        """
        gray = _as_gray(gray_frame, "gray_frame")
        b = _as_box(box)
        res = res_px = aff = npts = flow = var = par = cflow = math.nan
        if self._prev is not None and self._prev.shape != gray.shape:
            self._prev = None
        if self._prev is not None and self._prev_box is not None:
            pf = planar_flow(self._prev, gray, self._prev_box, max_corners=self.max_corners)
            res, aff, npts, flow = pf.residual, pf.affine_residual, float(pf.n_points), pf.flow
            res_px = pf.residual * pf.diagonal
            ctx = planar_flow(self._prev, gray, self._prev_box, max_corners=2 * self.max_corners,
                              expand=self.context, search=self.context + 0.3)
            par, cflow = ctx.parallax, ctx.flow_q90
            c0, c1 = _crop(self._prev, b), _crop(gray, b)
            if c0.size and c1.size:
                var = frame_variation(c0, c1, self.size)
        e = math.nan if ear is None else float(ear)
        for k, v in zip(self._keys, (res, res_px, aff, npts, flow, var, e, par, cflow),
                        strict=True):
            self._values[k].append(v)
        self._prev = gray
        self._prev_box = b

    def summary(self) -> CueSummary:
        """Reduce the window to one :class:`CueSummary`."""
        v = self.values()
        flow = v["flow"]
        moving = np.isfinite(v["residual"]) & np.isfinite(flow) & (flow >= self.min_flow)
        ear = v["ear"]
        par_ok = np.isfinite(v["parallax"]) & (v["context_flow"] >= self.min_parallax_flow)
        return CueSummary(
            frames=len(self),
            planarity=_nanmedian(v["residual"][moving]),
            moving_frames=int(moving.sum()),
            variation=_nanmedian(v["variation"]),
            blinks=count_blinks(ear, self.fps, drop=self.drop,
                                max_seconds=self.max_blink_seconds) if ear.size else 0,
            ear_frames=int(np.isfinite(ear).sum()),
            flow=_nanmedian(flow),
            affine_planarity=_nanmedian(v["affine"][moving]),
            planarity_px=_nanmedian(v["residual_px"][moving]),
            parallax=_nanmedian(v["parallax"][par_ok]),
            parallax_frames=int(par_ok.sum()),
        )


# --------------------------------------------------------------------------- fusion
@dataclass(frozen=True)
class FusionParams:
    """Weights and thresholds of :func:`fuse` (log-odds units; 1 is a factor e).

    Each cue adds a bounded log-likelihood ratio to the classifier's log-odds:
    ``weight * (2 s - 1)`` with ``s`` a logistic of the cue in log space, so a
    cue can move the odds at most by ``exp(weight)``.

    Attributes
    ----------
    min_frames : int
        Fewer frames in the window give the label ``"unknown"``.
    classifier_weight : float
        Multiplier of the logit of the mean classifier P(real) (clipped to
        ``[0.01, 0.99]``, so one classifier says at most about 4.6).
    planarity_threshold : float
        Homography residual (box-diagonal units) at which the planarity cue is
        neutral; below it the flow is planar (fake evidence), above it there is
        parallax (real evidence).  Physics: the residual of a plane is the
        tracking noise over the box diagonal.  On the synthetic scenes of the
        tests (face-sized box, 226 px diagonal) that floor is 1e-4 for sharp,
        high-contrast texture, 8e-4 for blurred low-contrast texture with 2
        grey levels of noise and 1.7e-3 with 3 grey levels and JPEG (quality
        70), while an
        ellipsoid of depth 0.6 of its radius turning 2 degrees per frame
        (30 deg/s at 15 fps) gives 2.2e-3 to 3.2e-3; the default sits between the
        realistic floors and that signal.  It is an absolute number: a
        noisier camera or a smaller face raises the floor (it scales with the
        pixel noise over the diagonal), a slower turn lowers the signal.
    planarity_width : float
        Width of the logistic in natural-log units of the residual.
    planarity_weight : float
        Largest log-likelihood ratio of the planarity cue.
    min_moving_frames : int
        Fewest moving frame pairs for the planarity cue to count at all.
    variation_threshold : float
        :func:`frame_variation` below which the face region is "still"
        (fake evidence); above it the cue fades to neutral (a moving photo
        varies too).  Physics: sensor noise of ``sigma`` grey levels on a face
        crop of contrast about 45 gives about ``0.0085 * sigma`` (0.017 at
        sigma 2), a sway of half a pixel of the same crop about 0.035.
    variation_width : float
        Width of its logistic in natural-log units.
    variation_weight : float
        Largest (fake) log-likelihood ratio of the variation cue.
    parallax_threshold : float
        :attr:`CueSummary.parallax` (share of the motion of the face and its
        surroundings that the best homography leaves unexplained) at which the
        parallax cue is neutral.  Physics: for a plane the ratio is tracking
        noise over motion: 0.025 on the synthetic plane of the tests (noise 2,
        JPEG 70), about 0.13 for 0.2 px of webcam tracking noise at the 1.5 px
        motion gate; a 3-D head turning in front of a static background leaves
        0.44-0.46 (synthetic ellipsoid, 0.6-0.2 rad/s), the face box alone
        0.22-0.38.  The default sits between.
    parallax_width : float
        Width of its logistic in natural-log units.
    parallax_weight : float
        Largest log-likelihood ratio of the parallax cue.
    min_parallax_frames : int
        Fewest frame pairs with enough motion for the parallax cue to count.
    blink_weight : float
        Log-likelihood ratio added when at least one blink was seen (no blink
        in a short window is normal and adds nothing; a replay blinks too).
    threshold : float
        Fused P(real) at or above which the label is ``"real"``.
    """

    min_frames: int = 10
    classifier_weight: float = 1.0
    planarity_threshold: float = 2.0e-3
    planarity_width: float = 0.3
    planarity_weight: float = 1.0
    min_moving_frames: int = 5
    parallax_threshold: float = 0.2
    parallax_width: float = 0.4
    parallax_weight: float = 2.5
    min_parallax_frames: int = 5
    variation_threshold: float = 0.02
    variation_width: float = 0.35
    variation_weight: float = 1.5
    blink_weight: float = 0.5
    threshold: float = 0.5


@dataclass(frozen=True)
class LivenessDecision:
    """Fused decision for one track.

    Attributes
    ----------
    label : str
        ``"real"``, ``"fake"`` or ``"unknown"`` (too few frames, or no evidence
        either way: every term exactly 0).
    score : float
        Fused P(real) in ``[0, 1]``.
    breakdown : dict
        Log-odds contribution of each source (``"classifier"``, ``"planarity"``,
        ``"variation"``, ``"blinks"``) and their sum ``"total"``.
    """

    label: str
    score: float
    breakdown: dict[str, float] = field(default_factory=dict)


def _logistic(z: float) -> float:
    return 1.0 / (1.0 + math.exp(-max(-60.0, min(60.0, z))))


def fuse(p_real_scores: Sequence[float], cues: CueSummary, *,
         params: FusionParams | None = None) -> LivenessDecision:
    """Fuse per-frame classifier scores with the motion cues of a track.

    Naive Bayes in log-odds: ``logit P = w_c * logit(mean p) + L_planar +
    L_parallax + L_variation + L_blink``, each cue's term a bounded log-likelihood ratio
    (:class:`FusionParams`).  The planarity term is
    ``w_p * (2 * logistic(ln(r / r0) / width) - 1)``, used only with
    ``min_moving_frames`` moving frames; the parallax term has the same form
    with ``parallax_threshold`` and ``parallax_width``; the variation term is
    ``-w_v * logistic(ln(v0 / v) / width)`` (only fake evidence); a blink adds
    ``w_b``.  With no classifier scores the classifier term is 0 (prior 0.5).

    Parameters
    ----------
    p_real_scores : sequence of float
        Classifier P(real) of the track's recent crops (may be empty).
    cues : CueSummary
        The track's motion cues (:meth:`TrackCues.summary`).
    params : FusionParams, optional
        Weights and thresholds (defaults: :class:`FusionParams`).

    Returns
    -------
    LivenessDecision
        Label, fused P(real) and per-source log-odds.
    """
    p = params if params is not None else FusionParams()
    scores = np.asarray(list(p_real_scores), dtype=np.float64).reshape(-1)
    scores = scores[np.isfinite(scores)]
    terms = {"classifier": 0.0, "planarity": 0.0, "parallax": 0.0, "variation": 0.0,
             "blinks": 0.0}
    if scores.size:
        m = float(np.clip(scores.mean(), 0.01, 0.99))
        terms["classifier"] = p.classifier_weight * math.log(m / (1.0 - m))
    if cues.moving_frames >= p.min_moving_frames and math.isfinite(cues.planarity) \
            and cues.planarity > 0:
        z = math.log(cues.planarity / p.planarity_threshold) / p.planarity_width
        terms["planarity"] = p.planarity_weight * (2.0 * _logistic(z) - 1.0)
    if cues.parallax_frames >= p.min_parallax_frames and math.isfinite(cues.parallax) \
            and cues.parallax > 0:
        z = math.log(cues.parallax / p.parallax_threshold) / p.parallax_width
        terms["parallax"] = p.parallax_weight * (2.0 * _logistic(z) - 1.0)
    if math.isfinite(cues.variation):
        z = math.log(p.variation_threshold / max(cues.variation, 1e-12)) / p.variation_width
        terms["variation"] = -p.variation_weight * _logistic(z)
    if cues.blinks > 0:
        terms["blinks"] = p.blink_weight
    total = float(sum(terms.values()))
    terms["total"] = total
    score = _logistic(total)
    if cues.frames < p.min_frames or total == 0.0:
        label = "unknown"
    else:
        label = "real" if score >= p.threshold else "fake"
    return LivenessDecision(label, score, terms)
