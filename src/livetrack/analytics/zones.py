"""Zone presence: which tracks are inside which polygon, their dwell time, and loitering.

One job: the :class:`ZoneAnalytics` pipeline step, configured by one validated
:class:`Zone` per polygon.  Each frame every confirmed track (``TRACKING``, or
``RECOVERY`` judged on its predicted box) is tested against every zone at once
(:class:`~livetrack.analytics.geometry.PolygonSet` over tracks x zones, or one compiled
call, :func:`livetrack.analytics.kernels.zone_update`); the per-track, per-zone state
lives in arrays indexed by a track-slot map, and Python runs only for the events that
fire.  Counting the presence of objects in image regions with an entry and
exit persistence is the "region of interest" analytics of video surveillance systems
(e.g. the virtual zones of Fuentes & Velastin, "People tracking in surveillance
applications", Image and Vision Computing 24(11), 2006); no single paper is implemented.

Semantics (per track and zone, each zone independently, so overlapping zones do not
interact):

- **Entering** needs ``inertia`` consecutive frames in which the track's anchor is inside
  the polygon *and* the track passes the zone's filters (classes, box area, score);
  ``zone_enter`` (phase start) is emitted on the last of them, and the visit's *enter
  time* is the timestamp of the first of them.
- **Leaving** needs ``exit_delay`` consecutive frames with the anchor outside (the filters
  only gate entry: a coasting track whose score decays stays inside); ``zone_exit``
  (phase end) is emitted on the last of them, its ``dwell_s`` is the timestamp of the
  first of those frames minus the enter time, ``reason`` ``"left"``.
- A track that is not reported in a frame keeps its state and its counters (an occlusion
  is not an exit); a ``track_ended`` event, or :meth:`ZoneAnalytics.finish` at the end of
  the stream, closes its open visits: ``zone_exit`` with ``reason`` ``"track_ended"`` or
  ``"end_of_stream"`` and ``dwell_s`` up to the last frame it was seen (or, if it was
  already outside for fewer than ``exit_delay`` frames, to the first of those frames).
- **Loitering** (``loitering`` start) fires on the first frame, inside, at which the dwell
  reaches the zone's ``loiter_s`` for the track's class; it stays open while the track
  stays (standing still included) and ends (``loitering`` end, just before its
  ``zone_exit``) when the visit ends.

Every event's data holds ``zone``, ``class_id``, ``score``, ``box`` (the track's last box
``[x1, y1, x2, y2]``), ``before`` and ``after`` (``{"inside": [...], "entered": [...]}``:
the zones the track is in and every zone it has ever entered, before and after the
event); ``zone_exit`` and ``loitering`` add ``dwell_s``; ends add ``reason``.  The
per-frame state goes to ``result.extras["zones"]``: zone name -> ``{"ids": [...],
"count": n, "by_class": {class_id: n}, "loitering": [...]}``.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

from livetrack.analytics._slots import SlotState, box_list, merge_extras, rows_in
from livetrack.analytics.geometry import (
    ANCHORS,
    AnchorSet,
    PolygonSet,
    check_polygon,
    resolve_points,
)
from livetrack.analytics.kernels import edge_table, resolve_backend
from livetrack.errors import ConfigError
from livetrack.types import STATE_CODES, TRACK_ENDED, Event, Frame, FrameResult, TrackState

__all__ = ["Zone", "ZoneAnalytics"]

_TRACKING = STATE_CODES.index(TrackState.TRACKING)
_RECOVERY = STATE_CODES.index(TrackState.RECOVERY)
_LIVE = (_TRACKING, _RECOVERY)  # confirmed tracks, seen or coasting


def _count(value: Any, name: str, zone: str, low: int) -> int:
    if isinstance(value, bool) or not isinstance(value, int | np.integer) or value < low:
        raise ConfigError(f"zone {zone!r}: {name}={value!r} must be an integer >= {low}")
    return int(value)


def _number(value: Any, name: str, zone: str, low: float = 0.0, high: float = math.inf) -> float:
    if (
        isinstance(value, bool)
        or not isinstance(value, int | float | np.integer | np.floating)
        or not math.isfinite(float(value))
        or not low <= float(value) <= high
    ):
        upper = "" if high == math.inf else f" and <= {high}"
        raise ConfigError(
            f"zone {zone!r}: {name}={value!r} must be a finite number >= {low}{upper}"
        )
    return float(value)


@dataclass(frozen=True)
class Zone:
    """One zone of :class:`ZoneAnalytics`, validated at construction.

    Parameters
    ----------
    name : str
        Unique name (the ``zone`` of its events).
    polygon : sequence of (x, y)
        At least three vertices in order around the zone (either direction), simple (no
        two non-adjacent edges meet) with positive area.
    units : str
        ``"pixels"`` or ``"fractions"`` (0-1 of the frame width and height, resolved to
        pixels with the size of the frames the step sees).
    anchor : str
        The box point tested (:data:`~livetrack.analytics.geometry.ANCHORS`):
        ``"bottom_center"`` (where an object stands), ``"center"``, a corner, or
        ``"all_corners"`` (the whole box must be inside).
    inertia : int
        Consecutive frames inside needed to enter (1 = at once).
    exit_delay : int
        Consecutive frames outside needed to leave (1 = at once).
    classes : sequence of int or None
        Only tracks of these classes enter; ``None``: every class.
    min_area, max_area : float
        Only boxes with ``min_area <= w * h <= max_area`` (square pixels) enter;
        ``max_area=None``: no upper bound.
    min_score : float
        Only tracks scoring at least this (0-1) enter.
    loiter_s : float or mapping of int to float or None
        Seconds in the zone after which a track is loitering: one number for every class,
        or ``{class_id: seconds}`` (classes not listed never loiter); ``None``: no
        loitering events.

    Raises
    ------
    ConfigError
        One line naming the zone and the problem.

    Examples
    --------
    >>> z = Zone("door", [[0, 0], [0.5, 0], [0.5, 1]], units="fractions", loiter_s={1: 30})
    >>> z.pixels((200, 100)).tolist(), z.loiter_s
    ([[0.0, 0.0], [100.0, 0.0], [100.0, 100.0]], {1: 30.0})
    """

    name: str
    polygon: Sequence[Sequence[float]]
    units: str = "pixels"
    anchor: str = "bottom_center"
    inertia: int = 3
    exit_delay: int = 3
    classes: Sequence[int] | None = None
    min_area: float = 0.0
    max_area: float | None = None
    min_score: float = 0.0
    loiter_s: float | Mapping[int, float] | None = None

    def __post_init__(self) -> None:
        name = self.name
        if not isinstance(name, str) or not name.strip():
            raise ConfigError(f"zone name {name!r} must be a non-empty string")
        if self.anchor not in ANCHORS:
            raise ConfigError(
                f"zone {name!r}: anchor {self.anchor!r} is not one of: {', '.join(ANCHORS)}"
            )
        poly = check_polygon(self.polygon, name, self.units)
        object.__setattr__(self, "polygon", tuple((float(x), float(y)) for x, y in poly))
        _count(self.inertia, "inertia", name, 1)
        _count(self.exit_delay, "exit_delay", name, 1)
        if self.classes is not None:
            try:
                classes = tuple(_count(c, "classes item", name, -1) for c in self.classes)
            except TypeError:
                raise ConfigError(
                    f"zone {name!r}: classes={self.classes!r} must be a list of class ids"
                ) from None
            if not classes:
                raise ConfigError(
                    f"zone {name!r}: classes is empty; give class ids or None for all"
                )
            object.__setattr__(self, "classes", classes)
        min_area = _number(self.min_area, "min_area", name)
        if self.max_area is not None:
            max_area = _number(self.max_area, "max_area", name)
            if max_area < min_area:
                raise ConfigError(
                    f"zone {name!r}: max_area={max_area} is below min_area={min_area}"
                )
        _number(self.min_score, "min_score", name, 0.0, 1.0)
        loiter = self.loiter_s
        if isinstance(loiter, Mapping):
            clean = {}
            for k, v in loiter.items():
                clean[_count(k, "loiter_s class", name, -1)] = _number(v, f"loiter_s[{k}]", name)
            object.__setattr__(self, "loiter_s", clean)
        elif loiter is not None:
            object.__setattr__(self, "loiter_s", _number(loiter, "loiter_s", name))

    def pixels(self, frame_size: tuple[int, int]) -> np.ndarray:
        """``(K, 2)`` float64 vertices in pixels for frames of ``(width, height)``."""
        return resolve_points(np.asarray(self.polygon, np.float64), self.units, frame_size)

    def loiter_threshold(self, class_id: int) -> float:
        """Seconds after which a track of ``class_id`` loiters (``inf``: never)."""
        if isinstance(self.loiter_s, Mapping):
            return float(self.loiter_s.get(int(class_id), math.inf))
        return math.inf if self.loiter_s is None else float(self.loiter_s)

    def admits_class(self, class_id: int) -> bool:
        """Whether tracks of ``class_id`` may enter."""
        return self.classes is None or int(class_id) in self.classes


class ZoneAnalytics:
    """Pipeline step: zone enter / exit with dwell time, and loitering, over several zones.

    Parameters
    ----------
    zones : sequence of Zone
        The zones (unique names); each is handled independently.
    backend : str
        ``"numba"`` (the per-frame update in one compiled kernel,
        :mod:`livetrack.analytics.kernels`), ``"numpy"`` (vectorised over tracks x zones) or
        ``"auto"`` (numba when installed).  Both give the same events.

    Attributes
    ----------
    zones : tuple of Zone
        The zones.
    members : dict of str to dict of int to int
        Zone name -> ``{track_id: class_id}`` of the tracks inside now.

    Raises
    ------
    ConfigError
        When ``zones`` is empty, holds something else than :class:`Zone`, or repeats a name.

    Examples
    --------
    >>> from livetrack.types import Detections, Frame, FrameResult, Tracks
    >>> step = ZoneAnalytics([Zone("pad", [[0, 0], [50, 0], [50, 50], [0, 50]], inertia=1)])
    >>> img = np.zeros((100, 100), np.uint8)
    >>> res = FrameResult(Frame(img, 0, 0.0), Detections.empty(),
    ...                   Tracks(np.array([[10, 10, 20, 20]]), id=[4]))
    >>> [(e.kind, e.phase, e.data["zone"]) for e in step.update(res)]
    [('zone_enter', 'start', 'pad')]
    >>> res.extras["zones"]["pad"]["ids"]
    [4]
    """

    def __init__(self, zones: Sequence[Zone], *, backend: str = "auto") -> None:
        self._kernels = resolve_backend(backend, "ZoneAnalytics")
        self.backend = "numpy" if self._kernels is None else "numba"
        zones = tuple(zones)
        if not zones:
            raise ConfigError("ZoneAnalytics needs at least one Zone")
        names: set[str] = set()
        for z in zones:
            if not isinstance(z, Zone):
                raise ConfigError(
                    f"ZoneAnalytics: {z!r} is not a Zone; build it with Zone(name, polygon)"
                )
            if z.name in names:
                raise ConfigError(
                    f"ZoneAnalytics: zone name {z.name!r} is used twice; "
                    "give each zone its own name"
                )
            names.add(z.name)
        self.zones = zones
        self.names = tuple(z.name for z in zones)
        nz = len(zones)
        self._anchors = AnchorSet([z.anchor for z in zones])
        self._inertia = np.array([z.inertia for z in zones], np.int32)
        self._exit_delay = np.array([z.exit_delay for z in zones], np.int32)
        self._min_area = np.array([z.min_area for z in zones])
        self._max_area = np.array([math.inf if z.max_area is None else z.max_area for z in zones])
        self._min_score = np.array([z.min_score for z in zones])
        self._area_filter = bool((self._min_area > 0).any() or np.isfinite(self._max_area).any())
        self._score_filter = bool((self._min_score > 0).any())
        self._class_filter = any(z.classes is not None for z in zones)
        self._filters = self._class_filter or self._area_filter or self._score_filter
        self._loiter = any(z.loiter_s is not None for z in zones)
        self._relative = any(z.units == "fractions" for z in zones)
        self._size: tuple[int, int] | None = None
        self._one_delay = bool((self._inertia == self._exit_delay).all())
        if not self._relative:
            self._bind((1, 1))
        self.state = SlotState(
            {
                "inside": ((nz,), bool, False),
                "pending": ((nz,), np.int32, 0),  # consecutive frames against the state
                "change_t": ((nz,), np.float64, 0.0),  # timestamp of the first of them
                "enter_t": ((nz,), np.float64, 0.0),
                "loiter_at": ((nz,), np.float64, math.inf),  # when loitering starts
                "loitering": ((nz,), bool, False),
                "ever": ((nz,), bool, False),
                "cls": (
                    (),
                    np.int64,
                    np.iinfo(np.int64).min,
                ),  # class the caches below were made for
                "class_ok": ((nz,), bool, True),
                "thr": ((nz,), np.float64, math.inf),  # loitering threshold of the class
                "box": ((4,), np.float32, 0.0),
                "score": ((), np.float32, 0.0),
                "last_seen": ((), np.float64, 0.0),
            }
        )
        self.members: dict[str, dict[int, int]] = {n: {} for n in self.names}
        self._loitering: dict[str, set[int]] = {n: set() for n in self.names}
        self._snapshot: dict[str, Any] = {}
        self._dirty = True
        self._changed: set[str] = set()  # zones whose snapshot entry is stale
        self._bufs: dict[int, list[np.ndarray]] = {}

    # ------------------------------------------------------------------ per frame
    def update(self, result: FrameResult) -> list[Event]:
        """Update every track's zone state from this frame; the events that fired.

        Parameters
        ----------
        result : FrameResult
            The frame's result (its ``tracks`` and the ``track_ended`` events in ``events``).

        Returns
        -------
        list of Event
            ``zone_enter``, ``zone_exit`` and ``loitering`` events, in track then zone order.
        """
        frame = result.frame
        t = float(frame.timestamp)
        events: list[Event] = []
        tracks = result.tracks
        if len(tracks):
            if self._relative and frame.size != self._size:
                self._bind(frame.size)
            ids, rows = rows_in(tracks, _LIVE)
            if rows is None:
                self._step(ids, tracks.xyxy, tracks.class_id, tracks.score, frame, t, events)
            elif ids:
                self._step(
                    ids,
                    tracks.xyxy[rows],
                    tracks.class_id[rows],
                    tracks.score[rows],
                    frame,
                    t,
                    events,
                )
        for e in result.events:
            if e.kind == TRACK_ENDED:
                self._close(e.track_id, frame, "track_ended", events)
        merge_extras(result.extras, "zones", self._current())
        return events

    def _step(
        self,
        ids: list[int],
        xyxy: np.ndarray,
        class_id: np.ndarray,
        score: np.ndarray,
        frame: Frame,
        t: float,
        events: list[Event],
    ) -> None:
        r = self.state.rows_for(ids)
        stale = r.cls != class_id
        if np.count_nonzero(stale):
            self._class_caches(r, np.flatnonzero(stale), class_id)
        if self._kernels is not None:
            toggled = self._buffer(len(ids), 0)
            fire = self._kernels.zone_update(
                xyxy,
                self._anchors.matrix,
                self._anchors.required,
                self._edges,
                self._starts,
                self._filters,
                r.class_ok,
                self._min_area,
                self._max_area,
                self._min_score,
                score,
                r.inside,
                r.pending,
                r.change_t,
                self._inertia,
                self._exit_delay,
                r.loiter_at,
                t,
                toggled,
            )
            r.box = xyxy
            r.score = score
            r.last_seen.fill(t)
            if fire:
                self._fire(r, toggled, ids, class_id, score, xyxy, frame, t, events)
            return
        each = self._test(xyxy)  # (n, U, Z)
        if self._anchors.single:
            geom = each[:, 0]
        else:
            geom = (each | ~self._anchors.required).all(axis=1)
        inside = r.inside
        hit = geom
        if self._filters:
            ok = r.class_ok
            if self._area_filter:
                x = np.asarray(xyxy, np.float64)
                area = ((x[:, 2] - x[:, 0]) * (x[:, 3] - x[:, 1]))[:, None]
                ok = ok & (area >= self._min_area) & (area <= self._max_area)
            if self._score_filter:
                ok = ok & (score[:, None] >= self._min_score)
            hit = geom & (ok | inside)  # the filters gate entry only
        pending = (r.pending + 1) * (hit != inside)
        r.change_t[pending == 1] = t
        if self._one_delay:
            toggled = pending >= self._inertia
        else:
            toggled = pending >= np.where(inside, self._exit_delay, self._inertia)
        r.pending = pending
        r.box = xyxy
        r.score = score
        r.last_seen.fill(t)
        fire = np.count_nonzero(toggled)
        if self._loiter and not fire:
            fire = np.count_nonzero(r.loiter_at <= t)
        if fire:
            self._fire(r, toggled, ids, class_id, score, xyxy, frame, t, events)

    def _fire(
        self,
        r: Any,
        toggled: np.ndarray,
        ids: list[int],
        class_id: np.ndarray,
        score: np.ndarray,
        xyxy: np.ndarray,
        frame: Frame,
        t: float,
        events: list[Event],
    ) -> None:
        """Apply this frame's entries, exits and loitering starts, and emit their events."""
        if self._kernels is not None:
            n = len(ids)
            enter, leave, loit, inside, was_loit, ever_before = (
                self._buffer(n, k) for k in range(1, 7)
            )
            enter_before = self._buffer(n, 7)
            self._kernels.zone_apply(
                toggled,
                r.inside,
                r.pending,
                r.change_t,
                r.enter_t,
                r.loiter_at,
                r.thr,
                r.loitering,
                r.ever,
                t,
                enter,
                leave,
                loit,
                inside,
                was_loit,
                ever_before,
                enter_before,
            )
        else:
            inside = r.inside
            enter = toggled & ~inside
            leave = toggled & inside
            r.pending[toggled] = 0
            enter_before = r.enter_t
            r.enter_t = np.where(enter, r.change_t, enter_before)
            loiter_at = np.where(enter, r.change_t + r.thr, r.loiter_at)
            loiter_at[leave] = math.inf
            now_in = inside ^ toggled
            loit = (loiter_at <= t) & now_in
            loiter_at[loit] = math.inf
            r.loiter_at = loiter_at
            was_loit = r.loitering
            r.loitering = (was_loit | loit) & now_in
            ever_before = r.ever
            r.ever = ever_before | enter
            r.inside = now_in
        fired = enter | leave | loit
        for row in fired.any(axis=1).nonzero()[0].tolist():
            tid = ids[row]
            cls = int(class_id[row])
            box = box_list(xyxy[row])
            sc = round(float(score[row]), 4)
            cur = [self.names[z] for z in inside[row].nonzero()[0].tolist()]
            ever = [self.names[z] for z in ever_before[row].nonzero()[0].tolist()]
            for z in fired[row].nonzero()[0].tolist():
                name = self.names[z]
                base = {"zone": name, "class_id": cls, "score": sc, "box": box}
                if enter[row, z]:
                    before = _where(cur, ever)
                    cur = self._ordered([*cur, name])
                    ever = ever if name in ever else self._ordered([*ever, name])
                    self.members[name][tid] = cls
                    self._dirty = True
                    self._changed.add(name)
                    events.append(
                        Event(
                            "zone_enter",
                            frame.index,
                            t,
                            tid,
                            {**base, "before": before, "after": _where(cur, ever)},
                            phase="start",
                        )
                    )
                if loit[row, z]:
                    self._loitering[name].add(tid)
                    self._dirty = True
                    self._changed.add(name)
                    w = _where(cur, ever)
                    events.append(
                        Event(
                            "loitering",
                            frame.index,
                            t,
                            tid,
                            {
                                **base,
                                "dwell_s": _secs(t - r.enter_t[row, z]),
                                "before": w,
                                "after": w,
                            },
                            phase="start",
                        )
                    )
                if leave[row, z]:
                    dwell = _secs(r.change_t[row, z] - enter_before[row, z])
                    cur = self._exit(
                        tid,
                        name,
                        base,
                        dwell,
                        "left",
                        cur,
                        ever,
                        bool(was_loit[row, z]),
                        frame,
                        events,
                    )

    def _exit(
        self,
        tid: int,
        name: str,
        base: dict[str, Any],
        dwell: float,
        reason: str,
        cur: list[str],
        ever: list[str],
        loitering: bool,
        frame: Frame | None,
        events: list[Event],
    ) -> list[str]:
        index = frame.index if frame is not None else -1
        t = float(frame.timestamp) if frame is not None else 0.0
        before = _where(cur, ever)
        if loitering:
            self._loitering[name].discard(tid)
            events.append(
                Event(
                    "loitering",
                    index,
                    t,
                    tid,
                    {**base, "dwell_s": dwell, "reason": reason, "before": before, "after": before},
                    phase="end",
                )
            )
        cur = [c for c in cur if c != name]
        self.members[name].pop(tid, None)
        self._dirty = True
        self._changed.add(name)
        events.append(
            Event(
                "zone_exit",
                index,
                t,
                tid,
                {
                    **base,
                    "dwell_s": dwell,
                    "reason": reason,
                    "before": before,
                    "after": _where(cur, ever),
                },
                phase="end",
            )
        )
        return cur

    def _close(self, track_id: int, frame: Frame | None, reason: str, events: list[Event]) -> None:
        """Close the open visits of ``track_id`` and free its slot."""
        st = self.state
        slot = st.find(track_id)
        if slot is None:
            return
        open_zones = np.flatnonzero(st.inside[slot]).tolist()
        if open_zones:
            cls = int(st.cls[slot])
            box = box_list(st.box[slot])
            sc = round(float(st.score[slot]), 4)
            cur = [self.names[z] for z in open_zones]
            ever = [self.names[z] for z in np.flatnonzero(st.ever[slot])]
            for z in open_zones:
                name = self.names[z]
                base = {"zone": name, "class_id": cls, "score": sc, "box": box}
                # until the first frame of a pending exit, else the last frame seen
                end = st.change_t[slot, z] if st.pending[slot, z] else st.last_seen[slot]
                dwell = _secs(end - st.enter_t[slot, z])
                cur = self._exit(
                    track_id,
                    name,
                    base,
                    dwell,
                    reason,
                    cur,
                    ever,
                    bool(st.loitering[slot, z]),
                    frame,
                    events,
                )
        st.release(track_id)

    def finish(self, frame: Frame | None) -> list[Event]:
        """End of stream: a ``zone_exit`` (``reason`` ``"end_of_stream"``) for every open visit."""
        events: list[Event] = []
        for slot in self.state.live().tolist():
            self._close(int(self.state.ids[slot]), frame, "end_of_stream", events)
        return events

    # ------------------------------------------------------------------ helpers
    def _buffer(self, n: int, k: int) -> np.ndarray:
        """Kernel output array ``k`` for ``n`` tracks (bool, or float for ``k == 7``), reused."""
        bufs = self._bufs.get(n)
        if bufs is None:
            shape = (n, len(self.zones))
            bufs = [np.empty(shape, bool) for _ in range(7)] + [np.empty(shape)]
            self._bufs[n] = bufs
        return bufs[k]

    def _bind(self, frame_size: tuple[int, int]) -> None:
        """The polygons in pixels for frames of this size, and their test of boxes."""
        self._size = frame_size
        pixels = [z.pixels(frame_size) for z in self.zones]
        self._polygons = PolygonSet(pixels)
        self._test = self._polygons.bind(self._anchors)
        self._edges, self._starts = edge_table(pixels)

    def _class_caches(self, r: Any, rows: np.ndarray, class_id: np.ndarray) -> None:
        """Per-class filter and loitering threshold of the tracks whose class changed."""
        cls, ok, thr = r.cls.copy(), r.class_ok.copy(), r.thr.copy()
        for row in rows.tolist():
            c = int(class_id[row])
            cls[row] = c
            ok[row] = [z.admits_class(c) for z in self.zones]
            thr[row] = [z.loiter_threshold(c) for z in self.zones]
            # a visit in progress: its loitering time follows the new class
            thr_open = r.inside[row] & ~r.loitering[row]
            r.loiter_at[row] = np.where(thr_open, r.enter_t[row] + thr[row], r.loiter_at[row])
        r.cls, r.class_ok, r.thr = cls, ok, thr

    def _ordered(self, names: list[str]) -> list[str]:
        return [n for n in self.names if n in names]

    def _current(self) -> dict[str, Any]:
        """The per-frame state for ``extras["zones"]`` (a new dict when it changed; the zones
        that did not change keep their entry)."""
        if self._dirty:
            snap = dict(self._snapshot)
            for name in self._changed if self._snapshot else self.names:
                members = self.members[name]
                by_class: dict[int, int] = {}
                for c in members.values():
                    by_class[c] = by_class.get(c, 0) + 1
                snap[name] = {
                    "ids": sorted(members),
                    "count": len(members),
                    "by_class": dict(sorted(by_class.items())),
                    "loitering": sorted(self._loitering[name]),
                }
            self._snapshot = {name: snap[name] for name in self.names}
            self._dirty = False
            self._changed = set()
        return self._snapshot


def _where(inside: list[str], entered: list[str]) -> dict[str, list[str]]:
    return {"inside": list(inside), "entered": list(entered)}


def _secs(value: float) -> float:
    return round(float(value), 6)
