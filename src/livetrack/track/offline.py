"""Offline post-processing of a recorded tracking run: fill recovered gaps, drop short tracks.

One job: improve a finished MOTChallenge-style track file when latency does not
matter.  An online tracker must decide in every frame; once the whole run is
recorded, a track that was lost and *recovered with the same id* tells us the
object was there all along, so its missing frames can be filled by linear
interpolation between the two boxes that bracket the gap (the "linear
interpolation" post-processing of ByteTrack, Zhang et al. ECCV 2022, and of
most MOTChallenge entries since).  Tracks with very few frames are mostly
clutter and are dropped.

Everything is vectorised over all rows: gaps are found with one comparison of
consecutive rows of the (id, frame)-sorted array and the missing rows are
generated with ``np.repeat``.
"""

from __future__ import annotations

import numpy as np

from livetrack.errors import ConfigError

__all__ = ["interpolate_gaps", "drop_short_tracks", "postprocess"]


def _rows(rows: np.ndarray | list, where: str) -> np.ndarray:
    a = np.asarray(rows, dtype=np.float64)
    if a.size == 0:
        return np.zeros((0, max(a.shape[-1] if a.ndim == 2 else 7, 6)))
    if a.ndim != 2 or a.shape[1] < 6:
        raise ConfigError(
            f"{where}: rows must be (N, >=6) 'frame, id, x, y, w, h[, score, ...]', got shape {a.shape}"
        )
    if not np.all(np.isfinite(a[:, :6])):
        raise ConfigError(f"{where}: rows contain NaN or infinite frame, id or box values")
    return a


def _by_track(a: np.ndarray) -> np.ndarray:
    return a[np.lexsort((a[:, 0], a[:, 1]))]


def _by_frame(a: np.ndarray) -> np.ndarray:
    return a[np.lexsort((a[:, 1], a[:, 0]))]


def interpolate_gaps(rows: np.ndarray, max_gap: int = 20) -> np.ndarray:
    """Fill the missing frames of each track by linear interpolation of its box.

    Parameters
    ----------
    rows : np.ndarray
        ``(N, C)`` rows ``frame, id, x, y, w, h[, score, ...]`` (``C >= 6``; MOTChallenge order).
    max_gap : int
        Longest gap (missing frames) to fill; longer ones are left alone, since the object may
        really have left and come back.

    Returns
    -------
    np.ndarray
        ``(M, C)`` float64 rows, ``M >= N``, sorted by frame then id.  Columns 2-6 (box and
        score) of new rows are interpolated, columns after 6 copied from the row before the gap.

    Examples
    --------
    >>> r = np.array([[1, 7, 0, 0, 10, 10, 1.0], [4, 7, 30, 0, 10, 10, 1.0]])
    >>> interpolate_gaps(r)[:, :3].tolist()
    [[1.0, 7.0, 0.0], [2.0, 7.0, 10.0], [3.0, 7.0, 20.0], [4.0, 7.0, 30.0]]
    """
    if isinstance(max_gap, bool) or not isinstance(max_gap, int | np.integer) or max_gap < 0:
        raise ConfigError(f"interpolate_gaps: max_gap={max_gap!r} must be an integer >= 0")
    a = _by_track(_rows(rows, "interpolate_gaps"))
    if len(a) < 2 or max_gap == 0:
        return _by_frame(a)
    gap = a[1:, 0] - a[:-1, 0] - 1.0
    fill = np.flatnonzero((a[1:, 1] == a[:-1, 1]) & (gap >= 1) & (gap <= max_gap))
    if not len(fill):
        return _by_frame(a)
    count = gap[fill].astype(np.intp)
    start = np.repeat(fill, count)
    step = np.arange(count.sum()) - np.repeat(np.cumsum(count) - count, count) + 1.0
    t = (step / np.repeat(count + 1.0, count))[:, None]
    new = a[start].copy()
    cols = min(a.shape[1], 7)
    new[:, 2:cols] += (a[start + 1, 2:cols] - a[start, 2:cols]) * t
    new[:, 0] = a[start, 0] + step
    return _by_frame(np.concatenate([a, new]))


def drop_short_tracks(rows: np.ndarray, min_length: int = 5) -> np.ndarray:
    """Remove the tracks that have fewer than ``min_length`` rows (frames).

    Parameters
    ----------
    rows : np.ndarray
        ``(N, C)`` rows ``frame, id, x, y, w, h, ...``.
    min_length : int
        Minimum number of frames a track must have to be kept.

    Returns
    -------
    np.ndarray
        The kept rows, sorted by frame then id.
    """
    if isinstance(min_length, bool) or not isinstance(min_length, int | np.integer) or min_length < 1:
        raise ConfigError(f"drop_short_tracks: min_length={min_length!r} must be an integer >= 1")
    a = _rows(rows, "drop_short_tracks")
    if not len(a):
        return a
    ids, inverse, counts = np.unique(a[:, 1], return_inverse=True, return_counts=True)
    return _by_frame(a[counts[inverse] >= min_length])


def postprocess(rows: np.ndarray, max_gap: int = 20, min_length: int = 5) -> np.ndarray:
    """The offline pass: :func:`interpolate_gaps`, then :func:`drop_short_tracks`.

    Parameters
    ----------
    rows : np.ndarray
        ``(N, C)`` MOTChallenge rows ``frame, id, x, y, w, h[, score, ...]`` of a whole run.
    max_gap : int
        Longest gap of a recovered track to fill, in frames.
    min_length : int
        Tracks with fewer frames (after filling) are dropped.

    Returns
    -------
    np.ndarray
        The processed rows, sorted by frame then id.
    """
    return drop_short_tracks(interpolate_gaps(rows, max_gap), min_length)
