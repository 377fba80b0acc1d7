"""Live face liveness: faces detected, tracked, classified and judged per track.

Each frame, as the three stages of a :class:`~livetrack.pipeline.Pipeline`:
the face detector (:mod:`livetrack.detect.faces`) finds faces, the
project's multi-object tracker (:class:`livetrack.track.multi.MultiTracker`)
gives each face a stable id, the liveness classifier scores the face crop
(P(real); a context classifier such as MiniFASNet scores the frame around the
face box instead, :func:`score_faces`), and the track's motion cues
(:mod:`livetrack.liveness.cues`: optical-flow planarity, frame-to-frame
variation, blinks from Face Mesh eye landmarks) accumulate over a window.
The per-track decision fuses the window's classifier scores with the cues
(:func:`livetrack.liveness.cues.fuse`), so one bad frame does not flip the label.
A track whose decision turns to "fake" emits a ``spoof_detected`` event; one
turning to "real" emits ``liveness_confirmed``.

The whole-source verdict (:meth:`LivenessMonitor.verdict`) is "fake" when any
face track that lasted ``min_frames`` frames was judged fake in most of its
decided frames: a spoof was presented, even if a real person was in view too.
"""

from __future__ import annotations

from collections import deque
from dataclasses import dataclass, field
from typing import Any

import cv2
import numpy as np

from livetrack.detect.faces import FaceDetector, crop_face
from livetrack.liveness.cues import FusionParams, LivenessDecision, TrackCues, fuse
from livetrack.liveness.landmarks import eye_aspect_ratio
from livetrack.liveness.model import LivenessClassifier
from livetrack.types import Detections, Event, Frame, FrameResult

#: BGR colours of the per-face labels
LABEL_COLOURS = {"real": (60, 200, 60), "fake": (40, 40, 230), "unknown": (190, 190, 190)}

#: MultiTracker settings for face boxes: every detection already passed the
#: face detector's confidence, faces move little between frames, and a face
#: that is not detected is not reported (no coasting box to classify).
FACE_TRACKER_PARAMS: dict[str, Any] = {
    "score_threshold": 0.0,
    "high_score": 0.0,
    "new_track_score": 0.0,
    "min_hits": 2,
    "max_misses": 15,
    "report_coasting": 0,
    "output_box": "detection",
}


@dataclass
class FaceLiveness:
    """One tracked face in one frame."""

    track_id: int
    xyxy: np.ndarray
    p_real: float
    decision: LivenessDecision
    frames: int


@dataclass
class _FaceTrack:
    cues: TrackCues
    scores: deque[float]
    first_frame: int
    last_frame: int = -1
    frames: int = 0
    label: str = "unknown"
    votes: dict[str, int] = field(default_factory=lambda: {"real": 0, "fake": 0, "unknown": 0})
    fused: list[float] = field(default_factory=list)


@dataclass
class TrackVerdict:
    """A face track's life summary."""

    track_id: int
    first_frame: int
    last_frame: int
    frames: int
    label: str
    votes: dict[str, int]
    mean_score: float


def score_faces(classifier: LivenessClassifier, image: np.ndarray, boxes: np.ndarray
                ) -> np.ndarray:
    """P(real) of each face box of one frame.

    A *context* classifier, one that defines ``predict_real_frame(image, boxes)``
    (:class:`livetrack.liveness.minifasnet.MiniFASNetClassifier`, which looks at the
    frame around the face), gets the whole frame and the boxes; any other classifier
    gets the tight face crops (:func:`livetrack.detect.faces.crop_face`) through
    :meth:`~livetrack.liveness.model.LivenessClassifier.predict_real`.

    Parameters
    ----------
    classifier : LivenessClassifier
        The face classifier.
    image : np.ndarray
        The BGR frame.
    boxes : np.ndarray
        ``(N, 4)`` face boxes ``x1, y1, x2, y2`` in the frame's pixels.

    Returns
    -------
    np.ndarray
        ``(N,)`` float64 P(real).
    """
    frame_scorer = getattr(classifier, "predict_real_frame", None)
    if callable(frame_scorer):
        return np.asarray(frame_scorer(image, boxes), np.float64).reshape(len(boxes))
    return np.asarray(classifier.predict_real([crop_face(image, b) for b in boxes]), np.float64)


class ConfidentFaces:
    """A face detector whose faces below ``confidence`` are dropped (a pipeline detector stage).

    Parameters
    ----------
    face_detector : FaceDetector
        Finds the faces.
    confidence : float
        Minimum face-detector score.
    """

    def __init__(self, face_detector: FaceDetector, confidence: float = 0.6) -> None:
        self.face_detector = face_detector
        self.confidence = float(confidence)

    @property
    def name(self) -> str:
        """The face detector's name."""
        return getattr(self.face_detector, "name", type(self.face_detector).__name__)

    def detect(self, image: np.ndarray) -> Detections:
        faces = self.face_detector.detect(image)
        return faces[faces.score >= self.confidence]


class LivenessJudge:
    """The pipeline analytics step that scores, accumulates and judges every tracked face.

    Reads the frame, the face detections and the face tracks of a
    :class:`~livetrack.types.FrameResult`; emits ``spoof_detected`` /
    ``liveness_confirmed`` when a track's decision changes; puts the frame's
    :class:`FaceLiveness` list in ``result.extras["faces"]`` and a drawable
    ``#id label score`` per face in ``result.extras["labels"]``
    (:class:`livetrack.draw.LabelAnnotator`).

    Parameters
    ----------
    classifier : LivenessClassifier or None
        Scores each face crop; ``None`` uses the motion cues alone.
    face_mesh : object, optional
        A :class:`livetrack.liveness.landmarks.FaceMesh`; when given, the eye
        aspect ratio of each face feeds the blink cue.
    window : int
        Frames of classifier scores and cues a decision looks at.
    fps : float
        Frame rate of the source (the blink detector's time scale).
    min_frames : int
        A track needs this many frames before its decision is final, and
        before it counts in :meth:`verdict`.
    fusion : FusionParams, optional
        Weights and thresholds of the decision.
    """

    def __init__(
        self,
        classifier: LivenessClassifier | None,
        *,
        face_mesh: Any | None = None,
        window: int = 45,
        fps: float = 15.0,
        min_frames: int = 10,
        fusion: FusionParams | None = None,
    ) -> None:
        self.classifier = classifier
        self.face_mesh = face_mesh
        self.window = int(window)
        self.fps = float(fps) if fps and fps > 0 else 15.0
        self.min_frames = int(min_frames)
        self.fusion = fusion or FusionParams()
        self._tracks: dict[int, _FaceTrack] = {}
        self.frames = 0

    def update(self, result: FrameResult) -> list[Event]:
        """Judge the faces of one frame (see the class docstring)."""
        self.frames += 1
        image, index, timestamp = result.frame.image, result.frame.index, result.frame.timestamp
        faces = result.detections
        gray = cv2.cvtColor(image, cv2.COLOR_BGR2GRAY) if image.ndim == 3 else image
        matched = [t for t in result.tracks if t.detection_index >= 0]
        boxes = faces.xyxy[[t.detection_index for t in matched]].reshape(-1, 4)
        scores = (score_faces(self.classifier, image, boxes)
                  if self.classifier is not None and len(boxes) else np.full(len(boxes), np.nan))
        out: list[FaceLiveness] = []
        events: list[Event] = []
        for track, p_real in zip(matched, scores, strict=True):
            box = faces.xyxy[track.detection_index]
            state = self._tracks.get(track.id)
            if state is None:
                state = _FaceTrack(TrackCues(window=self.window, fps=self.fps),
                                   deque(maxlen=self.window), first_frame=index)
                self._tracks[track.id] = state
            ear = None
            if self.face_mesh is not None:
                points, presence = self.face_mesh.landmarks(image, box)
                if presence >= 0.5:
                    ear = float(eye_aspect_ratio(points))
            state.cues.update(gray, box, ear)
            if np.isfinite(p_real):
                state.scores.append(float(p_real))
            state.frames += 1
            state.last_frame = index
            decision = fuse(list(state.scores) if self.classifier is not None else [],
                            state.cues.summary(), params=self.fusion)
            if state.frames < self.min_frames:
                decision = LivenessDecision("unknown", decision.score, decision.breakdown)
            state.votes[decision.label] += 1
            state.fused.append(decision.score)
            if decision.label != "unknown" and decision.label != state.label:
                kind = "spoof_detected" if decision.label == "fake" else "liveness_confirmed"
                events.append(Event(kind, index, timestamp, track.id, {
                    "box": [round(float(v), 1) for v in box],
                    "score": round(float(decision.score), 4),
                    "log_odds": {k: round(float(v), 3) for k, v in decision.breakdown.items()},
                }))
            if decision.label != "unknown":
                state.label = decision.label
            out.append(FaceLiveness(track.id, box, float(p_real), decision, state.frames))
        result.extras["faces"] = out
        result.extras["labels"] = {
            f.track_id: (f"#{f.track_id} {f.decision.label} {f.decision.score:.2f}",
                         LABEL_COLOURS.get(f.decision.label, LABEL_COLOURS["unknown"]))
            for f in out
        }
        return events

    def tracks(self) -> list[TrackVerdict]:
        """Every face track so far with its majority label over decided frames."""
        out = []
        for tid, s in sorted(self._tracks.items()):
            decided = {k: v for k, v in s.votes.items() if k != "unknown" and v}
            label = max(decided, key=decided.get) if decided else "unknown"
            if s.frames < self.min_frames:
                label = "unknown"
            mean = float(np.mean(s.fused)) if s.fused else float("nan")
            out.append(TrackVerdict(tid, s.first_frame, s.last_frame, s.frames, label,
                                    dict(s.votes), mean))
        return out

    def verdict(self) -> str:
        """``"fake"`` if any long-enough track is judged fake, else ``"real"`` if any is
        judged real, else ``"unknown"`` (no face followed for ``min_frames``)."""
        labels = [t.label for t in self.tracks()]
        if "fake" in labels:
            return "fake"
        return "real" if "real" in labels else "unknown"


class LivenessMonitor:
    """Detect, track and judge every face of a stream: the three pipeline stages together.

    The face detector (:class:`ConfidentFaces`) is the detector stage, the
    project's :class:`~livetrack.track.multi.MultiTracker` with
    :data:`FACE_TRACKER_PARAMS` the tracker stage, and :class:`LivenessJudge`
    the analytics step; :meth:`pipeline` puts them in a
    :class:`~livetrack.pipeline.Pipeline`, :meth:`process` runs one frame
    through them.

    Parameters
    ----------
    classifier : LivenessClassifier or None
        Scores each face crop; ``None`` uses the motion cues alone.
    face_detector : FaceDetector
        Finds the faces.
    face_mesh : object, optional
        A :class:`livetrack.liveness.landmarks.FaceMesh` for the blink cue.
    window, fps, min_frames, fusion
        See :class:`LivenessJudge`.
    confidence : float
        Minimum face-detector score.
    tracker_params : dict, optional
        Overrides of :data:`FACE_TRACKER_PARAMS`.
    """

    def __init__(
        self,
        classifier: LivenessClassifier | None,
        face_detector: FaceDetector,
        *,
        face_mesh: Any | None = None,
        window: int = 45,
        fps: float = 15.0,
        min_frames: int = 10,
        fusion: FusionParams | None = None,
        confidence: float = 0.6,
        tracker_params: dict[str, Any] | None = None,
    ) -> None:
        from livetrack.track.registry import TRACKERS

        self.faces = ConfidentFaces(face_detector, confidence)
        self.tracker = TRACKERS.build("kalman", **{**FACE_TRACKER_PARAMS, **(tracker_params or {})})
        self.judge = LivenessJudge(classifier, face_mesh=face_mesh, window=window, fps=fps,
                                   min_frames=min_frames, fusion=fusion)
        self._pipe: Any = None

    def pipeline(self, source: Any, sinks: Any = (), **options: Any) -> Any:
        """A :class:`~livetrack.pipeline.Pipeline` of the three stages over ``source``."""
        from livetrack.pipeline import Pipeline

        return Pipeline(source, self.faces, self.tracker, [self.judge], sinks, **options)

    def process(self, image: np.ndarray, index: int, timestamp: float = 0.0
                ) -> tuple[list[FaceLiveness], list[Event]]:
        """Judge the faces of one BGR frame.

        Returns
        -------
        faces : list of FaceLiveness
            The tracked faces seen in this frame.
        events : list of Event
            ``spoof_detected`` / ``liveness_confirmed`` when a track's decision changes
            (and the face tracks' lifecycle events).
        """
        if self._pipe is None:
            self._pipe = self.pipeline(())
        result = self._pipe.process(Frame(image, index, timestamp))
        kinds = ("spoof_detected", "liveness_confirmed")
        return result.extras.get("faces", []), [e for e in result.events if e.kind in kinds]

    @property
    def frames(self) -> int:
        """Frames judged so far."""
        return self.judge.frames

    def tracks(self) -> list[TrackVerdict]:
        """See :meth:`LivenessJudge.tracks`."""
        return self.judge.tracks()

    def verdict(self) -> str:
        """See :meth:`LivenessJudge.verdict`."""
        return self.judge.verdict()
