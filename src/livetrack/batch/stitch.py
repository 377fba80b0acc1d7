"""Joining the segments of one file into one set of tracks and events.

One job: segment *k+1* starts ``warmup`` frames before segment *k* ends, so
both saw the frames of the overlap.  Its tracks there are matched to segment
*k*'s by how many overlap frames their boxes agree (IoU >= ``iou``), with an
optimal one-to-one assignment (Kuhn, "The Hungarian method for the assignment
problem", Naval Research Logistics Quarterly 2, 1955; ``scipy``'s
``linear_sum_assignment``).  A matched track keeps the earlier id; an
unmatched one gets a new id.  Rows and events of a segment's warm-up are
dropped: the previous segment counted those frames.

What can differ from an unsplit run, at a cut only: a track that the later
segment has not yet confirmed by the cut (it was born in the last frames of
the warm-up) continues under a new id; a dwell that began before the warm-up
is measured from the warm-up's start.  This module implements no other paper.
"""

from __future__ import annotations

import io
import json
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
from scipy.optimize import linear_sum_assignment

from livetrack.batch.plan import Segment

#: IoU above which two boxes of one frame are the same object
MATCH_IOU = 0.5
#: overlap frames two tracks must agree on to be joined
MIN_AGREEING_FRAMES = 3


@dataclass
class SegmentPart:
    """One segment's outputs: MOTChallenge rows (N, 7) and event dicts (JSON lines)."""

    segment: Segment
    rows: np.ndarray
    events: list[dict]


def parse_rows(text: str) -> np.ndarray:
    """A tracks file's text as ``(N, 7)`` ``frame, id, x, y, w, h, score`` (1-based frames)."""
    if not text.strip():
        return np.zeros((0, 7))
    arr = np.loadtxt(io.StringIO(text), delimiter=",", ndmin=2)
    return arr[:, :7]


def parse_events(text: str) -> list[dict]:
    """An event log's text as a list of dicts."""
    return [json.loads(line) for line in text.splitlines() if line.strip()]


def _iou(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """IoU of ``x, y, w, h`` boxes ``a (N, 4)`` with ``b (M, 4)``."""
    ax2, ay2 = a[:, 0] + a[:, 2], a[:, 1] + a[:, 3]
    bx2, by2 = b[:, 0] + b[:, 2], b[:, 1] + b[:, 3]
    iw = np.clip(np.minimum(ax2[:, None], bx2) - np.maximum(a[:, None, 0], b[:, 0]), 0, None)
    ih = np.clip(np.minimum(ay2[:, None], by2) - np.maximum(a[:, None, 1], b[:, 1]), 0, None)
    inter = iw * ih
    union = (a[:, 2] * a[:, 3])[:, None] + b[:, 2] * b[:, 3] - inter
    return np.where(union > 0, inter / np.maximum(union, 1e-9), 0.0)


def match_ids(before: np.ndarray, after: np.ndarray, *, iou: float = MATCH_IOU,
              min_frames: int = MIN_AGREEING_FRAMES) -> dict[int, int]:
    """Which ids of ``after`` continue which ids of ``before``, from their common frames.

    Parameters
    ----------
    before, after : np.ndarray
        ``(N, 7)`` rows of the two segments in the overlap frames.
    iou : float
        Boxes of one frame agree above this IoU.
    min_frames : int
        Frames two tracks must agree on to be joined.

    Returns
    -------
    dict
        ``{id in after: id in before}``.

    Examples
    --------
    >>> a = np.array([[f, 7, 10 + f, 10, 20, 20, 1] for f in range(1, 6)], float)
    >>> b = a.copy(); b[:, 1] = 2
    >>> match_ids(a, b)
    {2: 7}
    """
    if not len(before) or not len(after):
        return {}
    ids_a, ids_b = np.unique(before[:, 1]), np.unique(after[:, 1])
    ia = {v: i for i, v in enumerate(ids_a.tolist())}
    ib = {v: i for i, v in enumerate(ids_b.tolist())}
    agree = np.zeros((len(ids_a), len(ids_b)))
    for f in np.intersect1d(before[:, 0], after[:, 0]):
        ra, rb = before[before[:, 0] == f], after[after[:, 0] == f]
        hit = _iou(ra[:, 2:6], rb[:, 2:6]) >= iou
        for i, j in zip(*np.nonzero(hit), strict=True):
            agree[ia[ra[i, 1]], ib[rb[j, 1]]] += 1
    rows, cols = linear_sum_assignment(-agree)
    return {int(ids_b[c]): int(ids_a[r]) for r, c in zip(rows, cols, strict=True)
            if agree[r, c] >= min_frames}


def _ended(track_id: int, frame: int, fps: float | None, camera: str) -> dict:
    """A ``track_ended`` event for a track the next segment does not continue."""
    from livetrack.io.events import event_to_dict
    from livetrack.types import Event

    stamp = frame / fps if fps else float("nan")
    return event_to_dict(Event("track_ended", frame, stamp, track_id, {"reason": "segment_cut"},
                               camera=camera))


def _fps(events: Sequence[dict]) -> float | None:
    rates = [e["frame"] / e["timestamp"] for e in events
             if e.get("frame", 0) > 0 and e.get("timestamp")]
    return float(np.median(rates)) if rates else None


def stitch(parts: Sequence[SegmentPart]) -> tuple[np.ndarray, list[dict], list[dict]]:
    """One file's rows and events from its segments (in order).

    A track of a later segment that began in its warm-up continues the earlier
    segment's track it matches; when it matches none it is a warm-up artefact
    (the background model was still learning) and is dropped.  A track of the
    earlier segment that is alive at the cut and not continued ends there
    (``track_ended`` with ``reason="segment_cut"``).

    Returns
    -------
    rows : np.ndarray
        ``(N, 7)`` MOTChallenge rows with ids consistent across the cuts.
    events : list of dict
        The events of every counted frame, track ids mapped alike.
    joins : list of dict
        Per cut: frame, tracks matched in the overlap, tracks of the earlier segment ended,
        warm-up tracks dropped.
    """
    out_rows: list[np.ndarray] = []
    out_events: list[dict] = []
    joins: list[dict] = []
    prev: np.ndarray | None = None
    next_id = 1
    fps = _fps([e for p in parts for e in p.events])
    for part in parts:
        seg, rows = part.segment, part.rows
        cut = seg.start  # 0-based; rows count frames from 1
        if prev is None:
            mapping = {int(i): int(i) for i in np.unique(rows[:, 1])}
            for e in part.events:
                mapping.setdefault(int(e.get("track_id", -1)), int(e.get("track_id", -1)))
            keep_events = list(part.events)
        else:
            lo = seg.warm_start + 1
            matched = match_ids(prev[(prev[:, 0] >= lo) & (prev[:, 0] <= cut)],
                                rows[(rows[:, 0] >= lo) & (rows[:, 0] <= cut)])
            inherited = {int(t) for t in rows[rows[:, 0] <= cut, 1]}
            inherited |= {int(e["track_id"]) for e in part.events
                          if e.get("frame", -1) < cut and e.get("track_id", -1) >= 0}
            mapping = {}
            order = [int(t) for t in rows[np.argsort(rows[:, 0], kind="stable"), 1]]
            order += [int(e["track_id"]) for e in part.events if e.get("track_id", -1) >= 0]
            for tid in dict.fromkeys(order):  # first appearance order, like a tracker's ids
                if tid in matched:
                    mapping[tid] = matched[tid]
                elif tid not in inherited:
                    mapping[tid] = next_id
                    next_id += 1
            alive = {int(t) for t in prev[prev[:, 0] == cut, 1]}
            continued = set(matched.values())
            camera = next((e.get("camera", "") for e in part.events), "")
            ended = sorted(alive - continued)
            out_events.extend(_ended(t, cut - 1, fps, camera) for t in ended)
            joins.append({"frame": cut, "matched": len(continued), "ended": len(ended),
                          "dropped": len(inherited - set(matched))})
            keep_events = [e for e in part.events if e.get("frame", -1) >= cut
                           and (e.get("track_id", -1) < 0 or int(e["track_id"]) in mapping)]
        ids = rows[:, 1].astype(int)
        known = np.array([t in mapping for t in ids.tolist()], bool)
        mapped = rows[known].copy()
        mapped[:, 1] = [mapping[int(t)] for t in mapped[:, 1]]
        counted = mapped[mapped[:, 0] >= cut + 1] if prev is not None else mapped
        out_rows.append(counted)
        for e in keep_events:
            tid = int(e.get("track_id", -1))
            out_events.append({**e, "track_id": mapping[tid]} if tid >= 0 else e)
        if mapping:
            next_id = max(next_id, max(mapping.values()) + 1)
        prev = mapped  # the next cut is matched against this segment's rows, ids mapped
    rows = np.concatenate(out_rows) if out_rows else np.zeros((0, 7))
    return rows, out_events, joins
