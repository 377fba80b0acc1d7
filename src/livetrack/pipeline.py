"""The one frame loop: frame source -> detector -> tracker -> analytics -> sinks.

:class:`Pipeline` composes the stages of ``../shared/DESIGN.md`` ("What flows
through the system") and is what every job runs: ``livetrack run``, ``detect``,
``track``, ``liveness run``, the demo, the dashboard and batch runs.  No stage
knows which stage feeds it:

- a *source* is any iterable of :class:`~livetrack.types.Frame` (a
  :class:`~livetrack.io.frame_source.FrameSource`, ``SyntheticScene.frames()``);
- a *detector* anything with ``detect(image) -> Detections`` (motion, colour
  rules, faces); if it has a ``last_mask`` attribute, the mask travels with the
  frame's result;
- a *tracker* anything with ``update(detections, image) -> Tracks`` (a list of
  :class:`~livetrack.types.Track` is accepted too) that may describe its
  lifecycle changes in ``last_events``: the multi-object tracker, or the
  single-target machine through :class:`~livetrack.track.target.TargetStage`;
  a tracker's ``last_extras`` dict, when it has one, is copied into the frame
  result's ``extras``;
- an *analytics step* anything with ``update(result) -> list[Event]`` (or a
  plain function of the :class:`~livetrack.types.FrameResult`); it may define
  ``finish(frame) -> list[Event]`` for events owed at the end of the stream;
- a *sink* anything with ``write(result)`` and ``close()``
  (:mod:`livetrack.io.sinks`).

Every frame becomes one :class:`~livetrack.types.FrameResult` (detections,
tracks, events, mask, per-stage milliseconds) that each sink writes and each
subscriber (:meth:`Pipeline.subscribe`, a newest-only hand-off) may read from
another thread.  ``detect_size`` runs the detector on a downscaled copy of the
frame (:class:`~livetrack.detect.scaled.ScaledDetector`); everything after it
stays in full-resolution pixels.  The pipeline times every stage
(:attr:`Pipeline.timings`), can be stopped from another thread
(:meth:`Pipeline.stop`), and closes every sink in a ``finally`` block, so an
error or Ctrl-C leaves valid partial outputs.  The track lifecycle (locking,
tracking, recovery, deletion) is that of the seed thesis, section 3.2; its
events are ``track_started``, ``track_lost`` (entered recovery),
``track_recovered`` and ``track_ended``.
"""

from __future__ import annotations

import dataclasses
import threading
import time
from collections.abc import Callable, Iterable, Iterator, Sequence
from dataclasses import dataclass, field
from typing import Any, Protocol, runtime_checkable

import numpy as np

from livetrack.errors import ConfigError, SourceError
from livetrack.handoff import Subscription
from livetrack.io.sinks.base import Sink, has_end_events
from livetrack.types import (
    TRACK_ENDED,
    TRACK_LOST,
    TRACK_RECOVERED,
    TRACK_STARTED,
    Detections,
    Event,
    Frame,
    FrameResult,
    Track,
    Tracks,
    TrackState,
)

#: the timed stages, in order (``"total"`` is the whole frame, source read included)
STAGES = ("source", "detect", "track", "analytics", "sinks")


# --------------------------------------------------------------------------- protocols


@runtime_checkable
class Detector(Protocol):
    """Anything that turns an image into :class:`Detections`."""

    def detect(self, image: np.ndarray) -> Detections: ...


@runtime_checkable
class Tracker(Protocol):
    """A tracker: ``update(detections, image) -> Tracks`` (or a list of :class:`Track`)."""

    def update(self, detections: Detections, image: np.ndarray | None = None) -> Tracks: ...


@runtime_checkable
class AnalyticsStep(Protocol):
    """An analytics step: ``update(result) -> events``; ``finish(frame)`` is optional."""

    def update(self, result: FrameResult) -> list[Event]: ...


class _FunctionStep:
    """A plain function ``f(result) -> events`` as an analytics step."""

    def __init__(self, fn: Callable[[FrameResult], Iterable[Event]]) -> None:
        self.fn = fn

    def update(self, result: FrameResult) -> list[Event]:
        return list(self.fn(result) or ())


def _check_detector(detector: Any) -> None:
    if detector is not None and not callable(getattr(detector, "detect", None)):
        raise ConfigError(
            f"Pipeline: detector {type(detector).__name__} has no detect(image) method; "
            "pass e.g. livetrack.MotionDetector() or None"
        )


def _check_tracker(tracker: Any) -> None:
    if tracker is not None and not callable(getattr(tracker, "update", None)):
        raise ConfigError(
            f"Pipeline: tracker {type(tracker).__name__} has no update(detections, image) "
            "method; pass e.g. livetrack.MultiTracker() or None"
        )


def _analytics_steps(analytics: Iterable[Any]) -> tuple[AnalyticsStep, ...]:
    steps: list[Any] = []
    for a in analytics:
        if callable(getattr(a, "update", None)):
            steps.append(a)
        elif callable(a):
            steps.append(_FunctionStep(a))
        else:
            raise ConfigError(
                f"Pipeline: analytics step {a!r} has no update(result) method and is not "
                "callable; pass an object with update(result) -> events"
            )
    return tuple(steps)


#: smallest frame side the pipeline takes: below it background models, the blob stage and the
#: video encoder fail in their own ways (a 1 x 1 frame), so the first frame is checked instead
MIN_FRAME_SIDE = 16


def check_frame(image: Any, source: Any) -> None:
    """Refuse a frame smaller than :data:`MIN_FRAME_SIDE` pixels a side, with one
    :class:`SourceError` naming ``source``."""
    name = getattr(source, "name", None) or type(source).__name__
    shape = getattr(image, "shape", ())
    if len(shape) < 2:
        raise SourceError(f"{name}: a frame is not an image (shape {shape}); pass a video, "
                          "an image folder or a camera")
    h, w = shape[:2]
    if min(h, w) < MIN_FRAME_SIDE:
        raise SourceError(f"{name}: frames are {w}x{h} pixels; livetrack needs at least "
                          f"{MIN_FRAME_SIDE}x{MIN_FRAME_SIDE}, upscale the video (e.g. ffmpeg -vf "
                          f"scale=...) or pass another source")


def _scaled(detector: Any, detect_size: tuple[int, int] | int | None) -> Any:
    if detect_size is None or detector is None:
        return detector
    from livetrack.detect.scaled import ScaledDetector

    return ScaledDetector(detector, detect_size)


#: "leave this stage as it is" for :meth:`Pipeline.reconfigure`
KEEP: Any = object()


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

    def add(self, seconds: float) -> None:
        """Count one more frame that took ``seconds``."""
        self.calls += 1
        self.total_s += seconds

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
    stopped : bool
        The run ended because :meth:`Pipeline.stop` was called.
    """

    frames: int = 0
    detections: int = 0
    track_ids: set[int] = field(default_factory=set)
    events: dict[str, int] = field(default_factory=dict)
    seconds: float = 0.0
    stopped: bool = False

    @property
    def fps(self) -> float:
        """Overall frames per second (every stage, source included)."""
        return self.frames / self.seconds if self.seconds > 0 else 0.0

    def count(self, events: Iterable[Event]) -> None:
        """Add ``events`` to the per-kind counts."""
        for e in events:
            self.events[e.kind] = self.events.get(e.kind, 0) + 1


# --------------------------------------------------------------------------- lifecycle


class _Lifecycle:
    """Open-track bookkeeping; derives lifecycle events for trackers that report none.

    A tracker without ``last_events`` gets events from the ids it reports: a new
    id starts, an id that stops being reported (or turns ``RECOVERY``) is lost, a
    lost id that is reported ``TRACKING`` again is recovered.  Every track still
    open at the end of the stream gets a ``track_ended`` (``reason``
    ``"end_of_stream"``, or ``"stopped"``).
    """

    def __init__(self) -> None:
        self.open: set[int] = set()
        self._active: set[int] = set()  # open and not lost

    def derive(self, frame: Frame, tracks: Tracks) -> list[Event]:
        events = []
        live = tracks[~tracks.in_state(TrackState.DELETED, TrackState.LOCKING)]
        now = dict(zip(live.id.tolist(), range(len(live)), strict=True))
        recovering = set(live.id[live.in_state(TrackState.RECOVERY)].tolist())
        for tid, row in now.items():
            if tid not in self.open:
                box = live.xyxy[row].astype(np.float64).round(2).tolist()
                events.append(Event(TRACK_STARTED, frame.index, frame.timestamp, tid, {"box": box}))
            elif tid not in self._active and tid not in recovering:
                box = live.xyxy[row].astype(np.float64).round(2).tolist()
                events.append(Event(TRACK_RECOVERED, frame.index, frame.timestamp, tid,
                                    {"box": box}))
        for tid in sorted(self._active):
            if tid not in now or tid in recovering:
                events.append(Event(TRACK_LOST, frame.index, frame.timestamp, tid, {}))
        self.note(events)
        self._active = set(now) - recovering
        return events

    def note(self, events: Iterable[Event]) -> None:
        for e in events:
            if e.kind == TRACK_STARTED:
                self.open.add(e.track_id)
                self._active.add(e.track_id)
            elif e.kind == TRACK_ENDED:
                self.open.discard(e.track_id)
                self._active.discard(e.track_id)

    def finish(self, frame: Frame | None, reason: str) -> list[Event]:
        index = frame.index if frame is not None else -1
        stamp = frame.timestamp if frame is not None else 0.0
        events = [Event(TRACK_ENDED, index, stamp, tid, {"reason": reason})
                  for tid in sorted(self.open)]
        self.open.clear()
        self._active.clear()
        return events


# --------------------------------------------------------------------------- pipeline


class Pipeline:
    """Source -> detector -> tracker -> analytics -> sinks, timed per stage.

    Parameters
    ----------
    source : iterable of Frame
        A :class:`~livetrack.io.frame_source.FrameSource` or any iterable of
        frames.  The pipeline does not close it: whoever opened it does.
    detector : Detector or None
        ``detect(image) -> Detections``; it is given ``frame.image``.  ``None``
        gives every frame no detections (a single-target tracker started from
        a box needs none).
    tracker : Tracker, optional
        ``update(detections, image) -> Tracks``.  Its lifecycle events are read
        from ``tracker.last_events`` after each update and stamped with the
        frame's index and timestamp; a tracker without them gets events derived
        from the ids it reports.  ``None`` runs detection only.
    analytics : sequence of analytics steps
        Each ``update(result) -> events`` (or a function of the result), run in
        order after the tracker; each sees the events of those before it.
    sinks : sequence of Sink
        Each gets ``write(result)`` per frame and ``close()`` once at the end,
        also on error or Ctrl-C.  A sink with ``write_events(events)`` also gets
        the end-of-stream events.
    detect_size : (int, int) or int, optional
        Working resolution of the detector (a size, or a height keeping the
        aspect ratio): the detector sees a downscaled frame and its boxes are
        mapped back to full-resolution pixels.
    camera : str
        Name of the camera this pipeline watches; stamped on every event that
        has none (for stores shared by several cameras).
    finish : bool
        When the source ends, emit the analytics steps' ``finish`` events and a
        ``track_ended`` for every open track (default).  A segment of a longer
        video that the next segment continues passes ``False``
        (:mod:`livetrack.batch`): its tracks did not end.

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
        detector: Detector | None = None,
        tracker: Tracker | None = None,
        analytics: Sequence[AnalyticsStep | Callable[[FrameResult], Iterable[Event]]] = (),
        sinks: Sequence[Sink] = (),
        *,
        detect_size: tuple[int, int] | int | None = None,
        camera: str = "",
        finish: bool = True,
    ) -> None:
        _check_detector(detector)
        _check_tracker(tracker)
        steps = _analytics_steps(analytics)
        for s in sinks:
            if not (callable(getattr(s, "write", None)) and callable(getattr(s, "close", None))):
                raise ConfigError(
                    f"Pipeline: sink {type(s).__name__} needs write(result) and close()"
                )
        self._base_detector = detector
        self.detect_size = detect_size
        detector = _scaled(detector, detect_size)
        self.source = source
        self.detector = detector
        self.tracker = tracker
        self.analytics = steps
        self.sinks = tuple(sinks)
        self.camera = str(camera)
        self.finish = bool(finish)
        self.timings: dict[str, StageTiming] = {name: StageTiming() for name in (*STAGES, "total")}
        self.stats = RunStats()
        self._lifecycle = _Lifecycle()
        self._last_frame: Frame | None = None
        self._closed = False
        self._stop = threading.Event()
        self._subscribers: tuple[Subscription[FrameResult], ...] = ()
        self._sub_lock = threading.Lock()

    # ------------------------------------------------------------------ consumers

    def subscribe(self) -> Subscription[FrameResult]:
        """A newest-only hand-off of every processed :class:`FrameResult`, for another thread.

        The pipeline never waits for a subscriber: a consumer slower than the
        pipeline gets the newest result and skips the rest.  The subscription
        closes when the pipeline does; call ``unsubscribe()`` to leave early.
        """
        sub: Subscription[FrameResult] = Subscription(on_close=self._unsubscribe)
        with self._sub_lock:
            if self._closed:
                sub.close()
            else:
                self._subscribers = (*self._subscribers, sub)
        return sub

    def _unsubscribe(self, sub: Subscription[FrameResult]) -> None:
        with self._sub_lock:
            self._subscribers = tuple(s for s in self._subscribers if s is not sub)

    def stop(self) -> None:
        """Ask the run to end after the frame in progress (safe from any thread).

        Tracks still open get ``track_ended`` with ``reason`` ``"stopped"`` and
        every sink is closed as at the end of the stream.
        """
        self._stop.set()

    def reconfigure(
        self,
        *,
        detector: Any = KEEP,
        tracker: Any = KEEP,
        analytics: Any = KEEP,
        detect_size: Any = KEEP,
        reason: str = "reconfigured",
    ) -> list[Event]:
        """Swap stages of a running pipeline between two frames.

        Call it from the thread that runs the pipeline (the dashboard does,
        between the frames its loop takes from :meth:`frames`); the next frame
        goes through the new stages.  Stages left at :data:`KEEP` stay.

        Parameters
        ----------
        detector : Detector or None
            The new detector (wrapped for the working resolution as in the
            constructor).
        tracker : Tracker or None
            The new tracker.  Every track of the old one ends: ``track_ended``
            with ``data["reason"] = reason``.
        analytics : sequence of analytics steps
            The new steps.  Steps that were running and are not in the new list
            (compared by identity) are finished: their ``finish`` events are
            emitted.  Pass the same objects to keep their state.
        detect_size : (int, int), int or None
            A new working resolution for the (new or current) detector.
        reason : str
            The ``reason`` of the ``track_ended`` events of a tracker swap.

        Returns
        -------
        list of Event
            The events the swap caused (also counted and given to the sinks
            that take ``write_events``).

        Raises
        ------
        ConfigError
            When a new stage lacks the method it needs (nothing is changed).
        """
        if self._closed:
            raise ConfigError("Pipeline.reconfigure: the pipeline is closed; build a new Pipeline")
        base = self._base_detector if detector is KEEP else detector
        size = self.detect_size if detect_size is KEEP else detect_size
        _check_detector(base)
        if tracker is not KEEP:
            _check_tracker(tracker)
        steps = self.analytics if analytics is KEEP else _analytics_steps(analytics)
        scaled = self.detector if detector is KEEP and detect_size is KEEP else _scaled(base, size)
        events: list[Event] = []
        if tracker is not KEEP:
            events.extend(self._lifecycle.finish(self._last_frame, reason))
            self.tracker = tracker
        kept = {id(s) for s in steps}
        for step in self.analytics:
            finish = getattr(step, "finish", None)
            if id(step) not in kept and callable(finish):
                events.extend(finish(self._last_frame) or ())
        self._base_detector, self.detect_size, self.detector = base, size, scaled
        self.analytics = steps
        events, error = self._end_events(events)
        if error is not None:
            raise error
        return events

    def _end_events(self, events: list[Event]) -> tuple[list[Event], BaseException | None]:
        """Stamp, count and hand events that belong to no frame to every sink that takes
        them; return them and the first error a sink raised (every sink is tried)."""
        if self.camera:
            events = self._stamp(events)
        self.stats.count(events)
        error: BaseException | None = None
        if events:
            for sink in self.sinks:
                if has_end_events(sink):
                    try:
                        sink.write_events(events)  # type: ignore[attr-defined]
                    except Exception as exc:  # noqa: BLE001 - the others still get them
                        error = error or exc
        return events, error

    @property
    def stopping(self) -> bool:
        """True once :meth:`stop` was called."""
        return self._stop.is_set()

    # ------------------------------------------------------------------ one frame

    def _tracker_events(self, frame: Frame, tracks: Tracks) -> list[Event]:
        raw = getattr(self.tracker, "last_events", None)
        if raw is None or callable(raw):
            return self._lifecycle.derive(frame, tracks)
        events = [
            e if (e.frame, e.timestamp) == (frame.index, frame.timestamp)
            else dataclasses.replace(e, frame=frame.index, timestamp=frame.timestamp)
            for e in raw
        ]
        self._lifecycle.note(events)
        return events

    def _stamp(self, events: Iterable[Event]) -> list[Event]:
        """``events`` with this pipeline's camera where they have none."""
        return [e if e.camera else dataclasses.replace(e, camera=self.camera) for e in events]

    def process(self, frame: Frame) -> FrameResult:
        """Run one frame through detector, tracker, analytics and sinks.

        Parameters
        ----------
        frame : Frame
            The frame (frames must come in order).

        Returns
        -------
        FrameResult
            Its detections, tracks, events, mask and per-stage milliseconds.
        """
        return self._process(frame, None)

    def _process(self, frame: Frame, source_s: float | None) -> FrameResult:
        if self._closed:
            raise ConfigError("Pipeline.process: the pipeline is closed; build a new Pipeline")
        if self.stats.frames == 0:
            check_frame(frame.image, self.source)
        clock = time.perf_counter
        t0 = clock()
        if self.detector is not None:
            detections = self.detector.detect(frame.image)
            mask = getattr(self.detector, "last_mask", None)
        else:
            detections, mask = Detections.empty(), None
        t1 = clock()
        events: list[Event] = []
        if self.tracker is not None:
            tracks = Tracks.coerce(self.tracker.update(detections, frame.image))
            events = self._tracker_events(frame, tracks)
        else:
            tracks = Tracks.empty()
        t2 = clock()
        result = FrameResult(frame, detections, tracks, events, mask)
        extras = getattr(self.tracker, "last_extras", None)
        if extras:
            result.extras.update(extras)
        for step in self.analytics:
            events.extend(step.update(result) or ())
        if self.camera and events:
            events[:] = self._stamp(events)
        t3 = clock()
        for sink in self.sinks:
            sink.write(result)
        t4 = clock()
        spans = (("detect", t1 - t0), ("track", t2 - t1), ("analytics", t3 - t2),
                 ("sinks", t4 - t3))
        if source_s is not None:
            spans = (("source", source_s), *spans, ("total", source_s + t4 - t0))
        for name, dt in spans:
            self.timings[name].add(dt)
            result.timings[name] = 1000.0 * dt
        st = self.stats
        st.frames += 1
        st.detections += len(detections)
        st.track_ids.update(tracks.id.tolist())
        st.count(events)
        self._last_frame = frame
        for sub in self._subscribers:
            sub.put(result)
        return result

    # ------------------------------------------------------------------ whole stream

    def frames(self, max_frames: int | None = None) -> Iterator[FrameResult]:
        """Process the source frame by frame, yielding each :class:`FrameResult`.

        The sinks are closed when the source ends, when ``max_frames`` is
        reached, when :meth:`stop` is called, on any exception (Ctrl-C
        included) and when the caller stops iterating (the generator is closed).
        """
        if max_frames is not None and (isinstance(max_frames, bool) or max_frames < 0):
            raise ConfigError(f"Pipeline: max_frames={max_frames} is negative; pass None or >= 0")
        clock = time.perf_counter
        start = clock()
        reason: str | None = None
        try:
            it = iter(self.source)
            while max_frames is None or self.stats.frames < max_frames:
                if self._stop.is_set():
                    self.stats.stopped = True
                    break
                t0 = clock()
                try:
                    frame = next(it)
                except StopIteration:
                    break
                result = self._process(frame, clock() - t0)
                self.stats.seconds = clock() - start
                yield result
            reason = "stopped" if self.stats.stopped else "end_of_stream"
        finally:
            self.stats.seconds = clock() - start
            self.close(end_of_stream=reason is not None and self.finish,
                       reason=reason or "end_of_stream")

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
            Called with each :class:`FrameResult` (progress bars).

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

    def close(self, end_of_stream: bool = True, reason: str = "end_of_stream") -> None:
        """Close every sink once (idempotent), even when one of them fails.

        With ``end_of_stream`` the analytics steps' ``finish`` events and a
        ``track_ended`` for every track still open (``data["reason"]`` is
        ``reason``) go to the sinks that define ``write_events``.  The first
        exception raised by a sink is re-raised after all sinks were closed.
        """
        with self._sub_lock:
            if self._closed:
                return
            self._closed = True
            subscribers, self._subscribers = self._subscribers, ()
        error: BaseException | None = None
        if end_of_stream:
            events: list[Event] = []
            for step in self.analytics:
                finish = getattr(step, "finish", None)
                if callable(finish):
                    try:
                        events.extend(finish(self._last_frame) or ())
                    except Exception as exc:  # noqa: BLE001 - sinks are closed below, re-raised after
                        error = error or exc
            events.extend(self._lifecycle.finish(self._last_frame, reason))
            _, sink_error = self._end_events(events)
            error = error or sink_error
        for sink in self.sinks:
            try:
                sink.close()
            except Exception as exc:  # noqa: BLE001 - every sink must get its close()
                error = error or exc
        for sub in subscribers:
            sub.close()
        if error is not None:
            raise error

    def timing_table(self) -> dict[str, dict[str, float]]:
        """:attr:`timings` as plain dicts (``calls``, ``mean_ms``, ``fps``) for JSON."""
        return {name: t.as_dict() for name, t in self.timings.items()}

    def summary(self) -> dict[str, Any]:
        """Totals and per-stage timings, as every job writes them to ``summary.json``."""
        st = self.stats
        return {
            "frames": st.frames,
            "detections": st.detections,
            "tracks": len(st.track_ids),
            "events": dict(sorted(st.events.items())),
            "fps": round(st.fps, 2),
            "timings": self.timing_table(),
            "stopped": st.stopped,
        }

    def __enter__(self) -> Pipeline:
        return self

    def __exit__(self, exc_type: Any, exc: Any, tb: Any) -> None:
        self.close(end_of_stream=exc_type is None)


__all__ = [
    "KEEP",
    "STAGES",
    "TRACK_ENDED",
    "TRACK_LOST",
    "TRACK_RECOVERED",
    "TRACK_STARTED",
    "AnalyticsStep",
    "Detector",
    "FrameResult",
    "Pipeline",
    "RunStats",
    "Sink",
    "StageTiming",
    "Track",
    "Tracker",
]
