"""Score background models and trackers on synthetic scenes against their exact ground truth.

:func:`pixel_precision_recall` pools a background model's pixel counts over a
scene; :class:`TruthScore` scores multi-object tracks.

Per frame, reported tracks are matched to the scene's truth boxes by optimal
IoU >= 0.5 assignment (scipy ``linear_sum_assignment``); an identity switch is
a change of the track id matched to the same truth object between two of its
matches (the CLEAR-MOT definition, Bernardin & Stiefelhagen 2008).
"""

from __future__ import annotations

from collections.abc import Iterable
from typing import Any

import numpy as np
from scipy.optimize import linear_sum_assignment

from livetrack.motion.base import FOREGROUND, BackgroundModel
from livetrack.track.assignment import iou_matrix
from livetrack.types import Event, Track


def pixel_precision_recall(
    model: BackgroundModel,
    frames: Any,
    start: int = 0,
    stop: int | None = None,
) -> tuple[float, float]:
    """Pooled pixel precision and recall of ``mask == 255`` against the truth masks.

    Parameters
    ----------
    model : BackgroundModel
        A fresh model; it sees every frame from the first.
    frames : SyntheticScene or iterable of (image, truth)
        A scene (rendered frame by frame) or pairs whose ``truth`` is a boolean
        mask or has a ``.mask`` attribute.
    start : int
        First frame index that is counted (earlier frames only train the model).
    stop : int, optional
        Stop before this frame index.

    Returns
    -------
    precision, recall : float
    """
    if hasattr(frames, "render"):
        scene = frames
        n = len(scene) if stop is None else min(stop, len(scene))
        pairs: Iterable[tuple[np.ndarray, Any]] = (scene.render(i) for i in range(n))
    else:
        pairs = frames
    tp = fp = fn = 0
    for i, (image, truth) in enumerate(pairs):
        if stop is not None and i >= stop:
            break
        fg = model.apply(image) == FOREGROUND
        if i < start:
            continue
        mask = getattr(truth, "mask", truth)
        tp += int(np.count_nonzero(fg & mask))
        fp += int(np.count_nonzero(fg & ~mask))
        fn += int(np.count_nonzero(~fg & mask))
    return tp / max(tp + fp, 1), tp / max(tp + fn, 1)


class TruthScore:
    """Per-frame IoU >= 0.5 optimal matching of reported tracks to the scene's truth boxes.

    ``matches[obj]`` lists ``(frame, track_id)``; an identity switch is a change of
    the track id matched to the same truth object between two of its matches.
    Truth objects that are fully hidden have no truth box, so they count neither
    as matched nor as missed.

    Parameters
    ----------
    warmup : int
        Frames before this index are not scored.
    objects : iterable of int, optional
        Score only these truth ids (e.g. the moving actors of a scripted scene,
        not a parcel that is part of the background from the first frame).
    """

    def __init__(self, warmup: int, objects: Iterable[int] | None = None) -> None:
        self.warmup = warmup
        self.objects = None if objects is None else np.array(sorted(objects), np.int64)
        self.truth_boxes = 0
        self.matches: dict[int, list[tuple[int, int]]] = {}
        self.events: list[Event] = []

    def add(self, index: int, truth: object, tracks: list[Track], events: list[Event]) -> None:
        self.events.extend(events)
        ids, boxes = truth.ids, truth.boxes
        if self.objects is not None:
            keep = np.isin(ids, self.objects)
            ids, boxes = ids[keep], boxes[keep]
        if index < self.warmup or not len(ids):
            return
        self.truth_boxes += len(ids)
        if not len(tracks):
            return
        track_ids = [t.id for t in tracks]
        iou = iou_matrix(np.array([t.xyxy for t in tracks], np.float64), boxes.astype(np.float64))
        rows, cols = linear_sum_assignment(-iou)
        for r, c in zip(rows, cols, strict=True):
            if iou[r, c] >= 0.5:
                self.matches.setdefault(int(ids[c]), []).append((index, track_ids[r]))

    @property
    def coverage(self) -> float:
        return sum(map(len, self.matches.values())) / max(self.truth_boxes, 1)

    def switches(self, obj: int, first: int = 0, last: int = 1 << 30) -> int:
        ids = [k for f, k in self.matches.get(obj, []) if first <= f <= last]
        return sum(a != b for a, b in zip(ids, ids[1:], strict=False))

    def id_switches(self) -> dict[int, int]:
        return {obj: self.switches(obj) for obj in self.matches}

    def ids_of(self, obj: int, first: int, last: int) -> list[int]:
        return [k for f, k in self.matches.get(obj, []) if first <= f <= last]
