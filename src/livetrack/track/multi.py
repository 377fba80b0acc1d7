"""Online multi-object tracker: batched Kalman prediction, gated assignment, track lifecycle.

One job: turn the detections of each frame into tracks with stable ids.  It is
the tracking-by-detection loop of SORT (Bewley et al., ICIP 2016) with the
track lifecycle of the seed thesis (section 3.2)::

    new detection --> LOCKING --(min_hits hits within lock_window frames)--> TRACKING
                         |                                                 |  ^
                   (cannot reach min_hits)                         (no match) (match: same id)
                         v                                                 v  |
                      DELETED <-----(more than max_misses frames)------ RECOVERY

* **LOCKING** (tentative): a track born from an unmatched detection must be
  matched ``min_hits`` times within its first ``lock_window`` frames to be
  confirmed; clutter rarely is.  Tentative tracks are not reported.
* **TRACKING**: confirmed and matched in this frame.
* **RECOVERY**: confirmed but unmatched.  The track coasts on its Kalman
  prediction (its covariance grows, so a Mahalanobis gate widens by itself;
  ``recovery_buffer`` widens an IoU gate too) and re-acquires the *same* id if
  a detection matches within ``max_misses`` frames (or ends at once when its
  centre leaves the frame).  Its predicted box is reported for the first
  ``report_coasting`` frames only, and only if the track has been predictable
  (running IoU of prediction and match >= ``coast_iou``) and the box lies
  inside the frame.
* **DELETED**: ended; never reported again.

Per frame (:meth:`MultiTracker.update`): predict every track with one batched
Kalman step (:class:`livetrack.track.kalman.BatchKalman`); split the
detections by score; associate the high-score ones with all tracks through a
gated optimal assignment on ``1 - IoU`` (or GIoU, centre distance,
Mahalanobis; optional chi-square gating); offer the low-score ones to the
tracks still unmatched that were tracked in the previous frame (ByteTrack,
Zhang et al., ECCV 2022); correct the matched tracks; start LOCKING tracks on
the unmatched confident detections; advance the lifecycle.  Everything is
array arithmetic over all tracks (``backend="numpy"``) or the same arithmetic
in six compiled kernels (``backend="numba"``, :mod:`livetrack.track.kernels`,
several times faster because a video frame has few tracks and numpy's per-call
overhead dominates); the only Python loops build the returned
:class:`~livetrack.types.Track` objects and the events.  The parameters are a
validated :class:`~livetrack.track.config.MultiTrackerConfig`.

References
----------
A. Bewley, Z. Ge, L. Ott, F. Ramos, B. Upcroft, "Simple Online and Realtime
Tracking", ICIP 2016.
Y. Zhang et al., "ByteTrack: Multi-Object Tracking by Associating Every
Detection Box", ECCV 2022.
N. Wojke, A. Bewley, D. Paulus, "Simple Online and Realtime Tracking with a
Deep Association Metric", ICIP 2017 (size-scaled noise, Mahalanobis gating).
H. Rezatofighi et al., "Generalized Intersection over Union", CVPR 2019.
"""

from __future__ import annotations

from dataclasses import fields, replace
from typing import Any

import numpy as np

from livetrack.errors import ConfigError
from livetrack.track.assignment import (
    _overlap,
    assign_pairs,
    centre_distance,
    chi2_gate,
    iou_matrix,
    mahalanobis_cost,
)
from livetrack.track.config import MOTION_TRACKER_PARAMS, MultiTrackerConfig
from livetrack.track.kalman import MOTION_MODELS, BatchKalman, xyxy_to_z, z_to_xyxy
from livetrack.track.kernels import (
    AGE,
    BOX,
    BUFFER_CAP,
    COAST_DECAY,
    DIR_TRAVEL,
    FIT,
    FIT_MEMORY,
    HITS,
    ID,
    LOCKING,
    MISSES,
    N_FLOAT,
    N_INT,
    NEXT_STATE,
    RECOVERY,
    REF,
    SCORE,
    SHRINK,
    STATE,
    TRACKING,
    numba_kernels,
)
from livetrack.types import STATE_CODES, Detections, Event, Tracks, TrackState

__all__ = ["COSTS", "MultiTracker"]

#: association costs and the default gate (largest admissible cost) of each, in the order of
#: :data:`livetrack.track.config.COST_NAMES`
COSTS: dict[str, float] = {
    "iou": 0.7,  # 1 - IoU: IoU >= 0.3, as SORT
    "giou": 1.0,  # 1 - GIoU: GIoU >= 0
    "centre": 1.0,  # centre distance in box sizes
    "mahalanobis": chi2_gate(4, 0.99),  # squared Mahalanobis distance
}

if STATE_CODES[:3] != (TrackState.LOCKING, TrackState.TRACKING, TrackState.RECOVERY) or (
    LOCKING, TRACKING, RECOVERY) != (0, 1, 2):  # pragma: no cover - a layout bug
    raise ImportError("track.kernels state codes no longer match livetrack.types.STATE_CODES")


def _nz(mask: np.ndarray) -> np.ndarray:
    """Indices of the true entries of a 1-D mask (``np.flatnonzero`` without its overhead)."""
    return mask.nonzero()[0]


def _make_config(config: MultiTrackerConfig | None, params: dict[str, Any]) -> MultiTrackerConfig:
    """``config`` (default ``MultiTrackerConfig()``) with the fields in ``params`` replaced."""
    if config is not None and not isinstance(config, MultiTrackerConfig):
        raise ConfigError(
            f"MultiTracker config={type(config).__name__} is not a MultiTrackerConfig; "
            "pass MultiTrackerConfig(...) or keyword parameters"
        )
    names = [f.name for f in fields(MultiTrackerConfig)]
    unknown = sorted(set(params) - set(names))
    if unknown:
        raise ConfigError(
            f"MultiTracker has no parameter {', '.join(unknown)}; valid: {', '.join(names)}"
        )
    if config is None:
        return MultiTrackerConfig(**params)
    return replace(config, **params) if params else config


_EVENT = {
    (LOCKING, TRACKING): "track_started",
    (TRACKING, RECOVERY): "track_lost",
    (RECOVERY, TRACKING): "track_recovered",
}


class MultiTracker:
    """Kalman + assignment multi-object tracker with the LOCKING / TRACKING / RECOVERY lifecycle.

    The defaults are tuned on the MOT15 Faster R-CNN detections of TUD-Campus and KITTI-17
    (HOTA 57.1 / 50.7, MOTA 71.9 / 66.5; ``benchmarks/mot_sweep.py`` prints the table with
    one lever changed at a time); the registry's ``"sort"`` preset is plain SORT for
    comparison.  The levers that matter there, in order: smoothing (``process_noise`` small
    against ``measurement_noise``: the detector's boxes jitter by about 8 % of the box size,
    and the filtered box matches the ground truth better than the raw one), reporting a
    coasting box only while the track has been predictable (``report_coasting`` with
    ``coast_iou``) and inside the frame, starting tracks only on confident detections
    (``new_track_score``) while any detection may extend one, and GIoU so that a drifted
    prediction can still re-acquire its object.

    Parameters
    ----------
    config : MultiTrackerConfig or None
        The parameters (``MultiTrackerConfig()`` when None); each is documented there and
        listed by ``livetrack methods``.
    **params
        Fields of :class:`MultiTrackerConfig` that override those of ``config``
        (``MultiTracker(frame_size=(640, 480), max_misses=3)``).

    Attributes
    ----------
    config : MultiTrackerConfig
        The validated parameters the tracker was built with.  The parameters the tracker
        reads are also attributes (``tracker.max_misses``, ``tracker.cost``, ...), with
        ``lock_window`` and ``max_cost`` resolved from their ``None`` defaults.
    backend : str
        The backend in use: ``"numba"`` or ``"numpy"`` (``"auto"`` resolved).
    frame_size : (int, int) or None
        ``(width, height)``: ``config.frame_size``, then the size of the last image given to
        :meth:`update`.
    last_events : list[Event]
        The events of the last :meth:`update`.

    Raises
    ------
    ConfigError
        For an invalid value (see :class:`MultiTrackerConfig`), a name that is not a
        parameter, or ``backend="numba"`` without numba installed.

    Notes
    -----
    The recovery pass is the "lost track" re-identification of the seed thesis' RECOVERY
    state and of Wojke et al.'s cascade (a lost track gets a wider, purely geometric gate),
    with the association made by motion alone: centre distance in the pre-occlusion box
    size under a gate growing with the coasted time, as the position uncertainty of a
    constant-velocity prediction does (Bar-Shalom et al. 2001, section 6.3), plus size and
    heading consistency in place of an appearance model.

    Examples
    --------
    >>> from livetrack.types import Detections
    >>> tracker = MultiTracker(frame_size=(640, 480))
    >>> for t in range(3):
    ...     tracks = tracker.update(Detections(np.array([[100 + 5 * t, 50, 140 + 5 * t, 130]])))
    >>> [(tr.id, tr.state.value, tr.detection_index) for tr in tracks]
    [(1, 'tracking', 0)]
    >>> [e.kind for e in tracker.last_events]
    []
    """

    #: the dataclass of the parameters (the registry documents its fields)
    config_class = MultiTrackerConfig

    def __init__(self, config: MultiTrackerConfig | None = None, **params: Any) -> None:
        self.config = c = _make_config(config, params)
        self._kernels = None
        if c.backend != "numpy" and c.numba_supported:
            self._kernels = numba_kernels()
            if self._kernels is None and c.backend == "numba":
                raise ConfigError("MultiTracker backend='numba' needs numba: pip install numba")
        self.backend = "numba" if self._kernels is not None else "numpy"
        self.frame_size = c.frame_size

        self.motion_model = c.motion_model
        self.size = c.size
        self.cost = c.cost
        self.max_cost = float(COSTS[c.cost] if c.max_cost is None else c.max_cost)
        self.gating = c.gating
        self._gate_d2 = chi2_gate(4, c.gating) if c.gating is not None else None
        self.score_threshold = float(c.score_threshold)
        self.high_score = float(c.high_score)
        self.new_track_score = float(c.new_track_score)
        self.second_pass_iou = float(c.second_pass_iou)
        self.min_hits = int(c.min_hits)
        self.lock_window = int(c.min_hits if c.lock_window is None else c.lock_window)
        self.max_misses = int(c.max_misses)
        self.recovery_buffer = float(c.recovery_buffer)
        self.recovery_gate = float(c.recovery_gate)
        self.recovery_growth = float(c.recovery_growth)
        self.recovery_size = float(c.recovery_size)
        self.recovery_min_cos = float(c.recovery_min_cos)
        self.report_coasting = int(c.report_coasting)
        self.coast_iou = float(c.coast_iou)
        self.report_tentative = bool(c.report_tentative)
        self.output_box = c.output_box
        self.confirm_at_start = bool(c.confirm_at_start)
        self._kf_args = dict(
            model=c.motion_model,
            dt=c.dt,
            process_noise=c.process_noise,
            measurement_noise=c.measurement_noise,
            init_rate_std=c.init_rate_std,
            size_scaled=c.size_scaled,
            size=c.size,
        )
        self._velocity = MOTION_MODELS[c.motion_model] >= 2
        self._two_pass = self.high_score > self.score_threshold
        self.reset()

    @classmethod
    def for_motion(cls, **params: Any) -> MultiTracker:
        """A tracker for motion-detector blobs (:data:`~livetrack.track.config.MOTION_TRACKER_PARAMS`:
        no score thresholds, since a blob's score is its fill ratio); ``params`` override.

        Examples
        --------
        >>> MultiTracker.for_motion(max_misses=10).config.new_track_score
        0.0
        """
        return cls(**{**MOTION_TRACKER_PARAMS, **params})

    # ------------------------------------------------------------------ state
    def reset(self) -> None:
        """Forget every track; ids start again from 1."""
        self.kf = BatchKalman(**self._kf_args)
        self._int = np.zeros((0, N_INT), np.int64)  # id, state, hits, misses, age
        self._flt = np.zeros((0, N_FLOAT), np.float64)  # score, fit, last box, remembered w h
        self._next_id = 1
        self.frame = -1
        self.last_events: list[Event] = []

    @property
    def events(self) -> list[Event]:
        """Events of the last :meth:`update` (alias of :attr:`last_events`)."""
        return self.last_events

    def __len__(self) -> int:
        """Number of live tracks (LOCKING, TRACKING and RECOVERY)."""
        return len(self._int)

    # ----------------------------------------------------------------- costs
    def _first_pass(self, pred: np.ndarray, boxes: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Cost (gated pairs set to inf) and IoU of every track against ``boxes``."""
        cost = self.cost
        if cost == "iou":
            buf = None
            if self.recovery_buffer > 0:
                buf = self.recovery_buffer * np.minimum(self._int[:, MISSES], BUFFER_CAP)
                iou = iou_matrix(pred, boxes)
                c = 1.0 - iou_matrix(pred, boxes, buf)
            else:
                iou = iou_matrix(pred, boxes)
                c = 1.0 - iou
        elif cost == "giou":
            iou, g = _overlap(pred, boxes, True)
            c = 1.0 - g
        else:
            iou = iou_matrix(pred, boxes)
            c = centre_distance(pred, boxes) if cost == "centre" else None
        if cost == "mahalanobis" or self._gate_d2 is not None:
            zp, S = self.kf.project()
            d2 = mahalanobis_cost(zp, S, xyxy_to_z(boxes, self.size))
            if c is None:
                c = d2
            else:
                c[d2 > self._gate_d2] = np.inf
        return c, iou

    # ---------------------------------------------------------------- update
    def update(
        self,
        detections: Detections,
        image: np.ndarray | None = None,
        timestamp: float | None = None,
    ) -> Tracks:
        """Advance one frame with ``detections``; return the tracks to report for it.

        Parameters
        ----------
        detections : Detections
            This frame's detections (possibly empty).
        image : np.ndarray or None
            The frame; only its size is used (it sets ``frame_size``).
        timestamp : float or None
            Time stamp put in the events (the frame index when ``None``).

        Returns
        -------
        Tracks
            Columns of the confirmed tracks matched this frame, plus RECOVERY tracks within
            ``report_coasting`` missed frames (and LOCKING tracks if ``report_tentative``),
            in increasing id order.  ``detection_index`` indexes ``detections``.
            The events of the frame (started = confirmed, lost = entered RECOVERY,
            recovered, ended) are in :attr:`last_events`.
        """
        if not isinstance(detections, Detections):
            raise ConfigError(
                f"MultiTracker.update expects livetrack.types.Detections, got {type(detections).__name__}"
            )
        if image is not None:
            self.frame_size = (int(image.shape[1]), int(image.shape[0]))
        self.frame += 1
        events: list[Event] = []
        if self._kernels is not None:
            det_of, free, xyxy, score = self._step_compiled(detections, timestamp, events)
        else:
            det_of, free, xyxy, score = self._step_numpy(detections, timestamp, events)
        # 5. Start LOCKING tracks on the unmatched high-score detections.
        if free is not None:
            new = _nz(free)
            if len(new):
                self._start(new, xyxy[new], score[new], self.frame, timestamp, events)
                det_of = np.concatenate([det_of, new])
        self.last_events = events
        return self._report(det_of)

    def _step_numpy(self, detections: Detections, timestamp, events):
        """Steps 1-4 with numpy arrays over all tracks."""
        kf = self.kf
        ints = self._int
        xyxy = detections.xyxy.astype(np.float64)
        score = detections.score.astype(np.float64)
        n = len(ints)
        nd = len(score)
        det_of = np.full(n, -1, np.intp)
        if n:
            back = None
            # 1. Predict every track with one batched Kalman step.
            kf.predict()
            pred = z_to_xyxy(kf.x[:, :4], self.size)
            fit = np.zeros(n)
            # 2. Associate: high-score detections with every track ...
            if nd:
                if self._two_pass:
                    high = score >= self.high_score
                    hi = _nz(high)
                else:
                    hi = _nz(score >= self.score_threshold)
                if len(hi):
                    c, iou = self._first_pass(pred, xyxy[hi])
                    r, k = assign_pairs(c, self.max_cost)
                    det_of[r] = hi[k]
                    fit[r] = iou[r, k]
                # ... then low-score ones with the still unmatched, recently matched tracks.
                if self._two_pass:
                    lo = _nz((score >= self.score_threshold) & ~high)
                    if len(lo):
                        rows = _nz(
                            (det_of < 0) & (ints[:, MISSES] == 0) & (ints[:, STATE] != LOCKING)
                        )
                        if len(rows):
                            iou = iou_matrix(pred[rows], xyxy[lo])
                            r, k = assign_pairs(1.0 - iou, 1.0 - self.second_pass_iou)
                            det_of[rows[r]] = lo[k]
                            fit[rows[r]] = iou[r, k]
                # ... then leftover detections with the coasting tracks (recovery pass).
                back = self._recover_numpy(det_of, xyxy, score) if self.recovery_gate else None
                if back is not None:
                    fit[back] = iou_matrix(pred[back], xyxy[det_of[back]]).diagonal()
            # 3. Correct the matched tracks, 4. advance the lifecycle.
            old, st, ended, dead = self._correct(pred, det_of, xyxy, score, fit)
            if back is not None:
                kf.reinitiate(back, xyxy_to_z(xyxy[det_of[back]], self.size))
            det_of = self._finish(pred, det_of, old, st, ended, dead, timestamp, events)
        if not nd:
            return det_of, None, xyxy, score
        free = score >= self.new_track_score
        free[det_of[det_of >= 0]] = False
        return det_of, free, xyxy, score

    def _step_compiled(self, detections: Detections, timestamp, events):
        """Steps 1-4 in the numba kernels (the same arithmetic as :meth:`_step_numpy`)."""
        kern = self._kernels
        kf = self.kf
        ints = self._int
        xyxy = detections.xyxy.astype(np.float64)
        score = detections.score.astype(np.float64)
        n = len(ints)
        nd = len(score)
        det_of = np.full(n, -1, np.intp)
        if not n:
            return det_of, (score >= self.new_track_score) if nd else None, xyxy, score
        back = None
        pred = kern.predict(kf.x, kf.P, kf.F, kf._q_pattern, kf.size_scaled)
        if nd:
            first = self.high_score if self._two_pass else self.score_threshold
            iou, c = kern.first_costs(pred, xyxy, score, first, self.cost == "giou")
            r, k = assign_pairs(c, self.max_cost)
            det_of[r] = k
            if self._two_pass:
                c, admissible = kern.second_costs(iou, det_of, ints, score, self.score_threshold, self.high_score)
                if admissible:
                    r, k = assign_pairs(c, 1.0 - self.second_pass_iou)
                    det_of[r] = k
            if self.recovery_gate:
                c, admissible = kern.recovery_costs(
                    kf.x, ints, self._flt, det_of, xyxy, score, first, self.recovery_gate,
                    self.recovery_growth, self.recovery_size, self.recovery_min_cos,
                    self._velocity,
                )
                if admissible:
                    r, k = assign_pairs(c, self._recovery_limit())
                    det_of[r] = k
                    back = r
        else:
            iou = np.zeros((n, 0))
        fw, fh = self.frame_size if self.frame_size is not None else (0, 0)
        old, ended, dead, free = kern.correct(
            kf.x, kf.P, kf._r_var_unit, kf.size_scaled, ints, self._flt, det_of, xyxy, score, iou,
            self.min_hits, self.lock_window, self.max_misses, fw, fh, self.new_track_score,
        )
        if back is not None:
            kf.reinitiate(back, xyxy_to_z(xyxy[det_of[back]], self.size))
        det_of = self._finish(pred, det_of, old, ints[:, STATE], ended, dead, timestamp, events)
        return det_of, free if nd else None, xyxy, score

    def _recovery_limit(self) -> float:
        """A finite assignment threshold above every admissible recovery cost."""
        return self.recovery_gate + self.recovery_growth * (self.max_misses + 1) + 1.0

    def _recover_numpy(self, det_of, xyxy, score) -> np.ndarray | None:
        """Recovery pass (numpy path of :func:`livetrack.track.kernels.recovery_costs`): match the unmatched RECOVERY
        tracks to the free detections; sets ``det_of`` and returns the re-acquired rows."""
        ints = self._int
        rows = _nz((det_of < 0) & (ints[:, STATE] == RECOVERY))
        if not len(rows):
            return None
        free = score >= (self.high_score if self._two_pass else self.score_threshold)
        free[det_of[det_of >= 0]] = False
        cols = _nz(free)
        if not len(cols):
            return None
        x = self.kf.x[rows]
        f = self._flt[rows]
        rw, rh = f[:, REF], f[:, REF + 1]
        ra = rw * rh
        s = np.sqrt(ra)
        m = ints[rows, MISSES] + 1.0
        b = xyxy[cols]
        dw, dh = b[:, 2] - b[:, 0], b[:, 3] - b[:, 1]
        r = self.recovery_size
        ok = (
            (dw[None] <= r * rw[:, None])
            & (dh[None] <= r * rh[:, None])
            & (dw * dh * (r * r) >= ra[:, None])
        )
        cx, cy = 0.5 * (b[:, 0] + b[:, 2]), 0.5 * (b[:, 1] + b[:, 3])
        d = np.sqrt((cx[None] - x[:, :1]) ** 2 + (cy[None] - x[:, 1:2]) ** 2) / s[:, None]
        ok &= d <= (self.recovery_gate + self.recovery_growth * m)[:, None]
        if self._velocity:
            vx, vy = x[:, 4:5], x[:, 5:6]
            speed = np.sqrt(vx * vx + vy * vy)
            check = speed[:, 0] * m >= DIR_TRAVEL * s
            last = f[:, BOX:BOX + 4]
            ex = cx[None] - 0.5 * (last[:, 0:1] + last[:, 2:3])
            ey = cy[None] - 0.5 * (last[:, 1:2] + last[:, 3:4])
            ahead = ex * vx + ey * vy >= self.recovery_min_cos * np.sqrt(ex * ex + ey * ey) * speed
            ok &= ahead | ~check[:, None]
        if not ok.any():
            return None
        i, k = assign_pairs(np.where(ok, d, np.inf), self._recovery_limit())
        if not len(i):
            return None
        det_of[rows[i]] = cols[k]
        return rows[i]

    def _finish(self, pred, det_of, old, st, ended, dead, timestamp, events) -> np.ndarray:
        """Emit the events of the state changes and drop the deleted tracks."""
        ints = self._int
        changed = _nz((st != old) | ended)
        if len(changed):
            frame = self.frame
            ts = float(frame) if timestamp is None else float(timestamp)
            rows = zip(
                ints[changed, ID].tolist(),
                old[changed].tolist(),
                st[changed].tolist(),
                ended[changed].tolist(),
                pred[changed].round(2).tolist(),
                strict=True,
            )
            for tid, was, now, gone, box in rows:
                if now != was:
                    events.append(Event(_EVENT[was, now], frame, ts, tid, {"box": box}))
                if gone:
                    events.append(Event("track_ended", frame, ts, tid, {"box": box}))
        if dead.any():
            keep = _nz(~dead)
            self.kf.keep(keep)
            self._int = ints[keep]
            self._flt = self._flt[keep]
            det_of = det_of[keep]
        return det_of

    def _correct(self, pred, det_of, xyxy, score, fit):
        """numpy path of steps 3-4: Kalman update, bookkeeping, lifecycle table."""
        kf = self.kf
        ints = self._int
        flts = self._flt
        # 3. Correct the matched tracks.
        matched = det_of >= 0
        mi = _nz(matched)
        if len(mi):
            dm = det_of[mi]
            mb = xyxy[dm]
            kf.update(mi, xyxy_to_z(mb, self.size))
            f = flts[mi]
            f[:, SCORE] = score[dm]
            f[:, FIT] += FIT_MEMORY * (fit[mi] - f[:, FIT])
            f[:, BOX:BOX + 4] = mb
            wh = mb[:, 2:] - mb[:, :2]
            steady = wh[:, 0] * wh[:, 1] >= SHRINK * (f[:, REF] * f[:, REF + 1])
            f[steady, REF:] = kf.x[mi[steady], 2:4]
            flts[mi] = f
        unmatched = ~matched
        flts[unmatched, SCORE] *= COAST_DECAY
        ints[:, HITS] += matched
        miss = ints[:, MISSES]
        miss += 1
        miss *= unmatched
        ints[:, AGE] += 1

        # 4. Lifecycle transitions: one table lookup on (state, matched, hits >= min_hits).
        old = ints[:, STATE].copy()
        hits = ints[:, HITS]
        st = NEXT_STATE[old * 4 + matched * 2 + (hits >= self.min_hits)]
        ended = (st == RECOVERY) & (miss > self.max_misses)
        if self.frame_size is not None and st.max() == RECOVERY:
            w, h = self.frame_size
            c = kf.x[:, :2]
            ended |= (st == RECOVERY) & ((c < 0).any(1) | (c[:, 0] > w) | (c[:, 1] > h))
        dead = ended | (
            (st == LOCKING) & (hits + (self.lock_window - 1) - ints[:, AGE] < self.min_hits)
        )
        ints[:, STATE] = st
        return old, st, ended, dead

    def _start(self, new, boxes, scores, frame, timestamp, events) -> None:
        k = len(new)
        self.kf.initiate(xyxy_to_z(boxes, self.size))
        at_once = self.min_hits <= 1 or (self.confirm_at_start and frame < self.min_hits)
        ints = np.zeros((k, N_INT), np.int64)
        ints[:, ID] = np.arange(self._next_id, self._next_id + k)
        ints[:, STATE] = TRACKING if at_once else LOCKING
        ints[:, HITS] = 1
        flts = np.zeros((k, N_FLOAT))
        flts[:, SCORE] = scores
        flts[:, BOX:BOX + 4] = boxes
        flts[:, REF:] = boxes[:, 2:] - boxes[:, :2]
        self._next_id += k
        self._int = np.concatenate([self._int, ints])
        self._flt = np.concatenate([self._flt, flts])
        if at_once:
            ts = float(frame) if timestamp is None else float(timestamp)
            for tid, box in zip(ints[:, ID].tolist(), boxes.round(2).tolist(), strict=True):
                events.append(Event("track_started", frame, ts, tid, {"box": box}))

    # ---------------------------------------------------------------- output
    def _report_rows(self, det_of: np.ndarray):
        """numpy path of :meth:`_report`: rows to report, float32 boxes and velocities."""
        ints = self._int
        st = ints[:, STATE]
        show = st == TRACKING
        if self.report_coasting:
            coast = (
                (st == RECOVERY)
                & (ints[:, MISSES] <= self.report_coasting)
                & (self._flt[:, FIT] >= self.coast_iou)
            )
            if self.frame_size is not None and coast.any():
                b = z_to_xyxy(self.kf.x[:, :4], self.size)
                w, h = self.frame_size
                coast &= (b[:, 0] >= 0) & (b[:, 1] >= 0) & (b[:, 2] <= w) & (b[:, 3] <= h)
            show |= coast
        if self.report_tentative:
            show |= st == LOCKING
        rows = _nz(show)
        if not len(rows):
            return None, None, None, None
        x = self.kf.x[rows]
        boxes = z_to_xyxy(x[:, :4], self.size).astype(np.float32)
        d = det_of[rows]
        if self.output_box == "detection":
            use = d >= 0
            boxes[use] = self._flt[rows[use], 2:6]
        vel = x[:, 4:6].astype(np.float32) if self._velocity else np.zeros((len(rows), 2), np.float32)
        return rows, boxes, vel, d

    def _report(self, det_of: np.ndarray) -> Tracks:
        """The reported tracks as columns (no per-track Python work)."""
        ints = self._int
        if self._kernels is not None:
            fw, fh = self.frame_size if self.frame_size is not None else (0, 0)
            rows, boxes, vel = self._kernels.report(
                self.kf.x, ints, self._flt, det_of, self.report_coasting, self.coast_iou,
                self.report_tentative, fw, fh, self.output_box == "detection",
            )
            if not len(rows):
                return Tracks.empty()
            d = det_of[rows]
        else:
            rows, boxes, vel, d = self._report_rows(det_of)
            if rows is None:
                return Tracks.empty()
        i = ints[rows]
        # the kernels' state codes are types.STATE_CODES' (checked at import)
        return Tracks(boxes, i[:, ID], i[:, STATE].astype(np.int8), self._flt[rows, SCORE],
                      None, d, i[:, AGE], i[:, HITS], i[:, MISSES], vel)
