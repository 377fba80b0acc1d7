"""Cost matrices and gated assignment against hand-made cases and brute force."""

from __future__ import annotations

import itertools

import numpy as np
import pytest

from livetrack.track import assignment as asg
from livetrack.track.assignment import (
    _scipy_assignment,
    assign_pairs,
    associate_two_pass,
    centre_distance,
    chi2_gate,
    giou_matrix,
    iou_matrix,
    linear_assignment,
    mahalanobis_cost,
)


def test_iou_hand_values():
    a = np.array([[0, 0, 10, 10], [0, 0, 0, 0]], np.float32)
    b = np.array([[5, 0, 15, 10], [0, 0, 10, 10], [20, 20, 30, 30], [2, 2, 4, 4]])
    iou = iou_matrix(a, b)
    assert iou.shape == (2, 4)
    assert np.allclose(iou[0], [50 / 150, 1.0, 0.0, 4 / 100])
    assert np.all(iou[1] == 0.0)  # degenerate box
    assert iou_matrix(np.zeros((0, 4)), b).shape == (0, 4)


def test_giou_hand_values():
    a = np.array([[0.0, 0, 1, 1]])
    b = np.array([[2.0, 0, 3, 1], [0, 0, 1, 1], [0.5, 0, 1.5, 1], [10, 0, 11, 1]])
    g = giou_matrix(a, b)
    assert np.allclose(g[0, :3], [-1 / 3, 1.0, 1 / 3 - (1.5 - 1.5) / 1.5])
    assert g[0, 3] < g[0, 0] < 0  # farther apart is worse, where IoU is flat at 0
    assert np.all(giou_matrix(a, b) <= iou_matrix(a, b) + 1e-12)


def test_buffered_iou_widens_for_displaced_boxes_only():
    a = np.array([[0.0, 0, 10, 10]])
    b = np.array([[0.0, 0, 10, 10], [12.0, 0, 22, 10]])
    plain = iou_matrix(a, b)
    buf = iou_matrix(a, b, buffer=np.array([0.3]))
    assert buf[0, 0] == pytest.approx(1.0)
    assert plain[0, 1] == 0.0 and buf[0, 1] > 0.1


def test_centre_distance():
    a = np.array([[0.0, 0, 10, 10]])
    b = np.array([[30.0, 40, 40, 50]])
    assert centre_distance(a, b, normalise=False)[0, 0] == pytest.approx(50.0)
    assert centre_distance(a, b)[0, 0] == pytest.approx(5.0)


def test_mahalanobis_matches_explicit_formula_and_gates():
    rng = np.random.default_rng(0)
    zp = rng.normal(size=(3, 4))
    A = rng.normal(size=(3, 4, 4))
    S = A @ np.swapaxes(A, 1, 2) + 0.5 * np.eye(4)
    z = rng.normal(size=(5, 4))
    d2 = mahalanobis_cost(zp, S, z)
    for i, j in itertools.product(range(3), range(5)):
        y = z[j] - zp[i]
        assert d2[i, j] == pytest.approx(y @ np.linalg.inv(S[i]) @ y)
    gated = mahalanobis_cost(zp, S, z, gate=float(np.median(d2)))
    assert np.isinf(gated[d2 > np.median(d2)]).all()
    assert chi2_gate(4, 0.99) == pytest.approx(13.2767, abs=1e-3)
    assert chi2_gate(2, 0.95) == pytest.approx(5.9915, abs=1e-3)
    with pytest.raises(ValueError):
        chi2_gate(4, 1.0)


def test_gated_assignment_is_the_gated_optimum_not_the_cut_optimum():
    cost = np.array([[0.1, 0.3], [0.6, 0.95]])
    # Plain optimum: (0,1)+(1,0) = 0.9; SORT would then cut (1,0) > 0.5 and keep only (0,1).
    # The gated problem prefers (0,0) alone: 0.1 + 0.5 (one pair unmade) < 0.3 + 0.5.
    m, ur, uc = linear_assignment(cost, 0.5)
    assert m.tolist() == [[0, 0]] and ur.tolist() == [1] and uc.tolist() == [1]
    r, c = _scipy_assignment(cost, 0.5)
    assert list(zip(r.tolist(), c.tolist(), strict=True)) == [(0, 0)]


def test_hand_cases_and_empty():
    m, ur, uc = linear_assignment(np.array([[0.1, 0.9], [0.2, 0.95]]), threshold=0.5)
    assert m.tolist() == [[0, 0]] and ur.tolist() == [1] and uc.tolist() == [1]
    m, ur, uc = linear_assignment(np.array([[4.0, 1, 3], [2, 0, 5], [3, 2, 2]]))
    assert sorted(map(tuple, m.tolist())) == [(0, 1), (1, 0), (2, 2)]
    m, ur, uc = linear_assignment(np.zeros((0, 3)), 0.5)
    assert m.shape == (0, 2) and ur.size == 0 and uc.tolist() == [0, 1, 2]
    m, ur, uc = linear_assignment(np.full((2, 2), np.inf), 0.5)
    assert m.shape == (0, 2) and ur.tolist() == [0, 1]


def _objective(cost, rows, cols, thr):
    n, m = cost.shape
    return cost[rows, cols].sum() + thr * (min(n, m) - len(rows))


def _brute(cost, thr):
    n, m = cost.shape
    best = np.inf
    for assign in itertools.product(range(-1, m), repeat=n):
        cols = [a for a in assign if a >= 0]
        if len(cols) != len(set(cols)):
            continue
        pairs = [(i, a) for i, a in enumerate(assign) if a >= 0]
        if any(not np.isfinite(cost[i, a]) or cost[i, a] > thr for i, a in pairs):
            continue
        best = min(best, sum(cost[i, a] for i, a in pairs) + thr * (min(n, m) - len(pairs)))
    return best


@pytest.mark.parametrize("seed", range(4))
def test_cv2_and_scipy_paths_reach_the_brute_force_optimum(seed):
    rng = np.random.default_rng(seed)
    for _ in range(40):
        n, m = rng.integers(1, 5, 2)
        cost = rng.random((n, m))
        cost[rng.random((n, m)) < 0.2] = np.inf
        thr = float(rng.choice([0.3, 0.6, 0.9]))
        best = _brute(cost, thr)
        for rows, cols in (assign_pairs(cost, thr), _scipy_assignment(cost, thr)):
            assert np.all(cost[rows, cols] <= thr)
            assert len(set(cols.tolist())) == len(cols)
            assert _objective(cost, rows, cols, thr) == pytest.approx(best)


def test_scipy_fallback_is_used_without_cv2(monkeypatch):
    monkeypatch.setattr(asg, "_cv_linear_assignment", None)
    m, ur, uc = asg.linear_assignment(np.array([[0.1, 0.3], [0.6, 0.95]]), 0.5)
    assert m.tolist() == [[0, 0]] and ur.tolist() == [1] and uc.tolist() == [1]
    m, _, _ = asg.linear_assignment(np.array([[4.0, 1, 3], [2, 0, 5], [3, 2, 2]]))
    assert sorted(map(tuple, m.tolist())) == [(0, 1), (1, 0), (2, 2)]


def test_two_pass_gives_low_score_boxes_to_leftover_tracks_only():
    cost_high = np.array([[0.1], [0.9], [0.95]])  # track 0 takes the only high detection
    cost_low = np.array([[0.2, 0.9], [0.3, 0.9], [0.9, 0.1]])
    mh, ml, uh = associate_two_pass(cost_high, 0.5, cost_low, 0.5)
    assert mh.tolist() == [[0, 0]] and uh.size == 0
    assert sorted(map(tuple, ml.tolist())) == [(1, 0), (2, 1)]
    mh, ml, _ = associate_two_pass(cost_high, 0.5, cost_low, 0.5, low_allowed=np.array([1, 0, 1], bool))
    assert ml.tolist() == [[2, 1]]
