"""Tests of livetrack.pipeline: the one frame loop.

Plumbing is tested with small stand-in stages; tracking accuracy with the real
motion detector and MultiTracker on synthetic scenes with exact ground truth.
"""

from __future__ import annotations

import cv2
import numpy as np
import pytest

from livetrack.errors import ConfigError, SourceError
from livetrack.eval.synthetic import TruthScore
from livetrack.io.events import read_events
from livetrack.io.mot import read_mot_tracks
from livetrack.io.sinks import AnnotatedVideoSink, EventLog, MotTracksSink
from livetrack.pipeline import STAGES, Pipeline
from livetrack.types import (
    TRACK_ENDED,
    TRACK_LOST,
    TRACK_RECOVERED,
    TRACK_STARTED,
    Detections,
    Event,
    Frame,
    Track,
    TrackState,
)

# --------------------------------------------------------------------------- stand-in stages


def _frames(n: int, boxes_at=None, size=(64, 48)) -> list[Frame]:
    """``n`` black frames with white squares at ``boxes_at(i) -> list of xyxy``."""
    out = []
    for i in range(n):
        img = np.zeros((size[1], size[0], 3), np.uint8)
        for x1, y1, x2, y2 in (boxes_at(i) if boxes_at else []):
            img[y1:y2, x1:x2] = 255
        out.append(Frame(img, i, i / 10.0))
    return out


class WhiteBoxDetector:
    """Connected components of white pixels."""

    def __init__(self, fail_at: int | None = None) -> None:
        self.calls = 0
        self.fail_at = fail_at

    def detect(self, image: np.ndarray) -> Detections:
        if self.fail_at is not None and self.calls == self.fail_at:
            raise SourceError("camera unplugged")
        self.calls += 1
        n, _, stats, _ = cv2.connectedComponentsWithStats((image[..., 0] > 128).astype(np.uint8))
        xywh = stats[1:, :4].astype(np.float32)
        xywh[:, 2:] += xywh[:, :2]
        return Detections(xywh, np.ones(n - 1, np.float32), np.zeros(n - 1, np.int32))


class OrderTracker:
    """Id = 1 + rank of the detection by x; reports events with a wrong frame number."""

    def __init__(self) -> None:
        self.last_events: list[Event] = []
        self.seen: set[int] = set()

    def update(self, detections: Detections, image=None) -> list[Track]:
        order = np.argsort(detections.xyxy[:, 0]) if len(detections) else []
        tracks = [Track(int(r) + 1, TrackState.TRACKING, detections.xyxy[i], np.zeros(2, np.float32),
                        1.0, detection_index=int(i)) for r, i in enumerate(order)]
        self.last_events = [Event(TRACK_STARTED, -99, -1.0, t.id) for t in tracks if t.id not in self.seen]
        self.seen |= {t.id for t in tracks}
        return tracks


class ScriptedTracker:
    """Reports the tracks of a script (frame -> [(id, state)]), no events of its own."""

    def __init__(self, script: dict[int, list[tuple[int, TrackState]]]) -> None:
        self.script = script
        self.n = 0

    def update(self, detections: Detections, image=None) -> list[Track]:
        tracks = [Track(i, s, np.array([0, 0, 4, 4], np.float32), np.zeros(2, np.float32))
                  for i, s in self.script.get(self.n, [])]
        self.n += 1
        return tracks


class RecordingSink:
    def __init__(self, fail_on_close: bool = False) -> None:
        self.frames: list[int] = []
        self.events: list[Event] = []
        self.end_events: list[Event] = []
        self.closed = 0
        self.fail_on_close = fail_on_close

    def write(self, result) -> None:
        self.frames.append(result.frame.index)
        self.events.extend(result.events)

    def write_events(self, events) -> None:
        self.end_events.extend(events)

    def close(self) -> None:
        self.closed += 1
        if self.fail_on_close:
            raise OSError("disk full")


def _two_boxes(i: int) -> list[tuple[int, int, int, int]]:
    return [(2 + i, 5, 10 + i, 13), (40, 20, 48, 30)]


# --------------------------------------------------------------------------- plumbing


def test_stages_run_in_order_and_are_timed():
    sink = RecordingSink()
    seen = []

    def analytics(result):
        frame = result.frame
        seen.append((frame.index, [t.id for t in result.tracks]))
        return [Event("zone_entered", frame.index, frame.timestamp, 1)] if frame.index == 2 else []

    pipe = Pipeline(_frames(6, _two_boxes), WhiteBoxDetector(), OrderTracker(), [analytics], [sink])
    stats = pipe.run()
    assert stats.frames == 6 and stats.detections == 12 and stats.track_ids == {1, 2}
    assert sink.frames == list(range(6)) and sink.closed == 1
    assert seen[0] == (0, [1, 2])
    for name in (*STAGES, "total"):
        assert pipe.timings[name].calls == 6
    assert pipe.timings["total"].mean_ms >= pipe.timings["detect"].mean_ms > 0
    assert pipe.timings["detect"].fps == pytest.approx(1000 / pipe.timings["detect"].mean_ms)
    assert set(pipe.timing_table()["track"]) == {"calls", "mean_ms", "fps"}
    # tracker events are stamped with the pipeline's frame; analytics events follow them
    kinds = [(e.kind, e.frame, e.timestamp, e.track_id) for e in sink.events]
    assert kinds == [(TRACK_STARTED, 0, 0.0, 1), (TRACK_STARTED, 0, 0.0, 2), ("zone_entered", 2, 0.2, 1)]
    # both tracks are still open at the end of the stream
    assert [(e.kind, e.track_id, e.data) for e in sink.end_events] == [
        (TRACK_ENDED, 1, {"reason": "end_of_stream"}), (TRACK_ENDED, 2, {"reason": "end_of_stream"})]
    assert stats.events == {TRACK_STARTED: 2, "zone_entered": 1, TRACK_ENDED: 2}


def test_detection_only_and_max_frames():
    sink = RecordingSink()
    pipe = Pipeline(iter(_frames(10, _two_boxes)), WhiteBoxDetector(), None, sinks=[sink])
    stats = pipe.run(max_frames=4)
    assert stats.frames == 4 and sink.frames == [0, 1, 2, 3] and sink.closed == 1
    assert stats.track_ids == set() and stats.events == {}
    assert stats.fps > 0


def test_derived_lifecycle_for_a_tracker_without_events():
    T, R = TrackState.TRACKING, TrackState.RECOVERY
    script = {0: [(1, T)], 1: [(1, T), (2, T)], 2: [(1, R), (2, T)], 3: [(2, T)], 4: [(1, T)]}
    sink = RecordingSink()
    Pipeline(_frames(5), WhiteBoxDetector(), ScriptedTracker(script), sinks=[sink]).run()
    got = [(e.kind, e.frame, e.track_id) for e in sink.events]
    assert got == [
        (TRACK_STARTED, 0, 1), (TRACK_STARTED, 1, 2), (TRACK_LOST, 2, 1),
        (TRACK_RECOVERED, 4, 1), (TRACK_LOST, 4, 2),
    ]
    assert [(e.kind, e.frame, e.track_id) for e in sink.end_events] == [
        (TRACK_ENDED, 4, 1), (TRACK_ENDED, 4, 2)]


def test_sinks_closed_on_error_and_partial_outputs_valid(tmp_path):
    rec = RecordingSink()
    log = EventLog(tmp_path / "events.jsonl")
    mot = MotTracksSink(tmp_path / "tracks.txt")
    video = AnnotatedVideoSink(tmp_path / "video.avi", fps=10)
    pipe = Pipeline(_frames(8, _two_boxes), WhiteBoxDetector(fail_at=5), OrderTracker(),
                    sinks=[rec, log, mot, video])
    with pytest.raises(SourceError, match="camera unplugged"):
        pipe.run()
    assert rec.closed == 1 and rec.frames == [0, 1, 2, 3, 4]
    assert rec.end_events == []  # not an end of stream: no made-up track_ended
    assert sorted(read_mot_tracks(tmp_path / "tracks.txt")) == [1, 2, 3, 4, 5]
    assert [e.kind for e in read_events(tmp_path / "events.jsonl")] == [TRACK_STARTED] * 2
    cap = cv2.VideoCapture(str(tmp_path / "video.avi"))
    assert int(cap.get(cv2.CAP_PROP_FRAME_COUNT)) == 5
    with pytest.raises(ConfigError, match="closed"):
        pipe.process(_frames(1)[0])


def test_ctrl_c_in_callback_closes_sinks():
    rec = RecordingSink()
    pipe = Pipeline(_frames(8, _two_boxes), WhiteBoxDetector(), OrderTracker(), sinks=[rec])

    def interrupt(result):
        if result.frame.index == 2:
            raise KeyboardInterrupt

    with pytest.raises(KeyboardInterrupt):
        pipe.run(on_frame=interrupt)
    assert rec.closed == 1 and rec.frames == [0, 1, 2]


def test_every_sink_is_closed_when_one_fails():
    bad, good = RecordingSink(fail_on_close=True), RecordingSink()
    pipe = Pipeline(_frames(3), WhiteBoxDetector(), sinks=[bad, good])
    with pytest.raises(OSError, match="disk full"):
        pipe.run()
    assert bad.closed == good.closed == 1
    pipe.close()  # idempotent
    assert good.closed == 1


def test_stages_are_checked():
    with pytest.raises(ConfigError, match="detect"):
        Pipeline([], object())
    with pytest.raises(ConfigError, match="update"):
        Pipeline([], WhiteBoxDetector(), tracker=object())
    with pytest.raises(ConfigError, match="write"):
        Pipeline([], WhiteBoxDetector(), sinks=[object()])
    with pytest.raises(ConfigError, match="update"):
        Pipeline([], WhiteBoxDetector(), analytics=[3])
    with pytest.raises(ConfigError, match="max_frames"):
        Pipeline([], WhiteBoxDetector()).run(max_frames=-1)


# --------------------------------------------------------------------------- with real sinks


def test_annotated_video_has_every_frame(tmp_path):
    sink = AnnotatedVideoSink(tmp_path / "a.mp4", fps=10, caption="test")
    Pipeline(_frames(7, _two_boxes), WhiteBoxDetector(), OrderTracker(), sinks=[sink]).run()
    cap = cv2.VideoCapture(str(tmp_path / "a.mp4"))
    shapes = []
    while True:
        ok, img = cap.read()
        if not ok:
            break
        shapes.append(img.shape)
    assert shapes == [(48, 64, 3)] * 7


# --------------------------------------------------------------------------- accuracy on synthetic scenes


def _default_tracker():
    """The tracker ``livetrack run`` uses: the default registry entry, motion-detection settings."""
    from livetrack.apps.run import build_tracker

    return build_tracker(motion=True)


def _visible_spans(scene, obj: int) -> list[tuple[str, int, int]]:
    """Runs of ``"visible"`` / ``"hidden"`` / ``"out"`` frames of one object."""
    spans: list[list] = []
    for i in range(len(scene)):
        truth = scene.render(i)[1]
        kind = "visible" if obj in truth.ids else "hidden" if obj in truth.hidden_ids else "out"
        if spans and spans[-1][0] == kind:
            spans[-1][2] = i
        else:
            spans.append([kind, i, i])
    return [tuple(s) for s in spans]


def _track_scene(scene, warmup: int = 10, tracker=None) -> tuple[TruthScore, Pipeline]:
    """Run motion detection + tracking over ``scene`` and score it against its truth."""
    from livetrack.detect.motion import MotionDetector

    score = TruthScore(scene.config.empty_frames + warmup)
    truths = {}

    def frames():
        for frame, truth in scene:
            truths[frame.index] = truth
            yield frame

    pipe = Pipeline(frames(), MotionDetector(), tracker if tracker is not None else _default_tracker())
    for r in pipe.frames():
        score.add(r.frame.index, truths.pop(r.frame.index), r.tracks, r.events)
    return score, pipe


# Detector kestrel (the default) + the tracker `livetrack run` builds (the default registry
# entry with MOTION_TRACKER_PARAMS).  Measured: plain scene coverage 0.904, 0 id switches;
# pillar scene 0.852, 3 switches over 4 objects (the hider keeps its id across the pillar);
# re-entering scene 0.882, 1 switch (not the re-entering object).  The floors leave a few points of margin.  Most misses are frames in
# which two objects touch or overlap and the motion detector returns one blob for both (a
# limit of blob detection: 9-20 % of the truth boxes of these scenes), and the first frames
# of each track (LOCKING).


def test_tracks_on_a_plain_scene():
    from livetrack.synth import SyntheticScene

    scene = SyntheticScene(n_objects=4, seed=1)
    score, pipe = _track_scene(scene)
    switches = score.id_switches()
    assert score.coverage >= 0.87, score.coverage
    assert sum(switches.values()) <= len(scene.objects), switches  # <= 1 per object on average
    assert max(switches.values()) <= 1, switches
    assert pipe.stats.frames == 200
    kinds = {e.kind for e in score.events}
    assert {"track_started", "track_ended"} <= kinds


@pytest.fixture(scope="module")
def pillar_run():
    """The pillar scene tracked once: ``(scene, score, hider id, spans)``."""
    from livetrack.synth import SyntheticScene

    scene = SyntheticScene(n_objects=4, seed=2, occluder=True)
    hider = next(o.id for o in scene.objects if o.role == "hider")
    spans = [s for s in _visible_spans(scene, hider) if s[0] != "out"]
    score, _ = _track_scene(scene)
    return scene, score, hider, spans


def test_tracks_on_a_scene_with_a_pillar(pillar_run):
    scene, score, hider, spans = pillar_run
    assert [s[0] for s in spans] == ["visible", "hidden", "visible"]
    assert spans[1][2] - spans[1][1] + 1 >= 8  # fully hidden for several frames
    assert score.coverage >= 0.80, score.coverage
    (_, a0, a1), _, (_, b0, b1) = spans
    for first, last in ((a0, a1), (b0, b1)):  # tracked, without switches, on both sides
        assert len(score.ids_of(hider, first, last)) >= 0.7 * (last - first)
        assert score.switches(hider, first, last) == 0
    # <= 1 switch per object on average, the hider's switch across the pillar (tested
    # below) left out: 3 measured
    switches = score.id_switches()
    switches[hider] = 0
    assert sum(switches.values()) <= len(scene.objects), switches


def test_object_hidden_by_the_pillar_keeps_its_id(pillar_run):
    _, score, hider, spans = pillar_run
    (_, a0, a1), _, (_, b0, b1) = spans
    before, after = score.ids_of(hider, a0, a1), score.ids_of(hider, b0, b1)
    assert after[0] == before[-1], (before[-1], after[0])  # same id after reappearing


def test_object_that_leaves_and_re_enters():
    """Behaviour chosen: an object that leaves the view comes back with a new id.

    Its track ends as soon as the coasting prediction's centre leaves the frame (the
    tracker's ``frame_size`` rule), even when it is away for less than the recovery time
    limit (``max_misses`` frames, here 30; it is out for 19): with no appearance model,
    an object entering through a border is a new object.  While it is in view its id
    never changes.
    """
    from livetrack.synth import SyntheticScene

    scene = SyntheticScene(n_objects=3, seed=1, reenter=True)
    tracker = _default_tracker()
    spans = [s for s in _visible_spans(scene, 0) if s[0] == "visible"]
    assert len(spans) == 2 and spans[1][1] - spans[0][2] - 1 < tracker.max_misses
    score, _ = _track_scene(scene, tracker=tracker)
    assert score.coverage >= 0.85, score.coverage
    ids = []
    for _, first, last in spans:
        seen = score.ids_of(0, first, last)
        assert len(seen) >= 0.8 * (last - first), (first, last, len(seen))
        assert score.switches(0, first, last) == 0
        ids.append(seen[0])
    ended = [e.frame for e in score.events if e.kind == "track_ended" and e.track_id == ids[0]]
    # ended as it left (its last frames show a sliver at the border), before it came back
    assert ended and spans[0][2] - 5 <= ended[0] < spans[1][1], (ended, spans)
    assert ids[1] != ids[0]


# --------------------------------------------------------------------------- stop, subscribe, size


class ColumnarTracker:
    """Reports one track per detection as Tracks, with extras."""

    def __init__(self) -> None:
        self.last_events: list[Event] = []
        self.last_extras: dict = {}

    def update(self, detections: Detections, image=None):
        from livetrack.types import Tracks

        n = len(detections)
        self.last_extras = {"seen": n}
        return Tracks(detections.xyxy, id=np.arange(1, n + 1), detection_index=np.arange(n))


def test_tracker_returning_tracks_and_extras_reach_the_sinks():
    sink = RecordingSink()
    results = list(Pipeline(_frames(3, _two_boxes), WhiteBoxDetector(), ColumnarTracker(),
                            sinks=[sink]).frames())
    assert [r.extras["seen"] for r in results] == [2, 2, 2]
    assert results[0].tracks.id.tolist() == [1, 2] and sink.frames == [0, 1, 2]
    assert set(results[0].timings) == {"source", "detect", "track", "analytics", "sinks", "total"}


def test_stop_from_another_thread_ends_cleanly():
    import threading

    def endless():
        i = 0
        while True:
            yield Frame(np.zeros((48, 64, 3), np.uint8), i, i / 10)
            i += 1

    rec = RecordingSink()
    pipe = Pipeline(endless(), WhiteBoxDetector(), OrderTracker(), sinks=[rec])
    seen = threading.Event()

    def on_frame(result):
        if result.frame.index == 5:
            seen.set()

    stopper = threading.Thread(target=lambda: (seen.wait(10), pipe.stop()))
    stopper.start()
    stats = pipe.run(on_frame=on_frame)
    stopper.join()
    assert stats.stopped and rec.closed == 1 and 6 <= stats.frames
    assert pipe.summary()["stopped"] is True


def test_stopped_run_ends_open_tracks_with_reason_stopped():
    rec = RecordingSink()
    pipe = Pipeline(_frames(10, _two_boxes), WhiteBoxDetector(), OrderTracker(), sinks=[rec])
    for r in pipe.frames():
        if r.frame.index == 3:
            pipe.stop()
    assert pipe.stats.frames == 4
    assert {e.data["reason"] for e in rec.end_events} == {"stopped"}


def test_subscriber_gets_the_newest_result_and_never_slows_the_loop():
    pipe = Pipeline(_frames(20, _two_boxes), WhiteBoxDetector(), OrderTracker())
    sub = pipe.subscribe()
    pipe.run()  # nobody reads while it runs: only the newest result is kept
    newest = sub.get(timeout=0)
    assert newest.frame.index == 19 and sub.dropped == 19
    assert sub.get(timeout=0) is None and sub.closed  # closed with the pipeline
    assert pipe.subscribe().closed


def test_subscriber_on_a_thread_sees_frames_in_order():
    import threading

    pipe = Pipeline(_frames(30, _two_boxes), WhiteBoxDetector(), OrderTracker())
    sub = pipe.subscribe()
    seen: list[int] = []
    reader = threading.Thread(target=lambda: seen.extend(r.frame.index for r in sub))
    reader.start()
    pipe.run()
    reader.join(10)
    assert not reader.is_alive() and seen and seen == sorted(seen) and seen[-1] == 29
    gone = pipe.subscribe()
    gone.unsubscribe()
    assert gone.closed


def test_detect_size_maps_boxes_back_to_full_resolution():
    def big(i):
        return [(40 + 4 * i, 40, 120 + 4 * i, 120)]

    frames = _frames(4, big, size=(320, 240))
    full = list(Pipeline(frames, WhiteBoxDetector()).frames())
    small = list(Pipeline(frames, WhiteBoxDetector(), detect_size=60).frames())
    for a, b in zip(full, small, strict=True):
        assert len(a.detections) == len(b.detections) == 1
        assert np.abs(a.detections.xyxy - b.detections.xyxy).max() <= 4  # one working pixel
    with pytest.raises(ConfigError, match="detect-size"):
        Pipeline(frames, WhiteBoxDetector(), detect_size="tiny")


def test_analytics_step_objects_and_their_finish_events():
    class Counter:
        def __init__(self):
            self.n = 0

        def update(self, result):
            self.n += len(result.tracks)
            return []

        def finish(self, frame):
            return [Event("count", frame.index, frame.timestamp, -1, {"n": self.n})]

    rec = RecordingSink()
    step = Counter()
    Pipeline(_frames(3, _two_boxes), WhiteBoxDetector(), OrderTracker(), [step], [rec]).run()
    assert step.n == 6 and rec.end_events[0].kind == "count" and rec.end_events[0].data == {"n": 6}


def test_no_detector_gives_empty_detections():
    results = list(Pipeline(_frames(2), None).frames())
    assert [len(r.detections) for r in results] == [0, 0] and results[0].mask is None
