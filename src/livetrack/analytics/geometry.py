"""Plane geometry of the analytics steps: polygons, box anchors, sides and segment crossings.

One job: the vectorised tests the zone, line, speed and heatmap steps share, on
``float64`` pixel coordinates (image axes: x to the right, y *down*):

- :func:`check_polygon` / :func:`resolve_points`: a zone polygon, validated (at least three
  finite points, no repeated neighbours, positive area, simple: no two non-adjacent edges
  meet) and given in pixels or in 0-1 fractions of the frame;
- :func:`anchor_points`: the point(s) of each box a test uses (:data:`ANCHORS`);
- :class:`PolygonSet` / :func:`points_in_polygon`: point in polygon by the crossing number
  (the even-odd rule of Shimrat, "Algorithm 112: Position of point relative to polygon",
  CACM 5(8), 1962; the half-open edge convention of Haines, "Point in Polygon Strategies",
  Graphics Gems IV, 1994), with points *on* an edge counted inside;
- :func:`side_of_line`: the side of a directed segment (the sign of the 2-D cross product);
- :func:`segment_intersection`: where a path cuts a segment, with the parameter along it
  (the parametric form of Goldman, "Intersection of two lines in three-space", Graphics
  Gems, 1990), and :func:`segments_touch`, the orientation test used for validation.

Sides are named *as seen in the image*: walking from A to B on the screen, the *left* is on
your left hand.  With y pointing down the cross product ``(B - A) x (P - A)`` is negative on
the left and positive on the right, so :func:`side_of_line` gives -1 on the left and +1 on
the right (for a horizontal segment drawn left to right, left is above it).
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from livetrack.errors import ConfigError

__all__ = [
    "ANCHORS",
    "UNITS",
    "PolygonSet",
    "anchor_indices",
    "anchor_points",
    "check_line",
    "check_polygon",
    "points_in_polygon",
    "polygon_area",
    "resolve_points",
    "segment_intersection",
    "segments_touch",
    "side_of_line",
]

#: the box points a test can use; ``all_corners`` needs all four corners to pass it
ANCHORS = (
    "bottom_center", "center", "top_left", "top_right", "bottom_left", "bottom_right",
    "all_corners",
)
#: how zone and line coordinates are given: pixels, or fractions (0-1) of the frame size
UNITS = ("pixels", "fractions")

# the six single points, as weights of (x1, y1, x2, y2): x = w . box[[0, 2]], y = w . box[[1, 3]]
_POINT_WEIGHTS = {
    "bottom_center": ((0.5, 0.5), (0.0, 1.0)),
    "center": ((0.5, 0.5), (0.5, 0.5)),
    "top_left": ((1.0, 0.0), (1.0, 0.0)),
    "top_right": ((0.0, 1.0), (1.0, 0.0)),
    "bottom_left": ((1.0, 0.0), (0.0, 1.0)),
    "bottom_right": ((0.0, 1.0), (0.0, 1.0)),
}
_POINTS = tuple(_POINT_WEIGHTS)
_CORNERS = ("top_left", "top_right", "bottom_left", "bottom_right")
_EDGE_TOL = 1e-6  # pixels: a point this close to an edge (horizontally) is on it


def anchor_indices(anchor: str) -> tuple[int, ...]:
    """Indices of the single points (columns of :func:`anchor_points` with ``"all"``) of ``anchor``.

    Raises
    ------
    ConfigError
        When ``anchor`` is not one of :data:`ANCHORS`.
    """
    if anchor == "all_corners":
        return tuple(_POINTS.index(c) for c in _CORNERS)
    if anchor not in _POINT_WEIGHTS:
        raise ConfigError(f"anchor {anchor!r} is not one of: {', '.join(ANCHORS)}")
    return (_POINTS.index(anchor),)


def _anchor_matrix(indices: Sequence[int]) -> np.ndarray:
    """``(4, 2k)`` matrix ``M`` with ``xyxy @ M`` the k points (x, y interleaved)."""
    m = np.zeros((4, 2 * len(indices)))
    for k, i in enumerate(indices):
        wx, wy = _POINT_WEIGHTS[_POINTS[i]]
        m[0, 2 * k], m[2, 2 * k] = wx
        m[1, 2 * k + 1], m[3, 2 * k + 1] = wy
    return m


def anchor_points(xyxy: np.ndarray, anchor: str = "bottom_center") -> np.ndarray:
    """The test points of each box.

    Parameters
    ----------
    xyxy : np.ndarray
        ``(N, 4)`` boxes ``x1, y1, x2, y2`` in pixels.
    anchor : str
        One of :data:`ANCHORS` (``bottom_center``: where an object stands on the ground).

    Returns
    -------
    np.ndarray
        ``(N, k, 2)`` float64 points: ``k = 4`` for ``all_corners`` (top-left, top-right,
        bottom-left, bottom-right), else 1.

    Examples
    --------
    >>> anchor_points(np.array([[0, 0, 4, 2]]), "bottom_center").tolist()
    [[[2.0, 2.0]]]
    >>> anchor_points(np.array([[0, 0, 4, 2]]), "all_corners")[0].tolist()
    [[0.0, 0.0], [4.0, 0.0], [0.0, 2.0], [4.0, 2.0]]
    """
    idx = anchor_indices(anchor)
    boxes = np.asarray(xyxy, np.float64).reshape(-1, 4)
    return (boxes @ _anchor_matrix(idx)).reshape(len(boxes), len(idx), 2)


class AnchorSet:
    """The union of the points several anchors need, computed with one matrix product.

    Parameters
    ----------
    anchors : sequence of str
        One anchor per test (zone or line), each one of :data:`ANCHORS`.

    Attributes
    ----------
    required : np.ndarray
        ``(U, T)`` bool: test ``t`` needs point ``u`` (every needed point must pass).
    single : bool
        Every test uses the same single point (the fast common case).
    """

    def __init__(self, anchors: Sequence[str]) -> None:
        per_test = [anchor_indices(a) for a in anchors]
        used = sorted({i for idx in per_test for i in idx}) or [0]
        self.used = tuple(used)
        self.matrix = _anchor_matrix(used)
        self.required = np.zeros((len(used), len(per_test)), bool)
        for t, idx in enumerate(per_test):
            for i in idx:
                self.required[used.index(i), t] = True
        self.single = len(used) == 1
        weights = self.required / np.maximum(self.required.sum(0), 1)
        self.mean_weights = weights  # (U, T): each test's reference point is its points' mean

    def points(self, xyxy: np.ndarray) -> np.ndarray:
        """``(N, U, 2)`` float64 points of ``(N, 4)`` boxes."""
        boxes = np.asarray(xyxy, np.float64).reshape(-1, 4)
        return (boxes @ self.matrix).reshape(len(boxes), len(self.used), 2)


# --------------------------------------------------------------------------- polygons


def polygon_area(points: np.ndarray) -> float:
    """Signed area of a polygon (shoelace formula; positive when counter-clockwise with y up).

    Examples
    --------
    >>> polygon_area(np.array([[0, 0], [4, 0], [4, 3]]))
    6.0
    """
    p = np.asarray(points, np.float64)
    x, y = p[:, 0], p[:, 1]
    return float(0.5 * (np.dot(x, np.roll(y, -1)) - np.dot(y, np.roll(x, -1))))


def _orient(p: np.ndarray, q: np.ndarray, r: np.ndarray) -> np.ndarray:
    """Sign of ``(q - p) x (r - p)`` (vectorised over the leading axes)."""
    v = (q[..., 0] - p[..., 0]) * (r[..., 1] - p[..., 1]) - (q[..., 1] - p[..., 1]) * (
        r[..., 0] - p[..., 0]
    )
    return np.sign(v)


def _on_segment(p: np.ndarray, q: np.ndarray, r: np.ndarray) -> np.ndarray:
    """For collinear ``p, q, r``: ``r`` lies within the bounding box of ``p q``."""
    return (
        (np.minimum(p[..., 0], q[..., 0]) <= r[..., 0])
        & (r[..., 0] <= np.maximum(p[..., 0], q[..., 0]))
        & (np.minimum(p[..., 1], q[..., 1]) <= r[..., 1])
        & (r[..., 1] <= np.maximum(p[..., 1], q[..., 1]))
    )


def segments_touch(p1: np.ndarray, p2: np.ndarray, q1: np.ndarray, q2: np.ndarray) -> np.ndarray:
    """Whether segments ``p1 p2`` and ``q1 q2`` share a point (crossing, touching or overlapping).

    The orientation test of Cormen et al., *Introduction to Algorithms*, section 33.1
    (``SEGMENTS-INTERSECT``), vectorised over the leading axes of the ``(..., 2)`` inputs.

    Examples
    --------
    >>> a = np.array([0.0, 0.0]); b = np.array([2.0, 2.0])
    >>> bool(segments_touch(a, b, np.array([0.0, 2.0]), np.array([2.0, 0.0])))
    True
    >>> bool(segments_touch(a, b, np.array([3.0, 0.0]), np.array([4.0, 0.0])))
    False
    """
    d1, d2 = _orient(q1, q2, p1), _orient(q1, q2, p2)
    d3, d4 = _orient(p1, p2, q1), _orient(p1, p2, q2)
    proper = (d1 * d2 < 0) & (d3 * d4 < 0)
    return (
        proper
        | ((d1 == 0) & _on_segment(q1, q2, p1))
        | ((d2 == 0) & _on_segment(q1, q2, p2))
        | ((d3 == 0) & _on_segment(p1, p2, q1))
        | ((d4 == 0) & _on_segment(p1, p2, q2))
    )


def check_polygon(points: object, name: str, units: str = "pixels") -> np.ndarray:
    """A zone polygon as ``(K, 2)`` float64, validated.

    Parameters
    ----------
    points : array-like
        ``K >= 3`` vertices ``(x, y)`` in order around the polygon (either direction).
    name : str
        The zone's name, for the error message.
    units : str
        ``"pixels"`` or ``"fractions"`` (0-1 of the frame width and height; checked here).

    Returns
    -------
    np.ndarray
        The vertices.

    Raises
    ------
    ConfigError
        One line naming the zone and the problem: fewer than three points, non-finite or
        out-of-range values, a repeated point, zero area (collinear points), or two
        non-adjacent edges that meet (a self-intersecting polygon).

    Examples
    --------
    >>> check_polygon([[0, 0], [1, 0], [1, 1], [0, 1]], "door", units="fractions").shape
    (4, 2)
    >>> check_polygon([[0, 0], [2, 2], [2, 0], [0, 2]], "bow")
    Traceback (most recent call last):
    ...
    livetrack.errors.ConfigError: zone 'bow': polygon edges 0 and 2 cross (the polygon intersects itself); list the points in order around the zone
    """
    if units not in UNITS:
        raise ConfigError(f"zone {name!r}: units {units!r} must be 'pixels' or 'fractions'")
    try:
        p = np.asarray(points, np.float64)
    except (TypeError, ValueError):
        raise ConfigError(
            f"zone {name!r}: polygon {points!r} is not a list of [x, y] points; "
            "write e.g. [[0, 0], [100, 0], [100, 80]]"
        ) from None
    if p.ndim != 2 or p.shape[1] != 2 or len(p) < 3:
        raise ConfigError(
            f"zone {name!r}: polygon needs at least 3 [x, y] points, got shape "
            f"{tuple(p.shape)}; write e.g. [[0, 0], [100, 0], [100, 80]]"
        )
    if not np.isfinite(p).all():
        raise ConfigError(f"zone {name!r}: polygon has a non-finite coordinate; give numbers")
    _check_fractions(p, f"zone {name!r}", units)
    nxt = np.roll(p, -1, axis=0)
    same = np.flatnonzero((p == nxt).all(axis=1))
    if len(same):
        i = int(same[0])
        raise ConfigError(
            f"zone {name!r}: polygon point {(i + 1) % len(p)} repeats point {i}; remove it"
        )
    spread = np.linalg.svd(p - p.mean(axis=0), compute_uv=False)
    if spread[1] <= 1e-12 * spread[0]:
        raise ConfigError(
            f"zone {name!r}: polygon has zero area (its points are collinear); give a real region"
        )
    k = len(p)
    i, j = np.triu_indices(k, 2)
    keep = ~((i == 0) & (j == k - 1))  # the first and the last edge are adjacent
    i, j = i[keep], j[keep]
    if len(i):
        hit = segments_touch(p[i], nxt[i], p[j], nxt[j])
        if hit.any():
            a, b = int(i[hit][0]), int(j[hit][0])
            raise ConfigError(
                f"zone {name!r}: polygon edges {a} and {b} cross (the polygon intersects "
                "itself); list the points in order around the zone"
            )
    return p


def _check_fractions(p: np.ndarray, what: str, units: str) -> None:
    if units == "fractions" and ((p < 0) | (p > 1)).any():
        bad = p[((p < 0) | (p > 1)).any(axis=1)][0].tolist()
        raise ConfigError(
            f"{what}: point {bad} is outside 0-1 but units are 'fractions'; "
            "give fractions of the frame size or set units='pixels'"
        )


def check_line(a: object, b: object, name: str, units: str = "pixels") -> tuple[np.ndarray, np.ndarray]:
    """The end points A and B of a counting line as two ``(2,)`` float64 arrays, validated.

    Raises
    ------
    ConfigError
        When a point is not two finite numbers, a fraction is outside 0-1, or A equals B
        (a zero-length line).

    Examples
    --------
    >>> check_line([0, 5], [0, 5], "gate")
    Traceback (most recent call last):
    ...
    livetrack.errors.ConfigError: line 'gate': A and B are the same point [0.0, 5.0] (a zero-length line); give two different end points
    """
    if units not in UNITS:
        raise ConfigError(f"line {name!r}: units {units!r} must be 'pixels' or 'fractions'")
    out = []
    for label, value in (("A", a), ("B", b)):
        try:
            v = np.asarray(value, np.float64).reshape(-1)
        except (TypeError, ValueError):
            v = np.zeros(0)
        if v.shape != (2,) or not np.isfinite(v).all():
            raise ConfigError(
                f"line {name!r}: end point {label}={value!r} must be two finite numbers [x, y]"
            )
        out.append(v)
    _check_fractions(np.stack(out), f"line {name!r}", units)
    if (out[0] == out[1]).all():
        raise ConfigError(
            f"line {name!r}: A and B are the same point {out[0].tolist()} (a zero-length line); "
            "give two different end points"
        )
    return out[0], out[1]


def resolve_points(points: np.ndarray, units: str, frame_size: tuple[int, int]) -> np.ndarray:
    """``(K, 2)`` points in pixels: fractions are scaled by the frame ``(width, height)``.

    Examples
    --------
    >>> resolve_points(np.array([[0.5, 1.0]]), "fractions", (640, 480)).tolist()
    [[320.0, 480.0]]
    """
    p = np.asarray(points, np.float64)
    if units == "fractions":
        return p * np.asarray(frame_size, np.float64)
    return p


class PolygonSet:
    """Several polygons tested at once against many points (crossing number, edges inclusive).

    The edges of all polygons are concatenated, so a test of M points against Z polygons
    with E edges in all is a handful of numpy operations on ``(M, E)`` arrays and one
    ``reduceat`` per polygon boundary.

    Parameters
    ----------
    polygons : sequence of np.ndarray
        ``(K_z, 2)`` vertices of each polygon, in pixels.

    Examples
    --------
    >>> square = np.array([[0, 0], [10, 0], [10, 10], [0, 10]], float)
    >>> tri = np.array([[5, 5], [20, 5], [5, 20]], float)
    >>> PolygonSet([square, tri]).contains(np.array([[1, 1], [10, 7], [15, 9], [30, 30]])).tolist()
    [[True, False], [True, True], [False, True], [False, False]]
    """

    def __init__(self, polygons: Sequence[np.ndarray]) -> None:
        polys = [np.asarray(p, np.float64).reshape(-1, 2) for p in polygons]
        self.n = len(polys)
        if not polys:
            self.starts = np.zeros(0, np.intp)
            return
        a = np.concatenate(polys)
        b = np.concatenate([np.roll(p, -1, axis=0) for p in polys])
        self.starts = np.cumsum([0] + [len(p) for p in polys[:-1]]).astype(np.intp)
        x1, y1, x2, y2 = a[:, 0], a[:, 1], b[:, 0], b[:, 1]
        horizontal = y1 == y2
        dy = np.where(horizontal, 1.0, y2 - y1)
        self._x1, self._y1, self._y2 = x1, y1, y2
        self._slope = np.where(horizontal, 0.0, (x2 - x1) / dy)  # dx per unit y
        self._ymin = np.minimum(y1, y2) - _EDGE_TOL
        self._ymax = np.maximum(y1, y2) + _EDGE_TOL
        # on the edge: px - x(py) within [lo, hi]; a horizontal edge spans its whole x range
        self._lo = np.where(horizontal, np.minimum(x1, x2) - x1, 0.0) - _EDGE_TOL
        self._hi = np.where(horizontal, np.maximum(x1, x2) - x1, 0.0) + _EDGE_TOL

    def contains(self, points: np.ndarray) -> np.ndarray:
        """``(M, Z)`` bool: point m is inside (or on the boundary of) polygon z.

        Parameters
        ----------
        points : np.ndarray
            ``(M, 2)`` points in pixels.
        """
        pts = np.asarray(points, np.float64).reshape(-1, 2)
        if self.n == 0 or len(pts) == 0:
            return np.zeros((len(pts), self.n), bool)
        px, py = pts[:, :1], pts[:, 1:]
        d = px - (self._x1 + (py - self._y1) * self._slope)  # (M, E): right of the edge's x at py
        spans = (self._y1 > py) != (self._y2 > py)
        inside = np.logical_xor.reduceat(spans & (d < 0), self.starts, axis=1)
        on = (py >= self._ymin) & (py <= self._ymax) & (d >= self._lo) & (d <= self._hi)
        return inside | np.logical_or.reduceat(on, self.starts, axis=1)


def points_in_polygon(points: np.ndarray, polygon: np.ndarray) -> np.ndarray:
    """``(M,)`` bool: which points lie inside ``polygon`` or on its boundary.

    Examples
    --------
    >>> sq = np.array([[0, 0], [4, 0], [4, 4], [0, 4]], float)
    >>> points_in_polygon(np.array([[2, 2], [4, 2], [4, 4], [5, 2]]), sq).tolist()
    [True, True, True, False]
    """
    return PolygonSet([polygon]).contains(points)[:, 0]


# --------------------------------------------------------------------------- lines


def side_of_line(points: np.ndarray, a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Side of each point relative to the directed segment A -> B, as seen in the image.

    Parameters
    ----------
    points : np.ndarray
        ``(..., 2)`` points in pixels (y down).
    a, b : np.ndarray
        ``(2,)`` end points; or ``(L, 2)`` for L lines, broadcast against a trailing
        axis of ``points`` of length L (``points`` of shape ``(..., L, 2)``).

    Returns
    -------
    np.ndarray
        int8 of ``points.shape[:-1]``: -1 on the left of A -> B, +1 on the right, 0 on
        the (infinite) line.

    Examples
    --------
    >>> a, b = np.array([0.0, 10.0]), np.array([20.0, 10.0])  # drawn left to right
    >>> side_of_line(np.array([[5.0, 0.0], [5.0, 20.0], [30.0, 10.0]]), a, b).tolist()
    [-1, 1, 0]
    """
    p = np.asarray(points, np.float64)
    a = np.asarray(a, np.float64)
    b = np.asarray(b, np.float64)
    cross = (b[..., 0] - a[..., 0]) * (p[..., 1] - a[..., 1]) - (b[..., 1] - a[..., 1]) * (
        p[..., 0] - a[..., 0]
    )
    return np.sign(cross).astype(np.int8)


def segment_intersection(
    p1: np.ndarray, p2: np.ndarray, a: np.ndarray, b: np.ndarray
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Where the path ``p1 -> p2`` cuts the segment ``a -> b``.

    Solves ``p1 + u (p2 - p1) = a + t (b - a)`` (vectorised over the leading axes).

    Parameters
    ----------
    p1, p2 : np.ndarray
        ``(..., 2)`` start and end of each path.
    a, b : np.ndarray
        ``(..., 2)`` end points of each segment (broadcast against the paths).

    Returns
    -------
    hit : np.ndarray
        bool: the path and the segment meet (``0 <= t <= 1`` and ``0 <= u <= 1``; parallel
        paths never hit).
    t : np.ndarray
        Parameter along ``a -> b`` of the meeting point of the two infinite lines (NaN
        when parallel): 0 at A, 1 at B.
    u : np.ndarray
        Parameter along ``p1 -> p2``.

    Examples
    --------
    >>> hit, t, u = segment_intersection(np.array([5.0, -1]), np.array([5.0, 1]),
    ...                                  np.array([0.0, 0]), np.array([10.0, 0]))
    >>> bool(hit), float(t), float(u)
    (True, 0.5, 0.5)
    >>> bool(segment_intersection(np.array([15.0, -1]), np.array([15.0, 1]),
    ...                           np.array([0.0, 0]), np.array([10.0, 0]))[0])
    False
    """
    p1 = np.asarray(p1, np.float64)
    p2 = np.asarray(p2, np.float64)
    a = np.asarray(a, np.float64)
    b = np.asarray(b, np.float64)
    r = p2 - p1
    s = b - a
    q = a - p1
    denom = r[..., 0] * s[..., 1] - r[..., 1] * s[..., 0]
    parallel = denom == 0
    safe = np.where(parallel, 1.0, denom)
    t = np.where(parallel, np.nan, (q[..., 0] * r[..., 1] - q[..., 1] * r[..., 0]) / safe)
    u = np.where(parallel, np.nan, (q[..., 0] * s[..., 1] - q[..., 1] * s[..., 0]) / safe)
    with np.errstate(invalid="ignore"):
        hit = ~parallel & (t >= 0) & (t <= 1) & (u >= 0) & (u <= 1)
    return hit, t, u
