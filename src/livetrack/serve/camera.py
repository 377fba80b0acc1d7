"""One live camera of the dashboard: its pipeline in a thread, its settings, its newest frame.

A :class:`LiveCamera` runs the camera's :class:`~livetrack.pipeline.Pipeline`
(source -> detector -> tracker -> analytics -> event store) in a thread of its
own and keeps only what a viewer needs: the newest frame with its overlay
(detections, tracks with trails, zone and line states, speeds, the target, the
faces) already serialised to JSON, and a short ring of recent events.  Viewers
(the WebSocket, MJPEG and snapshot routes of :mod:`livetrack.serve.app`) read
that state; the pipeline never waits for them.

Changes made through the API (background model, tracker, working resolution,
zones and lines, single-target mode) are validated in the caller's thread,
where an invalid one raises :class:`~livetrack.errors.ConfigError` and changes
nothing, and are then applied by the camera's thread between two frames with
:meth:`Pipeline.reconfigure`.  A source that cannot be opened, or that ends (a
dropped stream), leaves the camera ``offline``; it is opened again with an
exponential backoff until it comes back.  Files and the synthetic scene play in
a loop at their own frame rate (times ``speed``).  This module implements no paper.
"""

from __future__ import annotations

import dataclasses
import json
import logging
import threading
import time
from collections import deque
from collections.abc import Callable, Iterator
from concurrent.futures import Future
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from livetrack.config import CameraConfig, DetectorConfig, TrackerConfig
from livetrack.errors import ConfigError, LivetrackError
from livetrack.pipeline import KEEP, Pipeline
from livetrack.types import STATE_CODES, Event, Frame, FrameResult, TrackState

log = logging.getLogger("livetrack.serve")

#: camera modes
MOTION, TARGET, LIVENESS = "motion", "target", "liveness"
#: points kept per track trail (bottom centres)
TRAIL_POINTS = 32
#: recent events kept for viewers that skipped frames
EVENT_RING = 2000
_STATE_NAMES = {code: state.value for code, state in enumerate(STATE_CODES)}


def json_default(value: Any) -> Any:
    """``json.dumps`` fallback for numpy values, paths and dataclasses."""
    if isinstance(value, np.generic):
        return value.item()
    if isinstance(value, np.ndarray):
        return value.tolist()
    if isinstance(value, Path):
        return str(value)
    if dataclasses.is_dataclass(value) and not isinstance(value, type):
        return dataclasses.asdict(value)
    if isinstance(value, set | tuple | frozenset):
        return list(value)
    return str(value)


def dumps(value: Any) -> str:
    """Compact JSON of ``value`` (numpy values allowed)."""
    return json.dumps(value, default=json_default, separators=(",", ":"))


def event_json(event: Event, snapshot_base: str) -> dict[str, Any]:
    """An event as the dashboard sends it (analytics keys of ``data`` lifted, snapshot URL)."""
    data = dict(event.data)
    snap = data.get("snapshot")
    return {
        "kind": event.kind, "phase": event.phase, "frame": event.frame,
        "timestamp": round(float(event.timestamp), 3), "track_id": event.track_id,
        "camera": event.camera, "zone": data.get("zone"), "line": data.get("line"),
        "direction": data.get("direction"), "time": round(time.time(), 3),
        "snapshot": f"{snapshot_base}/{snap}" if snap else None, "data": data,
    }


@dataclass
class LiveFrame:
    """The newest processed frame of a camera, as viewers read it.

    Attributes
    ----------
    seq : int
        Frames published by this camera so far (1 for the first).
    frame : int
        The frame's index.
    capture_ms : float
        UTC epoch milliseconds when the frame was taken from the source.
    image : np.ndarray
        The full-resolution BGR frame.
    mask : np.ndarray or None
        The motion mask at the detector's working resolution.
    overlay : str
        JSON object of the frame's overlay (see ``docs/dashboard.md``) without
        ``events`` and ``sent_ms``.
    result : FrameResult
        The pipeline's result (server-drawn overlays use it).
    """

    seq: int
    frame: int
    capture_ms: float
    image: np.ndarray
    mask: np.ndarray | None
    overlay: str
    result: FrameResult


class _Change:
    """A change for the camera's thread: ``apply(pipeline or None) -> events``."""

    def __init__(self, apply: Callable[[Pipeline | None], list[Event]]) -> None:
        self.apply = apply
        self.future: Future[None] = Future()


class LiveCamera:
    """A camera of the dashboard: its pipeline running in a thread (see the module notes).

    Parameters
    ----------
    config : CameraConfig
        The camera's section of the deployment file (source, detector, tracker,
        analytics tables; a ``liveness`` table runs the face-liveness monitor).
    folder : Path
        The camera's output folder (snapshots).
    store : str or None
        The event store (a SQLite path or a URL); None keeps events in memory only.
    speed : float
        Playback speed of files and synthetic scenes (1 = their own frame rate,
        0 = as fast as the pipeline goes).  Live sources are never paced.
    snapshot_base : str
        URL prefix of the camera's snapshots.

    Attributes
    ----------
    status : str
        ``starting``, ``live``, ``paused``, ``offline`` or ``stopped``.
    error : str or None
        Why the camera is offline.
    frames : int
        Frames processed since the server started.
    """

    def __init__(self, config: CameraConfig, folder: Path, *, store: str | None = None,
                 speed: float = 1.0, snapshot_base: str = "") -> None:
        if speed < 0:
            raise ConfigError(f"camera {config.id}: speed={speed} must be >= 0")
        self.config = config
        self.folder = Path(folder)
        self.store = store
        self.speed = float(speed)
        self.snapshot_base = snapshot_base or f"/api/snapshots/{config.id}"
        self.mode = LIVENESS if config.analytics.get("liveness") else MOTION
        self.target_tracker = "dcf"
        self.error: str | None = None
        self.frames = 0
        self.paused = False
        self.size: tuple[int, int] | None = None
        self.source_fps: float | None = None
        #: bumped at every change of settings, geometry, mode or pause (viewers re-read describe())
        self.version = 0
        self._status = "starting"
        self._latest: LiveFrame | None = None
        self._events: deque[tuple[int, str]] = deque(maxlen=EVENT_RING)
        self._event_seq = 0
        self._seq = 0
        self._lock = threading.RLock()
        self._changes: deque[_Change] = deque()
        self._wake = threading.Event()
        self._halt = threading.Event()
        self._listeners: list[Callable[[str, int], None]] = []
        self._trails: dict[int, deque[tuple[int, int]]] = {}
        self._trail_seen: dict[int, int] = {}
        self._recent: deque[tuple[float, dict[str, float]]] = deque(maxlen=600)
        self._last_frame_t = 0.0
        self._frame_offset = 0
        self._stages: Any = None
        self._pipe: Pipeline | None = None
        self._thread: threading.Thread | None = None

    # ------------------------------------------------------------------ lifetime

    @property
    def id(self) -> str:
        """The camera id."""
        return self.config.id

    def start(self) -> None:
        """Start the camera's thread (idempotent)."""
        if self._thread is None:
            self._thread = threading.Thread(target=self._run, name=f"livetrack-camera-{self.id}",
                                            daemon=True)
            self._thread.start()

    def stop(self, timeout: float = 10.0) -> None:
        """Stop the pipeline (its sinks are closed, its events committed) and join the thread."""
        self._halt.set()
        self._wake.set()
        pipe = self._pipe
        if pipe is not None:
            pipe.stop()
        if self._thread is not None:
            self._thread.join(timeout)
        self._status = "stopped"

    def add_listener(self, callback: Callable[[str, int], None]) -> None:
        """Call ``callback(camera_id, seq)`` from the camera's thread after each frame.

        The callback must return at once (the server hands the news to its event loop).
        """
        self._listeners.append(callback)

    # ------------------------------------------------------------------ state for viewers

    @property
    def status(self) -> str:
        """``live``, ``paused``, ``offline`` (no frame for a while, or no source), ..."""
        s = self._status
        if s == "live" and not self.paused:
            stall = max(3.0, 5.0 / (self.source_fps or 25.0))
            if time.monotonic() - self._last_frame_t > stall:
                return "offline"
        return "paused" if self.paused and s == "live" else s

    @property
    def latest(self) -> LiveFrame | None:
        """The newest published frame (None before the first)."""
        return self._latest

    def overlay_layers(self) -> list[Any]:
        """The annotators that draw the camera's zones, lines and their counts."""
        stages = self._stages
        return list(stages.annotators) if stages is not None else []

    def events_since(self, event_seq: int) -> tuple[int, list[str]]:
        """The JSON of the events published after ``event_seq``, and the newest seq."""
        with self._lock:
            newest = self._event_seq
            if event_seq >= newest:
                return newest, []
            return newest, [e for s, e in self._events if s > event_seq]

    @property
    def event_seq(self) -> int:
        """Sequence number of the newest event."""
        return self._event_seq

    def stats(self) -> dict[str, Any]:
        """fps and per-stage mean milliseconds over the last two seconds."""
        now = time.monotonic()
        with self._lock:
            recent = [(t, tm) for t, tm in self._recent if now - t <= 2.0]
        fps = 0.0
        if len(recent) >= 2 and recent[-1][0] > recent[0][0]:
            fps = (len(recent) - 1) / (recent[-1][0] - recent[0][0])
        stages: dict[str, float] = {}
        for _, tm in recent:
            for k, v in tm.items():
                stages[k] = stages.get(k, 0.0) + v
        stages = {k: round(v / len(recent), 3) for k, v in stages.items()} if recent else {}
        return {"fps": round(fps, 2), "frames": self.frames, "stages_ms": stages}

    def describe(self) -> dict[str, Any]:
        """The CAMERA object of the API (``docs/dashboard.md``)."""
        c = self.config
        latest = self._latest
        d = c.detector
        an = c.analytics
        return {
            "id": c.id, "source": c.source, "status": self.status, "mode": self.mode,
            "paused": self.paused, "size": list(self.size) if self.size else None,
            "fps": self.stats()["fps"], "frame": latest.frame if latest else None,
            "objects": len(latest.result.tracks) if latest else 0, "error": self.error,
            "settings": {
                "detector": {"method": d.method, "params": dict(d.params), "shadows": d.shadows,
                             "illumination": d.illumination, "scene_cut": d.scene_cut,
                             "blobs": dict(d.blobs)},
                "tracker": {"name": c.tracker.name, "params": dict(c.tracker.params)},
                "detect_size": _size_text(c.detect_size), "target_tracker": self.target_tracker,
            },
            "zones": [_public(t) for t in an.get("zone", [])],
            "lines": [_public(t) for t in an.get("line", [])],
            "calibration": next((_public(t) for t in an.get("calibration", [])), None),
            "liveness": next((_public(t) for t in an.get("liveness", [])), None),
        }

    # ------------------------------------------------------------------ changes (any thread)

    def _submit(self, apply: Callable[[Pipeline | None], list[Event]]) -> Future[None]:
        def applied(pipe: Pipeline | None) -> list[Event]:
            try:
                return apply(pipe)
            finally:
                self.version += 1

        change = _Change(applied)
        with self._lock:
            self._changes.append(change)
        self._wake.set()
        if self._thread is None or not self._thread.is_alive():
            self._drain(None)
        return change.future

    def _check_mode(self, what: str, *allowed: str) -> None:
        if self.mode not in allowed:
            raise ConfigError(f"camera {self.id} runs the {self.mode} mode; {what} needs "
                              f"{' or '.join(allowed)} mode")

    def change_settings(self, *, detector: DetectorConfig | None = None,
                        tracker: TrackerConfig | None = None, detect_size: Any = KEEP,
                        target_tracker: str | None = None) -> Future[None]:
        """Switch the background model, the tracker or the working resolution (validated here).

        Raises
        ------
        ConfigError
            An unknown name or parameter, or a bad size; nothing is changed.
        """
        from livetrack.detect.scaled import parse_detect_size

        if detector is not None or tracker is not None:
            self._check_mode("choosing the detector or tracker", MOTION, TARGET)
        det = build_motion_detector(detector) if detector is not None else None
        trk = build_multi_tracker(tracker) if tracker is not None else None
        if detect_size is not KEEP:
            detect_size = parse_detect_size(detect_size)
        if target_tracker is not None:
            _check_single_tracker(target_tracker)
        with self._lock:
            changes: dict[str, Any] = {}
            if detector is not None:
                changes["detector"] = detector
            if tracker is not None:
                changes["tracker"] = tracker
            if detect_size is not KEEP:
                changes["detect_size"] = detect_size
            self.config = dataclasses.replace(self.config, **changes)
            if target_tracker is not None:
                self.target_tracker = target_tracker

        def apply(pipe: Pipeline | None) -> list[Event]:
            if pipe is None:
                return []
            kwargs: dict[str, Any] = {}
            if det is not None:
                kwargs["detector"] = det
            if detect_size is not KEEP:
                kwargs["detect_size"] = detect_size
            if trk is not None and self.mode == MOTION:
                kwargs["tracker"] = trk
            return pipe.reconfigure(**kwargs, reason="settings_changed") if kwargs else []

        return self._submit(apply)

    def set_tables(self, section: str, tables: list[dict[str, Any]]) -> Future[None]:
        """Replace the camera's ``section`` tables (``zone``, ``line``, ``calibration``).

        The steps of the shapes that did not change keep their state (counts,
        who is inside); the new ones count from the next frame.

        Raises
        ------
        ConfigError
            An invalid table (named); nothing is changed.
        """
        from livetrack.apps.site import build_stages

        self._check_mode("zones, lines and calibration", MOTION, TARGET)
        where = f"{self.config.where or 'camera'}.{section}"
        tagged = [{**{k: v for k, v in t.items() if k != "__where__"},
                   "__where__": f"{where}[{i}]" if section in ("zone", "line") else where}
                  for i, t in enumerate(tables)]
        analytics = {k: v for k, v in self.config.analytics.items() if k != section}
        if tagged:
            analytics[section] = tagged
        config = dataclasses.replace(self.config, analytics=analytics)
        stages = build_stages(config, self.folder, split=True)  # raises before anything changes
        with self._lock:
            self.config = config

        def apply(pipe: Pipeline | None) -> list[Event]:
            if pipe is None:
                return []
            old = dict(zip(self._stages.keys, self._stages.analytics, strict=True))
            steps = [old.get(k, s) for k, s in zip(stages.keys, stages.analytics, strict=True)]
            heat = [s for s in steps if type(s).__name__ == "HeatmapAnalytics"]
            stages.analytics, stages.heatmap = steps, (heat[0] if heat else None)
            self._stages = stages
            return pipe.reconfigure(analytics=steps)

        return self._submit(apply)

    def start_target(self, box: Any = None, tracker: str | None = None) -> Future[None]:
        """Single-target mode: lock on ``box`` (frame pixels ``x1, y1, x2, y2``) or, with
        no box, on the next moving object; follow it through lock / track / recover.

        Raises
        ------
        ConfigError
            A bad box or tracker name, or a liveness camera.
        """
        from livetrack.track.target import TargetStage, TargetTracker

        self._check_mode("single-target tracking", MOTION, TARGET)
        name = tracker or self.target_tracker
        _check_single_tracker(name)
        init = None if box is None else self._check_box(box)
        stage = TargetStage(TargetTracker(name), init_box=init)
        self.target_tracker = name

        def apply(pipe: Pipeline | None) -> list[Event]:
            if pipe is None:
                return []
            self.mode = TARGET
            return pipe.reconfigure(tracker=stage, reason="target_mode")

        return self._submit(apply)

    def stop_target(self) -> Future[None]:
        """Back to multi-object tracking with the camera's tracker."""
        trk = build_multi_tracker(self.config.tracker)

        def apply(pipe: Pipeline | None) -> list[Event]:
            was, self.mode = self.mode, MOTION if self.mode == TARGET else self.mode
            if pipe is None or was != TARGET:
                return []
            return pipe.reconfigure(tracker=trk, reason="target_mode_ended")

        return self._submit(apply)

    def pause(self, paused: bool = True) -> None:
        """Freeze (or continue) the camera's pipeline; the newest frame stays on view."""
        self.paused = bool(paused)
        self.version += 1
        self._wake.set()

    def _check_box(self, box: Any) -> np.ndarray:
        try:
            b = np.asarray(box, np.float64).reshape(4)
        except (TypeError, ValueError):
            raise ConfigError(f"box {box!r}: give four numbers x1, y1, x2, y2") from None
        if not np.isfinite(b).all() or b[2] <= b[0] or b[3] <= b[1]:
            raise ConfigError(f"box {b.tolist()}: needs x2 > x1 and y2 > y1 (frame pixels)")
        if self.size is not None:
            w, h = self.size
            if b[2] <= 0 or b[3] <= 0 or b[0] >= w or b[1] >= h:
                raise ConfigError(f"box {b.tolist()}: lies outside the {w}x{h} frame")
            b = np.clip(b, 0, [w - 1, h - 1, w, h])
            if b[2] - b[0] < 4 or b[3] - b[1] < 4:
                raise ConfigError(f"box {b.tolist()}: smaller than 4x4 pixels inside the frame")
        return b.astype(np.float32)

    # ------------------------------------------------------------------ the camera's thread

    def _drain(self, pipe: Pipeline | None) -> None:
        while True:
            with self._lock:
                if not self._changes:
                    return
                change = self._changes.popleft()
            try:
                events = change.apply(pipe)
                if events:
                    self._publish_events(events)
                change.future.set_result(None)
            except BaseException as exc:  # noqa: BLE001 - handed to the caller
                change.future.set_exception(exc)

    def _wait(self, seconds: float, pipe: Pipeline | None) -> None:
        """Sleep up to ``seconds``, applying changes as they come; returns early on stop."""
        end = time.monotonic() + seconds
        while not self._halt.is_set():
            self._drain(pipe)
            left = end - time.monotonic()
            if left <= 0:
                return
            self._wake.wait(min(left, 0.25))
            self._wake.clear()

    def _run(self) -> None:
        from livetrack.io.sources import open_source

        attempt = 0
        while not self._halt.is_set():
            try:
                src = open_source(self.config.source, loop=True, fps=self.config.fps)
            except LivetrackError as exc:
                self._offline(str(exc))
                self._wait(retry_delay(attempt), None)
                attempt += 1
                continue
            attempt = 0
            try:
                with src:
                    self._serve(src)
            except LivetrackError as exc:
                self._offline(str(exc))
            except Exception as exc:  # noqa: BLE001 - a camera must not take the server down
                log.exception("camera %s failed", self.id)
                self._offline(f"{type(exc).__name__}: {exc}")
            finally:
                self._pipe = None
            if not self._halt.is_set():
                if self._status != "offline":
                    self._offline(getattr(src, "error", None) or "the source ended")
                self._wait(retry_delay(0), None)
        self._drain(None)
        self._status = "stopped"

    def _offline(self, message: str) -> None:
        if self._status != "offline" or self.error != message:
            log.warning("camera %s offline: %s", self.id, message)
        self._status, self.error = "offline", message

    def _serve(self, src: Any) -> None:
        live = bool(getattr(src, "is_live", False))
        self.source_fps = float(getattr(src, "fps", 0) or 25.0)
        pipe = self._build(src, live)
        self._pipe = pipe
        period = 0.0 if live or self.speed == 0 else 1.0 / (self.source_fps * self.speed)
        due = time.monotonic()
        results = pipe.frames()
        try:
            for result in results:
                self._status, self.error = "live", None
                self._publish(result)
                if self.paused:
                    while self.paused and not self._halt.is_set():
                        self._wait(0.25, pipe)
                    due = time.monotonic()
                self._drain(pipe)
                if self._halt.is_set():
                    pipe.stop()
                elif period:
                    due = max(due + period, time.monotonic() - 0.25)
                    left = due - time.monotonic()
                    if left > 0:
                        self._wait(left, pipe)
        finally:
            results.close()

    def _stamped(self, src: Any) -> Iterator[Frame]:
        """The source's frames, their capture time noted and their index continued."""
        for frame in src:
            self._capture_ms = time.time() * 1000.0
            if self._frame_offset:
                frame = Frame(frame.image, frame.index + self._frame_offset, frame.timestamp)
            yield frame

    def _build(self, src: Any, live: bool) -> Pipeline:
        from livetrack.apps.site import build_stages

        c = self.config
        sinks: list[Any] = []
        if self.store is not None:
            from livetrack.store import StoreSink, open_store

            if not self._frame_offset:
                with open_store(self.store) as store:
                    last = store.last_frame(c.id)
                self._frame_offset = 0 if last is None else last + 1
            sinks.append(StoreSink(self.store, camera=c.id, live=True))
        try:
            if self.mode == LIVENESS:
                detector, tracker, steps = self._liveness(src)
                self._stages = None
            else:
                self.mode = MOTION
                detector = build_motion_detector(c.detector)
                tracker = build_multi_tracker(c.tracker)
                self._stages = build_stages(c, self.folder, split=True)
                steps = self._stages.analytics
            self._trails.clear()
            return Pipeline(self._stamped(src), detector, tracker, steps, sinks,
                            detect_size=c.detect_size, camera=c.id)
        except BaseException:
            for s in sinks:
                s.close()
            raise

    def _liveness(self, src: Any) -> tuple[Any, Any, list[Any]]:
        from livetrack.detect.faces import build_face_detector
        from livetrack.liveness.detector import LivenessMonitor

        opts = {k: v for k, v in self.config.analytics["liveness"][0].items() if k != "__where__"}
        known = {"model", "face_detector", "confidence", "window", "min_frames"}
        bad = sorted(set(opts) - known)
        if bad:
            raise ConfigError(f"{self.config.file or 'config'}: {self.config.where}.liveness."
                              f"{bad[0]} is not a known key; valid: {', '.join(sorted(known))}")
        classifier = None
        if opts.get("model"):
            from livetrack.liveness.model import load_model

            classifier = load_model(opts["model"])
        faces = build_face_detector(opts.get("face_detector", "auto"))
        monitor = LivenessMonitor(classifier, faces, window=int(opts.get("window", 45)),
                                  fps=float(getattr(src, "fps", 25.0) or 25.0),
                                  min_frames=int(opts.get("min_frames", 10)),
                                  confidence=float(opts.get("confidence", 0.6)))
        return monitor.faces, monitor.tracker, [monitor.judge]

    # ------------------------------------------------------------------ publishing

    def _publish_events(self, events: list[Event]) -> None:
        with self._lock:
            for e in events:
                self._event_seq += 1
                self._events.append((self._event_seq, dumps(event_json(e, self.snapshot_base))))

    def _publish(self, result: FrameResult) -> None:
        image = result.frame.image
        self.size = (int(image.shape[1]), int(image.shape[0]))
        now = time.monotonic()
        overlay = dumps(self._overlay(result))
        self._publish_events(result.events)
        with self._lock:
            self._seq += 1
            self._latest = LiveFrame(self._seq, result.frame.index,
                                     getattr(self, "_capture_ms", time.time() * 1000.0),
                                     image, result.mask, overlay, result)
            self._recent.append((now, dict(result.timings)))
            seq = self._seq
        self.frames += 1
        self._last_frame_t = now
        for callback in self._listeners:
            try:
                callback(self.id, seq)
            except Exception:  # noqa: BLE001 - a viewer must not stop the camera
                log.exception("camera %s: a frame listener failed", self.id)

    def _overlay(self, result: FrameResult) -> dict[str, Any]:
        det = result.detections
        tracks = result.tracks
        index = result.frame.index
        speed = result.extras.get("speed")
        out_tracks = []
        for row in range(len(tracks)):
            tid = int(tracks.id[row])
            x1, y1, x2, y2 = (round(float(v), 1) for v in tracks.xyxy[row])
            state = _STATE_NAMES.get(int(tracks.state[row]), "tracking")
            trail = self._trails.get(tid)
            if trail is None:
                trail = self._trails[tid] = deque(maxlen=TRAIL_POINTS)
            if state != TrackState.LOCKING.value:
                trail.append((round((x1 + x2) / 2), round(y2)))
            self._trail_seen[tid] = index
            entry: dict[str, Any] = {"id": tid, "box": [x1, y1, x2, y2], "state": state,
                                     "score": round(float(tracks.score[row]), 3),
                                     "class_id": int(tracks.class_id[row]), "trail": list(trail)}
            if speed:
                from livetrack.analytics.speed import speed_of

                s = speed_of(speed, tid)
                if s is not None and s.get("speed_kmh") is not None:
                    entry["speed_kmh"] = round(float(s["speed_kmh"]), 1)
            out_tracks.append(entry)
        for tid in [t for t, seen in self._trail_seen.items() if index - seen > 50]:
            self._trails.pop(tid, None)
            self._trail_seen.pop(tid, None)
        zones = {name: {"ids": list(state.get("ids", [])), "count": len(state.get("ids", []))}
                 for name, state in (result.extras.get("zones") or {}).items()}
        lines = {name: {d: {"total": int((v or {}).get("total", 0))} for d, v in per.items()}
                 for name, per in (result.extras.get("lines") or {}).items()}
        h, w = result.frame.image.shape[:2]
        msg: dict[str, Any] = {
            "type": "frame", "camera": self.id, "seq": self._seq + 1, "frame": index,
            "capture_ms": round(getattr(self, "_capture_ms", time.time() * 1000.0), 1),
            "size": [int(w), int(h)], "status": "paused" if self.paused else "live",
            "mode": self.mode, "fps": self.stats()["fps"],
            "detections": np.column_stack([det.xyxy.round(1), det.score.round(3),
                                           det.class_id]).tolist() if len(det) else [],
            "tracks": out_tracks, "zones": zones, "lines": lines,
            "timings": {k: round(v, 3) for k, v in result.timings.items()},
            "mask": result.mask is not None,
        }
        target = result.extras.get("target")
        if target is not None:
            msg["target"] = {"state": target.state.value, "reason": target.reason,
                             "score": round(float(target.score), 3), "ok": bool(target.ok),
                             "box": [round(float(v), 1) for v in target.box]}
        faces = result.extras.get("faces")
        if faces is not None:
            msg["faces"] = [{"track_id": f.track_id, "box": [round(float(v), 1) for v in f.xyxy],
                             "label": f.decision.label, "score": round(float(f.decision.score), 3),
                             "p_real": round(float(f.p_real), 3), "frames": f.frames,
                             "cues": {k: round(float(v), 3) for k, v in
                                      (f.decision.breakdown or {}).items()}} for f in faces]
        return msg


# --------------------------------------------------------------------------- builders


def build_motion_detector(cfg: DetectorConfig) -> Any:
    """The motion detector of a camera's ``[camera.detector]`` settings.

    Raises
    ------
    ConfigError
        An unknown model or parameter.
    """
    from livetrack.apps.run import build_detector

    params = dict(cfg.params)
    for key in ("shadows", "illumination", "scene_cut"):
        if getattr(cfg, key):
            params[key] = True
    try:
        return build_detector(cfg.method, dict(cfg.blobs), **params)
    except TypeError as exc:
        raise ConfigError(f"detector {cfg.method}: {exc}") from None


def build_multi_tracker(cfg: TrackerConfig) -> Any:
    """The multi-object tracker of a camera's ``[camera.tracker]`` settings.

    Raises
    ------
    ConfigError
        An unknown tracker or parameter.
    """
    from livetrack.apps.run import build_tracker

    try:
        return build_tracker(cfg.name, motion=True, **dict(cfg.params))
    except TypeError as exc:
        raise ConfigError(f"tracker {cfg.name}: {exc}") from None


def _check_single_tracker(name: str) -> None:
    from livetrack.track.single.registry import SINGLE_TRACKERS

    SINGLE_TRACKERS.entry(name)


def retry_delay(attempt: int, initial: float = 0.5, most: float = 10.0) -> float:
    """Seconds to wait before opening an offline camera again (doubling, at most ``most``).

    >>> [retry_delay(i) for i in range(7)]
    [0.5, 1.0, 2.0, 4.0, 8.0, 10.0, 10.0]
    """
    return min(initial * 2.0 ** min(attempt, 30), most)


def _public(table: dict[str, Any]) -> dict[str, Any]:
    return {k: v for k, v in table.items() if k != "__where__"}


def _size_text(size: Any) -> str | None:
    if size is None:
        return None
    if isinstance(size, int):
        return str(size)
    return f"{size[0]}x{size[1]}"
