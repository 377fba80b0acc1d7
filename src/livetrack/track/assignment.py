"""Track-to-detection association: vectorised cost matrices and gated linear assignment.

One job: decide which detection belongs to which track in one frame.

* Cost matrices between ``N`` track boxes and ``M`` detection boxes, all
  ``(N, M)`` and computed by broadcasting: :func:`iou_matrix`,
  :func:`giou_matrix` (generalised IoU, Rezatofighi et al. 2019, which stays
  informative when boxes do not overlap), :func:`centre_distance` and
  :func:`mahalanobis_cost` (squared Mahalanobis distance in the Kalman
  innovation space, gated with the chi-square quantile; Bar-Shalom et al.
  2001, section 3.5 / 7.3).
* :func:`linear_assignment` solves the rectangular assignment problem with a
  gate.  It uses ``cv2.linearAssignment`` (OpenCV >= 5.1, Jonker-Volgenant as
  extended by Crouse 2016), whose ``costThreshold`` is the *price of leaving a
  pair unmade*: it minimises ``sum(cost of pairs) + threshold * (pairs not
  made)``, so every pair costs at most ``threshold`` and the gated matching is
  optimal, not the plain optimum with the expensive pairs cut off afterwards
  (which is what SORT does).  Without it, the same problem is solved with
  :func:`scipy.optimize.linear_sum_assignment` on the matrix augmented with
  "unmatched" dummies costing ``threshold / 2`` per side, which has the same
  minimiser.
* :func:`associate_two_pass` is the ByteTrack association (Zhang et al., ECCV
  2022): high-score detections first, then the low-score ones offered to the
  tracks still unmatched.

References
----------
H. Rezatofighi et al., "Generalized Intersection over Union", CVPR 2019.
D. F. Crouse, "On implementing 2D rectangular assignment algorithms", IEEE
Trans. AES 52(4), 2016.  R. Jonker, A. Volgenant, Computing 38, 1987.
Y. Zhang et al., "ByteTrack: Multi-Object Tracking by Associating Every
Detection Box", ECCV 2022.
A. Bewley et al., "Simple Online and Realtime Tracking", ICIP 2016.
Y. Bar-Shalom, X. R. Li, T. Kirubarajan, "Estimation with Applications to
Tracking and Navigation", Wiley 2001.
"""

from __future__ import annotations

from functools import lru_cache

import numpy as np
from scipy.optimize import linear_sum_assignment
from scipy.stats import chi2

try:  # OpenCV >= 5.1
    from cv2 import linearAssignment as _cv_linear_assignment
except ImportError:  # pragma: no cover - older OpenCV
    _cv_linear_assignment = None

__all__ = [
    "assign_pairs",
    "iou_matrix",
    "giou_matrix",
    "centre_distance",
    "mahalanobis_cost",
    "chi2_gate",
    "linear_assignment",
    "associate_two_pass",
]

_EMPTY_PAIRS = np.zeros((0, 2), np.intp)


def _overlap(
    a: np.ndarray, b: np.ndarray, generalised: bool = False, buffer: np.ndarray | None = None
) -> tuple[np.ndarray, np.ndarray | None]:
    """Pairwise IoU and (if ``generalised``) GIoU of ``(N, 4)`` and ``(M, 4)`` ``xyxy`` boxes.

    Written as a few broadcast operations on ``(N, 1)`` and ``(M,)`` coordinate vectors: the
    tracker calls it every frame on small matrices, where the number of numpy calls, not the
    arithmetic, sets the cost.  Degenerate boxes (``x2 < x1``) count as empty.
    """
    a = np.asarray(a, np.float64).reshape(-1, 4)
    b = np.asarray(b, np.float64).reshape(-1, 4)
    if buffer is not None:
        grow = np.asarray(buffer, np.float64).reshape(-1, 1, 1)
        A = _widen(a[:, None, :], grow)
        B = _widen(b[None, :, :], grow)
        ax1, ay1, ax2, ay2 = A[..., 0], A[..., 1], A[..., 2], A[..., 3]
        bx1, by1, bx2, by2 = B[..., 0], B[..., 1], B[..., 2], B[..., 3]
    else:
        at = a.T[:, :, None]  # (4, N, 1)
        ax1, ay1, ax2, ay2 = at
        bx1, by1, bx2, by2 = b.T  # (M,) each
    iw = np.minimum(ax2, bx2) - np.maximum(ax1, bx1)
    ih = np.minimum(ay2, by2) - np.maximum(ay1, by1)
    inter = np.maximum(iw, 0.0) * np.maximum(ih, 0.0)
    area_a = np.maximum(ax2 - ax1, 0.0) * np.maximum(ay2 - ay1, 0.0)
    area_b = np.maximum(bx2 - bx1, 0.0) * np.maximum(by2 - by1, 0.0)
    union = area_a + area_b - inter
    iou = inter / np.maximum(union, 1e-12)  # union 0 only for two empty boxes: IoU 0
    if not generalised:
        return iou, None
    hull = (np.maximum(ax2, bx2) - np.minimum(ax1, bx1)) * (np.maximum(ay2, by2) - np.minimum(ay1, by1))
    return iou, iou - (hull - union) / np.maximum(hull, 1e-12)


def _widen(box: np.ndarray, ratio: np.ndarray) -> np.ndarray:
    """Grow ``box`` (``..., 4``) by ``ratio`` times its own size on every side."""
    wh = box[..., 2:] - box[..., :2]
    pad = np.concatenate([wh, wh], axis=-1) * ratio
    return box + pad * np.array([-1.0, -1.0, 1.0, 1.0])


def iou_matrix(a: np.ndarray, b: np.ndarray, buffer: np.ndarray | None = None) -> np.ndarray:
    """Intersection over union of every box in ``a`` with every box in ``b``.

    Parameters
    ----------
    a, b : np.ndarray
        ``(N, 4)`` and ``(M, 4)`` boxes ``x1, y1, x2, y2``.
    buffer : np.ndarray or None
        Optional ``(N,)`` buffer ratios: for row ``i`` both boxes are widened by ``buffer[i]``
        times their own width and height on every side before the IoU is taken (the buffered
        IoU of Yang et al., "Hard to track objects with irregular motions and similar
        appearances? Make it easier by buffering the matching space", WACV 2023).  A perfect
        match keeps IoU 1 while a displaced one gains overlap: a wider gate for a track that
        has been coasting.

    Returns
    -------
    np.ndarray
        ``(N, M)`` float64 IoU in ``[0, 1]`` (0 for degenerate boxes).

    Examples
    --------
    >>> iou_matrix(np.array([[0, 0, 2, 2]]), np.array([[1, 0, 3, 2], [5, 5, 6, 6]]))
    array([[0.33333333, 0.        ]])
    """
    return _overlap(a, b, False, buffer)[0]


def giou_matrix(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Generalised IoU (Rezatofighi et al. 2019): ``IoU - |C minus (A u B)| / |C|``.

    ``C`` is the smallest box enclosing both; the result lies in ``(-1, 1]`` and keeps
    decreasing as non-overlapping boxes move apart, where IoU is flat at 0.

    Parameters
    ----------
    a, b : np.ndarray
        ``(N, 4)`` and ``(M, 4)`` boxes ``x1, y1, x2, y2``.

    Returns
    -------
    np.ndarray
        ``(N, M)`` float64.

    Examples
    --------
    >>> giou_matrix(np.array([[0, 0, 1, 1]]), np.array([[2, 0, 3, 1]]))
    array([[-0.33333333]])
    """
    return _overlap(a, b, True)[1]


def centre_distance(a: np.ndarray, b: np.ndarray, normalise: bool = True) -> np.ndarray:
    """Euclidean distance between box centres, optionally in units of the ``a`` box's size.

    Parameters
    ----------
    a, b : np.ndarray
        ``(N, 4)`` (tracks) and ``(M, 4)`` (detections) boxes ``x1, y1, x2, y2``.
    normalise : bool
        Divide by ``sqrt(w * h)`` of each ``a`` box, so that the same threshold suits near and
        far objects (a size-dependent gate).

    Returns
    -------
    np.ndarray
        ``(N, M)`` float64 distances (pixels, or box sizes when ``normalise``).
    """
    a = np.asarray(a, np.float64).reshape(-1, 4)
    b = np.asarray(b, np.float64).reshape(-1, 4)
    pa, pb = a[:, None, :], b[None, :, :]
    ca = (pa[..., :2] + pa[..., 2:]) * 0.5
    cb = (pb[..., :2] + pb[..., 2:]) * 0.5
    d = np.sqrt(((ca - cb) ** 2).sum(-1))
    if normalise:
        wh = np.clip(pa[..., 2:] - pa[..., :2], 1e-6, None)
        d = d / np.sqrt(wh[..., 0] * wh[..., 1])
    return d


@lru_cache(maxsize=64)
def chi2_gate(dof: int = 4, probability: float = 0.99) -> float:
    """Chi-square quantile: the squared Mahalanobis distance that keeps ``probability`` of true matches.

    Parameters
    ----------
    dof : int
        Degrees of freedom (the measurement dimension, 4 for a box).
    probability : float
        Gate probability in ``(0, 1)``; 0.99 gives 13.28 for ``dof=4``.

    Returns
    -------
    float
        ``scipy.stats.chi2.ppf(probability, dof)``.
    """
    if not 0.0 < probability < 1.0:
        raise ValueError(f"chi-square gate probability {probability!r} must lie in (0, 1)")
    return float(chi2.ppf(probability, dof))


def mahalanobis_cost(
    z_pred: np.ndarray, S: np.ndarray, z: np.ndarray, gate: float | None = None
) -> np.ndarray:
    """Squared Mahalanobis distance ``(z_j - z_i)^T S_i^-1 (z_j - z_i)`` for every track ``i`` and detection ``j``.

    Parameters
    ----------
    z_pred : np.ndarray
        ``(N, d)`` predicted measurements (:meth:`BatchKalman.project`).
    S : np.ndarray
        ``(N, d, d)`` innovation covariances.
    z : np.ndarray
        ``(M, d)`` measurements of the detections (same parametrisation).
    gate : float or None
        If given, distances above it are set to ``inf`` (see :func:`chi2_gate`).

    Returns
    -------
    np.ndarray
        ``(N, M)`` float64.
    """
    z_pred = np.asarray(z_pred, np.float64)
    z = np.asarray(z, np.float64)
    n, d = z_pred.shape
    if n == 0 or len(z) == 0:
        return np.zeros((n, len(z)))
    L = np.linalg.cholesky(S)  # S = L L^T
    diff = z[None, :, :] - z_pred[:, None, :]  # (N, M, d)
    # Solve L u = diff for every pair at once: u = L^-1 diff, d2 = |u|^2.
    u = np.linalg.solve(L, np.swapaxes(diff, 1, 2))  # (N, d, M)
    d2 = np.einsum("ndm,ndm->nm", u, u)
    if gate is not None:
        d2[d2 > gate] = np.inf
    return d2


def linear_assignment(
    cost: np.ndarray, threshold: float = np.inf
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Optimal gated assignment of rows (tracks) to columns (detections).

    Minimises ``sum(cost[i, j] for matched pairs) + threshold * (min(N, M) - pairs)``: a pair is
    made only when it is cheaper than leaving it unmade, no pair costs more than ``threshold``,
    and ``inf`` / ``nan`` cells are forbidden.

    Parameters
    ----------
    cost : np.ndarray
        ``(N, M)`` cost matrix.
    threshold : float
        Gate: the largest admissible pair cost (``inf`` = plain optimal assignment).

    Returns
    -------
    matches : np.ndarray
        ``(K, 2)`` intp pairs ``(row, column)``, sorted by row.
    unmatched_rows, unmatched_cols : np.ndarray
        intp indices of the rows and columns left unmatched.

    Examples
    --------
    >>> m, ur, uc = linear_assignment(np.array([[0.1, 0.9], [0.2, 0.95]]), threshold=0.5)
    >>> m.tolist(), ur.tolist(), uc.tolist()
    ([[0, 0]], [1], [1])
    """
    cost = np.asarray(cost, np.float64)
    n, m = cost.shape
    if n == 0 or m == 0:
        return _EMPTY_PAIRS, np.arange(n, dtype=np.intp), np.arange(m, dtype=np.intp)
    if _cv_linear_assignment is not None:
        if np.isfinite(threshold):
            _, a = _cv_linear_assignment(cost, float(threshold))
        else:
            _, a = _cv_linear_assignment(cost)
        a = a.reshape(-1)
        rows = np.flatnonzero(a >= 0)
        cols = a[rows].astype(np.intp)
    else:  # pragma: no cover - exercised through _scipy_assignment in the tests
        rows, cols = _scipy_assignment(cost, threshold)
    matched_cols = np.zeros(m, bool)
    matched_cols[cols] = True
    matched_rows = np.zeros(n, bool)
    matched_rows[rows] = True
    return (
        np.stack([rows, cols], axis=1).astype(np.intp),
        np.flatnonzero(~matched_rows),
        np.flatnonzero(~matched_cols),
    )


def assign_pairs(cost: np.ndarray, threshold: float) -> tuple[np.ndarray, np.ndarray]:
    """Matched ``(rows, cols)`` of :func:`linear_assignment` without the unmatched lists (hot path).

    ``cost`` must be non-empty; ``threshold`` finite.
    """
    if _cv_linear_assignment is None:  # pragma: no cover
        return _scipy_assignment(np.asarray(cost, np.float64), threshold)
    a = _cv_linear_assignment(cost, threshold)[1].reshape(-1)
    rows = np.flatnonzero(a >= 0)
    return rows, a[rows].astype(np.intp)


def _scipy_assignment(cost: np.ndarray, threshold: float) -> tuple[np.ndarray, np.ndarray]:
    """The same gated problem through ``scipy.optimize.linear_sum_assignment``.

    Each row and each column gets a private "unmatched" dummy costing ``threshold / 2``, so a
    pair left unmade costs ``threshold`` as in ``cv2.linearAssignment``.
    """
    n, m = cost.shape
    bad = ~np.isfinite(cost)
    if np.isfinite(threshold):
        bad |= cost > threshold
    if bad.all():
        return np.zeros(0, np.intp), np.zeros(0, np.intp)
    finite = cost[~bad]
    big = (np.abs(finite).max() + abs(threshold) + 1.0) * (n + m + 1) if finite.size else 1.0
    if not np.isfinite(threshold):
        c = np.where(bad, big, cost)
        r, k = linear_sum_assignment(c)
        ok = ~bad[r, k]
        return r[ok].astype(np.intp), k[ok].astype(np.intp)
    half = threshold / 2.0
    aug = np.full((n + m, m + n), big)
    aug[:n, :m] = np.where(bad, big, cost)
    aug[np.arange(n), m + np.arange(n)] = half  # row i unmatched
    aug[n + np.arange(m), np.arange(m)] = half  # column j unmatched
    aug[n:, m:] = 0.0  # dummy-dummy
    r, k = linear_sum_assignment(aug)
    ok = (r < n) & (k < m)
    r, k = r[ok], k[ok]
    ok = ~bad[r, k]
    return r[ok].astype(np.intp), k[ok].astype(np.intp)


def associate_two_pass(
    cost_high: np.ndarray,
    threshold_high: float,
    cost_low: np.ndarray,
    threshold_low: float,
    low_allowed: np.ndarray | None = None,
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """ByteTrack association: high-score detections first, then low-score ones for the leftovers.

    Parameters
    ----------
    cost_high : np.ndarray
        ``(N, Mh)`` costs of every track against the high-score detections.
    threshold_high : float
        Gate of the first pass.
    cost_low : np.ndarray
        ``(N, Ml)`` costs against the low-score detections (ByteTrack uses ``1 - IoU``: the
        appearance of a low-score, often occluded, box is unreliable).
    threshold_low : float
        Gate of the second pass.
    low_allowed : np.ndarray or None
        ``(N,)`` bool: tracks that may take a low-score detection (ByteTrack: the ones tracked
        in the previous frame); all when ``None``.

    Returns
    -------
    matches_high : np.ndarray
        ``(K1, 2)`` pairs ``(track, high detection)``.
    matches_low : np.ndarray
        ``(K2, 2)`` pairs ``(track, low detection)``.
    unmatched_high : np.ndarray
        High-score detections left unmatched (candidates for new tracks).
    """
    mh, _, uh = linear_assignment(cost_high, threshold_high)
    n = cost_high.shape[0]
    free = np.ones(n, bool)
    free[mh[:, 0]] = False
    if low_allowed is not None:
        free &= low_allowed
    rows = np.flatnonzero(free)
    if len(rows) and cost_low.shape[1]:
        ml, _, _ = linear_assignment(cost_low[rows], threshold_low)
        ml = np.stack([rows[ml[:, 0]], ml[:, 1]], axis=1)
    else:
        ml = _EMPTY_PAIRS
    return mh, ml, uh
