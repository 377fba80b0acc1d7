"""The main job: frame source -> detector -> multi-object tracker -> analytics -> sinks.

:class:`Pipeline` composes the stages of ``../shared/DESIGN.md`` ("What flows
through the system") and is what ``livetrack run``, the dashboard and batch
runs call.  No stage knows which stage feeds it: a *source* is any iterable of
:class:`~livetrack.types.Frame`; a *detector* anything with ``detect(image) ->
Detections`` (e.g. :class:`livetrack.detect.motion.MotionDetector`); a *tracker*
anything with ``update(detections, image) -> list[Track]`` (e.g.
:class:`livetrack.track.multi.MultiTracker`) that may describe its lifecycle
changes in ``last_events``; an *analytics* step any callable ``(frame, tracks)
-> list[Event]``; a *sink* anything with ``write(frame, detections, tracks,
events)`` and ``close()``.

The pipeline times every stage (:attr:`Pipeline.timings`: mean milliseconds
and frames per second per stage) and closes every sink in a ``finally`` block,
so an error or Ctrl-C leaves valid partial outputs.  The track lifecycle
(locking, tracking, recovery, deletion) is that of the seed thesis, section 3.2;
its events are ``track_started``, ``track_lost`` (entered recovery),
``track_recovered`` and ``track_ended``.

The module also holds the sink adapters of ``livetrack run``:
:class:`AnnotatedVideoSink` (boxes, ids, trails) and :class:`MotTracksSink`
(MOTChallenge ``tracks.txt``); the JSON-lines event log is
:class:`livetrack.io.events.EventLog`.
"""

from __future__ import annotations

import dataclasses
import time
from collections.abc import Callable, Iterable, Iterator, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Protocol, runtime_checkable

import cv2
import numpy as np

from livetrack.draw import draw_caption
from livetrack.draw_tracks import DEFAULT_TRAIL_LENGTH, Trails, draw_tracks
from livetrack.errors import ConfigError
from livetrack.io.sinks import VideoSink
from livetrack.types import Detections, Event, Frame, Track, TrackState

#: the timed stages, in order (``"total"`` is the whole frame, source read included)
STAGES = ("source", "detect", "track", "analytics", "sinks")

#: lifecycle event kinds
TRACK_STARTED = "track_started"
TRACK_LOST = "track_lost"
TRACK_RECOVERED = "track_recovered"
TRACK_ENDED = "track_ended"


# --------------------------------------------------------------------------- protocols


@runtime_checkable
class Detector(Protocol):
    """Anything that turns an image into :class:`Detections`."""

    def detect(self, image: np.ndarray) -> Detections: ...


@runtime_checkable
class Tracker(Protocol):
    """A multi-object tracker: ``update(detections, image) -> tracks to report``."""

    def update(self, detections: Detections, image: np.ndarray | None = None) -> list[Track]: ...


@runtime_checkable
class Sink(Protocol):
    """A pipeline output.  It may also define ``write_events(events)`` for end-of-stream
    events, which belong to no frame."""

    def write(
        self, frame: Frame, detections: Detections, tracks: list[Track], events: list[Event]
    ) -> None: ...

    def close(self) -> None: ...


#: an analytics step: ``(frame, tracks) -> events``
Analytics = Callable[[Frame, list[Track]], list[Event]]


# --------------------------------------------------------------------------- results


@dataclass
class StageTiming:
    """Wall-clock time spent in one stage.

    Attributes
    ----------
    calls : int
        Frames the stage ran on.
    total_s : float
        Seconds spent in it.
    """

    calls: int = 0
    total_s: float = 0.0

    @property
    def mean_ms(self) -> float:
        """Mean milliseconds per frame (0 before the first frame)."""
        return 1000.0 * self.total_s / self.calls if self.calls else 0.0

    @property
    def fps(self) -> float:
        """Frames per second this stage alone could sustain (0 when unmeasured)."""
        return self.calls / self.total_s if self.total_s > 0 else 0.0

    def as_dict(self) -> dict[str, float]:
        """``{"calls", "mean_ms", "fps"}`` for summaries."""
        return {"calls": self.calls, "mean_ms": round(self.mean_ms, 4), "fps": round(self.fps, 2)}


@dataclass
class FrameResult:
    """What the pipeline made of one frame."""

    frame: Frame
    detections: Detections
    tracks: list[Track]
    events: list[Event]


@dataclass
class RunStats:
    """Totals of a :meth:`Pipeline.run`.

    Attributes
    ----------
    frames : int
        Frames processed.
    detections : int
        Detections over all frames.
    track_ids : set[int]
        Distinct ids of the reported tracks.
    events : dict[str, int]
        Events per kind (end-of-stream ``track_ended`` included).
    seconds : float
        Wall-clock duration of the run.
    """

    frames: int = 0
    detections: int = 0
    track_ids: set[int] = field(default_factory=set)
    events: dict[str, int] = field(default_factory=dict)
    seconds: float = 0.0

    @property
    def fps(self) -> float:
        """Overall frames per second (every stage, source included)."""
        return self.frames / self.seconds if self.seconds > 0 else 0.0


# --------------------------------------------------------------------------- lifecycle


class _Lifecycle:
    """Open-track bookkeeping; derives lifecycle events for trackers that report none.

    A tracker without ``last_events`` gets events from the ids it reports: a new
    id starts, an id that stops being reported (or turns ``RECOVERY``) is lost, a
    lost id that is reported ``TRACKING`` again is recovered.  Every track still
    open at the end of the stream gets a ``track_ended`` (``reason``
    ``"end_of_stream"``).
    """

    def __init__(self) -> None:
        self.open: set[int] = set()
        self._active: set[int] = set()  # open and not lost

    def derive(self, frame: Frame, tracks: Sequence[Track]) -> list[Event]:
        events = []
        now = {t.id: t for t in tracks if t.state is not TrackState.DELETED}
        for tid, t in now.items():
            box = np.asarray(t.xyxy, np.float64).round(2).tolist()
            if tid not in self.open:
                events.append(Event(TRACK_STARTED, frame.index, frame.timestamp, tid, {"box": box}))
            elif tid not in self._active and t.state is TrackState.TRACKING:
                events.append(Event(TRACK_RECOVERED, frame.index, frame.timestamp, tid, {"box": box}))
        for tid in sorted(self._active):
            if tid not in now or now[tid].state is TrackState.RECOVERY:
                events.append(Event(TRACK_LOST, frame.index, frame.timestamp, tid, {}))
        self.note(events)
        self._active = {i for i, t in now.items() if t.state is not TrackState.RECOVERY}
        return events

    def note(self, events: Iterable[Event]) -> None:
        for e in events:
            if e.kind == TRACK_STARTED:
                self.open.add(e.track_id)
            elif e.kind == TRACK_ENDED:
                self.open.discard(e.track_id)
                self._active.discard(e.track_id)

    def finish(self, frame: Frame | None) -> list[Event]:
        index = frame.index if frame is not None else -1
        stamp = frame.timestamp if frame is not None else 0.0
        events = [
            Event(TRACK_ENDED, index, stamp, tid, {"reason": "end_of_stream"})
            for tid in sorted(self.open)
        ]
        self.open.clear()
        self._active.clear()
        return events


# --------------------------------------------------------------------------- pipeline


class Pipeline:
    """Source -> detector -> tracker -> analytics -> sinks, timed per stage.

    Parameters
    ----------
    source : iterable of Frame
        A :class:`~livetrack.io.sources.FrameSource` or any iterable of frames
        (e.g. ``SyntheticScene.frames()``).  The pipeline does not close it:
        whoever opened it does.
    detector : Detector
        ``detect(image) -> Detections``; it is given ``frame.image``.
    tracker : Tracker, optional
        ``update(detections, image) -> list[Track]``.  Its lifecycle events are
        read from ``tracker.last_events`` (or ``tracker.events``) after each
        update and stamped with the frame's index and timestamp; a tracker with
        neither gets events derived from the ids it reports.  ``None`` runs
        detection only (no tracks).
    analytics : sequence of callables
        Each ``(frame, tracks) -> list[Event]``, run in order after the tracker.
    sinks : sequence of Sink
        Each gets ``write(frame, detections, tracks, events)`` per frame and
        ``close()`` once at the end, also on error or Ctrl-C.  A sink with
        ``write_events(events)`` also gets the end-of-stream events.

    Attributes
    ----------
    timings : dict[str, StageTiming]
        Per-stage time (``STAGES`` plus ``"total"``), updated every frame.
    stats : RunStats
        Totals of the frames processed so far.

    Raises
    ------
    ConfigError
        When a stage lacks the method it needs.

    Examples
    --------
    >>> from livetrack.detect.motion import MotionDetector
    >>> from livetrack.synth import SyntheticScene
    >>> scene = SyntheticScene(n_frames=10, n_objects=1)
    >>> pipe = Pipeline(scene.frames(), MotionDetector("framediff"))
    >>> pipe.run().frames, sorted(pipe.timings)[:3]
    (10, ['analytics', 'detect', 'sinks'])
    """

    def __init__(
        self,
        source: Iterable[Frame],
        detector: Detector,
        tracker: Tracker | None = None,
        analytics: Sequence[Analytics] = (),
        sinks: Sequence[Sink] = (),
    ) -> None:
        if not callable(getattr(detector, "detect", None)):
            raise ConfigError(
                f"Pipeline: detector {type(detector).__name__} has no detect(image) method; "
                "pass e.g. livetrack.detect.motion.MotionDetector()"
            )
        if tracker is not None and not callable(getattr(tracker, "update", None)):
            raise ConfigError(
                f"Pipeline: tracker {type(tracker).__name__} has no update(detections, image) "
                "method; pass e.g. livetrack.track.multi.MultiTracker() or None"
            )
        for a in analytics:
            if not callable(a):
                raise ConfigError(
                    f"Pipeline: analytics step {a!r} is not callable; pass f(frame, tracks) -> events"
                )
        for s in sinks:
            if not (callable(getattr(s, "write", None)) and callable(getattr(s, "close", None))):
                raise ConfigError(
                    f"Pipeline: sink {type(s).__name__} needs write(frame, detections, tracks, "
                    "events) and close()"
                )
        self.source = source
        self.detector = detector
        self.tracker = tracker
        self.analytics = tuple(analytics)
        self.sinks = tuple(sinks)
        self.timings: dict[str, StageTiming] = {name: StageTiming() for name in (*STAGES, "total")}
        self.stats = RunStats()
        self._lifecycle = _Lifecycle()
        self._last_frame: Frame | None = None
        self._closed = False

    # ------------------------------------------------------------------ one frame

    def _tracker_events(self, frame: Frame, tracks: list[Track]) -> list[Event]:
        raw = getattr(self.tracker, "last_events", None)
        if raw is None:
            raw = getattr(self.tracker, "events", None)
        if raw is None or callable(raw):
            return self._lifecycle.derive(frame, tracks)
        events = [
            e if (e.frame, e.timestamp) == (frame.index, frame.timestamp)
            else dataclasses.replace(e, frame=frame.index, timestamp=frame.timestamp)
            for e in raw
        ]
        self._lifecycle.note(events)
        return events

    def process(self, frame: Frame) -> FrameResult:
        """Run one frame through detector, tracker, analytics and sinks.

        Parameters
        ----------
        frame : Frame
            The frame (frames must come in order).

        Returns
        -------
        FrameResult
            Its detections, reported tracks and events.
        """
        if self._closed:
            raise ConfigError("Pipeline.process: the pipeline is closed; build a new Pipeline")
        clock = time.perf_counter
        t0 = clock()
        detections = self.detector.detect(frame.image)
        t1 = clock()
        tracks: list[Track] = []
        events: list[Event] = []
        if self.tracker is not None:
            tracks = list(self.tracker.update(detections, frame.image))
            events = self._tracker_events(frame, tracks)
        t2 = clock()
        for step in self.analytics:
            events.extend(step(frame, tracks))
        t3 = clock()
        for sink in self.sinks:
            sink.write(frame, detections, tracks, events)
        t4 = clock()
        for name, dt in (("detect", t1 - t0), ("track", t2 - t1), ("analytics", t3 - t2),
                         ("sinks", t4 - t3)):
            timing = self.timings[name]
            timing.calls += 1
            timing.total_s += dt
        st = self.stats
        st.frames += 1
        st.detections += len(detections)
        st.track_ids.update(t.id for t in tracks)
        for e in events:
            st.events[e.kind] = st.events.get(e.kind, 0) + 1
        self._last_frame = frame
        return FrameResult(frame, detections, tracks, events)

    # ------------------------------------------------------------------ whole stream

    def frames(self, max_frames: int | None = None) -> Iterator[FrameResult]:
        """Process the source frame by frame, yielding each :class:`FrameResult`.

        The sinks are closed when the source ends, when ``max_frames`` is reached,
        on any exception (Ctrl-C included) and when the caller stops iterating
        (the generator is closed).
        """
        if max_frames is not None and max_frames < 0:
            raise ConfigError(f"Pipeline: max_frames={max_frames} is negative; pass None or >= 0")
        clock = time.perf_counter
        start = clock()
        finished = False
        try:
            it = iter(self.source)
            while max_frames is None or self.stats.frames < max_frames:
                t0 = clock()
                try:
                    frame = next(it)
                except StopIteration:
                    break
                t1 = clock()
                result = self.process(frame)
                t2 = clock()
                for name, dt in (("source", t1 - t0), ("total", t2 - t0)):
                    self.timings[name].calls += 1
                    self.timings[name].total_s += dt
                self.stats.seconds = clock() - start
                yield result
            finished = True
        finally:
            self.stats.seconds = clock() - start
            self.close(end_of_stream=finished)

    def run(
        self,
        max_frames: int | None = None,
        on_frame: Callable[[FrameResult], None] | None = None,
    ) -> RunStats:
        """Process the whole source (or ``max_frames`` frames) and close the sinks.

        Parameters
        ----------
        max_frames : int, optional
            Stop after this many frames (a live source runs until it ends otherwise).
        on_frame : callable, optional
            Called with each :class:`FrameResult` (progress bars, dashboards).

        Returns
        -------
        RunStats
            The totals (also in :attr:`stats`).
        """
        results = self.frames(max_frames)
        try:
            for result in results:
                if on_frame is not None:
                    on_frame(result)
        finally:
            results.close()  # an error in on_frame must close the sinks too
        return self.stats

    def close(self, end_of_stream: bool = True) -> None:
        """Close every sink once (idempotent), even when one of them fails.

        With ``end_of_stream`` the tracks still open get a ``track_ended`` event
        (``data["reason"] == "end_of_stream"``), given to the sinks that define
        ``write_events``.  The first exception raised by a sink is re-raised
        after all sinks were closed.
        """
        if self._closed:
            return
        self._closed = True
        error: BaseException | None = None
        if end_of_stream:
            events = self._lifecycle.finish(self._last_frame)
            for e in events:
                self.stats.events[e.kind] = self.stats.events.get(e.kind, 0) + 1
            if events:
                for sink in self.sinks:
                    hook = getattr(sink, "write_events", None)
                    if callable(hook):
                        try:
                            hook(events)
                        except Exception as exc:  # noqa: BLE001 - closed below, re-raised after
                            error = error or exc
        for sink in self.sinks:
            try:
                sink.close()
            except Exception as exc:  # noqa: BLE001 - every sink must get its close()
                error = error or exc
        if error is not None:
            raise error

    def timing_table(self) -> dict[str, dict[str, float]]:
        """:attr:`timings` as plain dicts (``calls``, ``mean_ms``, ``fps``) for JSON."""
        return {name: t.as_dict() for name, t in self.timings.items()}

    def __enter__(self) -> Pipeline:
        return self

    def __exit__(self, exc_type: Any, exc: Any, tb: Any) -> None:
        self.close(end_of_stream=exc_type is None)


# --------------------------------------------------------------------------- sinks


class AnnotatedVideoSink:
    """Pipeline sink: the video with track boxes, ids, trails and (thin, grey) detections.

    Parameters
    ----------
    path : str or Path
        Output video (``.mp4`` mp4v, else MJPG), written atomically on close
        (:class:`livetrack.io.sinks.VideoSink`).
    fps : float
        Frame rate written into the file.
    trail_length : int
        Centres kept per track for its trail.
    detections : bool
        Also draw the raw detections (1-pixel grey boxes).
    caption : str or None
        Text of the top-left caption, followed by the frame number and counts;
        ``None`` for no caption.
    """

    def __init__(
        self,
        path: str | Path,
        fps: float = 25.0,
        *,
        trail_length: int = DEFAULT_TRAIL_LENGTH,
        detections: bool = True,
        caption: str | None = "",
    ) -> None:
        self.video = VideoSink(path, fps)
        self.path = self.video.path
        self.trails = Trails(trail_length)
        self.show_detections = detections
        self.caption = caption

    def render(self, frame: Frame, detections: Detections, tracks: list[Track]) -> np.ndarray:
        """The annotated image of one frame (updates the trails)."""
        self.trails.update(tracks)
        image = frame.image
        if self.show_detections and len(detections):
            image = image.copy() if image.ndim == 3 else cv2.cvtColor(image, cv2.COLOR_GRAY2BGR)
            for x1, y1, x2, y2 in np.round(detections.xyxy).astype(int):
                cv2.rectangle(image, (x1, y1), (x2, y2), (200, 200, 200), 1)
        view = draw_tracks(image, tracks, self.trails)
        if self.caption is not None:
            n_live = sum(t.state is not TrackState.DELETED for t in tracks)
            head = f"{self.caption}  " if self.caption else ""
            draw_caption(view, f"{head}frame {frame.index + 1}  tracks {n_live}  det {len(detections)}")
        return view

    def write(
        self, frame: Frame, detections: Detections, tracks: list[Track], events: list[Event]
    ) -> None:
        """Draw and append one frame."""
        self.video.write(self.render(frame, detections, tracks))

    def close(self) -> None:
        """Finish the video (moved to its final name)."""
        self.video.close()


class MotTracksSink:
    """Pipeline sink: MOTChallenge ``tracks.txt`` (``frame,id,x,y,w,h,score,-1,-1,-1``).

    Frames are written 1-based (``frame.index + 1``) through the streaming
    :class:`livetrack.io.mot.MotTrackWriter`, flushed every frame, so the file is
    valid up to the last frame written.

    Parameters
    ----------
    path : str or Path
        The output text file.
    states : iterable of TrackState
        Which reported tracks to write; default every track the tracker reports
        except tentative ones: matched (``TRACKING``) and the coasting
        (``RECOVERY``) boxes the tracker chooses to report.  Pass
        ``(TrackState.TRACKING,)`` to keep matched boxes only.
    """

    def __init__(
        self,
        path: str | Path,
        states: Iterable[TrackState] = (TrackState.TRACKING, TrackState.RECOVERY),
    ) -> None:
        from livetrack.io.mot import MotTrackWriter

        self.path = Path(path)
        self.states = frozenset(states)
        self.writer = MotTrackWriter(self.path)
        self.rows = 0

    def write(
        self, frame: Frame, detections: Detections, tracks: list[Track], events: list[Event]
    ) -> None:
        """Append this frame's tracks."""
        keep = [t for t in tracks if t.state in self.states]
        self.writer.write(frame.index + 1, keep)
        self.rows += len(keep)

    def close(self) -> None:
        """Close the writer."""
        self.writer.close()


__all__ = [
    "STAGES",
    "TRACK_ENDED",
    "TRACK_LOST",
    "TRACK_RECOVERED",
    "TRACK_STARTED",
    "Analytics",
    "AnnotatedVideoSink",
    "Detector",
    "FrameResult",
    "MotTracksSink",
    "Pipeline",
    "RunStats",
    "Sink",
    "StageTiming",
    "Tracker",
]
