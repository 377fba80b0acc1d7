"""Occupancy heatmap over a grid of the frame, and event counts per zone, line, class and time.

One job: the :class:`HeatmapAnalytics` pipeline step, configured by a validated
:class:`HeatmapConfig`.

- **Heatmap.** The frame is cut into ``grid = (columns, rows)`` cells; each observed track
  (``TRACKING``) adds one to the cell of its anchor point *once per time bucket* of
  ``bucket_s`` seconds, however long it stays there, so the map shows where objects go
  rather than how long a parked car stands (the "visit" occupancy maps of retail and
  traffic analytics; no single paper is implemented).  Each track's slot keeps, per cell,
  the last bucket it counted in; only a track's first frame in a bucket reaches Python.
- **Counts.** :class:`Counts` keeps, in memory, how many analytics events with a
  ``class_id`` started (or happened, for instants) per kind, zone or line, direction,
  class and time bucket -- ``zone_enter``, ``line_cross``, ``loitering``, ``stationary``,
  ``speeding`` from the steps that run *before* this one -- and, as kind ``"track"``, the
  distinct tracks seen per class and bucket.  The event store answers the same questions
  over any period; this is the cheap live view.

Buckets are ``floor(timestamp / bucket_s)``: bucket ``b`` covers ``[b * bucket_s, (b + 1) *
bucket_s)`` seconds of the frame timestamps.
"""

from __future__ import annotations

import math
from collections.abc import Iterator, Sequence
from dataclasses import dataclass
from typing import Any, NamedTuple

import numpy as np

from livetrack.analytics._slots import SlotState, rows_in
from livetrack.analytics.geometry import ANCHORS, AnchorSet
from livetrack.analytics.kernels import resolve_backend
from livetrack.errors import ConfigError
from livetrack.types import STATE_CODES, TRACK_ENDED, FrameResult, TrackState

__all__ = ["CountKey", "Counts", "HeatmapAnalytics", "HeatmapConfig"]

_TRACKING = STATE_CODES.index(TrackState.TRACKING)
_COUNTED_PHASES = ("start", "instant")


class CountKey(NamedTuple):
    """What one count is of: ``kind`` (event kind, or ``"track"``), ``name`` (zone or line, or
    ``""``), ``direction`` (of a line crossing, or ``""``), ``class_id`` and ``bucket``."""

    kind: str
    name: str
    direction: str
    class_id: int
    bucket: int


class Counts:
    """Counts per (kind, zone or line, direction, class, time bucket), in memory.

    Parameters
    ----------
    bucket_s : float
        Length of a time bucket in seconds.

    Examples
    --------
    >>> c = Counts(60.0)
    >>> c.add("line_cross", "gate", "in", 2, 75.0)
    >>> c.add("line_cross", "gate", "out", 2, 130.0)
    >>> c.total("line_cross", name="gate"), c.total(direction="in"), c.total(start_s=120)
    (2, 1, 1)
    >>> row = c.rows()[0]
    >>> row["kind"], row["name"], row["direction"], row["class_id"], row["start_s"], row["count"]
    ('line_cross', 'gate', 'in', 2, 60.0, 1)
    """

    def __init__(self, bucket_s: float) -> None:
        self.bucket_s = float(bucket_s)
        self.table: dict[CountKey, int] = {}

    def bucket(self, timestamp: float) -> int:
        """The bucket of ``timestamp`` seconds."""
        return math.floor(timestamp / self.bucket_s)

    def add(
        self, kind: str, name: str, direction: str, class_id: int, timestamp: float, n: int = 1
    ) -> None:
        """Count ``n`` more of this kind, name, direction and class at ``timestamp``."""
        key = CountKey(kind, name, direction, int(class_id), self.bucket(timestamp))
        self.table[key] = self.table.get(key, 0) + n

    def total(
        self,
        kind: str | None = None,
        *,
        name: str | None = None,
        direction: str | None = None,
        class_id: int | None = None,
        start_s: float | None = None,
        end_s: float | None = None,
    ) -> int:
        """The sum of the counts matching every filter given.

        ``start_s`` and ``end_s`` select the buckets that start at or after ``start_s`` and
        before ``end_s``.
        """
        total = 0
        for key, n in self.table.items():
            start = key.bucket * self.bucket_s
            if (
                (kind is None or key.kind == kind)
                and (name is None or key.name == name)
                and (direction is None or key.direction == direction)
                and (class_id is None or key.class_id == class_id)
                and (start_s is None or start >= start_s)
                and (end_s is None or start < end_s)
            ):
                total += n
        return total

    def rows(self) -> list[dict[str, Any]]:
        """Every count as a JSON-ready dict, sorted by kind, name, direction, class, bucket."""
        return [
            {
                "kind": k.kind,
                "name": k.name,
                "direction": k.direction,
                "class_id": k.class_id,
                "start_s": k.bucket * self.bucket_s,
                "count": n,
            }
            for k, n in sorted(self.table.items())
        ]

    def __iter__(self) -> Iterator[tuple[CountKey, int]]:
        return iter(self.table.items())

    def __len__(self) -> int:
        return len(self.table)


@dataclass(frozen=True)
class HeatmapConfig:
    """Parameters of :class:`HeatmapAnalytics`; every field has a default.

    Parameters
    ----------
    grid : (int, int)
        Number of cells across and down the frame.
    bucket_s : float
        Time bucket in seconds: a track counts once per cell per bucket, and counts are kept
        per bucket.
    anchor : str
        The box point placed on the grid (a single point of
        :data:`~livetrack.analytics.geometry.ANCHORS`, not ``all_corners``).
    classes : sequence of int or None
        Only tracks of these classes go on the heatmap; ``None``: every class.

    Raises
    ------
    ConfigError
        On an invalid value (one line naming it).
    """

    grid: tuple[int, int] = (32, 18)
    bucket_s: float = 60.0
    anchor: str = "bottom_center"
    classes: Sequence[int] | None = None

    def __post_init__(self) -> None:
        g = self.grid
        if (
            not isinstance(g, Sequence)
            or len(g) != 2
            or not all(isinstance(v, int) and not isinstance(v, bool) and v >= 1 for v in g)
        ):
            raise ConfigError(f"HeatmapConfig grid={g!r} must be two integers >= 1 (columns, rows)")
        object.__setattr__(self, "grid", (int(g[0]), int(g[1])))
        b = self.bucket_s
        if isinstance(b, bool) or not isinstance(b, int | float) or not 0 < b < math.inf:
            raise ConfigError(
                f"HeatmapConfig bucket_s={b!r} must be a finite number of seconds > 0"
            )
        if self.anchor not in ANCHORS or self.anchor == "all_corners":
            raise ConfigError(
                f"HeatmapConfig anchor={self.anchor!r} must be one point of: "
                f"{', '.join(a for a in ANCHORS if a != 'all_corners')}"
            )
        if self.classes is not None:
            try:
                classes = tuple(int(c) for c in self.classes)
            except (TypeError, ValueError):
                raise ConfigError(
                    f"HeatmapConfig classes={self.classes!r} must be a list of class ids"
                ) from None
            if not classes:
                raise ConfigError("HeatmapConfig classes is empty; give class ids or None for all")
            object.__setattr__(self, "classes", classes)


class HeatmapAnalytics:
    """Pipeline step: the occupancy heatmap and the in-memory :class:`Counts`.

    Parameters
    ----------
    config : HeatmapConfig, optional
        Grid, time bucket, anchor and classes.
    backend : str
        ``"numba"`` (the cell keys in one compiled kernel, :mod:`livetrack.analytics.kernels`),
        ``"numpy"`` or ``"auto"`` (numba when installed).  Both give the same heatmap.

    Attributes
    ----------
    heat : np.ndarray
        ``(rows, columns)`` int64: visits per cell (one per track per bucket).
    counts : Counts
        Events and distinct tracks per kind, name, direction, class and bucket.

    Examples
    --------
    >>> from livetrack.types import Detections, Frame, FrameResult, Tracks
    >>> step = HeatmapAnalytics(HeatmapConfig(grid=(4, 2), bucket_s=10))
    >>> img = np.zeros((100, 200), np.uint8)
    >>> for i in range(50):  # a parked box for 2 s: one visit of one cell
    ...     _ = step.update(FrameResult(Frame(img, i, i / 25), Detections.empty(),
    ...                                 Tracks(np.array([[10, 10, 20, 40]]), id=[1])))
    >>> step.heat.tolist(), step.counts.total("track")
    ([[1, 0, 0, 0], [0, 0, 0, 0]], 1)
    """

    def __init__(self, config: HeatmapConfig | None = None, *, backend: str = "auto") -> None:
        self._kernels = resolve_backend(backend, "HeatmapAnalytics")
        self.backend = "numpy" if self._kernels is None else "numba"
        config = HeatmapConfig() if config is None else config
        if not isinstance(config, HeatmapConfig):
            raise ConfigError(f"HeatmapAnalytics: {config!r} is not a HeatmapConfig")
        self.config = config
        cols, rows = config.grid
        self.heat = np.zeros((rows, cols), np.int64)
        self.counts = Counts(config.bucket_s)
        self._classes = None if config.classes is None else np.array(config.classes, np.int64)
        never = np.iinfo(np.int64).min
        self.state = SlotState(
            {
                "bucket": ((), np.int64, never),  # the bucket in which the track was counted
            },
            shared={
                "visited": ((cols * rows,), np.int64, never),  # per cell: the bucket it counted in
            },
        )
        i = ANCHORS.index(config.anchor)
        self._point = AnchorSet([ANCHORS[i]]).matrix  # (4, 2): box -> anchor point

    def density(self) -> np.ndarray:
        """:attr:`heat` as float32 in 0-1 (divided by its maximum; zeros when empty)."""
        top = self.heat.max()
        return (self.heat / top if top else self.heat).astype(np.float32)

    def update(self, result: FrameResult) -> list:
        """Add this frame's tracks to the heatmap and the earlier steps' events to the counts.

        Returns
        -------
        list
            Always empty: the step emits no events.
        """
        frame = result.frame
        t = float(frame.timestamp)
        counts = self.counts
        ended = []
        for e in result.events:
            if e.kind == TRACK_ENDED:
                ended.append(e.track_id)
            elif e.phase in _COUNTED_PHASES and "class_id" in e.data:
                d = e.data
                counts.add(
                    e.kind,
                    str(d.get("zone", d.get("line", ""))),
                    str(d.get("direction", "")),
                    d["class_id"],
                    e.timestamp,
                )
        tracks = result.tracks
        if len(tracks):
            ids, rows = rows_in(tracks, (_TRACKING,))
            if self._classes is not None and ids:
                keep = np.isin(
                    tracks.class_id if rows is None else tracks.class_id[rows], self._classes
                )
                rows = np.flatnonzero(keep) if rows is None else rows[keep]
                ids = tracks.id[rows].tolist()
            if ids:
                self._step(tracks, ids, rows, frame, t)
        for tid in ended:
            self.state.release(tid)
        return []

    def _step(
        self, tracks: Any, ids: list[int], rows: np.ndarray | None, frame: Any, t: float
    ) -> None:
        counts = self.counts
        xyxy = tracks.xyxy if rows is None else tracks.xyxy[rows]
        r = self.state.rows_for(ids)
        ncols, nrows = self.config.grid
        w, h = frame.size
        bucket = counts.bucket(t)
        st = self.state
        if self._kernels is not None:
            new = np.empty(len(ids), bool)
            if not self._kernels.heat_update(
                xyxy,
                self._point,
                ncols / w,
                nrows / h,
                ncols,
                nrows,
                bucket,
                r.slots,
                st.visited,
                self.heat.reshape(-1),
                r.bucket,
                new,
            ):
                return
        else:
            x = np.asarray(xyxy, np.float64)
            c = np.floor(x @ self._point * (ncols / w, nrows / h)).astype(np.int64)  # (n, 2)
            inside = ((c >= 0) & (c < self.config.grid)).view(np.uint16)[:, 0] == 0x0101
            s, cell = r.slots[inside], c[inside, 1] * ncols + c[inside, 0]
            fresh = st.visited[s, cell] != bucket  # the track's first visit of the cell now
            st.visited[s[fresh], cell[fresh]] = bucket
            np.add.at(self.heat.reshape(-1), cell[fresh], 1)
            new = r.bucket != bucket
            if not np.count_nonzero(new):
                return
            r.bucket = np.where(new, bucket, r.bucket)
        cls = tracks.class_id if rows is None else tracks.class_id[rows]
        for row in new.nonzero()[0].tolist():  # first frame of the track in this bucket
            counts.add("track", "", "", int(cls[row]), t)

    def finish(self, frame: Any) -> list:
        """End of stream: nothing is owed (the heatmap and counts stay readable)."""
        return []
