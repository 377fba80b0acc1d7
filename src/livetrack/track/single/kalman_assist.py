"""Kalman-assisted single-object tracking: predict the target through occlusion.

One job: wrap any :class:`~livetrack.track.single.base.SingleTracker` so that a
small Kalman filter on the target box (centre and size) carries the target
through the frames where the wrapped ("inner") tracker loses it, and puts the
inner tracker back on the target when it reappears.  This is the prediction
part of the seed thesis' lock / track / recover machine (section 3.2) and the
classical remedy for short full occlusions (Kalman, 1960; combined with a
mean-shift tracker by Comaniciu, Ramesh & Meer, "Kernel-based object
tracking", IEEE TPAMI 25(5), 2003).  The filter is
:class:`livetrack.track.kalman.BatchKalman` with a single row: its motion
models and size-scaled noise (in box sizes, so one setting fits small and
large targets) serve one target as they serve many.

Per frame
---------
1. **predict** the box one frame ahead with the motion model (``"cv"``
   constant velocity or ``"ca"`` constant acceleration, the matrices of
   :mod:`livetrack.track.kalman`);
2. run the inner tracker and **judge** its answer: it is a *measurement* when
   the inner tracker says ``ok``, its score is at least
   ``max(min_score, relative_score * running mean of the accepted scores)``
   and -- only while coasting, i.e. when re-acquiring -- its centre lies within
   the filter's chi-square gate around the prediction, its size is close to the
   predicted size and the candidate looks like the stored key appearance
   (``verify``);
3. a measurement **corrects** the filter and is reported as is; otherwise the
   wrapper **coasts**: it reports the prediction (sizes held constant) and
   **moves the inner tracker to the prediction** -- at once when the inner
   tracker reports no target or strays from the prediction, after
   ``relocate_after`` frames when its score merely dips -- so that its next
   local search is centred where the target should be.

A caller with its own evidence that the measurements have gone wrong (e.g. the
appearance check of :class:`livetrack.track.target.TargetTracker`) calls
:meth:`KalmanAssisted.mark_lost`, which also rewinds the filter past the wrong
measurements.

Moving an arbitrary tracker
---------------------------
The :class:`SingleTracker` interface has no "move your search window" call.  A
tracker that defines the optional hook ``relocate(box)`` is moved with it.
Any other tracker is re-initialised on the current frame into which the stored
*key patch* (the target and its surroundings at the last confident frame) has
been pasted at the predicted position: it restarts at the prediction with the
target's clean pre-occlusion appearance instead of learning the occluder.

References
----------
R. E. Kalman, "A new approach to linear filtering and prediction problems",
Trans. ASME J. Basic Engineering 82(1), 1960.
Y. Bar-Shalom, X. R. Li, T. Kirubarajan, "Estimation with Applications to
Tracking and Navigation", Wiley 2001 (chapter 6: the CV and CA models).
D. Comaniciu, V. Ramesh, P. Meer, "Kernel-based object tracking",
IEEE TPAMI 25(5), 2003.

Examples
--------
>>> import numpy as np
>>> from livetrack.track.single.base import SingleTracker, TrackResult
>>> class Blind(SingleTracker):          # a tracker that never sees anything
...     def _init(self, image, box): self.box = box
...     def _update(self, image): return TrackResult(self.box, 0.0, False)
>>> kt = KalmanAssisted(Blind(), model="cv")
>>> kt.init(np.zeros((100, 200), np.uint8), [10, 40, 30, 60])
>>> r = kt.update(np.zeros((100, 200), np.uint8))
>>> r.ok, kt.coasting, [round(float(v)) for v in r.box]
(True, 1, [10, 40, 30, 60])
"""

from __future__ import annotations

from collections import deque
from collections.abc import Callable
from typing import Any

import numpy as np

from livetrack.errors import ConfigError, ModelError
from livetrack.track.kalman import MOTION_MODELS, BatchKalman, xyxy_to_z
from livetrack.track.single.appearance import Appearance
from livetrack.track.single.base import SingleTracker, TrackResult, clip_region
from livetrack.track.single.registry import build_single_tracker

__all__ = ["ASSIST_MODELS", "DEFAULT_PROCESS_NOISE", "MAX_REWIND", "KalmanAssisted"]

#: supported motion models (a subset of :data:`livetrack.track.kalman.MOTION_MODELS`)
ASSIST_MODELS = ("cv", "ca")

#: default ``process_noise`` per model (centre, size), in box sizes per frame**order
DEFAULT_PROCESS_NOISE: dict[str, tuple[float, float]] = {"cv": (0.01, 0.005), "ca": (0.0005, 0.0002)}

#: how many frames :meth:`KalmanAssisted.mark_lost` can rewind the filter
MAX_REWIND = 8

_KEY_SCORE = 0.9  # the key patch is refreshed while the score is >= this times ...
_KEY_MEMORY = 0.05  # ... a slow running mean of the accepted scores
_KEY_CONTEXT = 1.0  # key patch = box grown by this many box sizes on each side


class KalmanAssisted(SingleTracker):
    """Wrap a single-object tracker with a Kalman filter that predicts through occlusions.

    Parameters
    ----------
    tracker : SingleTracker or str
        The inner tracker, or its name in
        :data:`livetrack.track.single.registry.SINGLE_TRACKERS` (built with ``tracker_params``).
    model : str
        Motion model of the box centre and size: ``"cv"`` (constant velocity, discrete
        white-noise acceleration) or ``"ca"`` (constant acceleration, discrete white-noise
        jerk); Bar-Shalom et al. 2001, section 6.3.
    min_score : float
        Absolute floor of the inner tracker's score for a measurement to be accepted.
    relative_score : float
        A measurement also needs a score of at least this fraction of the running mean of
        the accepted scores, which makes the test independent of each tracker's score scale
        (0 disables).
    score_memory : float
        Weight of the newest accepted score in that running mean, in ``(0, 1]``.
    gate : float or None
        While coasting, a measurement is accepted only if the squared Mahalanobis distance of
        its centre from the prediction is at most this (chi-square with 2 degrees of freedom:
        13.8 keeps 99.9 % of true re-detections).  ``None`` disables the gate.
    verify : callable or None
        ``verify(image, box) -> float`` appearance similarity in ``[0, 1]`` that a
        re-acquired measurement (after coasting) must reach ``verify_threshold`` with;
        ``None`` uses the :class:`~livetrack.track.single.appearance.Appearance` similarity with the key patch, the target at
        the last confident frame.  A given ``verify`` must also pass for the key patch to be
        refreshed.
    verify_threshold : float
        Similarity a re-acquisition needs (0 accepts any).
    size_tolerance : float
        A re-acquired measurement's width and height must lie within this factor of the
        predicted (held) size; a box clipped by the image border or shrunk onto a fragment
        is not the reappearing target.
    relocate_after : int
        While coasting, the inner tracker is moved to the prediction when it reports no
        target or strays more than half a box from the prediction, and in any case from
        this many coasted frames on (a brief dip of the score leaves it alone).
    max_coast : int
        Report ``ok=True`` for at most this many consecutive predicted frames; afterwards
        (and whenever the prediction has left the image) ``ok`` is False.
    hold_size : bool
        While coasting, freeze the box size (zero its rates): occlusions shrink the
        measured boxes just before the target disappears, and a size trend extrapolated
        over many frames is rarely right.
    process_noise : float, (float, float) or None
        Standard deviation of the driving noise of the centre and of the size, in box sizes
        per frame squared (``"cv"``: white acceleration) or cubed (``"ca"``: white jerk); see
        :class:`~livetrack.track.kalman.BatchKalman`.  ``None``: :data:`DEFAULT_PROCESS_NOISE`
        of the model, low values that let a prediction run straight through a long
        occlusion (a CA filter with a noisy acceleration estimate diverges quadratically).
    measurement_noise : float or (float, float)
        Standard deviation of the inner tracker's error on the centre and the size, in box
        sizes.
    output : str
        ``"measurement"`` reports the inner tracker's box when it is accepted (most accurate
        for a good tracker); ``"filtered"`` reports the corrected Kalman estimate.
    tracker_params : dict or None
        Keyword arguments for the inner tracker when ``tracker`` is a name.

    Attributes
    ----------
    inner : SingleTracker
        The wrapped tracker.
    kf : BatchKalman
        The filter (one row).
    coasting : int
        Consecutive frames without an accepted measurement (0 while tracking).
    last_inner : TrackResult or None
        The inner tracker's own answer in the last frame.
    last_reason : str
        Why the last measurement was accepted or rejected (e.g. ``"score 0.21 < 0.35"``).
    threshold : float
        The score the next measurement needs.
    last_similarity : float or None
        The ``verify`` value of the last re-acquisition attempt.

    Raises
    ------
    ConfigError
        For an unknown model or tracker name, or an out-of-range parameter.
    ModelError
        When ``tracker`` names a registered tracker whose module is missing.
    """

    #: registry name with the default inner tracker; instances are named ``kalman_<inner>``
    name = "kalman_dcf"

    def __init__(
        self,
        tracker: SingleTracker | str = "dcf",
        model: str = "cv",
        min_score: float = 0.0,
        relative_score: float = 0.35,
        score_memory: float = 0.3,
        gate: float | None = 13.8,
        verify: Callable[[np.ndarray, np.ndarray], float] | None = None,
        verify_threshold: float = 0.5,
        size_tolerance: float = 1.5,
        relocate_after: int = 3,
        max_coast: int = 25,
        hold_size: bool = True,
        process_noise: float | tuple[float, float] | None = None,
        measurement_noise: float | tuple[float, float] = (0.1, 0.2),
        output: str = "measurement",
        tracker_params: dict[str, Any] | None = None,
    ) -> None:
        super().__init__()
        if model not in ASSIST_MODELS:
            known = ", ".join(ASSIST_MODELS)
            hint = " (a multi-object model)" if model in MOTION_MODELS else ""
            raise ConfigError(f"KalmanAssisted: model={model!r}{hint} is not one of: {known}")
        checks = [
            (0.0 <= min_score <= 1.0, f"min_score={min_score} must lie in [0, 1]"),
            (0.0 <= relative_score <= 1.0, f"relative_score={relative_score} must lie in [0, 1]"),
            (0.0 < score_memory <= 1.0, f"score_memory={score_memory} must lie in (0, 1]"),
            (gate is None or gate > 0, f"gate={gate} must be positive or None"),
            (0.0 <= verify_threshold <= 1.0,
             f"verify_threshold={verify_threshold} must lie in [0, 1]"),
            (size_tolerance >= 1.0, f"size_tolerance={size_tolerance} must be >= 1"),
            (isinstance(relocate_after, int) and relocate_after >= 1,
             f"relocate_after={relocate_after!r} must be an int >= 1"),
            (isinstance(max_coast, int) and max_coast >= 0,
             f"max_coast={max_coast!r} must be an int >= 0"),
            (output in ("measurement", "filtered"),
             f"output={output!r} must be 'measurement' or 'filtered'"),
            (verify is None or callable(verify), "verify must be a callable or None"),
        ]
        for ok, message in checks:
            if not ok:
                raise ConfigError(f"KalmanAssisted: {message}")
        self.inner = build_single_tracker(tracker, tracker_params, "KalmanAssisted")
        self.name = f"kalman_{self.inner.name or type(self.inner).__name__}"
        self.model = model
        self.min_score = float(min_score)
        self.relative_score = float(relative_score)
        self.score_memory = float(score_memory)
        self.gate = None if gate is None else float(gate)
        self.verify = verify
        self.verify_threshold = float(verify_threshold)
        self.size_tolerance = float(size_tolerance)
        self.relocate_after = int(relocate_after)
        self.max_coast = int(max_coast)
        self.hold_size = bool(hold_size)
        self.output = output
        if process_noise is None:
            process_noise = DEFAULT_PROCESS_NOISE[model]
        self._kf_args = dict(model=model, process_noise=process_noise,
                             measurement_noise=measurement_noise, size_scaled=True, size="wh")
        self.kf = BatchKalman(**self._kf_args)
        self.coasting = 0
        self.last_inner: TrackResult | None = None
        self.last_reason = ""
        self.last_similarity: float | None = None
        self._mean_score: float | None = None
        self._key_mean: float | None = None
        self._history: deque[tuple[np.ndarray, np.ndarray]] = deque(maxlen=MAX_REWIND)
        self._key: tuple[np.ndarray, np.ndarray, Appearance] | None = None  # patch, box, look
        self._shape: tuple[int, ...] = ()

    # ------------------------------------------------------------------ state
    @property
    def threshold(self) -> float:
        """Score the next measurement needs: ``max(min_score, relative_score * mean)``."""
        if self._mean_score is None:
            return self.min_score
        return max(self.min_score, self.relative_score * self._mean_score)

    @property
    def predicted_box(self) -> np.ndarray:
        """The filter's current box estimate ``(4,)`` float32 ``xyxy``."""
        return self.kf.boxes()[0].astype(np.float32)

    @property
    def velocity(self) -> np.ndarray:
        """Estimated centre velocity ``(2,)`` in pixels per frame."""
        return self.kf.x[0, 4:6].astype(np.float32)

    # -------------------------------------------------------------- interface
    def _init(self, image: np.ndarray, box: np.ndarray) -> None:
        self.inner.init(image, box)
        self.kf = BatchKalman(**self._kf_args)
        self.kf.initiate(xyxy_to_z(box[None]))
        self.coasting = 0
        self.last_inner = None
        self.last_reason = "initialised"
        self.last_similarity = None
        self._mean_score = None
        self._key_mean = None
        self._history.clear()
        self._shape = image.shape
        self._store_key(image, box)

    def _update(self, image: np.ndarray) -> TrackResult:
        if image.shape != self._shape:
            raise ModelError(
                f"KalmanAssisted: frame shape {image.shape} differs from the initial "
                f"{self._shape}; call init() again for a new source"
            )
        self._history.append((self.kf.x.copy(), self.kf.P.copy()))
        self.kf.predict()
        pred = self.predicted_box
        r = self.inner.update(image)
        self.last_inner = r
        accepted, reason = self._judge(image, r, pred)
        self.last_reason = reason
        if accepted:
            box = np.asarray(r.box, np.float32).reshape(4)
            self.kf.update(np.array([0]), xyxy_to_z(box[None]))
            score = float(r.score)
            # the key appearance follows the target while the score stays near its slow
            # running mean (not while it sinks, e.g. into an occlusion)
            confident = self._key_mean is None or score >= _KEY_SCORE * self._key_mean
            m = self.score_memory
            self._mean_score = score if self._mean_score is None else (
                (1.0 - m) * self._mean_score + m * score)
            self._key_mean = score if self._key_mean is None else (
                (1.0 - _KEY_MEMORY) * self._key_mean + _KEY_MEMORY * score)
            self.coasting = 0
            if confident and (self.verify is None
                              or self._similarity(image, box) >= self.verify_threshold):
                self._store_key(image, box)
            if self.output == "filtered":
                box = self.predicted_box
            return TrackResult(box, score, True)
        self.coasting += 1
        if self.coasting == 1 and self.hold_size:
            self._freeze_size()
            pred = self.predicted_box
        inside = self._visible(pred)
        if inside and self._should_relocate(r, pred):
            self._relocate(image, pred)
        base = self._mean_score if self._mean_score is not None else float(r.score)
        score = float(np.clip(base * 0.9**self.coasting, 0.0, 1.0))
        return TrackResult(pred, score, bool(inside and self.coasting <= self.max_coast))

    # --------------------------------------------------------------- helpers
    def relock(self, image: np.ndarray, box: np.ndarray, keep_motion: bool = True) -> None:
        """Restart the inner tracker on ``box`` of ``image`` (a re-detection found elsewhere).

        Parameters
        ----------
        image : np.ndarray
            The current frame (the one last passed to :meth:`update`).
        box : np.ndarray
            The target's ``xyxy`` box in it.
        keep_motion : bool
            Correct the filter with ``box`` and keep its velocity (the target reappeared
            where it was expected); False restarts the filter at rest (it came back
            elsewhere, e.g. re-entering the view from another side).
        """
        from livetrack.motion.base import as_uint8_image
        from livetrack.track.single.base import check_box

        image = as_uint8_image(image, "KalmanAssisted.relock")
        b = check_box(box, image.shape, "KalmanAssisted.relock")
        if len(self.kf) == 0 or self._key is None:
            self._init(image, b)
            self._initialised = True
            return
        # Restart the inner tracker from the clean key appearance placed on the new box (the
        # current view may still be partly occluded or slightly misaligned).
        self._relocate(image, b, force_init=True)
        if keep_motion:
            self.kf.update(np.array([0]), xyxy_to_z(b[None]))
        else:
            self.kf = BatchKalman(**self._kf_args)
            self.kf.initiate(xyxy_to_z(b[None]))
        self.coasting = 0
        self.last_reason = "re-locked"

    def mark_lost(self, rewind: int = 0) -> None:
        """Declare the target lost from outside (e.g. an appearance check of the caller).

        The wrapper coasts from now on: the next measurements must pass the gate and the
        verification to be accepted, and the inner tracker is moved to the prediction.

        Parameters
        ----------
        rewind : int
            The last ``rewind`` accepted measurements (this frame's included) were wrong:
            the filter is restored to its state before them and predicted over those frames
            instead, so that they do not bend the motion estimate (at most
            :data:`MAX_REWIND` frames).
        """
        k = min(int(rewind), len(self._history))
        if k > 0:
            x, P = self._history[-k]
            self.kf.x, self.kf.P = x.copy(), P.copy()
        if self.coasting == 0:
            self.coasting = 1
            if self.hold_size:
                self._freeze_size()
        for _ in range(k):
            self.kf.predict()
        self.last_reason = "declared lost"

    def _judge(self, image: np.ndarray, r: TrackResult, pred: np.ndarray) -> tuple[bool, str]:
        if not r.ok:
            return False, "the inner tracker reports no target"
        box = np.asarray(r.box, np.float64).reshape(-1)
        if box.size != 4 or not np.all(np.isfinite(box)) or box[2] <= box[0] or box[3] <= box[1]:
            return False, "the inner tracker returned an invalid box"
        thr = self.threshold
        if float(r.score) < thr:
            return False, f"score {float(r.score):.2f} < {thr:.2f}"
        if self.coasting == 0:
            return True, f"score {float(r.score):.2f}"
        if self.gate is not None:
            z = xyxy_to_z(box[None])[0]
            s = self.kf.innovation_var()[0]
            d2 = float(((z[:2] - self.kf.x[0, :2]) ** 2 / s[:2]).sum())
            if d2 > self.gate:
                return False, f"gated: squared distance {d2:.1f} > {self.gate:.1f} from the prediction"
        pw, ph = float(pred[2] - pred[0]), float(pred[3] - pred[1])
        bw, bh = float(box[2] - box[0]), float(box[3] - box[1])
        tol = self.size_tolerance
        if not (pw / tol <= bw <= pw * tol and ph / tol <= bh <= ph * tol):
            return False, f"size {bw:.0f}x{bh:.0f} is not within {tol:g}x of the predicted " \
                          f"{pw:.0f}x{ph:.0f}"
        sim = self._similarity(image, box.astype(np.float32))
        self.last_similarity = sim
        if sim < self.verify_threshold:
            return False, f"appearance {sim:.2f} < {self.verify_threshold:.2f}"
        return True, f"re-acquired: appearance {sim:.2f}"

    def _similarity(self, image: np.ndarray, box: np.ndarray) -> float:
        if self.verify is not None:
            return float(self.verify(image, box))
        if self._key is None:
            return 1.0
        return self._key[2].similarity(image, box)[0]

    def _store_key(self, image: np.ndarray, box: np.ndarray) -> None:
        """Keep the target with its surroundings for relocation, and its appearance for
        verifying re-acquisitions."""
        w, h = float(box[2] - box[0]), float(box[3] - box[1])
        grown = np.array([box[0] - _KEY_CONTEXT * w, box[1] - _KEY_CONTEXT * h,
                          box[2] + _KEY_CONTEXT * w, box[3] + _KEY_CONTEXT * h])
        x1, y1, x2, y2 = clip_region(grown, image.shape)
        bx1, by1, bx2, by2 = clip_region(box, image.shape)
        if x2 - x1 < 2 or y2 - y1 < 2 or bx2 - bx1 < 3 or by2 - by1 < 3:
            return
        origin = np.array([x1, y1], np.float64)
        self._key = (image[y1:y2, x1:x2].copy(), np.concatenate([np.asarray(box[:2]) - origin,
                                                                 np.asarray(box[2:]) - origin]),
                     Appearance(image, np.asarray(box, np.float32)))

    def _should_relocate(self, r: TrackResult, pred: np.ndarray) -> bool:
        """Move the inner tracker when it has lost the target, has wandered more than half a
        box from the prediction, or has stayed unconvincing for ``relocate_after`` frames.

        A learning tracker whose score merely dips for a frame or two is left alone:
        re-initialising it would throw away the appearance model it has adapted."""
        if not r.ok or self.coasting >= self.relocate_after:
            return True
        b = np.asarray(r.box, np.float64).reshape(-1)
        if b.size != 4 or not np.all(np.isfinite(b)):
            return True
        d = 0.5 * np.hypot(b[0] + b[2] - pred[0] - pred[2], b[1] + b[3] - pred[1] - pred[3])
        return bool(d > 0.5 * max(pred[2] - pred[0], pred[3] - pred[1]))

    def _freeze_size(self) -> None:
        """Zero the rates of the width and height (every derivative order)."""
        for order in range(1, self.kf.k):
            self.kf.x[0, 4 * order + 2:4 * order + 4] = 0.0

    def _visible(self, box: np.ndarray) -> bool:
        h, w = self._shape[:2]
        return bool(box[2] - box[0] >= 1 and box[3] - box[1] >= 1 and box[2] > 0 and box[3] > 0
                    and box[0] < w and box[1] < h)

    def _relocate(self, image: np.ndarray, pred: np.ndarray, force_init: bool = False) -> None:
        """Move the inner tracker's search to ``pred`` (see the module docstring).

        ``force_init`` skips the ``relocate`` hook: the inner tracker is re-initialised with
        the key appearance at ``pred``.
        """
        hook = getattr(self.inner, "relocate", None)
        if callable(hook) and not force_init:
            hook(pred)
            return
        if self._key is None:
            return
        patch, kbox, _ = self._key
        kw, kh = kbox[2] - kbox[0], kbox[3] - kbox[1]
        cx, cy = 0.5 * (pred[0] + pred[2]), 0.5 * (pred[1] + pred[3])
        # integer shift that puts the key box centre on the predicted centre
        ox = int(round(cx - 0.5 * (kbox[0] + kbox[2])))
        oy = int(round(cy - 0.5 * (kbox[1] + kbox[3])))
        H, W = image.shape[:2]
        ph, pw = patch.shape[:2]
        x1, y1, x2, y2 = max(0, ox), max(0, oy), min(W, ox + pw), min(H, oy + ph)
        new_box = np.array([ox + kbox[0], oy + kbox[1], ox + kbox[0] + kw, oy + kbox[1] + kh],
                           np.float32)
        clipped = np.array([max(new_box[0], 0), max(new_box[1], 0), min(new_box[2], W),
                            min(new_box[3], H)], np.float32)
        if x2 - x1 < 2 or y2 - y1 < 2 or clipped[2] - clipped[0] < 1 or clipped[3] - clipped[1] < 1:
            return
        canvas = image.copy()
        canvas[y1:y2, x1:x2] = patch[y1 - oy:y2 - oy, x1 - ox:x2 - ox]
        self.inner.init(canvas, clipped)

