"""Ground speed and heading of tracks through a ground-plane homography, and speeding events.

One job: the :class:`SpeedAnalytics` pipeline step, configured by a validated
:class:`SpeedConfig` holding one camera's :class:`Calibration`.

- **Calibration.** Four image points (pixels) and their ground-plane coordinates (metres)
  give the plane-to-plane homography ``H`` (the normalised direct linear transform of
  Hartley & Zisserman, *Multiple View Geometry in Computer Vision*, 2nd ed., algorithm 4.2,
  in float64).  The calibrated area is the quadrilateral of the four image points; a point
  outside it has no speed (the homography extrapolates badly, and beyond the horizon not
  at all).
- **Speed.** A track's ground point (the bottom centre of its box) is mapped to the plane
  each frame; its velocity is the least-squares slope of position against time over the
  samples of the last ``window_s`` seconds (a first-order Savitzky-Golay-style smoother,
  robust to per-frame jitter of the box bottom).  The speed is reported in km/h (capped at
  ``max_kmh``), with the running mean and maximum of the track, and the heading in
  degrees (0 along the world +X axis, 90 along +Y; ``None`` below ``heading_min_kmh``).
  Samples come from every confirmed track reported (``TRACKING``, and ``RECOVERY`` on its
  predicted box); the speed is ``None`` until the window spans ``min_span_s`` and while
  the ground point is outside the calibrated area.
- **Speeding.** Each :class:`SpeedLimit` names a zone (a
  :class:`~livetrack.analytics.zones.Zone`, tested here with the zone's own polygon and
  anchor, or the name of a zone of a :class:`~livetrack.analytics.zones.ZoneAnalytics`
  that runs earlier in the pipeline, read from ``result.extras["zones"]``) and a limit:
  ``speeding`` starts on the first frame a track in the zone goes faster than the limit
  and ends when it slows below ``limit - release_kmh`` (``reason`` ``"slowed"``: the
  hysteresis), leaves the zone (``"left_zone"``), has no speed (``"no_speed"``), ends
  (``"track_ended"``) or the stream does (``"end_of_stream"``).

Event data: ``zone``, ``class_id``, ``score``, ``box``, ``speed_kmh``, ``heading_deg`` and
``limit_kmh``; the end adds ``max_kmh``, ``duration_s`` and ``reason``.  Per frame
``result.extras["speed"]`` holds columns over the confirmed tracks reported: ``{"ids":
[...], "speed_kmh": [...], "mean_kmh": [...], "max_kmh": [...], "heading_deg": [...]}``
(``None`` where unknown); :func:`speed_of` picks one track's row.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass
from itertools import combinations
from types import SimpleNamespace
from typing import Any

import numpy as np

from livetrack.analytics._slots import SlotState, box_list, rows_in
from livetrack.analytics.geometry import AnchorSet, PolygonSet, segments_touch
from livetrack.analytics.kernels import edge_table, resolve_backend
from livetrack.analytics.zones import Zone
from livetrack.errors import ConfigError
from livetrack.types import STATE_CODES, TRACK_ENDED, Event, Frame, FrameResult, TrackState

__all__ = ["Calibration", "SpeedAnalytics", "SpeedConfig", "SpeedLimit", "homography", "speed_of"]

_TRACKING = STATE_CODES.index(TrackState.TRACKING)
_RECOVERY = STATE_CODES.index(TrackState.RECOVERY)
_MS_TO_KMH = 3.6
_REBASE_S = 600.0  # the common time origin of the terms moves to now after this long
_END_REASONS = {1: "left_zone", 2: "no_speed", 3: "slowed"}  # speeding end codes
_NO_SPEEDS: dict[str, list] = {
    "ids": [],
    "speed_kmh": [],
    "mean_kmh": [],
    "max_kmh": [],
    "heading_deg": [],
}


def _quad(points: object, what: str, name: str) -> np.ndarray:
    """Four distinct finite points, no three collinear, as ``(4, 2)`` float64."""
    try:
        p = np.asarray(points, np.float64)
    except (TypeError, ValueError):
        p = np.zeros(0)
    if p.shape != (4, 2):
        raise ConfigError(
            f"calibration {name!r}: {what} points must be four [x, y] pairs, got {np.shape(points)}"
        )
    if not np.isfinite(p).all():
        raise ConfigError(
            f"calibration {name!r}: {what} points have a non-finite value; give numbers"
        )
    for i, j in combinations(range(4), 2):
        if (p[i] == p[j]).all():
            raise ConfigError(
                f"calibration {name!r}: {what} points {i} and {j} are the same {p[i].tolist()}; "
                "give four different points"
            )
    scale = float(np.ptp(p, axis=0).max())
    for i, j, k in combinations(range(4), 3):
        u, v = p[j] - p[i], p[k] - p[i]
        if abs(u[0] * v[1] - u[1] * v[0]) <= 1e-9 * scale * scale:
            raise ConfigError(
                f"calibration {name!r}: {what} points {i}, {j} and {k} are collinear; "
                "pick four points of which no three lie on a line"
            )
    return p


def homography(src: np.ndarray, dst: np.ndarray) -> np.ndarray:
    """The 3x3 homography mapping four ``src`` points onto four ``dst`` points (float64).

    The normalised DLT (Hartley & Zisserman, algorithm 4.2): both point sets are moved to
    their centroid and scaled to a mean distance of sqrt(2), the 8x8 system with
    ``h33 = 1`` is solved, and the normalisation is undone.

    Examples
    --------
    >>> src = np.array([[0, 0], [10, 0], [10, 10], [0, 10]], float)
    >>> h = homography(src, 2 * src + 1)
    >>> np.round(h / h[2, 2], 6).tolist()
    [[2.0, 0.0, 1.0], [0.0, 2.0, 1.0], [0.0, 0.0, 1.0]]
    """

    def normaliser(p: np.ndarray) -> np.ndarray:
        c = p.mean(axis=0)
        d = np.sqrt(((p - c) ** 2).sum(axis=1)).mean()
        s = math.sqrt(2.0) / d
        return np.array([[s, 0, -s * c[0]], [0, s, -s * c[1]], [0, 0, 1]])

    src = np.asarray(src, np.float64)
    dst = np.asarray(dst, np.float64)
    ts, td = normaliser(src), normaliser(dst)
    a = (np.c_[src, np.ones(4)] @ ts.T)[:, :2]
    b = (np.c_[dst, np.ones(4)] @ td.T)[:, :2]
    m = np.zeros((8, 8))
    rhs = np.zeros(8)
    for i, ((x, y), (u, v)) in enumerate(zip(a, b, strict=True)):
        m[2 * i] = [x, y, 1, 0, 0, 0, -u * x, -u * y]
        m[2 * i + 1] = [0, 0, 0, x, y, 1, -v * x, -v * y]
        rhs[2 * i], rhs[2 * i + 1] = u, v
    h = np.append(np.linalg.solve(m, rhs), 1.0).reshape(3, 3)
    h = np.linalg.inv(td) @ h @ ts
    return h / h[2, 2]


@dataclass(frozen=True)
class Calibration:
    """A camera's ground plane: four image points and their world coordinates.

    Parameters
    ----------
    image_points : sequence of (x, y)
        Four points in pixels, in order around the calibrated area (a simple
        quadrilateral), no three collinear.
    world_points : sequence of (X, Y)
        The same points on the ground plane in metres, in the same order.
    name : str
        The camera's name, for messages.

    Attributes
    ----------
    matrix : np.ndarray
        The 3x3 float64 homography from pixels to metres.
    area : PolygonSet
        The calibrated quadrilateral (image points).

    Raises
    ------
    ConfigError
        One line naming the problem: not four points, non-finite values, duplicates, three
        collinear points, a self-intersecting quadrilateral, or a mapping that folds the area
        through the horizon (a concave quadrilateral matched with a convex one).

    Examples
    --------
    >>> cal = Calibration([[0, 0], [100, 0], [100, 50], [0, 50]],
    ...                   [[0, 0], [20, 0], [20, 10], [0, 10]])
    >>> cal.to_world(np.array([[50.0, 25.0]])).round(6).tolist()
    [[10.0, 5.0]]
    >>> Calibration([[0, 0], [1, 1], [2, 2], [0, 5]], [[0, 0], [1, 0], [1, 1], [0, 1]])
    ... # doctest: +ELLIPSIS
    Traceback (most recent call last):
    ...
    livetrack.errors.ConfigError: calibration 'camera': image points 0, 1 and 2 are collinear; ...
    """

    image_points: Sequence[Sequence[float]]
    world_points: Sequence[Sequence[float]]
    name: str = "camera"

    def __post_init__(self) -> None:
        img = _quad(self.image_points, "image", self.name)
        world = _quad(self.world_points, "world", self.name)
        for what, p in (("image", img), ("world", world)):
            if segments_touch(p[0], p[1], p[2], p[3]) or segments_touch(p[1], p[2], p[3], p[0]):
                raise ConfigError(
                    f"calibration {self.name!r}: the {what} points make a self-intersecting "
                    "quadrilateral; list them in order around the area"
                )
        h = homography(img, world)
        w = np.c_[img, np.ones(4)] @ h[2]
        if not (np.sign(w) == np.sign(w[0])).all():
            raise ConfigError(
                f"calibration {self.name!r}: the mapping folds the area through the horizon "
                "(one quadrilateral is concave where the other is not); pick four points "
                "around a convex area, listed in the same order"
            )
        object.__setattr__(self, "image_points", tuple(map(tuple, img.tolist())))
        object.__setattr__(self, "world_points", tuple(map(tuple, world.tolist())))
        object.__setattr__(self, "matrix", h)
        object.__setattr__(self, "area", PolygonSet([img]))

    def to_world(self, points: np.ndarray) -> np.ndarray:
        """``(N, 2)`` ground-plane metres of ``(N, 2)`` image points (pixels)."""
        p = np.asarray(points, np.float64).reshape(-1, 2)
        h = self.matrix
        w = p @ h[2, :2] + h[2, 2]
        return (p @ h[:2, :2].T + h[:2, 2]) / w[:, None]

    def covers(self, points: np.ndarray) -> np.ndarray:
        """``(N,)`` bool: which image points lie in the calibrated area (edges included)."""
        return self.area.contains(points)[:, 0]


@dataclass(frozen=True)
class SpeedLimit:
    """A speed limit in one zone.

    Parameters
    ----------
    zone : Zone or str
        The zone: a :class:`~livetrack.analytics.zones.Zone` (tested on the track's box with
        the zone's own polygon and anchor), or the name of a zone of a ``ZoneAnalytics``
        step that runs before the speed step (its ``extras["zones"]`` membership).
    limit_kmh : float
        The limit (> 0).
    """

    zone: Zone | str
    limit_kmh: float

    def __post_init__(self) -> None:
        if not isinstance(self.zone, Zone) and not (isinstance(self.zone, str) and self.zone):
            raise ConfigError(f"SpeedLimit zone={self.zone!r} must be a Zone or a zone name")
        v = self.limit_kmh
        if isinstance(v, bool) or not isinstance(v, int | float) or not 0 < v < math.inf:
            raise ConfigError(
                f"SpeedLimit {self.zone_name!r}: limit_kmh={v!r} must be a number > 0"
            )

    @property
    def zone_name(self) -> str:
        """The zone's name."""
        return self.zone.name if isinstance(self.zone, Zone) else self.zone


@dataclass(frozen=True)
class SpeedConfig:
    """Parameters of :class:`SpeedAnalytics`.

    Parameters
    ----------
    calibration : Calibration
        The camera's ground plane.
    window_s : float
        Length of the sliding window of the least-squares fit (about a second).
    min_span_s : float
        Least time the samples in the window must span before a speed is reported.
    max_kmh : float
        Speeds above it are reported as it (a glitch of the box bottom can fake any speed).
    max_samples : int
        Ring-buffer length per track; the window holds at most this many samples (64: a
        second at 60 fps).
    limits : sequence of SpeedLimit
        Zone speed limits raising ``speeding`` events.
    release_kmh : float
        Hysteresis: a speeding track ends when it slows below ``limit - release_kmh``.
    heading_min_kmh : float
        Below this speed the heading is ``None`` (a still object has no direction).

    Raises
    ------
    ConfigError
        On an invalid value (one line naming it).
    """

    calibration: Calibration
    window_s: float = 1.0
    min_span_s: float = 0.3
    max_kmh: float = 200.0
    max_samples: int = 64
    limits: Sequence[SpeedLimit] = ()
    release_kmh: float = 2.0
    heading_min_kmh: float = 1.0

    def __post_init__(self) -> None:
        if not isinstance(self.calibration, Calibration):
            raise ConfigError(
                f"SpeedConfig calibration={self.calibration!r} must be a Calibration(image_points, "
                "world_points)"
            )
        for name, low in (("window_s", 0.0), ("max_kmh", 0.0)):
            v = getattr(self, name)
            if isinstance(v, bool) or not isinstance(v, int | float) or not low < v < math.inf:
                raise ConfigError(f"SpeedConfig {name}={v!r} must be a finite number > {low:g}")
        for name in ("min_span_s", "release_kmh", "heading_min_kmh"):
            v = getattr(self, name)
            if isinstance(v, bool) or not isinstance(v, int | float) or not 0 <= v < math.inf:
                raise ConfigError(f"SpeedConfig {name}={v!r} must be a finite number >= 0")
        if self.min_span_s > self.window_s:
            raise ConfigError(
                f"SpeedConfig min_span_s={self.min_span_s} is longer than window_s="
                f"{self.window_s}; lower it"
            )
        m = self.max_samples
        if isinstance(m, bool) or not isinstance(m, int) or m < 2:
            raise ConfigError(f"SpeedConfig max_samples={m!r} must be an integer >= 2")
        limits = tuple(self.limits)
        for lim in limits:
            if not isinstance(lim, SpeedLimit):
                raise ConfigError(
                    f"SpeedConfig limits item {lim!r} is not a SpeedLimit(zone, limit_kmh)"
                )
        names = [lim.zone_name for lim in limits]
        if len(set(names)) != len(names):
            raise ConfigError(
                f"SpeedConfig limits: a zone has two limits ({names}); keep one per zone"
            )
        object.__setattr__(self, "limits", limits)


class SpeedAnalytics:
    """Pipeline step: per-track ground speed and heading, and ``speeding`` events.

    Parameters
    ----------
    config : SpeedConfig
        Calibration, smoothing window, cap and speed limits.
    backend : str
        ``"numba"`` (the per-track arithmetic in one compiled kernel,
        :mod:`livetrack.analytics.kernels`), ``"numpy"`` (vectorised over tracks) or
        ``"auto"`` (numba when installed).  Both give the same speeds and events.

    Examples
    --------
    >>> from livetrack.types import Detections, Frame, FrameResult, Tracks
    >>> cal = Calibration([[0, 0], [100, 0], [100, 100], [0, 100]],
    ...                   [[0, 0], [10, 0], [10, 10], [0, 10]])  # 10 pixels per metre
    >>> step = SpeedAnalytics(SpeedConfig(cal))
    >>> img = np.zeros((100, 100), np.uint8)
    >>> for i in range(30):  # 25 fps, 1 pixel = 0.1 m per frame: 2.5 m/s = 9 km/h
    ...     x = 10.0 + i
    ...     res = FrameResult(Frame(img, i, i / 25), Detections.empty(),
    ...                       Tracks(np.array([[x - 5, 40, x + 5, 50]]), id=[1]))
    ...     _ = step.update(res)
    >>> s = speed_of(res.extras["speed"], 1)
    >>> round(s["speed_kmh"], 3), round(s["heading_deg"], 3)
    (9.0, 0.0)
    """

    def __init__(self, config: SpeedConfig, *, backend: str = "auto") -> None:
        self._kernels = resolve_backend(backend, "SpeedAnalytics")
        self.backend = "numpy" if self._kernels is None else "numba"
        if not isinstance(config, SpeedConfig):
            raise ConfigError(f"SpeedAnalytics: {config!r} is not a SpeedConfig")
        self.config = config
        self.calibration = config.calibration
        self.limits = config.limits
        nl = len(self.limits)
        self._limit = np.array([lim.limit_kmh for lim in self.limits])
        self._own = [k for k, lim in enumerate(self.limits) if isinstance(lim.zone, Zone)]
        self._named = [k for k, lim in enumerate(self.limits) if not isinstance(lim.zone, Zone)]
        own_zones = [self.limits[k].zone for k in self._own]
        self._anchors = AnchorSet([z.anchor for z in own_zones]) if own_zones else None
        self._own_cols = np.array(self._own, np.int64)
        self._anchors_matrix = self._anchors.matrix if own_zones else np.zeros((4, 2))
        self._required = self._anchors.required if own_zones else np.zeros((1, 0), bool)
        self._edges, self._starts = np.zeros((0, 11)), np.zeros(1, np.int64)
        self._bufs: dict[int, Any] = {}
        self._relative = any(z.units == "fractions" for z in own_zones)
        self._size: tuple[int, int] | None = None
        if own_zones and not self._relative:
            self._bind((1, 1))
        k = config.max_samples
        self.state = SlotState(
            {
                "first_t": ((), np.float64, math.inf),  # first sample since it is in the area
                "ssum": ((), np.float64, 0.0),  # sum, number and maximum of its speeds
                "scount": ((), np.int64, 0),
                "smax": ((), np.float64, 0.0),
                "speeding": ((nl,), bool, False),
                "since": ((nl,), np.float64, 0.0),
                "top": ((nl,), np.float64, 0.0),
                "box": ((4,), np.float32, 0.0),
                "score": ((), np.float32, 0.0),
                "cls": ((), np.int32, 0),
                "last": ((2,), np.float64, math.nan),  # last speed, heading
            },
            shared={
                # the least-squares terms outer([1, t], [1, t, X, Y]) of each track's sample in
                # each frame of the window (t from a common origin), and their sums
                "ring": ((k, 2, 4), np.float64, 0.0),
                "sums": ((2, 4), np.float64, 0.0),
            },
        )
        self._k = k
        self._ring_t = np.zeros(k)  # the frames in the window: their times ...
        self._head = 0  # ... the next one to write ...
        self._frames = 0  # ... and how many there are
        self._origin: float | None = None  # the common time origin of the terms
        # box -> homogeneous ground point: H @ (bottom centre, 1)
        h = self.calibration.matrix
        bottom = np.array([[0.5, 0.0], [0.0, 0.0], [0.5, 0.0], [0.0, 1.0]])
        self._to_plane = bottom @ h[:, :2].T  # (4, 3)
        self._plane_off = h[:, 2].copy()
        self._covers = self.calibration.area.bind(AnchorSet(["bottom_center"]))
        self._quad = edge_table([np.asarray(self.calibration.image_points)])[0]

    def update(self, result: FrameResult) -> list[Event]:
        """Add this frame's ground points; the speeding events that fired.

        The window is a ring of the last frames shared by all tracks: each holds every
        track's least-squares terms (zero for a track absent from it), so dropping the oldest
        frame is one subtraction for all tracks.

        Parameters
        ----------
        result : FrameResult
            The frame's result (``tracks``; ``extras["zones"]`` for limits named by zone).

        Returns
        -------
        list of Event
            ``speeding`` starts and ends.
        """
        frame = result.frame
        events: list[Event] = []
        tracks = result.tracks
        per_track: dict[str, list] = _NO_SPEEDS
        if len(tracks):
            ids, rows = rows_in(tracks, (_TRACKING, _RECOVERY))
            if rows is None:
                per_track = self._step(
                    ids, tracks.xyxy, tracks.score, tracks.class_id, result, events
                )
            elif ids:
                per_track = self._step(
                    ids,
                    tracks.xyxy[rows],
                    tracks.score[rows],
                    tracks.class_id[rows],
                    result,
                    events,
                )
        for e in result.events:
            if e.kind == TRACK_ENDED:
                slot = self.state.find(e.track_id)
                if slot is not None:
                    for k in np.flatnonzero(self.state.speeding[slot]).tolist():
                        self._end(slot, k, frame, "track_ended", events)
                    self.state.release(e.track_id)
        result.extras["speed"] = per_track
        return events

    def _step(
        self,
        ids: list[int],
        xyxy: np.ndarray,
        score: np.ndarray,
        cls: np.ndarray,
        result: FrameResult,
        events: list[Event],
    ) -> dict[str, list]:
        cfg = self.config
        st = self.state
        t = float(result.frame.timestamp)
        r = st.rows_for(ids)
        s = r.slots
        # the window: drop the frames older than window_s (and the oldest when it is full)
        if self._origin is None or t - self._origin > _REBASE_S:
            self._rebase(t)
        k = self._k
        cut = t - cfg.window_s - 1e-9
        drop = []
        while self._frames and (
            self._frames == k or self._ring_t[(self._head - self._frames) % k] < cut
        ):
            drop.append((self._head - self._frames) % k)
            self._frames -= 1
        h = self._head
        self._ring_t[h] = t
        self._head = (h + 1) % k
        self._frames += 1
        oldest = self._ring_t[(self._head - self._frames) % k]
        if self._kernels is not None:
            b = self._buffers(len(ids))
            if self._named:
                self._named_zones(ids, result, b.inside)
            if self._own and self._relative and result.frame.size != self._size:
                self._bind(result.frame.size)
            b.fp[:] = (
                t,
                t - self._origin,
                oldest,
                cfg.min_span_s,
                cfg.max_kmh,
                cfg.heading_min_kmh,
                cfg.release_kmh,
            )
            fired = self._kernels.speed_frame(
                xyxy,
                self._to_plane,
                self._plane_off,
                self._quad,
                s,
                st.ring,
                st.sums,
                np.array(drop, np.int64),
                h,
                b.fp,
                r.first_t,
                r.ssum,
                r.scount,
                r.smax,
                b.ok,
                b.kmh,
                b.heading,
                b.has_heading,
                b.mean,
                self._anchors_matrix,
                self._required,
                self._edges,
                self._starts,
                self._own_cols,
                b.inside,
                self._limit,
                r.speeding,
                r.top,
                r.last,
                b.start,
                b.stop,
            )
            ok, kmh, heading, has_heading, mean = b.ok, b.kmh, b.heading, b.has_heading, b.mean
            r.box = xyxy
            r.score = score
            r.cls = cls
            if fired:
                self._speeding_events(r, ids, xyxy, kmh, b.start, b.stop, t, result.frame, events)
        else:
            for d in drop:
                st.sums -= st.ring[:, d]
            st.ring[:, h] = 0.0
            ok, kmh, heading, has_heading = self._numpy_speeds(
                r, s, np.asarray(xyxy, np.float64), h, oldest, t
            )
            mean = np.where(r.scount > 0, r.ssum / np.maximum(r.scount, 1), math.nan)
            r.box = xyxy
            r.score = score
            r.cls = cls
            if self.limits:
                self._speeding(r, ids, xyxy, ok, kmh, heading, has_heading, result, events)
        seen = r.scount > 0
        return {
            "ids": list(ids),
            "speed_kmh": _nullable(kmh, ok),
            "mean_kmh": _nullable(mean, seen),
            "max_kmh": _nullable(r.smax, seen),
            "heading_deg": _nullable(heading, has_heading),
        }

    def _numpy_speeds(
        self, r: Any, s: np.ndarray, x: np.ndarray, h: int, oldest: float, t: float
    ) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """The vectorised path of the kernel: terms into the ring, sums, velocity, statistics."""
        cfg = self.config
        st = self.state
        covered = self._covers(x)[:, 0, 0]
        q = x @ self._to_plane + self._plane_off
        p = np.empty((len(x), 4))
        p[:, 0] = covered  # points outside the calibrated area add nothing
        p[:, 1] = (t - self._origin) * covered
        p[:, 2:] = q[:, :2] / np.where(covered, q[:, 2], 1.0)[:, None]
        terms = p[:, :2, None] * p[:, None, :]  # (n, 2, 4): 1, t, X, Y and t, t^2, tX, tY
        st.ring[s, h] = terms
        sums = st.sums[s] + terms
        st.sums[s] = sums
        # the least-squares slope of X and Y against t over the window
        cnt, sx = sums[:, 0, 0], sums[:, 0, 1]
        den = cnt * sums[:, 1, 1] - sx * sx
        first = np.where(covered, np.minimum(r.first_t, t), math.inf)
        r.first_t = first
        ok = (t - np.maximum(first, oldest) >= cfg.min_span_s - 1e-9) & (den > 1e-12)
        v = (cnt[:, None] * sums[:, 1, 2:] - sx[:, None] * sums[:, 0, 2:]) / np.where(ok, den, 1.0)[
            :, None
        ]
        kmh = np.minimum(_MS_TO_KMH * np.hypot(v[:, 0], v[:, 1]), cfg.max_kmh)
        heading = np.rint(np.degrees(np.arctan2(v[:, 1], v[:, 0])) * 1e6) / 1e6 % 360.0
        used = kmh * ok
        r.ssum = r.ssum + used
        r.scount = r.scount + ok
        r.smax = np.maximum(r.smax, used)
        return ok, kmh, heading, ok & (kmh >= cfg.heading_min_kmh)

    def _rebase(self, t: float) -> None:
        """Move the common time origin of the terms to ``t`` (keeps the sums well conditioned).

        With ``t' = t - d`` the terms ``[1, t, X, Y; t, t^2, tX, tY]`` change linearly, so the
        stored terms and their sums are shifted in place.
        """
        if self._origin is not None:
            d = t - self._origin
            st = self.state
            for a in (st.ring, st.sums):
                one, tt = a[..., 0, 0].copy(), a[..., 0, 1].copy()
                a[..., 1, 1] += -2 * d * tt + d * d * one  # t'^2
                a[..., 1, 2:] -= d * a[..., 0, 2:]  # t' X, t' Y
                a[..., 0, 1] = tt - d * one  # t'
                a[..., 1, 0] = a[..., 0, 1]
        self._origin = t

    def _buffers(self, n: int) -> Any:
        """Output arrays of the kernel for ``n`` tracks (reused from frame to frame)."""
        b = self._bufs.get(n)
        if b is None:
            nl = len(self.limits)
            b = SimpleNamespace(
                ok=np.empty(n, bool),
                has_heading=np.empty(n, bool),
                kmh=np.empty(n),
                heading=np.empty(n),
                mean=np.empty(n),
                fp=np.empty(7),
                inside=np.zeros((n, nl), bool),
                start=np.empty((n, nl), bool),
                stop=np.empty((n, nl), np.int8),
            )
            self._bufs[n] = b
        return b

    def _named_zones(self, ids: list[int], result: FrameResult, out: np.ndarray) -> None:
        """Fill the columns of the limits named by zone from ``result.extras["zones"]``."""
        zones = result.extras.get("zones")
        for k in self._named:
            name = self.limits[k].zone_name
            if not isinstance(zones, dict) or name not in zones:
                raise ConfigError(
                    f"SpeedAnalytics: speed limit zone {name!r} is not in "
                    "result.extras['zones']; run a ZoneAnalytics with that zone before the "
                    "speed step, or give the Zone itself in SpeedLimit"
                )
            members = set(zones[name]["ids"])
            out[:, k] = [tid in members for tid in ids]

    def _bind(self, frame_size: tuple[int, int]) -> None:
        """The limit zones in pixels for frames of this size, and their tests."""
        self._size = frame_size
        pixels = [self.limits[k].zone.pixels(frame_size) for k in self._own]
        self._test = PolygonSet(pixels).bind(self._anchors)
        self._edges, self._starts = edge_table(pixels)

    def _in_zones(self, id_list: list[int], boxes: np.ndarray, result: FrameResult) -> np.ndarray:
        """``(n, L)`` bool: track in the zone of each limit."""
        inside = np.zeros((len(id_list), len(self.limits)), bool)
        if self._own:
            size = result.frame.size
            if self._relative and size != self._size:
                self._bind(size)
            if self._kernels is not None:
                geom = np.empty((len(id_list), len(self._own)), bool)
                self._kernels.zones_inside(
                    boxes,
                    self._anchors.matrix,
                    self._anchors.required,
                    self._edges,
                    self._starts,
                    geom,
                )
            else:
                each = self._test(boxes)
                if self._anchors.single:
                    geom = each[:, 0]
                else:
                    geom = (each | ~self._anchors.required).all(axis=1)
            if len(self._own) == len(self.limits):
                return geom
            inside[:, self._own] = geom
        if self._named:
            self._named_zones(id_list, result, inside)
        return inside

    def _speeding(
        self,
        r: Any,
        ids: list[int],
        xyxy: np.ndarray,
        ok: np.ndarray,
        kmh: np.ndarray,
        heading: np.ndarray,
        has_heading: np.ndarray,
        result: FrameResult,
        events: list[Event],
    ) -> None:
        frame = result.frame
        t = float(frame.timestamp)
        inside = self._in_zones(ids, xyxy, result)
        if self._kernels is not None:
            start = np.empty(inside.shape, bool)
            stop = np.empty(inside.shape, np.int8)
            if not self._kernels.speeding_update(
                inside,
                ok,
                kmh,
                heading,
                has_heading,
                self._limit,
                self.config.release_kmh,
                r.speeding,
                r.top,
                r.last,
                start,
                stop,
            ):
                return
            self._speeding_events(r, ids, xyxy, kmh, start, stop, t, frame, events)
            return
        active = r.speeding
        fast = ok[:, None] & (kmh[:, None] > self._limit)
        start = inside & fast & ~active
        slow = ok[:, None] & (kmh[:, None] < self._limit - self.config.release_kmh)
        stop = active & (~inside | ~ok[:, None] | slow)
        r.top = np.where(active & ok[:, None], np.maximum(r.top, kmh[:, None]), r.top)
        last = np.empty((len(ids), 2))
        last[:, 0] = np.where(ok, kmh, np.nan)
        last[:, 1] = np.where(has_heading, heading, np.nan)
        r.last = last
        if not (start.any() or stop.any()):
            return
        code = np.where(~inside, 1, np.where(~ok[:, None], 2, 3)) * stop
        self._speeding_events(r, ids, xyxy, kmh, start, code, t, frame, events)

    def _speeding_events(
        self,
        r: Any,
        ids: list[int],
        xyxy: np.ndarray,
        kmh: np.ndarray,
        start: np.ndarray,
        stop: np.ndarray,
        t: float,
        frame: Frame,
        events: list[Event],
    ) -> None:
        """The ``speeding`` events of this frame: ``stop`` holds the end reason codes."""
        st = self.state
        slots = r.slots
        last = r.last
        st.flush()  # the events below read and write through slots
        for row, k in zip(*np.nonzero(stop), strict=True):
            reason = _END_REASONS[int(stop[row, k])]
            self._end(int(slots[row]), int(k), frame, reason, events)
        for row, k in zip(*np.nonzero(start), strict=True):
            slot = int(slots[row])
            st.speeding[slot, k] = True
            st.since[slot, k] = t
            st.top[slot, k] = kmh[row]
            lim = self.limits[k]
            events.append(
                Event(
                    "speeding",
                    frame.index,
                    t,
                    ids[row],
                    {
                        "zone": lim.zone_name,
                        "class_id": int(st.cls[slot]),
                        "score": round(float(st.score[slot]), 4),
                        "box": box_list(xyxy[row]),
                        "speed_kmh": round(float(kmh[row]), 3),
                        "heading_deg": _opt(last[row, 1]),
                        "limit_kmh": float(lim.limit_kmh),
                    },
                    phase="start",
                )
            )

    def _end(
        self, slot: int, k: int, frame: Frame | None, reason: str, events: list[Event]
    ) -> None:
        st = self.state
        st.speeding[slot, k] = False
        lim = self.limits[k]
        t = float(frame.timestamp) if frame is not None else 0.0
        events.append(
            Event(
                "speeding",
                frame.index if frame is not None else -1,
                t,
                int(st.ids[slot]),
                {
                    "zone": lim.zone_name,
                    "class_id": int(st.cls[slot]),
                    "score": round(float(st.score[slot]), 4),
                    "box": box_list(st.box[slot]),
                    "speed_kmh": _opt(st.last[slot, 0]),
                    "heading_deg": _opt(st.last[slot, 1]),
                    "limit_kmh": float(lim.limit_kmh),
                    "max_kmh": round(float(st.top[slot, k]), 3),
                    "duration_s": round(t - float(st.since[slot, k]), 6),
                    "reason": reason,
                },
                phase="end",
            )
        )

    def finish(self, frame: Frame | None) -> list[Event]:
        """End of stream: a ``speeding`` end (``reason`` ``"end_of_stream"``) for each open one."""
        events: list[Event] = []
        st = self.state
        for slot in st.live().tolist():
            for k in np.flatnonzero(st.speeding[slot]).tolist():
                self._end(slot, k, frame, "end_of_stream", events)
            st.release(int(st.ids[slot]))
        return events


def _nullable(values: np.ndarray, valid: np.ndarray) -> list[float | None]:
    """``values`` as a list, with None where not ``valid``."""
    out = values.tolist()
    if np.count_nonzero(valid) < len(out):
        out = [v if k else None for v, k in zip(out, valid.tolist(), strict=True)]
    return out


def speed_of(speeds: dict[str, list], track_id: int) -> dict[str, float | None] | None:
    """One track's entry of ``result.extras["speed"]``: ``{"speed_kmh", "mean_kmh", "max_kmh",
    "heading_deg"}``, or None when the track was not reported.

    Examples
    --------
    >>> speed_of({"ids": [4, 9], "speed_kmh": [None, 30.0], "mean_kmh": [None, 28.0],
    ...           "max_kmh": [None, 31.0], "heading_deg": [None, 90.0]}, 9)["speed_kmh"]
    30.0
    """
    try:
        row = speeds["ids"].index(track_id)
    except ValueError:
        return None
    return {k: speeds[k][row] for k in ("speed_kmh", "mean_kmh", "max_kmh", "heading_deg")}


def _opt(value: float) -> float | None:
    v = float(value)
    return None if v != v else round(v, 3)
