"""The lock / track / recover machine for one chosen target (seed thesis, section 3.2).

One job: follow *one* target through a live video, acquiring it automatically,
tracking it cheaply, and getting it back after it was lost::

              confirmed after n frames                lost for k frames
   LOCKING ---------------------------------> TRACKING -----------------> RECOVERY
      ^      (or init(image, box))               ^                            |
      |                                          +---- re-locked: appearance -+
      +----------------------- timeout: not re-found --------------------------+

* **LOCKING** -- automatic target acquisition.  The moving objects of a
  background-subtraction detector (:class:`livetrack.detect.motion.MotionDetector`)
  are candidates; a candidate is confirmed when it persists over ``lock_frames``
  consecutive frames with box overlap (IoU) continuity, clear of the image border
  (the data-association view of track initiation, Bar-Shalom et al. 2001).
  :meth:`TargetTracker.init` locks on a given box instead.
* **TRACKING** -- the wrapped single-object tracker's cheap local search, inside a
  :class:`~livetrack.track.single.kalman_assist.KalmanAssisted` wrapper whose
  Kalman filter predicts the box and rides out short drop-outs.  The stored
  appearance (a template and a colour histogram) adapts slowly while the match
  is good; when the tracked box stops looking like it (``drift_threshold``) the
  local tracker has drifted onto something else even if its own score is high,
  and the filter is rewound to before the drift.
* **RECOVERY** -- after ``lost_frames`` frames without an accepted measurement or
  with a drifted box (or as soon as the prediction leaves the image).  The filter
  keeps predicting and
  the wrapper keeps moving the local tracker to the prediction; in addition the
  stored appearance is searched in a window around the prediction that grows
  with every frame and, after ``window_frames`` frames (or when the prediction
  is outside the image), over the whole frame at low resolution, and around
  every moving object the detector reports.  The target is re-locked when a
  candidate's appearance similarity reaches ``relock_threshold``.  After
  ``recovery_timeout`` frames the machine returns to LOCKING.

Appearance similarity (:class:`~livetrack.track.single.appearance.Appearance`) is
the geometric mean of the masked zero-mean normalised cross-correlation with the
stored template (Lewis, "Fast normalized cross-correlation", Vision Interface
1995) and the Bhattacharyya coefficient of kernel-masked colour histograms
(Comaniciu, Ramesh & Meer, "Kernel-based object tracking", IEEE TPAMI 25(5),
2003), after a 1-pixel blur.  On the synthetic scenes the same object scores at
least 0.75 and different objects at most 0.35 (``relock_threshold`` 0.65,
``drift_threshold`` 0.4).

Every :class:`TargetResult` carries the state, the confidence and a reason (the
transition's reason on the frame it happens, otherwise what the state is doing);
:attr:`TargetTracker.transitions` keeps the history.

Examples
--------
>>> from livetrack.synth import SyntheticScene
>>> scene = SyntheticScene(n_frames=40, n_objects=1, seed=1, enter_leave=False, empty_frames=5)
>>> image, truth = scene.render(10)
>>> tt = TargetTracker("ncc")
>>> tt.init(image, truth.boxes[0]).reason
'locked on the given box'
>>> r = tt.update(scene.render(11)[0])
>>> r.state.value, r.ok
('tracking', True)
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

import numpy as np

from livetrack.detect.motion import MotionDetector
from livetrack.errors import ConfigError, ModelError
from livetrack.motion.base import as_uint8_image
from livetrack.track.assignment import iou_matrix
from livetrack.track.single.appearance import Appearance
from livetrack.track.single.base import SingleTracker, check_box, clip_box
from livetrack.track.single.kalman_assist import ASSIST_MODELS, KalmanAssisted
from livetrack.track.single.registry import build_single_tracker
from livetrack.types import (
    TRACK_LOST,
    TRACK_RECOVERED,
    TRACK_STARTED,
    Detections,
    Event,
    Frame,
    Tracks,
    TrackState,
)

__all__ = ["TargetResult", "TargetStage", "TargetTracker", "Transition"]

_CORE = 0.7  # the search template is the central 70 % of the box (see Appearance.search)
_MIN_SEARCH_PX = 6  # the low-resolution search keeps the core template at least this big
_MAX_DETECTIONS = 8  # detections examined per frame in recovery (largest first)
_MIN_INSIDE = 0.95  # a re-lock candidate has at least this fraction of its box in the image


@dataclass(frozen=True, slots=True)
class TargetResult:
    """What :meth:`TargetTracker.update` reports for one frame.

    Attributes
    ----------
    box : np.ndarray
        ``(4,)`` float32 ``xyxy``: the tracked box (TRACKING), the Kalman prediction
        (RECOVERY; it may lie partly or wholly outside the image), the leading candidate
        or zeros (LOCKING).
    score : float
        Confidence in ``[0, 1]``: the tracker's score while tracking, a decaying value while
        predicting, the candidate's progress ``seen / lock_frames`` while locking.
    ok : bool
        True when ``box`` is a current estimate of the target (state TRACKING).
    state : TrackState
        State after this frame.
    reason : str
        The reason of the transition made on this frame (e.g. ``"lost: score 0.21 < 0.35
        for 3 frames"``), otherwise what the state is doing (e.g. ``"tracking: score 0.91"``).
    frame : int
        0-based index of the frame (counted by the tracker, or the :class:`Frame`'s index).
    changed : bool
        True when a transition happened on this frame.
    """

    box: np.ndarray
    score: float
    ok: bool
    state: TrackState
    reason: str
    frame: int
    changed: bool = False


@dataclass(frozen=True, slots=True)
class Transition:
    """One state change of the machine: ``before -> after`` at ``frame``, with its reason."""

    frame: int
    before: TrackState
    after: TrackState
    reason: str


class TargetTracker:
    """Lock onto one target, track it, and recover it after occlusion or exit.

    Parameters
    ----------
    tracker : str, SingleTracker or callable
        The local tracker: a name of
        :data:`livetrack.track.single.registry.SINGLE_TRACKERS` (built with
        ``tracker_params``), a :class:`SingleTracker` instance, or a factory (a class or a
        function with no arguments) that returns one.
    detector : MotionDetector or None
        Moving-object detector for automatic locking and for recovery candidates.  It sees
        every frame (its background model learns online).  ``None``: no detector until
        :meth:`update` needs one to lock automatically, when a default
        :class:`~livetrack.detect.motion.MotionDetector` is built.
    model : str
        Kalman motion model of the target: ``"cv"`` or ``"ca"``.
    lock_frames : int
        A detection is confirmed as the target after persisting this many consecutive
        frames.
    lock_iou : float
        Overlap (IoU) a detection needs with the candidate's previous box to continue it.
    lock_margin : float
        A candidate is confirmed only when its box is at least this many pixels inside the
        image (objects still entering through the border are not locked half-seen; an
        object cut by the border for good is not locked automatically either: use
        :meth:`init` or ``lock_margin=-1``).
    lock_motion : float
        A candidate is confirmed only when its centre has moved at least this many pixels
        since it was first seen (a static false detection, e.g. a ghost, is not locked).
    lost_frames : int
        Frames in a row without an accepted measurement before TRACKING turns to RECOVERY.
    min_score : float
        Absolute score the local tracker needs (see
        :class:`~livetrack.track.single.kalman_assist.KalmanAssisted`).
    relative_score : float
        Score the local tracker needs relative to its running mean.
    relock_threshold : float
        Appearance similarity in ``[0, 1]`` a candidate needs to be re-locked.
    drift_threshold : float
        While tracking, a box whose appearance similarity stays below this for
        ``lost_frames`` frames means the local tracker has drifted off the target (some
        trackers keep a confident score on the background): the machine turns to RECOVERY.
        0 disables the check.
    recovery_timeout : int
        Frames of RECOVERY before giving up and returning to LOCKING.
    window_frames : int
        Frames of the growing local window search before the whole frame is searched.
    window_growth : float
        The search window's half-size grows by this many box sizes per recovery frame (from
        one box size).
    lowres_width : int
        Image width of the whole-frame search (the frame is downscaled to it).
    appearance_rate : float
        Learning rate of the stored appearance while tracking well (0 keeps the first one).
    tracker_params : dict or None
        Constructor arguments of the local tracker when ``tracker`` is a name.

    Attributes
    ----------
    state : TrackState
        Current state.
    transitions : list[Transition]
        Every state change so far, oldest first.
    kalman : KalmanAssisted or None
        The local tracker in its Kalman wrapper (None before the first lock).

    Raises
    ------
    ConfigError
        For an out-of-range parameter or an unknown tracker name.
    """

    def __init__(
        self,
        tracker: str | SingleTracker | Callable[[], SingleTracker] = "dcf",
        detector: MotionDetector | None = None,
        model: str = "cv",
        lock_frames: int = 5,
        lock_iou: float = 0.3,
        lock_margin: float = 2.0,
        lock_motion: float = 2.0,
        lost_frames: int = 3,
        min_score: float = 0.0,
        relative_score: float = 0.35,
        relock_threshold: float = 0.65,
        drift_threshold: float = 0.4,
        recovery_timeout: int = 75,
        window_frames: int = 15,
        window_growth: float = 0.5,
        lowres_width: int = 160,
        appearance_rate: float = 0.02,
        tracker_params: dict[str, Any] | None = None,
    ) -> None:
        checks = [
            (model in ASSIST_MODELS, f"model={model!r} is not one of {ASSIST_MODELS}"),
            (isinstance(lock_frames, int) and lock_frames >= 1,
             f"lock_frames={lock_frames!r} must be an int >= 1"),
            (0.0 < lock_iou <= 1.0, f"lock_iou={lock_iou} must lie in (0, 1]"),
            (np.isfinite(lock_margin), f"lock_margin={lock_margin} must be a finite number"),
            (lock_motion >= 0, f"lock_motion={lock_motion} must be >= 0"),
            (isinstance(lost_frames, int) and lost_frames >= 1,
             f"lost_frames={lost_frames!r} must be an int >= 1"),
            (0.0 <= relock_threshold <= 1.0,
             f"relock_threshold={relock_threshold} must lie in [0, 1]"),
            (0.0 <= drift_threshold <= 1.0,
             f"drift_threshold={drift_threshold} must lie in [0, 1]"),
            (isinstance(recovery_timeout, int) and recovery_timeout >= 1,
             f"recovery_timeout={recovery_timeout!r} must be an int >= 1"),
            (isinstance(window_frames, int) and window_frames >= 0,
             f"window_frames={window_frames!r} must be an int >= 0"),
            (window_growth >= 0, f"window_growth={window_growth} must be >= 0"),
            (isinstance(lowres_width, int) and lowres_width >= 16,
             f"lowres_width={lowres_width!r} must be an int >= 16"),
            (0.0 <= appearance_rate < 1.0, f"appearance_rate={appearance_rate} must lie in [0, 1)"),
            (detector is None or isinstance(detector, MotionDetector),
             f"detector must be a MotionDetector or None, got {type(detector).__name__}"),
        ]
        for ok, message in checks:
            if not ok:
                raise ConfigError(f"TargetTracker: {message}")
        self._inner = self._make_inner(tracker, tracker_params)
        self.detector = detector
        self.model = model
        self.lock_frames = lock_frames
        self.lock_iou = float(lock_iou)
        self.lock_margin = float(lock_margin)
        self.lock_motion = float(lock_motion)
        self.lost_frames = lost_frames
        self.min_score = float(min_score)
        self.relative_score = float(relative_score)
        self.relock_threshold = float(relock_threshold)
        self.drift_threshold = float(drift_threshold)
        self.recovery_timeout = recovery_timeout
        self.window_frames = window_frames
        self.window_growth = float(window_growth)
        self.lowres_width = lowres_width
        self.appearance_rate = float(appearance_rate)
        self.state = TrackState.LOCKING
        self.transitions: list[Transition] = []
        self.kalman: KalmanAssisted | None = None
        self._appearance: Appearance | None = None
        self._frame = -1
        self._recovery_age = 0
        self._drift = 0
        self._sim_cache: tuple[Any, float] = (None, 0.0)
        self._shape: tuple[int, ...] = ()
        self._chains = np.zeros((0, 4), np.float64)  # LOCKING candidates: last boxes
        self._chain_first = np.zeros((0, 2), np.float64)  # their first centres
        self._chain_count = np.zeros(0, np.int64)
        self._last_box = np.zeros(4, np.float32)
        self._last_score = 0.0

    # ------------------------------------------------------------------ setup
    @staticmethod
    def _make_inner(tracker: Any, params: dict[str, Any] | None) -> SingleTracker:
        if isinstance(tracker, str | SingleTracker):
            return build_single_tracker(tracker, params, "TargetTracker")
        if callable(tracker):
            if params:
                raise ConfigError(
                    "TargetTracker: tracker_params apply only when the tracker is given by name"
                )
            built = tracker()
            if not isinstance(built, SingleTracker):
                raise ConfigError(
                    f"TargetTracker: the tracker factory returned {type(built).__name__}, "
                    "not a SingleTracker"
                )
            return built
        raise ConfigError(
            "TargetTracker: tracker must be a registry name, a SingleTracker or a factory, "
            f"got {type(tracker).__name__}"
        )

    def reset(self) -> None:
        """Forget the target and return to LOCKING (the detector keeps its background)."""
        self._move(TrackState.LOCKING, "reset")
        self.kalman = None
        self._appearance = None
        self._drop_chains()

    # -------------------------------------------------------------- interface
    def init(self, image: np.ndarray | Frame, box: np.ndarray | tuple | list,
             detections: Detections | None = None) -> TargetResult:
        """Lock on the target inside ``box`` (``xyxy``) of ``image``; the state becomes TRACKING.

        The frame also goes to the detector (when there is one and ``detections``
        were not given: the detector learns from every frame), so call
        :meth:`update` from the next frame on.
        """
        image, _ = self._frame_of(image)
        b = check_box(box, image.shape, "TargetTracker.init")
        if self.detector is not None and detections is None:
            self.detector.detect(image)
        self._lock(image, b, keep_motion=False)
        return self._result(b, 1.0, "locked on the given box")

    def update(self, image: np.ndarray | Frame,
               detections: Detections | None = None) -> TargetResult:
        """Process the next frame and return the target's box, state, confidence and reason.

        Parameters
        ----------
        image : np.ndarray or Frame
            The frame.
        detections : Detections, optional
            This frame's moving objects from a detector run outside the machine
            (the pipeline's detector stage).  Without them the machine's own
            ``detector`` sees the frame (one is built when locking needs it).
        """
        image, _ = self._frame_of(image)
        if detections is None:
            if self.detector is None and self.state is TrackState.LOCKING:
                self.detector = MotionDetector()
            detections = self.detector.detect(image) if self.detector is not None else None
        if self.state is TrackState.LOCKING:
            return self._step_locking(image, detections)
        if self.state is TrackState.TRACKING:
            return self._step_tracking(image)
        return self._step_recovery(image, detections)

    # ---------------------------------------------------------------- states
    def _step_locking(self, image: np.ndarray, detections: Detections | None) -> TargetResult:
        dets = np.zeros((0, 4)) if detections is None else detections.xyxy.astype(np.float64)
        n_old = len(self._chains)
        matched_chain = np.full(len(dets), -1)
        if n_old and len(dets):
            iou = iou_matrix(self._chains, dets)
            # greedy one-to-one matching by decreasing IoU
            pairs = np.argwhere(iou >= self.lock_iou)
            pairs = pairs[np.argsort(-iou[pairs[:, 0], pairs[:, 1]], kind="stable")]
            used_c, used_d = set(), set()
            for c, d in pairs:
                if c not in used_c and d not in used_d:
                    used_c.add(c)
                    used_d.add(d)
                    matched_chain[d] = c
        centres = 0.5 * (dets[:, :2] + dets[:, 2:])
        first, count = centres.copy(), np.ones(len(dets), np.int64)
        cont = np.flatnonzero(matched_chain >= 0)
        first[cont] = self._chain_first[matched_chain[cont]]
        count[cont] = self._chain_count[matched_chain[cont]] + 1
        chains = dets
        self._chains, self._chain_first, self._chain_count = chains, first, count
        if not len(chains):
            return self._result(np.zeros(4, np.float32), 0.0, "locking: no moving object")
        h, w = image.shape[:2]
        m = self.lock_margin
        clear = ((chains[:, 0] >= m) & (chains[:, 1] >= m) & (chains[:, 2] <= w - m)
                 & (chains[:, 3] <= h - m))
        moved = np.hypot(*(centres - first).T) >= self.lock_motion
        area = (chains[:, 2] - chains[:, 0]) * (chains[:, 3] - chains[:, 1])
        ready = np.flatnonzero(clear & moved & (count >= self.lock_frames))
        if len(ready):
            best = ready[np.lexsort((-area[ready], -count[ready]))[0]]
            box = chains[best].astype(np.float32)
            self._drop_chains()
            self._lock(image, box, keep_motion=False)
            return self._result(box, 1.0, f"confirmed after {int(count[best])} frames "
                                          f"(IoU >= {self.lock_iou:.2f}, {len(chains)} candidates)")
        lead = int(np.lexsort((-area, -count))[0])
        return self._result(chains[lead].astype(np.float32),
                            float(count[lead]) / self.lock_frames,
                            f"locking: {len(chains)} candidates, best seen "
                            f"{int(count[lead])}/{self.lock_frames} frames")

    def _step_tracking(self, image: np.ndarray) -> TargetResult:
        assert self.kalman is not None and self._appearance is not None
        r = self.kalman.update(image)
        if self.kalman.coasting == 0:
            sim = self._similarity(image, r.box)
            if sim >= self.relock_threshold:
                self._appearance.blend(image, r.box, self.appearance_rate)
            self._drift = self._drift + 1 if sim < self.drift_threshold else 0
            if self._drift >= self.lost_frames:
                self.kalman.mark_lost(rewind=self._drift)  # the drifted boxes were not it
                self._enter_recovery()
                return self._result(self.kalman.predicted_box, r.score * 0.5,
                                    f"lost: appearance {sim:.2f} < "
                                    f"{self.drift_threshold:.2f} for {self.lost_frames} frames")
            return self._result(r.box, r.score, f"tracking: score {r.score:.2f}, "
                                                f"appearance {sim:.2f}")
        if not self._in_view(r.box):
            self._enter_recovery()
            return self._result(r.box, r.score, "lost: the prediction left the image")
        if self.kalman.coasting >= self.lost_frames:
            why = self.kalman.last_reason
            self._enter_recovery()
            return self._result(r.box, r.score, f"lost: {why} for {self.lost_frames} frames")
        return self._result(r.box, r.score, f"tracking: predicting ({self.kalman.last_reason}, "
                                            f"{self.kalman.coasting}/{self.lost_frames})")

    def _step_recovery(self, image: np.ndarray, detections: Detections | None) -> TargetResult:
        assert self.kalman is not None and self._appearance is not None
        self._recovery_age += 1
        t = self._recovery_age
        r = self.kalman.update(image)
        if self.kalman.coasting == 0:  # the local tracker re-found it at the prediction
            sim = self.kalman.last_similarity or 0.0
            self._move(TrackState.TRACKING, f"re-locked: appearance {sim:.2f} (local tracker "
                                             f"at the prediction, after {t} frames)")
            return self._result(r.box, r.score, self.transitions[-1].reason)
        pred = np.asarray(r.box, np.float64)
        best, where = self._search(image, pred, t, detections)
        if best is not None and best[0] >= self.relock_threshold:
            score, box = best
            c_pred, c_box = 0.5 * (pred[:2] + pred[2:]), 0.5 * (box[:2] + box[2:])
            near = np.hypot(*(c_box - c_pred)) <= 2.0 * max(pred[2] - pred[0], pred[3] - pred[1])
            box = box.astype(np.float32)
            self._lock(image, box, keep_motion=bool(near), relock=True)
            self._move(TrackState.TRACKING, f"re-locked: appearance {score:.2f} ({where}, "
                                             f"after {t} frames)")
            return self._result(box, score, self.transitions[-1].reason)
        if t >= self.recovery_timeout:
            self._move(TrackState.LOCKING, f"timeout: not re-found in {t} frames")
            self._drop_chains()
            return self._result(pred.astype(np.float32), 0.0, self.transitions[-1].reason)
        seen = "none" if best is None else f"{best[0]:.2f}"
        return self._result(pred.astype(np.float32), r.score,
                            f"recovery: predicting, {where} search (best appearance {seen}), "
                            f"{t}/{self.recovery_timeout} frames")

    # -------------------------------------------------------------- recovery
    def _search(self, image: np.ndarray, pred: np.ndarray, t: int,
                detections: Detections | None) -> tuple[tuple[float, np.ndarray] | None, str]:
        """Best ``(appearance, box)`` among the candidates of this recovery frame."""
        app = self._appearance
        assert app is not None and self.kalman is not None
        h, w = image.shape[:2]
        bw, bh = float(pred[2] - pred[0]), float(pred[3] - pred[1])
        size = (bw, bh)
        side = max(bw, bh)
        half = side * (1.0 + self.window_growth * t)
        cx, cy = 0.5 * (pred[0] + pred[2]), 0.5 * (pred[1] + pred[3])
        window = np.array([cx - half, cy - half, cx + half, cy + half])
        local = t <= self.window_frames and self._in_view(pred)
        if local:
            region, scale, where = window, 1.0, "window"
        else:
            region = np.array([0.0, 0.0, w, h])
            scale = min(1.0, max(self.lowres_width / w, _MIN_SEARCH_PX / (_CORE * min(bw, bh))))
            where = "whole-frame"
        boxes = app.search(image, region, size, scale)
        if scale < 1.0:  # refine the low-resolution peaks at full resolution
            r = 1.0 / scale + 2.0
            boxes = [b for box in boxes
                     for b in app.search(image, box + np.array([-r, -r, r, r]), size, 1.0)[:1]]
        if detections is not None and len(detections):
            d = detections.xyxy.astype(np.float64)
            if local:  # only the detections that overlap the window
                d = d[(d[:, 2] > window[0]) & (d[:, 0] < window[2]) & (d[:, 3] > window[1])
                      & (d[:, 1] < window[3])]
            d = d[np.argsort(-(d[:, 2] - d[:, 0]) * (d[:, 3] - d[:, 1]))[:_MAX_DETECTIONS]]
            pad = np.array([-bw, -bh, bw, bh]) * 0.5
            for det in d:
                boxes += app.search(image, det + pad, size, 1.0)[:1]
            if len(d):
                where += " + detections"
        best: tuple[float, np.ndarray] | None = None
        for box in boxes:
            inside = clip_box(box, image.shape)
            area = (box[2] - box[0]) * (box[3] - box[1])
            if (inside[2] - inside[0]) * (inside[3] - inside[1]) < _MIN_INSIDE * area:
                continue  # re-lock on whole views only (not on an object still entering)
            s = app.similarity(image, box)[0]
            if best is None or s > best[0]:
                best = (s, box)
        return best, where

    # --------------------------------------------------------------- helpers
    def _frame_of(self, image: np.ndarray | Frame) -> tuple[np.ndarray, int]:
        if isinstance(image, Frame):
            self._frame = image.index
            image = image.image
        else:
            self._frame += 1
        image = as_uint8_image(image, "TargetTracker")
        if self._shape and image.shape[:2] != self._shape[:2]:
            raise ModelError(
                f"TargetTracker: frame size {image.shape[1]}x{image.shape[0]} differs from "
                f"{self._shape[1]}x{self._shape[0]}; create a new TargetTracker for a new source"
            )
        self._shape = image.shape
        return image, self._frame

    def _lock(self, image: np.ndarray, box: np.ndarray, keep_motion: bool,
              relock: bool = False) -> None:
        """Start (or restart) the local tracker and, on a fresh lock, learn the appearance."""
        box = np.asarray(box, np.float32)
        if not relock or self._appearance is None:
            self._appearance = Appearance(image, box)
        if self.kalman is None:
            self.kalman = KalmanAssisted(
                self._inner, model=self.model, min_score=self.min_score,
                relative_score=self.relative_score, max_coast=self.recovery_timeout,
                verify=self._verify, verify_threshold=self.relock_threshold,
            )
        if relock:
            self.kalman.relock(image, box, keep_motion=keep_motion)
        else:
            self.kalman.init(image, box)
            self._move(TrackState.TRACKING, "")  # reason filled by the caller's result
        self._recovery_age = 0
        self._drift = 0

    def _verify(self, image: np.ndarray, box: np.ndarray) -> float:
        if self._appearance is None:
            return 0.0
        return self._similarity(image, box)

    def _similarity(self, image: np.ndarray, box: np.ndarray) -> float:
        """Appearance similarity of ``box``, computed once per frame and box."""
        key = (self._frame, tuple(np.asarray(box, np.float64).round(3).tolist()))
        if self._sim_cache[0] != key:
            assert self._appearance is not None
            self._sim_cache = (key, self._appearance.similarity(image, box)[0])
        return self._sim_cache[1]

    def _enter_recovery(self) -> None:
        self._recovery_age = 0
        self._drift = 0
        self._move(TrackState.RECOVERY, "")

    def _in_view(self, box: np.ndarray) -> bool:
        h, w = self._shape[:2]
        return bool(box[2] > 0 and box[3] > 0 and box[0] < w and box[1] < h)

    def _drop_chains(self) -> None:
        self._chains = np.zeros((0, 4), np.float64)
        self._chain_first = np.zeros((0, 2), np.float64)
        self._chain_count = np.zeros(0, np.int64)

    def _move(self, after: TrackState, reason: str) -> None:
        self.transitions.append(Transition(self._frame, self.state, after, reason))
        self.state = after

    def _result(self, box: np.ndarray, score: float, reason: str) -> TargetResult:
        changed = bool(self.transitions) and self.transitions[-1].frame == self._frame
        if changed and not self.transitions[-1].reason:
            last = self.transitions[-1]
            self.transitions[-1] = Transition(last.frame, last.before, last.after, reason)
        return TargetResult(
            box=np.asarray(box, np.float32).reshape(4).copy(),
            score=float(np.clip(score, 0.0, 1.0)),
            ok=self.state is TrackState.TRACKING,
            state=self.state,
            reason=reason,
            frame=self._frame,
            changed=changed,
        )


# --------------------------------------------------------------------------- pipeline stage

#: the id of the one target in the stage's Tracks
TARGET_ID = 1

_EVENTS = {
    (TrackState.LOCKING, TrackState.TRACKING): TRACK_STARTED,
    (TrackState.TRACKING, TrackState.RECOVERY): TRACK_LOST,
    (TrackState.RECOVERY, TrackState.TRACKING): TRACK_RECOVERED,
}


class TargetStage:
    """The single-target machine (or a bare single-object tracker) as a pipeline tracker stage.

    ``update(detections, image) -> Tracks`` with at most one track (id
    :data:`TARGET_ID`): TRACKING while the target is followed, RECOVERY while
    it is searched for (the predicted box), LOCKING with the leading candidate
    while none is confirmed (none when there is no candidate).  The pipeline's
    detector feeds the machine's locking and recovery, so the machine needs no
    detector of its own.  ``last_events`` reports ``track_started`` at each
    lock, ``track_lost`` and ``track_recovered``; the frame's
    :class:`TargetResult` (with its reason) is in :attr:`last_result`, and the
    pipeline copies :attr:`last_extras` (``{"target": result}``) into the frame
    result's ``extras``.

    Parameters
    ----------
    tracker : TargetTracker or SingleTracker
        The machine, or a bare single-object tracker (it then needs ``init_box``;
        its ``ok`` maps to TRACKING, a failure to RECOVERY).
    init_box : array-like, optional
        ``xyxy`` of the target on the first frame: lock on it instead of locking
        automatically.

    Examples
    --------
    >>> from livetrack.synth import SyntheticScene
    >>> scene = SyntheticScene(n_frames=3, n_objects=1, seed=1, enter_leave=False, empty_frames=0)
    >>> image, truth = scene.render(0)
    >>> stage = TargetStage(TargetTracker("ncc"), init_box=truth.boxes[0])
    >>> tracks = stage.update(Detections.empty(), image)
    >>> tracks.id.tolist(), tracks.states()[0].value, [e.kind for e in stage.last_events]
    ([1], 'tracking', ['track_started'])
    """

    def __init__(self, tracker: TargetTracker | SingleTracker,
                 init_box: np.ndarray | tuple | list | None = None) -> None:
        if not isinstance(tracker, TargetTracker | SingleTracker):
            raise ConfigError(
                f"TargetStage: expected a TargetTracker or a SingleTracker, got "
                f"{type(tracker).__name__}"
            )
        if isinstance(tracker, SingleTracker) and init_box is None:
            raise ConfigError("TargetStage: a bare single-object tracker needs init_box; use "
                              "TargetTracker for automatic locking")
        self.tracker = tracker
        self.init_box = None if init_box is None else np.asarray(init_box, np.float32)
        self.last_events: list[Event] = []
        self.last_result: TargetResult | None = None
        self.last_extras: dict[str, Any] = {}
        self.frames = 0
        self.ok_frames = 0
        self._state = TrackState.LOCKING

    @property
    def name(self) -> str:
        """The single-object tracker's registry name."""
        inner = self.tracker._inner if isinstance(self.tracker, TargetTracker) else self.tracker
        return getattr(inner, "name", type(inner).__name__)

    def update(self, detections: Detections, image: np.ndarray | None = None) -> Tracks:
        """Advance the target by one frame; at most one track."""
        if image is None:
            raise ConfigError("TargetStage.update needs the frame image")
        first = self.frames == 0
        self.frames += 1
        if isinstance(self.tracker, TargetTracker):
            if first and self.init_box is not None:
                r = self.tracker.init(image, self.init_box, detections)
            else:
                r = self.tracker.update(image, detections)
        else:
            r = self._bare(image, first)
        self.last_result = r
        self.last_extras = {"target": r}
        before, self._state = self._state, r.state
        self.last_events = []
        if (before, r.state) in _EVENTS:
            self.last_events.append(Event(_EVENTS[before, r.state], r.frame, 0.0, TARGET_ID,
                                          {"box": r.box.astype(np.float64).round(2).tolist(),
                                           "reason": r.reason}))
        elif before is not TrackState.LOCKING and r.state is TrackState.LOCKING:
            self.last_events.append(Event("track_ended", r.frame, 0.0, TARGET_ID,
                                          {"reason": r.reason}))
        self.ok_frames += int(r.ok)
        b = r.box
        if r.state is TrackState.LOCKING and not (b[2] > b[0] and b[3] > b[1]):
            return Tracks.empty()
        return Tracks(b[None], id=[TARGET_ID], state=Tracks.codes([r.state]), score=[r.score])

    def _bare(self, image: np.ndarray, first: bool) -> TargetResult:
        tracker = self.tracker
        assert isinstance(tracker, SingleTracker) and self.init_box is not None
        index = self.frames - 1
        if first:
            box = check_box(self.init_box, image.shape, "--init")
            tracker.init(image, box)
            return TargetResult(box, 1.0, True, TrackState.TRACKING, "locked on the given box",
                                index, True)
        r = tracker.update(image)
        state = TrackState.TRACKING if r.ok else TrackState.RECOVERY
        changed = state is not self._state
        reason = f"tracking: score {float(r.score):.2f}" if r.ok else "lost: the tracker failed"
        return TargetResult(np.asarray(r.box, np.float32).reshape(4), float(r.score), bool(r.ok),
                            state, reason, index, changed)
