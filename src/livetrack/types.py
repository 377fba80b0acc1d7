"""Core value types that flow between pipeline stages.

``Frame`` carries one image with its index and timestamp; ``Detections`` is the
single type every detector returns (boxes in ``xyxy`` float pixels).
"""

from __future__ import annotations

from dataclasses import dataclass, field
from enum import StrEnum
from typing import Any

import numpy as np


@dataclass(frozen=True, slots=True)
class Frame:
    """One video frame.

    Parameters
    ----------
    image : np.ndarray
        ``H x W x 3`` uint8 BGR (OpenCV order) or ``H x W`` uint8 gray.
    index : int
        0-based position of the frame in its source.
    timestamp : float
        Seconds since the source was opened (or frame index / fps for files).
    """

    image: np.ndarray
    index: int
    timestamp: float = 0.0

    @property
    def size(self) -> tuple[int, int]:
        """``(width, height)`` in pixels."""
        return int(self.image.shape[1]), int(self.image.shape[0])


@dataclass(slots=True)
class Detections:
    """A set of detected objects in one frame.

    Parameters
    ----------
    xyxy : np.ndarray
        ``(N, 4)`` float32 boxes ``x1, y1, x2, y2`` in pixels.
    score : np.ndarray
        ``(N,)`` float32 confidence in ``[0, 1]``.
    class_id : np.ndarray
        ``(N,)`` int32 class index (0 for generic moving objects).
    mask : np.ndarray or None
        Optional ``(N, H, W)`` bool masks, one per detection.
    keypoints : np.ndarray or None
        Optional ``(N, K, 2)`` float32 landmark points in pixels (a face
        detector's eyes, nose and mouth corners, say).

    Examples
    --------
    >>> d = Detections(np.array([[0, 0, 10, 10]]), np.array([0.9]), np.array([0]))
    >>> len(d), d[d.score > 0.5].xyxy.shape
    (1, (1, 4))
    """

    xyxy: np.ndarray
    score: np.ndarray = field(default_factory=lambda: np.zeros(0, np.float32))
    class_id: np.ndarray = field(default_factory=lambda: np.zeros(0, np.int32))
    mask: np.ndarray | None = None
    keypoints: np.ndarray | None = None

    def __post_init__(self) -> None:
        self.xyxy = np.asarray(self.xyxy, dtype=np.float32).reshape(-1, 4)
        n = len(self.xyxy)
        self.score = (
            np.ones(n, np.float32) if np.size(self.score) == 0 and n else np.asarray(self.score, np.float32).reshape(-1)
        )
        self.class_id = (
            np.zeros(n, np.int32) if np.size(self.class_id) == 0 and n else np.asarray(self.class_id, np.int32).reshape(-1)
        )
        if len(self.score) != n or len(self.class_id) != n:
            raise ValueError(
                f"Detections: {n} boxes but {len(self.score)} scores and {len(self.class_id)} class ids"
            )
        if self.mask is not None and len(self.mask) != n:
            raise ValueError(f"Detections: {n} boxes but {len(self.mask)} masks")
        if self.keypoints is not None:
            self.keypoints = np.asarray(self.keypoints, np.float32)
            if self.keypoints.ndim != 3 or len(self.keypoints) != n or self.keypoints.shape[2] != 2:
                raise ValueError(
                    f"Detections: {n} boxes need (N, K, 2) keypoints, got {self.keypoints.shape}"
                )

    @classmethod
    def empty(cls) -> Detections:
        """No detections."""
        return cls(np.zeros((0, 4), np.float32), np.zeros(0, np.float32), np.zeros(0, np.int32))

    def __len__(self) -> int:
        return len(self.xyxy)

    def __getitem__(self, index: int | slice | np.ndarray | list[int]) -> Detections:
        if isinstance(index, int | np.integer):
            index = [int(index)]
        return Detections(
            self.xyxy[index],
            self.score[index],
            self.class_id[index],
            None if self.mask is None else self.mask[index],
            None if self.keypoints is None else self.keypoints[index],
        )

    @property
    def area(self) -> np.ndarray:
        """``(N,)`` box areas in square pixels."""
        wh = np.clip(self.xyxy[:, 2:] - self.xyxy[:, :2], 0, None)
        return wh[:, 0] * wh[:, 1]

    @property
    def xywh(self) -> np.ndarray:
        """Boxes as ``x, y, w, h`` (top-left corner plus size)."""
        out = self.xyxy.copy()
        out[:, 2:] -= out[:, :2]
        return out

    @staticmethod
    def concatenate(parts: list[Detections]) -> Detections:
        """Join several detection sets into one.

        Masks and keypoints are kept only when every part has them (and, for
        keypoints, the same number per detection).
        """
        parts = [p for p in parts if len(p)]
        if not parts:
            return Detections.empty()
        masks = None
        if all(p.mask is not None for p in parts):
            masks = np.concatenate([p.mask for p in parts])
        keypoints = None
        if all(p.keypoints is not None for p in parts) and (
            len({p.keypoints.shape[1] for p in parts}) == 1
        ):
            keypoints = np.concatenate([p.keypoints for p in parts])
        return Detections(
            np.concatenate([p.xyxy for p in parts]),
            np.concatenate([p.score for p in parts]),
            np.concatenate([p.class_id for p in parts]),
            masks,
            keypoints,
        )


class TrackState(StrEnum):
    """Lifecycle state of a track (seed thesis, section 3.2).

    ``LOCKING``: tentative, not yet confirmed by enough hits.
    ``TRACKING``: confirmed and matched recently.
    ``RECOVERY``: confirmed but unmatched; coasting on its prediction and
    waiting to re-acquire the same id within a time limit.
    ``DELETED``: ended (lost too long, or never confirmed).
    """

    LOCKING = "locking"
    TRACKING = "tracking"
    RECOVERY = "recovery"
    DELETED = "deleted"


@dataclass(slots=True)
class Track:
    """One tracked object as returned by a multi-object tracker for one frame.

    Attributes
    ----------
    id : int
        Stable identity (1-based, as in MOTChallenge files).
    state : TrackState
        Lifecycle state.
    xyxy : np.ndarray
        ``(4,)`` float32 box estimate in pixels.
    velocity : np.ndarray
        ``(2,)`` float32 box-centre velocity in pixels per frame.
    score : float
        Confidence (the matched detection's score, decayed while coasting).
    age : int
        Frames since the track was created.
    hits : int
        Frames in which it was matched to a detection.
    misses : int
        Consecutive frames without a match.
    detection_index : int
        Index of the detection matched this frame, or -1.
    """

    id: int
    state: TrackState
    xyxy: np.ndarray
    velocity: np.ndarray
    score: float = 0.0
    age: int = 0
    hits: int = 0
    misses: int = 0
    detection_index: int = -1


@dataclass(frozen=True, slots=True)
class Event:
    """Something that happened: a track started, was lost, recovered or ended; a zone was entered.

    Attributes
    ----------
    kind : str
        ``"track_started"``, ``"track_lost"``, ``"track_recovered"``, ``"track_ended"``, ...
    frame : int
        0-based frame index.
    timestamp : float
        Seconds, as in :class:`Frame`.
    track_id : int
        The track concerned, or -1.
    data : dict
        Extra JSON-serialisable fields (box, zone name, ...).
    """

    kind: str
    frame: int
    timestamp: float = 0.0
    track_id: int = -1
    data: dict[str, Any] = field(default_factory=dict)
