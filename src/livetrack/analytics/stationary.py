"""Stationary objects: tracks whose box stays put for a while (parked cars, people waiting).

One job: the :class:`StationaryAnalytics` pipeline step, configured by a validated
:class:`StationaryConfig`.  Each frame the box of every observed track is compared with
the reference box of its still period, for all tracks at once, on arrays indexed by a
track-slot map (numpy, or one compiled call: :func:`livetrack.analytics.kernels.still_update`);
Python runs only for the events that fire.  The rule is the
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

from livetrack.analytics._slots import SlotState, box_list, rows_in
from livetrack.analytics.kernels import resolve_backend
from livetrack.errors import ConfigError
from livetrack.types import STATE_CODES, TRACK_ENDED, Event, Frame, FrameResult, TrackState

__all__ = ["StationaryAnalytics", "StationaryConfig"]

_TRACKING = STATE_CODES.index(TrackState.TRACKING)
_RECOVERY = STATE_CODES.index(TrackState.RECOVERY)


def _positive(value: Any, name: str, zero_ok: bool = False) -> float:
    ok = (
        not isinstance(value, bool)
        and isinstance(value, int | float | np.integer | np.floating)
        and math.isfinite(float(value))
        and (float(value) >= 0 if zero_ok else float(value) > 0)
    )
    if not ok:
        raise ConfigError(
            f"StationaryConfig {name}={value!r} must be a finite number "
            f"{'>=' if zero_ok else '>'} 0"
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
    >>> StationaryConfig(tolerance=0.3, release_tolerance=0.1)  # doctest: +ELLIPSIS
    Traceback (most recent call last):
    ...
    livetrack.errors.ConfigError: StationaryConfig release_tolerance=0.1 must be >= ...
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
                raise ConfigError(
                    f"StationaryConfig classes={self.classes!r} must be a list of class ids"
                ) from None
            if not classes:
                raise ConfigError(
                    "StationaryConfig classes is empty; give class ids or None for all"
                )
            object.__setattr__(self, "classes", classes)


class StationaryAnalytics:
    """Pipeline step: ``stationary`` start / end events and moving vs stationary counts.

    Parameters
    ----------
    config : StationaryConfig, optional
        The parameters (default: :class:`StationaryConfig` defaults).
    backend : str
        ``"numba"`` (the per-frame update in one compiled kernel,
        :mod:`livetrack.analytics.kernels`), ``"numpy"`` (vectorised over tracks) or
        ``"auto"`` (numba when installed).  Both give the same events.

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

    def __init__(self, config: StationaryConfig | None = None, *, backend: str = "auto") -> None:
        self._kernels = resolve_backend(backend, "StationaryAnalytics")
        self.backend = "numpy" if self._kernels is None else "numba"
        config = StationaryConfig() if config is None else config
        if not isinstance(config, StationaryConfig):
            raise ConfigError(f"StationaryAnalytics: {config!r} is not a StationaryConfig")
        self.config = config
        self._ratio = config.release_tolerance / config.tolerance
        self._classes = None if config.classes is None else np.array(config.classes, np.int64)
        self.state = SlotState(
            {
                "ref": ((4,), np.float64, 0.0),  # reference box of the still period
                "tol": ((4,), np.float64, 0.0),  # its tolerance in pixels ...
                "rtol": ((4,), np.float64, 0.0),  # ... and its release tolerance
                "since": ((), np.float64, 0.0),  # first frame of the still period
                "start_at": ((), np.float64, math.inf),  # when it becomes stationary
                "last_seen": ((), np.float64, -math.inf),
                "still": ((), bool, False),
                "box": ((4,), np.float32, 0.0),
                "score": ((), np.float32, 0.0),
                "cls": ((), np.int32, 0),
            }
        )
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
        st = self.state
        events: list[Event] = []
        tracks = result.tracks
        n_moving = 0
        ids: list[int] = []
        if len(tracks):
            ids, rows = rows_in(tracks, (_TRACKING,))
            if self._classes is not None and ids:
                keep = np.isin(
                    tracks.class_id if rows is None else tracks.class_id[rows], self._classes
                )
                rows = np.flatnonzero(keep) if rows is None else rows[keep]
                ids = tracks.id[rows].tolist()
            if rows is None:
                n_moving += self._step(
                    ids, tracks.xyxy, tracks.score, tracks.class_id, frame, t, events
                )
            elif ids:
                n_moving += self._step(
                    ids,
                    tracks.xyxy[rows],
                    tracks.score[rows],
                    tracks.class_id[rows],
                    frame,
                    t,
                    events,
                )
            coasting, _ = rows_in(tracks, (_RECOVERY,))
            if coasting:
                n_moving += sum(1 for tid in coasting if tid not in self.stationary_ids)
        if self.stationary_ids:  # stationary but unobserved for too long: end
            for tid in sorted(self.stationary_ids.difference(ids)):
                slot = st.find(tid)
                if slot is not None and t - st.last_seen[slot] > self.config.max_gap_s:
                    self._end(slot, frame, "unseen", events)
        for e in result.events:
            if e.kind == TRACK_ENDED:
                slot = st.find(e.track_id)
                if slot is not None:
                    if st.still[slot]:
                        self._end(slot, frame, "track_ended", events)
                    st.release(e.track_id)
        if events:
            self._ids_snapshot = sorted(self.stationary_ids)
        result.extras["stationary"] = {
            "stationary": len(self.stationary_ids),
            "moving": n_moving,
            "ids": self._ids_snapshot,
        }
        return events

    def _step(
        self,
        ids: list[int],
        xyxy: np.ndarray,
        score: np.ndarray,
        cls: np.ndarray,
        frame: Frame,
        t: float,
        events: list[Event],
    ) -> int:
        """Update the observed tracks; the number of them that are not stationary."""
        cfg = self.config
        r = self.state.rows_for(ids)
        if self._kernels is not None:
            return self._step_numba(r, ids, xyxy, score, cls, frame, t, events)
        x = np.asarray(xyxy, np.float64)
        still = r.still
        # beyond the period's tolerance (the release tolerance once stationary) on any side
        limit = np.where(still[:, None], r.rtol, r.tol)
        beyond = (np.abs(x - r.ref) > limit).view(np.uint32)[:, 0] != 0
        gap = t - r.last_seen > cfg.max_gap_s  # seen again after too long: a new period
        restart = beyond | gap
        if not np.count_nonzero(restart):
            restart = None
        else:
            moved = still & restart
            if np.count_nonzero(moved):  # end before the new period replaces the reference
                for row in moved.nonzero()[0].tolist():
                    self._end_row(r, row, frame, "unseen" if gap[row] else "moved", events)
                still = still & ~moved
                r.still = still
        if restart is not None:
            boxes = x[restart]
            wh = boxes[:, 2:] - boxes[:, :2]
            tol = np.maximum(cfg.tolerance * np.concatenate([wh, wh], axis=1), cfg.min_tolerance_px)
            r.ref[restart] = boxes
            r.tol[restart] = tol
            r.rtol[restart] = tol * self._ratio
            r.since[restart] = t
            r.start_at[restart] = t + cfg.seconds
        r.last_seen.fill(t)
        r.box = xyxy
        r.score = score
        r.cls = cls
        start = r.start_at <= t
        if np.count_nonzero(start):
            r.start_at[start] = math.inf
            r.still = still | start
            for row in start.nonzero()[0].tolist():
                self._start_event(
                    ids[row], cls[row], score[row], xyxy[row], t - r.since[row], frame, events
                )
            still = r.still
        return len(ids) - int(np.count_nonzero(still))

    def _step_numba(
        self,
        r: Any,
        ids: list[int],
        xyxy: np.ndarray,
        score: np.ndarray,
        cls: np.ndarray,
        frame: Frame,
        t: float,
        events: list[Event],
    ) -> int:
        """:meth:`_step` with the per-track arithmetic in one compiled kernel."""
        cfg = self.config
        n = len(ids)
        ended, gap, started = (np.empty(n, bool) for _ in range(3))
        end_since, end_last = np.empty(n), np.empty(n)
        counts = self._kernels.still_update(
            xyxy,
            r.ref,
            r.tol,
            r.rtol,
            r.since,
            r.start_at,
            r.last_seen,
            r.still,
            t,
            cfg.max_gap_s,
            cfg.tolerance,
            cfg.min_tolerance_px,
            self._ratio,
            cfg.seconds,
            ended,
            gap,
            end_since,
            end_last,
            started,
        )
        if counts >= 65536:
            for row in ended.nonzero()[0].tolist():
                self._end_event(
                    ids[row],
                    r.cls[row],
                    r.score[row],
                    r.box[row],
                    end_last[row] - end_since[row],
                    "unseen" if gap[row] else "moved",
                    frame,
                    events,
                )
        r.box = xyxy
        r.score = score
        r.cls = cls
        if counts % 65536:
            for row in started.nonzero()[0].tolist():
                self._start_event(
                    ids[row], cls[row], score[row], xyxy[row], t - r.since[row], frame, events
                )
        return n - int(np.count_nonzero(r.still))

    def _start_event(
        self,
        tid: int,
        cls: Any,
        score: Any,
        box: np.ndarray,
        still_s: float,
        frame: Frame,
        events: list[Event],
    ) -> None:
        self.stationary_ids.add(tid)
        events.append(
            Event(
                "stationary",
                frame.index,
                float(frame.timestamp),
                tid,
                {
                    "class_id": int(cls),
                    "score": round(float(score), 4),
                    "box": box_list(box),
                    "duration_s": round(float(still_s), 6),
                },
                phase="start",
            )
        )

    def _end_event(
        self,
        tid: int,
        cls: Any,
        score: Any,
        box: np.ndarray,
        still_s: float,
        reason: str,
        frame: Frame | None,
        events: list[Event],
    ) -> None:
        self.stationary_ids.discard(tid)
        events.append(
            Event(
                "stationary",
                frame.index if frame is not None else -1,
                float(frame.timestamp) if frame is not None else 0.0,
                tid,
                {
                    "class_id": int(cls),
                    "score": round(float(score), 4),
                    "box": box_list(box),
                    "duration_s": round(float(still_s), 6),
                    "reason": reason,
                },
                phase="end",
            )
        )

    def _end_row(self, r: Any, row: int, frame: Frame, reason: str, events: list[Event]) -> None:
        """End a stationary track of the working set (its box and times from last frame)."""
        self._end_event(
            r.ids[row],
            r.cls[row],
            r.score[row],
            r.box[row],
            r.last_seen[row] - r.since[row],
            reason,
            frame,
            events,
        )

    def _end(self, slot: int, frame: Frame | None, reason: str, events: list[Event]) -> None:
        """End a stationary track through its slot."""
        st = self.state
        st.still[slot] = False
        self._end_event(
            int(st.ids[slot]),
            st.cls[slot],
            st.score[slot],
            st.box[slot],
            st.last_seen[slot] - st.since[slot],
            reason,
            frame,
            events,
        )

    def finish(self, frame: Frame | None) -> list[Event]:
        """End of stream: ``stationary`` ends (``reason`` ``"end_of_stream"``) for the open ones."""
        events: list[Event] = []
        st = self.state
        for slot in st.live().tolist():
            if st.still[slot]:
                self._end(slot, frame, "end_of_stream", events)
            st.release(int(st.ids[slot]))
        self._ids_snapshot = []
        return events
