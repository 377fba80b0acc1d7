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

from collections.abc import Callable, Sequence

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
    "is_convex",
    "points_in_polygon",
    "polygon_area",
    "resolve_points",
    "segment_intersection",
    "segments_touch",
    "side_of_line",
]

#: the box points a test can use; ``all_corners`` needs all four corners to pass it
ANCHORS = (
    "bottom_center",
    "center",
    "top_left",
    "top_right",
    "bottom_left",
    "bottom_right",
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
        p = np.asarray(xyxy, np.float64).reshape(-1, 4) @ self.matrix
        return p.reshape(len(p), len(self.used), 2)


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
    >>> check_polygon([[0, 0], [2, 2], [2, 0], [0, 2]], "bow")  # doctest: +ELLIPSIS
    Traceback (most recent call last):
    ...
    livetrack.errors.ConfigError: zone 'bow': polygon edges 0 and 2 cross (the polygon ...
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


def check_line(
    a: object, b: object, name: str, units: str = "pixels"
) -> tuple[np.ndarray, np.ndarray]:
    """The end points A and B of a counting line as two ``(2,)`` float64 arrays, validated.

    Raises
    ------
    ConfigError
        When a point is not two finite numbers, a fraction is outside 0-1, or A equals B
        (a zero-length line).

    Examples
    --------
    >>> check_line([0, 5], [0, 5], "gate")  # doctest: +ELLIPSIS
    Traceback (most recent call last):
    ...
    livetrack.errors.ConfigError: line 'gate': A and B are the same point [0.0, 5.0] (a ...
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


def is_convex(points: np.ndarray) -> bool:
    """Whether a simple polygon is convex (every turn the same way; straight turns allowed).

    Examples
    --------
    >>> is_convex(np.array([[0, 0], [4, 0], [4, 4], [0, 4]])), is_convex(np.array(
    ...     [[0, 0], [4, 0], [4, 4], [2, 1], [0, 4]]))
    (True, False)
    """
    p = np.asarray(points, np.float64)
    e = np.roll(p, -1, axis=0) - p
    turn = e[:, 0] * np.roll(e, -1, axis=0)[:, 1] - e[:, 1] * np.roll(e, -1, axis=0)[:, 0]
    return bool((turn >= 0).all() or (turn <= 0).all())


class PolygonSet:
    """Several polygons tested at once against many points (edges and vertices count inside).

    Concave polygons use the crossing number; convex ones (most zones) take a shortcut with
    the same answers: a point is inside when its signed distance to every edge's line is at
    least ``-1e-6`` pixel.  Every polygon's edges are padded to the same count (4, or a
    multiple of 8: a repeated edge for a convex polygon, a zero-length one that never
    crosses for a concave one), so the per-edge booleans of one polygon fill whole 32- or
    64-bit words and "all edges", "any edge" and "odd number of crossings" are one integer
    comparison or bit count per word instead of a ``reduceat`` -- a test of M points
    against Z polygons is a handful of numpy operations on ``(M, E)`` arrays.

    Parameters
    ----------
    polygons : sequence of np.ndarray
        ``(K_z, 2)`` vertices of each polygon, in pixels (simple polygons, as validated by
        :func:`check_polygon`).
    crossing_only : bool
        Use the crossing number for convex polygons too (the reference the tests compare
        the shortcut with).

    Examples
    --------
    >>> square = np.array([[0, 0], [10, 0], [10, 10], [0, 10]], float)
    >>> tri = np.array([[5, 5], [20, 5], [5, 20]], float)
    >>> PolygonSet([square, tri]).contains(np.array([[1, 1], [10, 7], [15, 9], [30, 30]])).tolist()
    [[True, False], [True, True], [False, True], [False, False]]
    """

    def __init__(self, polygons: Sequence[np.ndarray], crossing_only: bool = False) -> None:
        polys = [np.asarray(p, np.float64).reshape(-1, 2) for p in polygons]
        self.n = len(polys)
        convex = np.array([not crossing_only and is_convex(p) for p in polys], bool)
        self._convex = np.flatnonzero(convex)
        self._concave = np.flatnonzero(~convex)
        self._half = _HalfPlanes([polys[z] for z in self._convex]) if len(self._convex) else None
        self._cross = _Crossing([polys[z] for z in self._concave]) if len(self._concave) else None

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
        if self._cross is None:
            return self._half.contains(pts)
        if self._half is None:
            return self._cross.contains(pts)
        out = np.empty((len(pts), self.n), bool)
        out[:, self._convex] = self._half.contains(pts)
        out[:, self._concave] = self._cross.contains(pts)
        return out

    def bind(self, anchors: AnchorSet) -> Callable[[np.ndarray], np.ndarray]:
        """A test of boxes: ``f(xyxy) -> (N, U, Z)`` bool, anchor point u of box n in polygon z.

        When every polygon is convex the anchor's linear map is folded into the half-plane
        matrix, so the test is one matrix product from the boxes and one comparison.

        Examples
        --------
        >>> square = np.array([[0, 0], [10, 0], [10, 10], [0, 10]], float)
        >>> test = PolygonSet([square]).bind(AnchorSet(["bottom_center"]))
        >>> test(np.array([[2, 0, 4, 10], [2, 4, 4, 11]], np.float32))[:, 0, 0].tolist()
        [True, False]
        """
        m, u = anchors.matrix, len(anchors.used)
        if self._cross is None and self.n:
            half = self._half
            # point u = x @ m[:, 2u:2u+2]; its distances = point @ A + b
            w = np.concatenate([m[:, 2 * k : 2 * k + 2] @ half.a for k in range(u)], axis=1)
            thr = np.tile(-half.b, u)
            words = half.words

            def convex(xyxy: np.ndarray) -> np.ndarray:
                x = np.asarray(xyxy, np.float64).reshape(-1, 4)
                ok = x @ w >= thr  # (N, U * E)
                return words.all(ok.reshape(len(x) * u, -1)).reshape(len(x), u, self.n)

            return convex

        def general(xyxy: np.ndarray) -> np.ndarray:
            x = np.asarray(xyxy, np.float64).reshape(-1, 4)
            return self.contains((x @ m).reshape(-1, 2)).reshape(len(x), u, self.n)

        return general


def _padded_edges(polys: list[np.ndarray], repeat: bool) -> tuple[np.ndarray, np.ndarray, int]:
    """Edge start and end points of every polygon padded to the same count ``P``.

    ``P`` is 4 when every polygon has at most 4 edges, else a multiple of 8.  Padding
    repeats the last edge (``repeat``) or adds zero-length edges at the first vertex.
    """
    k = max(len(p) for p in polys)
    pad = 4 if k <= 4 else 8 * -(-k // 8)
    starts, ends = [], []
    for p in polys:
        a, b = p, np.roll(p, -1, axis=0)
        extra = pad - len(p)
        if repeat:
            a = np.concatenate([a, np.repeat(a[-1:], extra, axis=0)])
            b = np.concatenate([b, np.repeat(b[-1:], extra, axis=0)])
        else:
            a = np.concatenate([a, np.repeat(p[:1], extra, axis=0)])
            b = np.concatenate([b, np.repeat(p[:1], extra, axis=0)])
        starts.append(a)
        ends.append(b)
    return np.concatenate(starts), np.concatenate(ends), pad


class _Words:
    """Per-polygon reductions of ``(M, Z * P)`` booleans through integer views of the bytes."""

    def __init__(self, pad: int, n: int) -> None:
        self.dtype = np.uint32 if pad == 4 else np.uint64
        self.per = 1 if pad == 4 else pad // 8  # words per polygon
        self.n = n
        ones = 0x01010101 if pad == 4 else 0x0101010101010101
        self.all_ones = self.dtype(ones)

    def words(self, flags: np.ndarray) -> np.ndarray:
        w = flags.view(self.dtype)
        return w if self.per == 1 else w.reshape(len(flags), self.n, self.per)

    def all(self, flags: np.ndarray) -> np.ndarray:
        eq = self.words(flags) == self.all_ones
        return eq if self.per == 1 else eq.all(axis=2)

    def any(self, flags: np.ndarray) -> np.ndarray:
        nz = self.words(flags) != 0
        return nz if self.per == 1 else nz.any(axis=2)

    def odd(self, flags: np.ndarray) -> np.ndarray:
        bits = np.bitwise_count(self.words(flags))
        return (bits if self.per == 1 else bits.sum(axis=2)) & 1 == 1


class _HalfPlanes:
    """Convex polygons: inside when on the inner side of every edge (within the tolerance)."""

    def __init__(self, polys: list[np.ndarray]) -> None:
        a, b, pad = _padded_edges(polys, repeat=True)
        sign = np.concatenate([np.full(pad, 1.0 if polygon_area(p) >= 0 else -1.0) for p in polys])
        e = b - a
        scale = sign / np.hypot(e[:, 0], e[:, 1])
        # signed distance of p to the edge's line, positive inside: sign * (e x (p - a)) / |e|
        self.a = np.stack([-e[:, 1] * scale, e[:, 0] * scale])  # (2, E)
        self.b = (e[:, 1] * a[:, 0] - e[:, 0] * a[:, 1]) * scale + _EDGE_TOL
        self.words = _Words(pad, len(polys))

    def contains(self, pts: np.ndarray) -> np.ndarray:
        return self.words.all(pts @ self.a >= -self.b)


class _Crossing:
    """Any simple polygons: the crossing number, with points on an edge counted inside.

    For an edge A -> B spanning the point's y (half-open, so each vertex counts once), the
    ray to the left crosses it when the point is right of A B for an edge going down and
    left of it for one going up: the sign of the cross product times the sign of ``B_y -
    A_y``.  The same cross product over the edge length is the point's distance to the
    edge's line, which with the projection on the edge gives the on-edge test (robust for
    nearly horizontal edges, where an x-intercept is not).
    """

    def __init__(self, polys: list[np.ndarray]) -> None:
        a, b, pad = _padded_edges(polys, repeat=False)
        e = b - a
        down = np.where(e[:, 1] < 0, -1.0, 1.0)
        length = np.hypot(e[:, 0], e[:, 1])
        self._ax, self._ay = a[:, 0], a[:, 1]
        self._ex, self._ey = e[:, 0], e[:, 1]
        self._sx, self._sy = e[:, 0] * down, e[:, 1] * down
        self._ylo = np.minimum(a[:, 1], b[:, 1])
        self._yhi = np.maximum(a[:, 1], b[:, 1])
        # cross products are distances times the length; padding edges are never "on"
        self._tol = np.where(length > 0, _EDGE_TOL * length, -1.0)
        self._lo = -_EDGE_TOL * length
        self._hi = length * length + _EDGE_TOL * length
        self._words = _Words(pad, len(polys))

    def contains(self, pts: np.ndarray) -> np.ndarray:
        px, py = pts[:, :1], pts[:, 1:]
        rx = px - self._ax  # (M, E)
        ry = py - self._ay
        cross = self._sx * ry - self._sy * rx
        crossing = (py >= self._ylo) & (py < self._yhi) & (cross > 0)
        dot = self._ex * rx + self._ey * ry
        on = (np.abs(cross) <= self._tol) & (dot >= self._lo) & (dot <= self._hi)
        return self._words.odd(crossing) | self._words.any(on)


def points_in_polygon(points: np.ndarray, polygon: np.ndarray) -> np.ndarray:
    """``(M,)`` bool: which points lie inside ``polygon`` or on its boundary.

    Examples
    --------
    >>> sq = np.array([[0, 0], [4, 0], [4, 4], [0, 4]], float)
    >>> points_in_polygon(np.array([[2, 2], [4, 2], [4, 4], [5, 2]]), sq).tolist()
    [True, True, True, False]
    """
    return PolygonSet([polygon], crossing_only=True).contains(points)[:, 0]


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
