"""The multi-object tracker's bookkeeping layout and its six numba kernels.

One job: the per-frame arithmetic of :class:`livetrack.track.multi.MultiTracker`
written as loops for numba (``backend="numba"``).  On the few tracks of a video
frame, numpy spends its time in about 150 call overheads per frame, which these
kernels replace; :mod:`livetrack.track.multi` keeps the vectorised numpy path
of the same arithmetic, and the tests run both backends on the same input.

The kernels are plain functions here, jitted on the first call of
:func:`numba_kernels`, so importing this module never needs numba.

The layout of the tracker's bookkeeping arrays (one row per live track: the
integer columns ``ID`` .. ``AGE``, the float columns ``SCORE`` .. ``REF + 1``),
the lifecycle state codes with their transition table, and the lifecycle
constants are defined here, once, for both paths.  numba freezes module-level
constants into the compiled code, and its on-disk cache (``cache=True``) is
invalidated by a change of *this* file only: the constants must therefore live
in the same file as the kernels.
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np

__all__ = [
    "AGE", "BOX", "BUFFER_CAP", "COAST_DECAY", "DIR_TRAVEL", "FIT", "FIT_MEMORY", "HITS", "ID",
    "LOCKING", "MISSES", "NEXT_STATE", "N_FLOAT", "N_INT", "RECOVERY", "REF", "SCORE", "SHRINK",
    "STATE", "TRACKING", "Kernels", "numba_kernels",
]

# ------------------------------------------------------------------ layout
#: lifecycle state codes (the ``STATE`` column)
LOCKING, TRACKING, RECOVERY = 0, 1, 2

#: columns of the integer bookkeeping array: track id, state, hits, consecutive misses, age
ID, STATE, HITS, MISSES, AGE = range(5)
N_INT = 5

#: columns of the float bookkeeping array: last matched score, running prediction fit (IoU),
#: the last matched detection box in ``BOX:BOX + 4`` and the remembered (pre-occlusion) width
#: and height in ``REF:REF + 2``
SCORE, FIT, BOX, REF = 0, 1, 2, 6
N_FLOAT = 8

#: next state indexed by ``state * 4 + matched * 2 + (hits >= min_hits)``
NEXT_STATE = np.array(
    [
        LOCKING, LOCKING, LOCKING, TRACKING,  # LOCKING: confirmed once matched enough
        RECOVERY, RECOVERY, TRACKING, TRACKING,  # TRACKING: lost when unmatched
        RECOVERY, RECOVERY, TRACKING, TRACKING,  # RECOVERY: recovered when matched
    ],
    np.int64,
)

# ------------------------------------------------------------------ lifecycle constants
COAST_DECAY = 0.9  # reported score factor per coasted frame
FIT_MEMORY = 0.3  # weight of the newest prediction IoU in a track's running fit
BUFFER_CAP = 4  # recovery_buffer grows for at most this many missed frames
SHRINK = 0.9  # a match whose box area is below this times the remembered size keeps that size
DIR_TRAVEL = 0.25  # check the direction of a recovery match once the coasted travel exceeds
# this many remembered box sizes (a slow track may reappear on any side)


# ------------------------------------------------------------------ kernels
def predict(x, P, F, qpat, scaled):  # pragma: no cover - run compiled
    """In place ``x <- F x`` (sizes >= 1), ``P <- F P F^T + Q``; returns the ``(N, 4)`` xyxy boxes."""
    N, n = x.shape
    row = np.empty(n)
    tmp = np.empty((n, n))
    pred = np.empty((N, 4))
    for i in range(N):
        for a in range(n):
            acc = 0.0
            for b in range(n):
                acc += F[a, b] * x[i, b]
            row[a] = acc
        for a in range(n):
            x[i, a] = row[a]
        if x[i, 2] < 1.0:
            x[i, 2] = 1.0
        if x[i, 3] < 1.0:
            x[i, 3] = 1.0
        g2 = x[i, 2] * x[i, 3] if scaled else 1.0
        for a in range(n):
            for b in range(n):
                acc = 0.0
                for c in range(n):
                    acc += F[a, c] * P[i, c, b]
                tmp[a, b] = acc
        for a in range(n):
            for b in range(n):
                acc = 0.0
                for c in range(n):
                    acc += tmp[a, c] * F[b, c]
                P[i, a, b] = acc + qpat[a, b] * g2
        hw = 0.5 * x[i, 2]
        hh = 0.5 * x[i, 3]
        pred[i, 0] = x[i, 0] - hw
        pred[i, 1] = x[i, 1] - hh
        pred[i, 2] = x[i, 0] + hw
        pred[i, 3] = x[i, 1] + hh
    return pred


def first_costs(pred, det, score, min_score, generalised):  # pragma: no cover - run compiled
    """IoU of every track with every detection ``(N, M)``, and the first-pass cost.

    The cost is ``1 - (G)IoU``, infinite (forbidden) for detections scoring below
    ``min_score`` so that the assignment sees only the high-score ones.
    """
    N = pred.shape[0]
    M = det.shape[0]
    iou = np.empty((N, M))
    cost = np.empty((N, M))
    for i in range(N):
        area_a = max(pred[i, 2] - pred[i, 0], 0.0) * max(pred[i, 3] - pred[i, 1], 0.0)
        for j in range(M):
            iw = min(pred[i, 2], det[j, 2]) - max(pred[i, 0], det[j, 0])
            ih = min(pred[i, 3], det[j, 3]) - max(pred[i, 1], det[j, 1])
            inter = max(iw, 0.0) * max(ih, 0.0)
            area_b = max(det[j, 2] - det[j, 0], 0.0) * max(det[j, 3] - det[j, 1], 0.0)
            union = area_a + area_b - inter
            v = inter / max(union, 1e-12)
            iou[i, j] = v
            if score[j] < min_score:
                cost[i, j] = np.inf
            elif generalised:
                hull = (max(pred[i, 2], det[j, 2]) - min(pred[i, 0], det[j, 0])) * (
                    max(pred[i, 3], det[j, 3]) - min(pred[i, 1], det[j, 1])
                )
                cost[i, j] = 1.0 - (v - (hull - union) / max(hull, 1e-12))
            else:
                cost[i, j] = 1.0 - v
    return iou, cost


def second_costs(iou, det_of, ints, score, low, high):  # pragma: no cover - run compiled
    """Second-pass cost ``1 - IoU`` of the unmatched, recently matched, confirmed tracks
    against the free low-score detections (``low <= score < high``); inf elsewhere.

    Returns the cost and the number of admissible cells.
    """
    N, M = iou.shape
    cost = np.full((N, M), np.inf)
    taken = np.zeros(M, np.bool_)
    for i in range(N):
        if det_of[i] >= 0:
            taken[det_of[i]] = True
    count = 0
    for i in range(N):
        if det_of[i] >= 0 or ints[i, MISSES] != 0 or ints[i, STATE] == LOCKING:
            continue
        for j in range(M):
            if not taken[j] and low <= score[j] < high:
                cost[i, j] = 1.0 - iou[i, j]
                count += 1
    return cost, count


def correct(
    x, P, r_unit, scaled, ints, flts, det_of, det, score, iou, min_hits, lock_window, max_misses,
    frame_w, frame_h, new_score,
):  # pragma: no cover - run compiled
    """Kalman update of the matched tracks, bookkeeping and the lifecycle (``NEXT_STATE``), in place.

    Returns the previous states, the tracks that ended, the tracks to delete and the
    detections that may start new tracks (unmatched, scoring at least ``new_score``).
    """
    N, n = x.shape
    M = det.shape[0]
    old = ints[:, STATE].copy()
    ended = np.zeros(N, np.bool_)
    dead = np.zeros(N, np.bool_)
    free = np.empty(M, np.bool_)
    for j in range(M):
        free[j] = score[j] >= new_score
    K = np.empty((n, 4))
    Ph = np.empty((4, n))
    y = np.empty(4)
    for i in range(N):
        j = det_of[i]
        if j >= 0:
            free[j] = False
            g2 = x[i, 2] * x[i, 3] if scaled else 1.0
            y[0] = 0.5 * (det[j, 0] + det[j, 2]) - x[i, 0]
            y[1] = 0.5 * (det[j, 1] + det[j, 3]) - x[i, 1]
            y[2] = (det[j, 2] - det[j, 0]) - x[i, 2]
            y[3] = (det[j, 3] - det[j, 1]) - x[i, 3]
            for c in range(4):
                sc = P[i, c, c] + r_unit[c] * g2
                for a in range(n):
                    K[a, c] = P[i, a, c] / sc
                for b in range(n):
                    Ph[c, b] = P[i, c, b]
            for a in range(n):
                acc = 0.0
                for c in range(4):
                    acc += K[a, c] * y[c]
                x[i, a] += acc
                for b in range(n):
                    acc = 0.0
                    for c in range(4):
                        acc += K[a, c] * Ph[c, b]
                    P[i, a, b] -= acc
            flts[i, SCORE] = score[j]
            flts[i, FIT] += FIT_MEMORY * (iou[i, j] - flts[i, FIT])
            for c in range(4):
                flts[i, BOX + c] = det[j, c]
            if (det[j, 2] - det[j, 0]) * (det[j, 3] - det[j, 1]) >= SHRINK * (
                flts[i, REF] * flts[i, REF + 1]
            ):
                flts[i, REF] = x[i, 2]
                flts[i, REF + 1] = x[i, 3]
            ints[i, HITS] += 1
            ints[i, MISSES] = 0
        else:
            flts[i, SCORE] *= COAST_DECAY
            ints[i, MISSES] += 1
        ints[i, AGE] += 1
        matched = 1 if j >= 0 else 0
        confirmed = 1 if ints[i, HITS] >= min_hits else 0
        st = NEXT_STATE[old[i] * 4 + matched * 2 + confirmed]
        ints[i, STATE] = st
        if st == RECOVERY:
            if ints[i, MISSES] > max_misses:
                ended[i] = True
            elif frame_w > 0 and (
                x[i, 0] < 0 or x[i, 1] < 0 or x[i, 0] > frame_w or x[i, 1] > frame_h
            ):
                ended[i] = True
        dead[i] = ended[i] or (
            st == LOCKING and ints[i, HITS] + (lock_window - 1) - ints[i, AGE] < min_hits
        )
    return old, ended, dead, free


def recovery_costs(
    x, ints, flts, det_of, det, score, min_score, gate, growth, ratio, min_cos, velocity
):  # pragma: no cover - run compiled
    """Recovery-pass cost of the unmatched RECOVERY tracks against the free detections scoring
    at least ``min_score`` (numpy path: ``MultiTracker._recover_numpy``); inf elsewhere.

    Returns the ``(N, M)`` cost and the number of admissible cells.
    """
    N = x.shape[0]
    M = det.shape[0]
    cost = np.full((N, M), np.inf)
    taken = np.zeros(M, np.bool_)
    for i in range(N):
        if det_of[i] >= 0:
            taken[det_of[i]] = True
    count = 0
    for i in range(N):
        if det_of[i] >= 0 or ints[i, STATE] != RECOVERY:
            continue
        rw = flts[i, REF]
        rh = flts[i, REF + 1]
        ra = rw * rh
        s = np.sqrt(ra)
        m = ints[i, MISSES] + 1.0
        g = gate + growth * m
        lx = 0.5 * (flts[i, BOX] + flts[i, BOX + 2])
        ly = 0.5 * (flts[i, BOX + 1] + flts[i, BOX + 3])
        vx = x[i, 4] if velocity else 0.0
        vy = x[i, 5] if velocity else 0.0
        speed = np.sqrt(vx * vx + vy * vy)
        check = velocity and speed * m >= DIR_TRAVEL * s
        for j in range(M):
            if taken[j] or score[j] < min_score:
                continue
            dw = det[j, 2] - det[j, 0]
            dh = det[j, 3] - det[j, 1]
            if dw > ratio * rw or dh > ratio * rh or dw * dh * (ratio * ratio) < ra:
                continue
            cx = 0.5 * (det[j, 0] + det[j, 2])
            cy = 0.5 * (det[j, 1] + det[j, 3])
            d = np.sqrt((cx - x[i, 0]) ** 2 + (cy - x[i, 1]) ** 2) / s
            if d > g:
                continue
            if check:
                ex = cx - lx
                ey = cy - ly
                if ex * vx + ey * vy < min_cos * np.sqrt(ex * ex + ey * ey) * speed:
                    continue
            cost[i, j] = d
            count += 1
    return cost, count


def report(
    x, ints, flts, det_of, coast, coast_iou, tentative, frame_w, frame_h, raw
):  # pragma: no cover - run compiled
    """Rows to report and their float32 boxes and velocities (see ``MultiTracker._report``)."""
    N, n = x.shape
    show = np.zeros(N, np.bool_)
    count = 0
    for i in range(N):
        st = ints[i, STATE]
        ok = st == TRACKING or (tentative and st == LOCKING)
        if (
            not ok and st == RECOVERY and coast > 0 and ints[i, MISSES] <= coast
            and flts[i, FIT] >= coast_iou
        ):
            ok = True
            if frame_w > 0:
                hw = 0.5 * x[i, 2]
                hh = 0.5 * x[i, 3]
                ok = (
                    x[i, 0] - hw >= 0 and x[i, 1] - hh >= 0
                    and x[i, 0] + hw <= frame_w and x[i, 1] + hh <= frame_h
                )
        show[i] = ok
        if ok:
            count += 1
    rows = np.empty(count, np.int64)
    boxes = np.empty((count, 4), np.float32)
    vel = np.zeros((count, 2), np.float32)
    k = 0
    for i in range(N):
        if not show[i]:
            continue
        rows[k] = i
        if raw and det_of[i] >= 0:
            for c in range(4):
                boxes[k, c] = flts[i, BOX + c]
        else:
            hw = 0.5 * max(x[i, 2], 0.0)
            hh = 0.5 * max(x[i, 3], 0.0)
            boxes[k, 0] = x[i, 0] - hw
            boxes[k, 1] = x[i, 1] - hh
            boxes[k, 2] = x[i, 0] + hw
            boxes[k, 3] = x[i, 1] + hh
        if n > 4:
            vel[k, 0] = x[i, 4]
            vel[k, 1] = x[i, 5]
        k += 1
    return rows, boxes, vel


class Kernels(NamedTuple):
    """The jitted kernels, in the order of a frame's steps."""

    predict: object
    first_costs: object
    second_costs: object
    correct: object
    report: object
    recovery_costs: object


_KERNELS: Kernels | tuple | None = None


def numba_kernels() -> Kernels | None:
    """The jitted kernels, compiled (or loaded from numba's cache) on first call; None without numba."""
    global _KERNELS
    if _KERNELS is None:
        try:
            import numba
        except ImportError:
            _KERNELS = ()
        else:
            jit = numba.njit(cache=True, nogil=True)
            _KERNELS = Kernels(
                *(
                    jit(f)
                    for f in (
                        predict, first_costs, second_costs, correct, report, recovery_costs,
                    )
                )
            )
    return _KERNELS or None
