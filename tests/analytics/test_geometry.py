"""Tests of livetrack.analytics.geometry: anchors, point in polygon, sides, segment crossings."""

from __future__ import annotations

import cv2
import numpy as np
import pytest

from livetrack.analytics.geometry import (
    ANCHORS,
    AnchorSet,
    PolygonSet,
    anchor_points,
    check_line,
    check_polygon,
    is_convex,
    points_in_polygon,
    resolve_points,
    segment_intersection,
    segments_touch,
    side_of_line,
)
from livetrack.errors import ConfigError

SQUARE = np.array([[0, 0], [10, 0], [10, 10], [0, 10]], float)
# an L shape (concave): the square minus its top-right quarter
ELL = np.array([[0, 0], [5, 0], [5, 5], [10, 5], [10, 10], [0, 10]], float)


def test_anchor_points_of_every_anchor():
    box = np.array([[2, 4, 6, 10]])
    expect = {
        "bottom_center": [[4, 10]],
        "center": [[4, 7]],
        "top_left": [[2, 4]],
        "top_right": [[6, 4]],
        "bottom_left": [[2, 10]],
        "bottom_right": [[6, 10]],
        "all_corners": [[2, 4], [6, 4], [2, 10], [6, 10]],
    }
    assert set(expect) == set(ANCHORS)
    for name, pts in expect.items():
        assert anchor_points(box, name)[0].tolist() == pts, name
    with pytest.raises(ConfigError, match="anchor 'middle' is not one of"):
        anchor_points(box, "middle")


def test_anchor_set_shares_points_between_tests():
    s = AnchorSet(["bottom_center", "all_corners", "center"])
    assert len(s.used) == 6 and not s.single
    assert s.required.sum(axis=0).tolist() == [1, 4, 1]
    assert s.points(np.array([[0, 0, 2, 2]])).shape == (1, 6, 2)
    assert AnchorSet(["center", "center"]).single


def test_point_in_polygon_inside_outside_and_on_every_kind_of_boundary():
    pts = np.array(
        [
            [5, 5],  # inside
            [10, 5],  # on a vertical edge
            [5, 10],  # on a horizontal edge
            [0, 0],  # on a vertex
            [10, 10],  # on a vertex
            [10.0001, 5],
            [5, -0.0001],
            [11, 11],
            [-1, 5],  # outside
        ]
    )
    assert points_in_polygon(pts, SQUARE).tolist() == [True] * 5 + [False] * 4
    tri = np.array([[0, 0], [10, 0], [0, 10]], float)
    diag = np.array([[5, 5], [2.5, 7.5], [5.01, 5.01]])  # on the hypotenuse, twice; just outside
    assert points_in_polygon(diag, tri).tolist() == [True, True, False]


def test_concave_polygon_notch_is_outside():
    pts = np.array([[7, 2], [9, 4.9], [2, 7], [7.5, 7.5], [5, 2], [7.5, 5], [5, 5]])
    # the notch (x > 5, y < 5) is outside; its two edges and corner are on the boundary
    assert points_in_polygon(pts, ELL).tolist() == [False, False, True, True, True, True, True]


def test_point_in_polygon_agrees_with_opencv_on_random_points():
    rng = np.random.default_rng(0)
    star = np.array(
        [
            [50 + r * np.cos(a), 50 + r * np.sin(a)]
            for a, r in zip(
                np.linspace(0, 2 * np.pi, 10, endpoint=False), [40, 15] * 5, strict=True
            )
        ]
    )
    pts = rng.uniform(0, 100, (2000, 2))
    ours = points_in_polygon(pts, star)
    cv = np.array(
        [
            cv2.pointPolygonTest(
                star.astype(np.float32).reshape(-1, 1, 2), (float(x), float(y)), False
            )
            >= 0
            for x, y in pts
        ]
    )
    assert ours.tolist() == cv.tolist()
    assert 200 < ours.sum() < 1800  # the test covers both answers


def test_polygon_set_equals_one_polygon_at_a_time():
    rng = np.random.default_rng(1)
    polys = [SQUARE, ELL + 3, np.array([[0, 0], [20, 3], [4, 18]], float)]
    pts = rng.uniform(-2, 22, (500, 2))
    together = PolygonSet(polys).contains(pts)
    for z, poly in enumerate(polys):
        assert together[:, z].tolist() == points_in_polygon(pts, poly).tolist()
    assert PolygonSet([]).contains(pts).shape == (500, 0)
    assert PolygonSet(polys).contains(np.zeros((0, 2))).shape == (0, 3)


def test_side_of_line_as_seen_in_the_image():
    a, b = np.array([0.0, 10.0]), np.array([20.0, 10.0])  # left to right: left is above
    assert side_of_line(np.array([[5, 0], [5, 20], [-50, 10]]), a, b).tolist() == [-1, 1, 0]
    # reversed direction swaps the sides; a vertical line drawn downwards has its left at +x
    assert side_of_line(np.array([[5, 0]]), b, a).tolist() == [1]
    assert side_of_line(np.array([[5, 5]]), np.array([0, 0]), np.array([0, 10])).tolist() == [-1]
    # several lines at once, broadcast on the trailing axis
    lines_a = np.array([[0, 10], [0, 0]], float)
    lines_b = np.array([[20, 10], [0, 10]], float)
    pts = np.array([[[5, 0], [5, 0]]], float)
    assert side_of_line(pts, lines_a, lines_b).tolist() == [[-1, -1]]


def test_segment_intersection_parameter_ends_and_parallel():
    a, b = np.array([0.0, 0.0]), np.array([10.0, 0.0])
    p1 = np.array([[2.0, -1], [10.0, -1], [10.5, -1], [0.0, 1], [3.0, -2]])
    p2 = np.array([[2.0, 3], [10.0, 1], [10.5, 1], [10.0, 1], [3.0, -1]])
    hit, t, u = segment_intersection(p1, p2, a, b)
    assert hit.tolist() == [True, True, False, False, False]
    assert t[:3].tolist() == [0.2, 1.0, 1.05] and u[0] == 0.25
    assert np.isnan(t[3])  # parallel
    assert t[4] == pytest.approx(0.3) and u[4] == pytest.approx(2.0)  # the path stops short


def test_segments_touch_crossing_touching_and_collinear_overlap():
    z = np.array
    assert segments_touch(z([0, 0]), z([2, 2]), z([0, 2]), z([2, 0]))
    assert segments_touch(z([0, 0]), z([2, 0]), z([2, 0]), z([3, 5]))  # shared end
    assert segments_touch(z([0, 0]), z([4, 0]), z([2, 0]), z([6, 0]))  # collinear overlap
    assert not segments_touch(z([0, 0]), z([1, 0]), z([2, 0]), z([6, 0]))  # collinear apart
    assert not segments_touch(z([0, 0]), z([1, 1]), z([2, 0]), z([3, -5]))


def _one_line_config_error(fn, *args, match, **kwargs) -> str:
    with pytest.raises(ConfigError, match=match) as info:
        fn(*args, **kwargs)
    message = str(info.value)
    assert "\n" not in message
    return message


def test_check_polygon_rejects_each_problem_naming_the_zone():
    one = _one_line_config_error
    assert "'bow'" in one(
        check_polygon, [[0, 0], [2, 2], [2, 0], [0, 2]], "bow", match="edges 0 and 2 cross"
    )
    one(check_polygon, [[0, 0], [10, 0], [5, 0], [5, 5]], "spike", match="intersects itself")
    one(check_polygon, [[0, 0], [1, 1], [2, 2]], "flat", match="zero area")
    one(check_polygon, [[0, 0], [1, 1], [2, 2], [3, 3]], "flat4", match="zero area")
    one(check_polygon, [[0, 0], [1, 1]], "two", match="at least 3")
    one(check_polygon, [[0, 0], [1, np.nan], [0, 1]], "nan", match="non-finite")
    one(check_polygon, [[0, 0], [1, 0], [1, 0], [0, 1]], "dup", match="repeats point 1")
    one(
        check_polygon,
        [[0, 0], [1.5, 0], [1, 1]],
        "frac",
        units="fractions",
        match=r"point \[1.5, 0.0\] is outside 0-1",
    )
    one(check_polygon, [[0, 0], [1, 0], [1, 1]], "u", units="metres", match="units 'metres'")
    one(check_polygon, "abc", "text", match="not a list|at least 3")
    ok = check_polygon([[0, 0], [1, 0], [1, 1]], "fine", units="fractions")
    assert resolve_points(ok, "fractions", (640, 480)).tolist() == [[0, 0], [640, 0], [640, 480]]


def test_check_line_rejects_zero_length_and_bad_points():
    one = _one_line_config_error
    one(check_line, [3, 4], [3, 4], "gate", match="'gate': A and B are the same point")
    one(check_line, [3, 4, 5], [3, 4], "gate", match="end point A=")
    one(check_line, [0, 0], [np.inf, 4], "gate", match="end point B=")
    one(check_line, [0, 0], [2, 0.5], "gate", units="fractions", match="outside 0-1")
    a, b = check_line([0, 0], (5, 1), "gate")
    assert a.tolist() == [0, 0] and b.tolist() == [5, 1]


def test_convex_shortcut_gives_the_crossing_number_answers_edges_included():
    rng = np.random.default_rng(2)
    hexagon = np.array(
        [
            [50 + 30 * np.cos(a), 40 + 20 * np.sin(a)]
            for a in np.linspace(0, 2 * np.pi, 6, endpoint=False)
        ]
    )
    twelve = np.array(
        [
            [40 + 35 * np.cos(a), 45 + 30 * np.sin(a)]
            for a in np.linspace(0, 2 * np.pi, 12, endpoint=False)
        ]
    )
    star = np.array(
        [
            [40 + r * np.cos(a), 40 + r * np.sin(a)]
            for a, r in zip(
                np.linspace(0, 2 * np.pi, 18, endpoint=False), [35, 12] * 9, strict=True
            )
        ]
    )
    # edge counts 4, 6, 6, 3, 12 (padded to 16) convex; 6, 18 (padded to 24) concave
    polys = [
        SQUARE * 7,
        hexagon,
        hexagon[::-1] + 5,
        np.array([[0, 0], [60, 10], [20, 70]], float),
        twelve,
        ELL * 6,
        star,
    ]
    assert [is_convex(p) for p in polys] == [True] * 5 + [False] * 2
    pts = [rng.uniform(-5, 85, (3000, 2))]
    for p in polys:  # points on every edge and every vertex
        a, b = p, np.roll(p, -1, axis=0)
        u = rng.uniform(0, 1, (len(p), 20, 1))
        pts += [(a[:, None] + u * (b - a)[:, None]).reshape(-1, 2), p]
    pts = np.concatenate(pts)
    fast = PolygonSet(polys).contains(pts)
    reference = PolygonSet(polys, crossing_only=True).contains(pts)
    assert fast.tolist() == reference.tolist()
    n_random = 3000
    assert reference[n_random:].any(axis=1).all()  # every boundary point is inside some polygon


def test_points_on_a_nearly_horizontal_edge_of_a_concave_polygon():
    # y differs by 1e-13 along the top edge: an x-intercept formula breaks there
    dart = np.array([[0, 0], [10, 1e-13], [10, 10], [5, 3], [0, 10]])
    assert not is_convex(dart)
    on_top = np.array([[x, x * 1e-14] for x in (0.5, 3.3, 7.1, 9.9)])
    assert points_in_polygon(on_top, dart).all()
    assert not points_in_polygon(on_top - [0, 1e-3], dart).any()


def test_bind_tests_boxes_as_the_anchor_points_would():
    rng = np.random.default_rng(3)
    boxes = np.sort(rng.uniform(-5, 25, (400, 2, 2)), axis=1).transpose(0, 2, 1).reshape(-1, 4)
    boxes = boxes[:, [0, 2, 1, 3]].astype(np.float32)  # x1 < x2, y1 < y2
    for polys in ([SQUARE, SQUARE + 8], [SQUARE, ELL + 5]):  # convex only, and mixed
        ps = PolygonSet(polys)
        for names in (["bottom_center"], ["center", "all_corners"]):
            anchors = AnchorSet(names)
            got = ps.bind(anchors)(boxes)
            pts = anchors.points(boxes)
            want = np.stack([ps.contains(pts[:, u]) for u in range(pts.shape[1])], axis=1)
            assert got.tolist() == want.tolist()
