"""Core value types that flow between pipeline stages.

``Frame`` carries one image with its index and timestamp; ``Detections`` is the
single type every detector returns (boxes in ``xyxy`` float pixels);
``Tracks`` is its columnar twin that every tracker returns (the multi-object
tracker and the single-target machine alike), read by drawing, sinks and
analytics; ``Track`` is one row of it; ``TrackState`` the lifecycle of the
seed thesis (section 3.2) shared by all trackers; ``Event`` what trackers and
analytics report.
"""

from __future__ import annotations

from collections.abc import Iterable, Iterator, Sequence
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


#: lifecycle event kinds every tracker reports (the pipeline derives them for trackers that don't)
TRACK_STARTED = "track_started"
TRACK_LOST = "track_lost"
TRACK_RECOVERED = "track_recovered"
TRACK_ENDED = "track_ended"

#: the states in code order: ``Tracks.state`` holds ``STATE_CODES.index(state)``
STATE_CODES: tuple[TrackState, ...] = (
    TrackState.LOCKING, TrackState.TRACKING, TrackState.RECOVERY, TrackState.DELETED,
)
_CODE = {s: i for i, s in enumerate(STATE_CODES)}


@dataclass(slots=True)
class Track:
    """One tracked object in one frame: a row of :class:`Tracks`.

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
    class_id : int
        Class of the object (0 for generic moving objects, -1 unknown).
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
    class_id: int = 0


@dataclass(slots=True)
class Tracks:
    """The tracks a tracker reports for one frame, as columns (the twin of :class:`Detections`).

    Every tracker returns this type, so drawing, sinks and analytics read one
    thing.  Iterating gives :class:`Track` rows; an integer index gives one
    :class:`Track`; a slice, boolean mask or index array gives a smaller
    :class:`Tracks`.

    Parameters
    ----------
    xyxy : np.ndarray
        ``(N, 4)`` float32 boxes in pixels.
    id : np.ndarray
        ``(N,)`` int64 track ids.
    state : np.ndarray
        ``(N,)`` int8 state codes, indexes into :data:`STATE_CODES` (use
        :meth:`states`, :meth:`in_state` or :meth:`with_state` rather than codes).
    score, class_id, detection_index, age, hits, misses, velocity : np.ndarray or None, optional
        ``(N,)`` float32 score, int32 class id (default 0), int64 matched
        detection index (default -1), int64 age, hits and misses (default 0),
        ``(N, 2)`` float32 centre velocity in pixels per frame (default 0).

    Examples
    --------
    >>> t = Tracks(np.array([[0, 0, 4, 4], [5, 5, 9, 9]]), id=[3, 7],
    ...            state=Tracks.codes([TrackState.TRACKING, TrackState.RECOVERY]))
    >>> len(t), [x.id for x in t], t.with_state(TrackState.TRACKING).id.tolist()
    (2, [3, 7], [3])
    >>> t[1].state.value
    'recovery'
    """

    xyxy: np.ndarray
    id: np.ndarray = field(default_factory=lambda: np.zeros(0, np.int64))
    state: np.ndarray = field(default_factory=lambda: np.zeros(0, np.int8))
    score: np.ndarray = field(default_factory=lambda: np.zeros(0, np.float32))
    class_id: np.ndarray = field(default_factory=lambda: np.zeros(0, np.int32))
    detection_index: np.ndarray = field(default_factory=lambda: np.zeros(0, np.int64))
    age: np.ndarray = field(default_factory=lambda: np.zeros(0, np.int64))
    hits: np.ndarray = field(default_factory=lambda: np.zeros(0, np.int64))
    misses: np.ndarray = field(default_factory=lambda: np.zeros(0, np.int64))
    velocity: np.ndarray = field(default_factory=lambda: np.zeros((0, 2), np.float32))

    def __post_init__(self) -> None:
        self.xyxy = np.asarray(self.xyxy, dtype=np.float32).reshape(-1, 4)
        n = len(self.xyxy)

        def column(value: Any, dtype: Any, default: float, name: str, shape=()) -> np.ndarray:
            if value is None or (n and np.size(value) == 0):
                return np.full((n, *shape), default, dtype)
            arr = np.asarray(value, dtype)
            arr = arr.reshape(-1, *shape)
            if len(arr) != n:
                raise ValueError(f"Tracks: {n} boxes but {len(arr)} values of {name}")
            return arr

        if n and np.size(self.id) == 0:
            raise ValueError(f"Tracks: {n} boxes but no ids; every track needs one")
        self.id = column(self.id, np.int64, 0, "id")
        self.state = column(self.state, np.int8, _CODE[TrackState.TRACKING], "state")
        self.score = column(self.score, np.float32, 0.0, "score")
        self.class_id = column(self.class_id, np.int32, 0, "class_id")
        self.detection_index = column(self.detection_index, np.int64, -1, "detection_index")
        self.age = column(self.age, np.int64, 0, "age")
        self.hits = column(self.hits, np.int64, 0, "hits")
        self.misses = column(self.misses, np.int64, 0, "misses")
        self.velocity = column(self.velocity, np.float32, 0.0, "velocity", (2,))

    # ------------------------------------------------------------------ construction
    @classmethod
    def empty(cls) -> Tracks:
        """No tracks."""
        return cls(np.zeros((0, 4), np.float32))

    @staticmethod
    def codes(states: Iterable[TrackState | str]) -> np.ndarray:
        """``(N,)`` int8 codes of ``states`` (for the ``state`` column)."""
        return np.array([_CODE[TrackState(s)] for s in states], np.int8)

    @classmethod
    def from_tracks(cls, tracks: Iterable[Track]) -> Tracks:
        """Columns from :class:`Track` rows (e.g. a custom tracker's list)."""
        rows = list(tracks)
        if not rows:
            return cls.empty()
        return cls(
            np.stack([np.asarray(t.xyxy, np.float32).reshape(4) for t in rows]),
            id=[t.id for t in rows],
            state=cls.codes(t.state for t in rows),
            score=[t.score for t in rows],
            class_id=[getattr(t, "class_id", 0) for t in rows],
            detection_index=[t.detection_index for t in rows],
            age=[t.age for t in rows],
            hits=[t.hits for t in rows],
            misses=[t.misses for t in rows],
            velocity=np.stack([np.asarray(t.velocity, np.float32).reshape(2) for t in rows]),
        )

    @classmethod
    def coerce(cls, tracks: Tracks | Iterable[Track] | None) -> Tracks:
        """``tracks`` as :class:`Tracks` (a list of :class:`Track` is converted, None is empty)."""
        if isinstance(tracks, Tracks):
            return tracks
        return cls.empty() if tracks is None else cls.from_tracks(tracks)

    # ------------------------------------------------------------------ access
    def __len__(self) -> int:
        return len(self.xyxy)

    def __repr__(self) -> str:
        rows = ", ".join(f"#{i} {STATE_CODES[c].value}" for i, c in
                         zip(self.id.tolist(), self.state.tolist(), strict=True))
        return f"Tracks({len(self)}: {rows})"

    def __iter__(self) -> Iterator[Track]:
        for i in range(len(self.xyxy)):
            yield self._row(i)

    def _row(self, i: int) -> Track:
        return Track(
            int(self.id[i]), STATE_CODES[self.state[i]], self.xyxy[i], self.velocity[i],
            float(self.score[i]), int(self.age[i]), int(self.hits[i]), int(self.misses[i]),
            int(self.detection_index[i]), int(self.class_id[i]),
        )

    def __getitem__(self, index: int | slice | np.ndarray | Sequence[int]) -> Any:
        if isinstance(index, int | np.integer):
            n = len(self.xyxy)
            if not -n <= int(index) < n:
                raise IndexError(f"Tracks index {index} out of range for {n} tracks")
            return self._row(int(index) % n)
        return Tracks(
            self.xyxy[index], self.id[index], self.state[index], self.score[index],
            self.class_id[index], self.detection_index[index], self.age[index],
            self.hits[index], self.misses[index], self.velocity[index],
        )

    def states(self) -> list[TrackState]:
        """The state of every track, as :class:`TrackState` values."""
        return [STATE_CODES[c] for c in self.state.tolist()]

    def in_state(self, *states: TrackState) -> np.ndarray:
        """``(N,)`` bool: which tracks are in one of ``states``."""
        return np.isin(self.state, [_CODE[s] for s in states])

    def with_state(self, *states: TrackState) -> Tracks:
        """The tracks in one of ``states``."""
        return self[self.in_state(*states)]

    def by_id(self, track_id: int) -> Track | None:
        """The track with this id, or None."""
        hit = np.flatnonzero(self.id == track_id)
        return self._row(int(hit[0])) if len(hit) else None

    @property
    def centre(self) -> np.ndarray:
        """``(N, 2)`` box centres."""
        return 0.5 * (self.xyxy[:, :2] + self.xyxy[:, 2:])

    @property
    def xywh(self) -> np.ndarray:
        """Boxes as ``x, y, w, h`` (top-left corner plus size)."""
        out = self.xyxy.copy()
        out[:, 2:] -= out[:, :2]
        return out

    def scaled(self, sx: float, sy: float) -> Tracks:
        """A copy with boxes and velocities scaled by ``sx`` horizontally and ``sy`` vertically."""
        scale = np.array([sx, sy, sx, sy], np.float32)
        return Tracks(self.xyxy * scale, self.id, self.state, self.score, self.class_id,
                      self.detection_index, self.age, self.hits, self.misses,
                      self.velocity * scale[:2])

    @staticmethod
    def concatenate(parts: Sequence[Tracks]) -> Tracks:
        """Join several track sets into one."""
        parts = [p for p in parts if len(p)]
        if not parts:
            return Tracks.empty()
        cat = np.concatenate
        return Tracks(
            cat([p.xyxy for p in parts]), cat([p.id for p in parts]),
            cat([p.state for p in parts]), cat([p.score for p in parts]),
            cat([p.class_id for p in parts]), cat([p.detection_index for p in parts]),
            cat([p.age for p in parts]), cat([p.hits for p in parts]),
            cat([p.misses for p in parts]), cat([p.velocity for p in parts]),
        )


@dataclass(frozen=True, slots=True)
class Event:
    """Something that happened: a track started, was lost, recovered or ended; a zone was entered.

    Events that last (a dwell in a zone, loitering, a stationary object, speeding) have a
    lifecycle: one ``"start"``, any number of ``"update"`` and one ``"end"`` with the same
    ``kind`` and ``track_id``; a moment (a line crossing, a track's lifecycle change) is
    ``"instant"``.

    Attributes
    ----------
    kind : str
        ``"track_started"``, ``"track_lost"``, ``"track_recovered"``, ``"track_ended"``,
        ``"zone_enter"``, ``"line_cross"``, ``"loitering"``, ... (see :data:`EVENT_KINDS`).
    frame : int
        0-based frame index.
    timestamp : float
        Seconds, as in :class:`Frame`.
    track_id : int
        The track concerned, or -1.
    data : dict
        Extra JSON-serialisable fields (box, zone name, ...; see :mod:`livetrack.analytics`).
    phase : str
        ``"start"``, ``"update"``, ``"end"`` or ``"instant"`` (:data:`PHASES`); when not
        given, :data:`DEFAULT_PHASES` of the kind, else ``"instant"``.
    camera : str
        The camera (pipeline) it comes from; ``""`` for a single-camera job.
    """

    kind: str
    frame: int
    timestamp: float = 0.0
    track_id: int = -1
    data: dict[str, Any] = field(default_factory=dict)
    phase: str = ""
    camera: str = ""

    def __post_init__(self) -> None:
        if not self.phase:
            object.__setattr__(self, "phase", DEFAULT_PHASES.get(self.kind, "instant"))
        elif self.phase not in PHASES:
            raise ValueError(f"Event: phase {self.phase!r} is not one of {PHASES}")


#: the phases of an :class:`Event`
PHASES = ("start", "update", "end", "instant")
#: the event kinds livetrack emits (analytics may add their own)
EVENT_KINDS = (
    TRACK_STARTED, TRACK_LOST, TRACK_RECOVERED, TRACK_ENDED,
    "zone_enter", "zone_exit", "line_cross", "loitering", "stationary", "abandoned", "removed",
    "speeding", "spoof_detected", "liveness_confirmed",
)
#: the phase an event gets when none is given: a track's life is start / update / end, a
#: zone visit is zone_enter (start) ... zone_exit (end); everything else is an instant
DEFAULT_PHASES: dict[str, str] = {
    TRACK_STARTED: "start", TRACK_LOST: "update", TRACK_RECOVERED: "update", TRACK_ENDED: "end",
    "zone_enter": "start", "zone_exit": "end",
}


@dataclass(slots=True)
class FrameResult:
    """What the pipeline made of one frame: the unit every sink, annotator and subscriber reads.

    Attributes
    ----------
    frame : Frame
        The frame (its image is never modified by the pipeline or its sinks).
    detections : Detections
        The detector's output, in full-resolution pixels.
    tracks : Tracks
        The tracker's output (empty without a tracker).
    events : list of Event
        Lifecycle events of the tracker, then those of each analytics step.
    mask : np.ndarray or None
        The detector's foreground mask (uint8 0 / 127 / 255) when it has one, at the
        detector's working resolution; :meth:`full_mask` gives it at frame size.
    extras : dict
        Per-frame outputs of stages that have more to say (the single-target
        machine's reason, the liveness labels per face, ...), by stage name.
    timings : dict of str to float
        Milliseconds each stage took on this frame.
    """

    frame: Frame
    detections: Detections
    tracks: Tracks
    events: list[Event] = field(default_factory=list)
    mask: np.ndarray | None = None
    extras: dict[str, Any] = field(default_factory=dict)
    timings: dict[str, float] = field(default_factory=dict)
    _full_mask: np.ndarray | None = field(default=None, repr=False)

    def full_mask(self) -> np.ndarray | None:
        """:attr:`mask` resized (nearest neighbour) to the frame's size, or None."""
        if self.mask is None:
            return None
        h, w = self.frame.image.shape[:2]
        if self.mask.shape[:2] == (h, w):
            return self.mask
        if self._full_mask is None:
            import cv2

            self._full_mask = cv2.resize(self.mask, (w, h), interpolation=cv2.INTER_NEAREST)
        return self._full_mask

