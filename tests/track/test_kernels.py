"""Tests of livetrack.track.kernels: the bookkeeping layout and the kernels run as plain Python."""

from __future__ import annotations

import numpy as np
import pytest

from livetrack.track import kernels as K
from livetrack.track.kalman import BatchKalman, xyxy_to_z


def test_next_state_table():
    def nxt(state, matched, confirmed):
        return K.NEXT_STATE[state * 4 + matched * 2 + confirmed]

    assert nxt(K.LOCKING, 0, 0) == K.LOCKING and nxt(K.LOCKING, 1, 0) == K.LOCKING
    assert nxt(K.LOCKING, 1, 1) == K.TRACKING
    assert nxt(K.TRACKING, 0, 1) == K.RECOVERY and nxt(K.TRACKING, 1, 1) == K.TRACKING
    assert nxt(K.RECOVERY, 0, 1) == K.RECOVERY and nxt(K.RECOVERY, 1, 1) == K.TRACKING
    assert len({K.ID, K.STATE, K.HITS, K.MISSES, K.AGE}) == K.N_INT
    assert K.REF + 2 == K.N_FLOAT and K.BOX + 4 == K.REF


def _two_tracks():
    """A TRACKING track that will be matched and one that will coast, with their filter."""
    boxes = np.array([[10.0, 10.0, 30.0, 50.0], [100.0, 20.0, 140.0, 60.0]])
    kf = BatchKalman()
    kf.initiate(xyxy_to_z(boxes))
    ints = np.zeros((2, K.N_INT), np.int64)
    ints[:, K.ID] = [1, 2]
    ints[:, K.STATE] = K.TRACKING
    ints[:, K.HITS] = 5
    flts = np.zeros((2, K.N_FLOAT))
    flts[:, K.SCORE] = 0.8
    flts[:, K.FIT] = 0.5
    flts[:, K.BOX:K.BOX + 4] = boxes
    flts[:, K.REF:] = boxes[:, 2:] - boxes[:, :2]
    return kf, ints, flts


def test_correct_applies_the_lifecycle_constants():
    kf, ints, flts = _two_tracks()
    det = np.array([[11.0, 10.0, 31.0, 50.0]])
    score = np.array([0.95])
    iou = np.array([[0.9], [0.0]])
    det_of = np.array([0, -1])
    old, ended, dead, free = K.correct(
        kf.x, kf.P, kf._r_var_unit, kf.size_scaled, ints, flts, det_of, det, score, iou,
        2, 2, 30, 0, 0, 0.9,
    )
    assert old.tolist() == [K.TRACKING, K.TRACKING]
    assert ints[:, K.STATE].tolist() == [K.TRACKING, K.RECOVERY]
    assert ints[:, K.HITS].tolist() == [6, 5] and ints[:, K.MISSES].tolist() == [0, 1]
    assert ints[:, K.AGE].tolist() == [1, 1]
    assert flts[0, K.SCORE] == 0.95 and flts[1, K.SCORE] == pytest.approx(0.8 * K.COAST_DECAY)
    assert flts[0, K.FIT] == pytest.approx(0.5 + K.FIT_MEMORY * (0.9 - 0.5))
    assert flts[0, K.BOX:K.BOX + 4].tolist() == det[0].tolist()
    assert not ended.any() and not dead.any() and free.tolist() == [False]


def test_second_costs_offer_low_scores_only_to_recently_matched_confirmed_tracks():
    _, ints, _ = _two_tracks()
    ints[1, K.STATE] = K.LOCKING
    iou = np.array([[0.6, 0.2], [0.7, 0.1]])
    cost, count = K.second_costs(iou, np.array([-1, -1]), ints, np.array([0.6, 0.9]), 0.5, 0.7)
    assert count == 1 and cost[0, 0] == pytest.approx(0.4) and np.isinf(cost[1]).all()


def test_numba_kernels_compile_once_with_the_disk_cache():
    pytest.importorskip("numba")
    k = K.numba_kernels()
    assert isinstance(k, K.Kernels) and k is K.numba_kernels()
    assert k._fields == ("predict", "first_costs", "second_costs", "correct", "report",
                         "recovery_costs")
    for f in k:
        # numba's dispatchers keep a NullCache unless ``cache=True``
        assert type(f._cache).__name__ != "NullCache"
