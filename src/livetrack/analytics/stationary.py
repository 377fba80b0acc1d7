"""Stationary objects: tracks whose box stays put for a while (parked cars, people waiting).

One job: the :class:`StationaryAnalytics` pipeline step, configured by a validated
:class:`StationaryConfig`.  Each frame the box of every observed track is compared with
the reference box of its still period, for all tracks at once, on arrays indexed by a
track-slot map; Python runs only for the events that fire.  The rule is the
persistence test of stationary-object detection in surveillance video (an object whose
position stays within a small radius for a set time; e.g. Bayona et al., "Comparative
evaluation of stationary foreground object detection algorithms based on background
subtraction techniques", AVSS 2009, applied here to tracks rather than pixels), with
hysteresis so that a little jitter does not end and restart it.

Semantics, per confirmed track:

- **Still period.** A period starts with a *reference box* (the box of its first frame) and
  a tolerance in pixels fixed then: ``tolerance`` times the reference width (for x1, x2)
  and height (for y1, y2), at least ``min_tolerance_px``.  While every side of the box
  stays within the tolerance of the reference, the period goes on; a frame beyond it
  starts a new period at that box.
- **Start.** After ``seconds`` (timestamps) within the period the track is stationary:
  ``stationary`` start.
- **Hysteresis.** Once stationary the track ends only beyond the *release* tolerance
  (``release_tolerance / tolerance`` times the period's tolerance); a frame between the two
  tolerances changes nothing.  Ending on a move (``reason`` ``"moved"``) starts a new period
  at the new box.
- **Occlusion.** Only ``TRACKING`` frames are observations (a coasting ``RECOVERY`` box is a
  prediction, and ``LOCKING`` tracks are unconfirmed).  A track unobserved for at most
  ``max_gap_s`` keeps its period and its stationary state, and is judged against its
  reference box when seen again; unobserved for longer, a stationary track ends
  (``reason`` ``"unseen"``) and a candidate starts afresh when seen again.
- **End of track.** ``track_ended`` ends it (``reason`` ``"track_ended"``), and
  :meth:`StationaryAnalytics.finish` at the end of the stream (``"end_of_stream"``).

Event data: ``class_id``, ``score``, ``box`` and ``duration_s`` (seconds still so far at the
start; from the period's first frame to its last still observation at the end), plus
``reason`` at the end.  Per frame, ``result.extras["stationary"]`` holds ``{"stationary": n,
"moving": n, "ids": [...]}``: the stationary tracks (occluded ones within ``max_gap_s``
included) and the other confirmed tracks reported this frame.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

from livetrack.analytics._slots import SlotState, box_list
from livetrack.errors import ConfigError
from livetrack.types import STATE_CODES, TRACK_ENDED, Event, Frame, FrameResult, TrackState

__all__ = ["StationaryAnalytics", "StationaryConfig"]

_TRACKING = STATE_CODES.index(TrackState.TRACKING)
_RECOVERY = STATE_CODES.index(TrackState.RECOVERY)
_SINCE, _LAST_SEEN = range(2)


def _positive(value: Any, name: str, zero_ok: bool = False) -> float:
    ok = (
        not isinstance(value, bool)
        and isinstance(value, int | float | np.integer | np.floating)
        and math.isfinite(float(value))
        and (float(value) >= 0 if zero_ok else float(value) > 0)
    )
    if not ok:
        raise ConfigError(
            f"StationaryConfig {name}={value!r} must be a finite number {'>=' if zero_ok else '>'} 0"
        )
    return float(value)


@dataclass(frozen=True)
class StationaryConfig:
    """Parameters of :class:`StationaryAnalytics`; every field has a default.

    Parameters
    ----------
    seconds : float
        Time a box must stay within the tolerance to become stationary (> 0).
    tolerance : float
        Allowed movement of each box side during a still period, as a fraction of the
        reference box's width (x) or height (y).
    release_tolerance : float
        Movement, as the same fraction, beyond which a stationary track ends (at least
        ``tolerance``: the hysteresis).
    min_tolerance_px : float
        Least tolerance in pixels (detector jitter on small boxes).
    max_gap_s : float
        Longest time a track may go unobserved (occluded, coasting) and keep its state.
    classes : sequence of int or None
        Only tracks of these classes; ``None``: every class.

    Raises
    ------
    ConfigError
        On an invalid value (one line naming it).

    Examples
    --------
    >>> StationaryConfig(seconds=5, tolerance=0.1, release_tolerance=0.3).release_tolerance
    0.3
    >>> StationaryConfig(tolerance=0.3, release_tolerance=0.1)
    Traceback (most recent call last):
    ...
    livetrack.errors.ConfigError: StationaryConfig release_tolerance=0.1 must be >= tolerance=0.3 (the hysteresis); raise it
    """

    seconds: float = 10.0
    tolerance: float = 0.1
    release_tolerance: float = 0.3
    min_tolerance_px: float = 2.0
    max_gap_s: float = 1.0
    classes: Sequence[int] | None = None

    def __post_init__(self) -> None:
        _positive(self.seconds, "seconds")
        tol = _positive(self.tolerance, "tolerance")
        rel = _positive(self.release_tolerance, "release_tolerance")
        if rel < tol:
            raise ConfigError(
                f"StationaryConfig release_tolerance={self.release_tolerance} must be >= "
                f"tolerance={self.tolerance} (the hysteresis); raise it"
            )
        _positive(self.min_tolerance_px, "min_tolerance_px", zero_ok=True)
        _positive(self.max_gap_s, "max_gap_s", zero_ok=True)
        if self.classes is not None:
            try:
                classes = tuple(int(c) for c in self.classes)
            except (TypeError, ValueError):
                raise ConfigError(f"StationaryConfig classes={self.classes!r} must be a list of class ids") from None
            if not classes:
                raise ConfigError("StationaryConfig classes is empty; give class ids or None for all")
            object.__setattr__(self, "classes", classes)


class StationaryAnalytics:
    """Pipeline step: ``stationary`` start / end events and moving vs stationary counts.

    Parameters
    ----------
    config : StationaryConfig, optional
        The parameters (default: :class:`StationaryConfig` defaults).

    Attributes
    ----------
    stationary_ids : set of int
        Tracks stationary now.

    Examples
    --------
    >>> from livetrack.types import Detections, Frame, FrameResult, Tracks
    >>> step = StationaryAnalytics(StationaryConfig(seconds=1.0))
    >>> img = np.zeros((100, 100), np.uint8)
    >>> out = []
    >>> for i in range(30):  # 25 fps, a box that does not move
    ...     res = FrameResult(Frame(img, i, i / 25), Detections.empty(),
    ...                       Tracks(np.array([[10, 10, 30, 40]]), id=[3]))
    ...     out += step.update(res)
    >>> [(e.kind, e.phase, e.frame) for e in out], res.extras["stationary"]
    ([('stationary', 'start', 25)], {'stationary': 1, 'moving': 0, 'ids': [3]})
    """

    def __init__(self, config: StationaryConfig | None = None) -> None:
        config = StationaryConfig() if config is None else config
        if not isinstance(config, StationaryConfig):
            raise ConfigError(f"StationaryAnalytics: {config!r} is not a StationaryConfig")
        self.config = config
        self._ratio = config.release_tolerance / config.tolerance
        self._classes = None if config.classes is None else np.array(config.classes, np.int64)
        self.state = SlotState({
            "ref": ((4,), np.float64, 0.0),
            "tol": ((4,), np.float64, 0.0),
            "times": ((2,), np.float64, -math.inf),
            "still": ((), bool, False),
            "box": ((4,), np.float64, 0.0),
            "score": ((), np.float64, 0.0),
            "cls": ((), np.int64, 0),
        })
        self.stationary_ids: set[int] = set()
        self._ids_snapshot: list[int] = []

    def update(self, result: FrameResult) -> list[Event]:
        """Advance every observed track's still period; the ``stationary`` events that fired.

        Parameters
        ----------
        result : FrameResult
            The frame's result (``tracks``; ``track_ended`` events end their tracks).

        Returns
        -------
        list of Event
            ``stationary`` starts and ends.
        """
        frame = result.frame
        t = float(frame.timestamp)
        cfg = self.config
        st = self.state
        events: list[Event] = []
        if self.stationary_ids:  # unseen for too long: end
            live = st.live()
            lost = live[st.still[live] & (t - st.times[live, _LAST_SEEN] > cfg.max_gap_s)]
            for slot in lost.tolist():
                self._end(slot, frame, "unseen", events)
        tracks = result.tracks
        n_moving = 0
        if len(tracks):
            code = tracks.state
            observed = code == _TRACKING
            if self._classes is not None:
                observed &= np.isin(tracks.class_id, self._classes)
            if observed.any():
                rows = None if observed.all() else np.flatnonzero(observed)
                n_moving += self._step(tracks, rows, frame, t, events)
            coasting = code == _RECOVERY
            if coasting.any():
                n_moving += sum(1 for tid in tracks.id[coasting].tolist()
                                if tid not in self.stationary_ids)
        for e in result.events:
            if e.kind == TRACK_ENDED:
                slot = st.find(e.track_id)
                if slot is not None:
                    if st.still[slot]:
                        self._end(slot, frame, "track_ended", events)
                    st.release(e.track_id)
        if events:
            self._ids_snapshot = sorted(self.stationary_ids)
        result.extras["stationary"] = {"stationary": len(self.stationary_ids),
                                       "moving": n_moving, "ids": self._ids_snapshot}
        return events

    def _step(self, tracks: Any, rows: np.ndarray | None, frame: Frame, t: float,
              events: list[Event]) -> int:
        """Update the observed tracks; the number of them that are not stationary."""
        cfg = self.config
        st = self.state
        if rows is None:
            ids, xyxy, score, cls = tracks.id, tracks.xyxy, tracks.score, tracks.class_id
        else:
            ids, xyxy = tracks.id[rows], tracks.xyxy[rows]
            score, cls = tracks.score[rows], tracks.class_id[rows]
        s = st.slots(ids.tolist())
        boxes = xyxy.astype(np.float64)
        times = st.times[s]
        ref, tol = st.ref[s], st.tol[s]
        still = st.still[s]
        dev = np.abs(boxes - ref)
        within = (dev <= tol).all(axis=1)
        moved = still & ~(dev <= tol * self._ratio).all(axis=1)
        restart = (t - times[:, _LAST_SEEN] > cfg.max_gap_s) | (~still & ~within) | moved
        if moved.any():  # end before the new period overwrites the reference
            for r in np.flatnonzero(moved).tolist():
                self._end(int(s[r]), frame, "moved", events)
        if restart.any():
            ref[restart] = boxes[restart]
            wh = boxes[restart, 2:] - boxes[restart, :2]
            tol[restart] = np.maximum(cfg.tolerance * np.concatenate([wh, wh], axis=1),
                                      cfg.min_tolerance_px)
            times[restart, _SINCE] = t
            st.ref[s] = ref
            st.tol[s] = tol
        still = still & ~moved
        start = ~still & (t - times[:, _SINCE] >= cfg.seconds)
        times[:, _LAST_SEEN] = t
        st.times[s] = times
        st.box[s] = boxes
        st.score[s] = score
        st.cls[s] = cls
        if start.any():
            st.still[s] = still | start
            for r in np.flatnonzero(start).tolist():
                tid = int(ids[r])
                self.stationary_ids.add(tid)
                events.append(Event(
                    "stationary", frame.index, t, tid,
                    {"class_id": int(cls[r]), "score": round(float(score[r]), 4),
                     "box": box_list(boxes[r]), "duration_s": round(t - times[r, _SINCE], 6)},
                    phase="start"))
            still = still | start
        elif moved.any():
            st.still[s] = still
        return int(len(s) - still.sum())

    def _end(self, slot: int, frame: Frame | None, reason: str, events: list[Event]) -> None:
        st = self.state
        tid = int(st.ids[slot])
        st.still[slot] = False
        self.stationary_ids.discard(tid)
        since, last = st.times[slot]
        events.append(Event(
            "stationary", frame.index if frame is not None else -1,
            float(frame.timestamp) if frame is not None else 0.0, tid,
            {"class_id": int(st.cls[slot]), "score": round(float(st.score[slot]), 4),
             "box": box_list(st.box[slot]), "duration_s": round(float(last - since), 6),
             "reason": reason},
            phase="end"))

    def finish(self, frame: Frame | None) -> list[Event]:
        """End of stream: a ``stationary`` end (``reason`` ``"end_of_stream"``) for each open one."""
        events: list[Event] = []
        st = self.state
        for slot in st.live().tolist():
            if st.still[slot]:
                self._end(slot, frame, "end_of_stream", events)
            st.release(int(st.ids[slot]))
        self._ids_snapshot = []
        return events
