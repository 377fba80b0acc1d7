"""Line crossing counts: confirmed tracks that cross a directed segment, per direction and class.

One job: the :class:`LineAnalytics` pipeline step, configured by one validated
:class:`Line` per counting line.  Each frame the side of every confirmed track's anchor
relative to every line is one vectorised cross product over tracks x lines (or one
compiled call, :func:`livetrack.analytics.kernels.line_update`); the crossing state
machine runs on arrays indexed by a track-slot map, and Python runs only for the
crossings that are confirmed.  This is the virtual "tripwire" or counting
line of traffic and people counting (e.g. Barandiaran et al., "Real-time people
counting using multiple lines", WIAMIS 2008), with a persistence rule on both sides
against jitter; no single paper is implemented.

Semantics, per track and line:

- **Sides.** A line is the directed segment A -> B; sides are taken *as seen in the image*
  (y down): walking from A to B on the screen, *left* is on your left hand (for a
  horizontal line drawn left to right, left is above it).  A track is on a side in a frame
  only when all of the line's anchor points are strictly on it; a frame with the anchors
  on the line or split across it is neutral (it neither counts nor breaks a run).
- **Directions.** ``directions[0]`` (default ``"a_to_b"``) is a crossing from the left to the
  right, ``directions[1]`` (default ``"b_to_a"``) from the right to the left.
- **Crossing.** A track first settles on a side after ``min_frames`` consecutive frames on
  it; it crosses when it then spends ``min_frames`` consecutive frames on the other side.
  A track that flickers across the line for fewer frames counts nothing; one that
  crosses and comes back counts twice (once with ``once_per_track``).  The crossing counts
  only if the path of the anchor (the mean of the line's anchor points) from its last
  position on the old side to its first position of the run on the new side cuts the
  segment itself, not its infinite extension; a pass beyond an end still moves the track
  to the new side (so a later return through the segment counts).
- **Which tracks.** Only ``TRACKING`` tracks count and move the state (``LOCKING`` ids are
  unconfirmed; a coasting ``RECOVERY`` box is a prediction, and its frames are skipped:
  a crossing made while occluded is counted, from the last seen and the first re-seen
  positions, when the track is seen again).

``line_cross`` (instant) is emitted on the frame the crossing is confirmed (the
``min_frames``-th on the new side), data ``line``, ``direction``, ``class_id``, ``score``
and ``box``.  Running counts are in :attr:`LineAnalytics.counts` and, per frame, in
``result.extras["lines"]``: line -> direction -> ``{"total": n, "by_class": {class_id: n}}``.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

from livetrack.analytics._slots import SlotState, box_list, merge_extras, rows_in
from livetrack.analytics.geometry import (
    ANCHORS,
    AnchorSet,
    check_line,
    resolve_points,
    segment_intersection,
)
from livetrack.analytics.kernels import resolve_backend
from livetrack.errors import ConfigError
from livetrack.types import STATE_CODES, TRACK_ENDED, Event, Frame, FrameResult, TrackState

__all__ = ["Line", "LineAnalytics"]

_TRACKING = STATE_CODES.index(TrackState.TRACKING)


@dataclass(frozen=True)
class Line:
    """One counting line of :class:`LineAnalytics`, validated at construction.

    Parameters
    ----------
    name : str
        Unique name (the ``line`` of its events).
    a, b : (x, y)
        End points A and B of the directed segment (distinct).
    units : str
        ``"pixels"`` or ``"fractions"`` (0-1 of the frame width and height).
    anchor : str
        The box point(s) tested (:data:`~livetrack.analytics.geometry.ANCHORS`); with
        ``"all_corners"`` the whole box must have passed the line.
    min_frames : int
        Consecutive frames on a side needed to settle there, before and after a crossing.
    directions : (str, str)
        Names of a left-to-right crossing and of a right-to-left one (sides as seen in the
        image walking from A to B).
    once_per_track : bool
        Count at most one crossing per track (the first).
    classes : sequence of int or None
        Only tracks of these classes are counted; ``None``: every class.

    Raises
    ------
    ConfigError
        One line naming the line and the problem (a zero-length line, a bad point, ...).

    Examples
    --------
    >>> gate = Line("gate", (0, 0.5), (1, 0.5), units="fractions", directions=("in", "out"))
    >>> gate.pixels((640, 480)).tolist()
    [[0.0, 240.0], [640.0, 240.0]]
    """

    name: str
    a: Sequence[float]
    b: Sequence[float]
    units: str = "pixels"
    anchor: str = "bottom_center"
    min_frames: int = 3
    directions: tuple[str, str] = ("a_to_b", "b_to_a")
    once_per_track: bool = False
    classes: Sequence[int] | None = None

    def __post_init__(self) -> None:
        name = self.name
        if not isinstance(name, str) or not name.strip():
            raise ConfigError(f"line name {name!r} must be a non-empty string")
        a, b = check_line(self.a, self.b, name, self.units)
        object.__setattr__(self, "a", (float(a[0]), float(a[1])))
        object.__setattr__(self, "b", (float(b[0]), float(b[1])))
        if self.anchor not in ANCHORS:
            raise ConfigError(
                f"line {name!r}: anchor {self.anchor!r} is not one of: {', '.join(ANCHORS)}"
            )
        m = self.min_frames
        if isinstance(m, bool) or not isinstance(m, int | np.integer) or m < 1:
            raise ConfigError(f"line {name!r}: min_frames={m!r} must be an integer >= 1")
        d = self.directions
        if (
            not isinstance(d, Sequence)
            or isinstance(d, str)
            or len(d) != 2
            or not all(isinstance(x, str) and x.strip() for x in d)
            or d[0] == d[1]
        ):
            raise ConfigError(
                f"line {name!r}: directions={d!r} must be two different names, e.g. ('in', 'out')"
            )
        object.__setattr__(self, "directions", (d[0], d[1]))
        if not isinstance(self.once_per_track, bool):
            raise ConfigError(
                f"line {name!r}: once_per_track={self.once_per_track!r} must be true or false"
            )
        if self.classes is not None:
            try:
                classes = tuple(int(c) for c in self.classes)
            except (TypeError, ValueError):
                raise ConfigError(
                    f"line {name!r}: classes={self.classes!r} must be a list of class ids"
                ) from None
            if not classes:
                raise ConfigError(
                    f"line {name!r}: classes is empty; give class ids or None for all"
                )
            object.__setattr__(self, "classes", classes)

    def pixels(self, frame_size: tuple[int, int]) -> np.ndarray:
        """``(2, 2)`` float64 end points A, B in pixels for frames of ``(width, height)``."""
        return resolve_points(np.array([self.a, self.b], np.float64), self.units, frame_size)


class LineAnalytics:
    """Pipeline step: ``line_cross`` events and running counts over several lines.

    Parameters
    ----------
    lines : sequence of Line
        The counting lines (unique names).
    backend : str
        ``"numba"`` (the per-frame update in one compiled kernel,
        :mod:`livetrack.analytics.kernels`), ``"numpy"`` (vectorised over tracks x lines) or
        ``"auto"`` (numba when installed).  Both give the same events.

    Attributes
    ----------
    counts : dict
        Line name -> direction name -> ``{class_id: crossings}``.

    Raises
    ------
    ConfigError
        When ``lines`` is empty, holds something else than :class:`Line`, or repeats a name.

    Examples
    --------
    >>> from livetrack.types import Detections, Frame, FrameResult, Tracks
    >>> step = LineAnalytics([Line("gate", (0, 50), (100, 50), min_frames=1)])
    >>> img = np.zeros((100, 100), np.uint8)
    >>> out = []
    >>> for i, y in enumerate([30, 40, 60]):  # the box bottom moves down across y = 50
    ...     res = FrameResult(Frame(img, i, i / 25), Detections.empty(),
    ...                       Tracks(np.array([[40, y - 10, 50, y]]), id=[1]))
    ...     out += step.update(res)
    >>> [(e.kind, e.frame, e.data["direction"]) for e in out], step.total("gate")
    ([('line_cross', 2, 'a_to_b')], 1)
    """

    def __init__(self, lines: Sequence[Line], *, backend: str = "auto") -> None:
        self._kernels = resolve_backend(backend, "LineAnalytics")
        self.backend = "numpy" if self._kernels is None else "numba"
        lines = tuple(lines)
        if not lines:
            raise ConfigError("LineAnalytics needs at least one Line")
        names: set[str] = set()
        for ln in lines:
            if not isinstance(ln, Line):
                raise ConfigError(
                    f"LineAnalytics: {ln!r} is not a Line; build it with Line(name, a, b)"
                )
            if ln.name in names:
                raise ConfigError(
                    f"LineAnalytics: line name {ln.name!r} is used twice; "
                    "give each line its own name"
                )
            names.add(ln.name)
        self.lines = lines
        self.names = tuple(ln.name for ln in lines)
        nl = len(lines)
        self._anchors = anchors = AnchorSet([ln.anchor for ln in lines])
        self._min_frames = np.array([ln.min_frames for ln in lines], np.float64)
        # the reference point of each line (the mean of its anchor points), as a linear map
        # of the box: distinct ones only (usually one for all lines)
        refs, ref_of = np.unique(anchors.mean_weights.T, axis=0, return_inverse=True)
        self._ref_of = ref_of.reshape(-1).astype(np.int64)
        m = anchors.matrix.reshape(4, len(anchors.used), 2)
        self._ref_map = np.einsum("kuc,ru->krc", m, refs).reshape(4, -1)  # (4, 2R)
        self._relative = any(ln.units == "fractions" for ln in lines)
        self._size: tuple[int, int] | None = None
        self._ends = np.zeros((nl, 2, 2))
        if not self._relative:
            self._set_ends((1, 1))
        self.state = SlotState(
            {
                "conf": ((nl,), np.float64, 0.0),  # settled side: -1 left, +1 right, 0 not yet
                "run": ((nl,), np.float64, 0.0),  # frames in a row on run_side, off the settled one
                "run_side": ((nl,), np.float64, 0.0),
                "was_on": ((nl,), bool, False),  # on the settled side in the last frame seen
                "counted": ((nl,), bool, False),
                "last_old": ((nl, 2), np.float64, 0.0),  # last position on the settled side
                "run_start": ((nl, 2), np.float64, 0.0),  # first position of the current run
                "prev": ((len(refs), 2), np.float64, 0.0),  # reference points in the last frame
                "pending": ((), bool, True),  # some line is not on its settled side
            }
        )
        self.counts: dict[str, dict[str, dict[int, int]]] = {
            ln.name: {d: {} for d in ln.directions} for ln in lines
        }
        self._snapshot: dict[str, Any] = {}
        self._dirty = True
        self._changed: set[str] = set()  # lines whose snapshot entry is stale

    def _set_ends(self, frame_size: tuple[int, int]) -> None:
        self._size = frame_size
        self._ends = np.stack([ln.pixels(frame_size) for ln in self.lines])
        a = self._ends[:, 0]
        d = self._ends[:, 1] - a
        # (B - A) x (P - A) = px (-dy) + py dx - c for each anchor point P = x @ m_u
        c = d[:, 0] * a[:, 1] - d[:, 1] * a[:, 0]
        m = self._anchors.matrix
        u = len(self._anchors.used)
        self._side_map = np.concatenate(
            [
                np.outer(m[:, 2 * k], -d[:, 1]) + np.outer(m[:, 2 * k + 1], d[:, 0])
                for k in range(u)
            ],
            axis=1,
        )  # (4, U * L)
        self._side_c = np.tile(c, u)

    def total(self, line: str, direction: str | None = None) -> int:
        """Crossings of ``line`` so far, in ``direction`` or in both."""
        per = self.counts[line]
        return sum(sum(per[d].values()) for d in per if direction is None or d == direction)

    # ------------------------------------------------------------------ per frame
    def update(self, result: FrameResult) -> list[Event]:
        """Advance every confirmed track's crossing state; the ``line_cross`` events.

        Parameters
        ----------
        result : FrameResult
            The frame's result (its ``tracks``; ``track_ended`` events free their state).

        Returns
        -------
        list of Event
            One ``line_cross`` per confirmed crossing, in track then line order.
        """
        frame = result.frame
        events: list[Event] = []
        tracks = result.tracks
        if len(tracks):
            if self._relative and frame.size != self._size:
                self._set_ends(frame.size)
            ids, rows = rows_in(tracks, (_TRACKING,))
            if rows is None:
                self._step(ids, tracks.xyxy, tracks.class_id, tracks.score, frame, events)
            elif ids:
                self._step(
                    ids, tracks.xyxy[rows], tracks.class_id[rows], tracks.score[rows], frame, events
                )
        for e in result.events:
            if e.kind == TRACK_ENDED:
                self.state.release(e.track_id)
        merge_extras(result.extras, "lines", self._current())
        return events

    def _step(
        self,
        ids: list[int],
        xyxy: np.ndarray,
        class_id: np.ndarray,
        score: np.ndarray,
        frame: Frame,
        events: list[Event],
    ) -> None:
        r = self.state.rows_for(ids)
        if self._kernels is not None:
            side = np.empty(r.conf.shape)
            crossed = np.empty(r.conf.shape, bool)
            if self._kernels.line_update(
                xyxy,
                self._side_map,
                self._side_c,
                self._anchors.required,
                self._ref_map,
                self._ref_of,
                self._min_frames,
                self._ends,
                r.conf,
                r.run,
                r.run_side,
                r.was_on,
                r.last_old,
                r.run_start,
                r.prev,
                r.pending,
                side,
                crossed,
            ):
                self._count(
                    r, crossed, side, ids, class_id, score, xyxy, frame, events, checked=True
                )
            return
        x = np.asarray(xyxy, np.float64)
        n = len(x)
        cross = x @ self._side_map - self._side_c  # (n, U * L)
        if self._anchors.single:
            side = np.sign(cross)
        else:
            above = (cross > 0).reshape(n, len(self._anchors.used), -1)
            below = (cross < 0).reshape(n, len(self._anchors.used), -1)
            req = ~self._anchors.required
            side = (above | req).all(axis=1).astype(np.float64) - (below | req).all(axis=1)
        pts = (x @ self._ref_map).reshape(n, -1, 2)  # (n, R, 2)
        prev = r.prev
        r.prev = pts
        if not np.count_nonzero(side != r.conf) and not np.count_nonzero(r.pending):
            return  # every track on the settled side of every line, as in the last frame
        # a run: frames in a row on one side other than the settled one; neutral frames
        # (anchors on the line or split across it) neither count nor break it
        seen = side != 0
        conf = r.conf
        on = (side == conf) & seen
        off = seen & ~on
        same = side == r.run_side
        run = np.where(off, np.where(same, r.run + 1, 1), np.where(on, 0, r.run))
        r.run_side = np.where(off, side, np.where(on, 0, r.run_side))
        r.run = run
        ref = pts[:, self._ref_of]  # (n, L, 2)
        started = off & ~same
        if np.count_nonzero(started):
            r.run_start[started] = ref[started]
        leaving = r.was_on & ~on  # the last position on the settled side was last frame's
        if np.count_nonzero(leaving):
            r.last_old[leaving] = prev[:, self._ref_of][leaving]
        settle = off & (run >= self._min_frames)
        crossed = settle & (conf != 0)
        conf = np.where(settle, side, conf)
        r.conf = conf
        now_on = (side == conf) & seen
        r.was_on = now_on
        r.pending = ~now_on.all(axis=1)
        if np.count_nonzero(crossed):
            self._count(r, crossed, side, ids, class_id, score, xyxy, frame, events)

    def _count(
        self,
        r: Any,
        crossed: np.ndarray,
        side: np.ndarray,
        ids: list[int],
        class_id: np.ndarray,
        score: np.ndarray,
        xyxy: np.ndarray,
        frame: Frame,
        events: list[Event],
        checked: bool = False,
    ) -> None:
        """Check the candidate crossings against the segments (unless ``checked``); count and
        emit the real ones."""
        r_idx, l_idx = np.nonzero(crossed)
        if checked:
            hit = np.ones(len(r_idx), bool)
        else:
            hit, _, _ = segment_intersection(
                r.last_old[r_idx, l_idx],
                r.run_start[r_idx, l_idx],
                self._ends[l_idx, 0],
                self._ends[l_idx, 1],
            )
        for row, k, ok in zip(r_idx.tolist(), l_idx.tolist(), hit.tolist(), strict=True):
            line = self.lines[k]
            cls = int(class_id[row])
            if not ok or (line.classes is not None and cls not in line.classes):
                continue
            if line.once_per_track:
                if r.counted[row, k]:
                    continue
                r.counted[row, k] = True
            direction = line.directions[0] if side[row, k] > 0 else line.directions[1]
            per = self.counts[line.name][direction]
            per[cls] = per.get(cls, 0) + 1
            self._dirty = True
            self._changed.add(line.name)
            events.append(
                Event(
                    "line_cross",
                    frame.index,
                    float(frame.timestamp),
                    ids[row],
                    {
                        "line": line.name,
                        "direction": direction,
                        "class_id": cls,
                        "score": round(float(score[row]), 4),
                        "box": box_list(xyxy[row]),
                    },
                    phase="instant",
                )
            )

    def finish(self, frame: Frame | None) -> list[Event]:
        """End of stream: crossings are instants, so nothing is owed; the state is cleared."""
        for slot in self.state.live().tolist():
            self.state.release(int(self.state.ids[slot]))
        return []

    def _current(self) -> dict[str, Any]:
        """The per-frame counts for ``extras["lines"]`` (a new dict when they changed; the
        lines that did not change keep their entry)."""
        if self._dirty:
            snap = dict(self._snapshot)
            for name in self._changed if self._snapshot else self.names:
                snap[name] = {
                    d: {"total": sum(per.values()), "by_class": dict(sorted(per.items()))}
                    for d, per in self.counts[name].items()
                }
            self._snapshot = {name: snap[name] for name in self.names}
            self._dirty = False
            self._changed = set()
        return self._snapshot
