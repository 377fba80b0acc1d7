"""Tests of livetrack.io.sinks: every pipeline output, written so partial results stay valid."""

from __future__ import annotations

import json
import os

import cv2
import numpy as np
import pytest

from livetrack.errors import OutputError
from livetrack.io.events import read_events
from livetrack.io.mot import read_mot_tracks
from livetrack.io.sinks import (
    AnnotatedVideoSink,
    BoxesCsvSink,
    EventLog,
    MaskFolderSink,
    MotTracksSink,
    Sink,
    VideoFile,
)
from livetrack.types import (
    TRACK_ENDED,
    TRACK_LOST,
    Detections,
    Event,
    Frame,
    FrameResult,
    Tracks,
    TrackState,
)

T, R, L = TrackState.TRACKING, TrackState.RECOVERY, TrackState.LOCKING


def _result(index=0, tracks=None, events=(), mask=None, size=(64, 48)) -> FrameResult:
    image = np.zeros((size[1], size[0], 3), np.uint8)
    return FrameResult(Frame(image, index, index / 10), Detections.empty(),
                       tracks if tracks is not None else Tracks.empty(), list(events), mask)


def _tracks(*rows) -> Tracks:
    """rows of (id, state, box)."""
    return Tracks(np.array([r[2] for r in rows], np.float32), id=[r[0] for r in rows],
                  state=Tracks.codes([r[1] for r in rows]), score=[0.5] * len(rows))


def _frames_in(path) -> int:
    cap = cv2.VideoCapture(str(path))
    n = 0
    while cap.read()[0]:
        n += 1
    return n


def test_every_sink_follows_the_protocol(tmp_path):
    for sink in (AnnotatedVideoSink(tmp_path / "a.mp4"), MotTracksSink(tmp_path / "t.txt"),
                 BoxesCsvSink(tmp_path / "b.csv"), MaskFolderSink(tmp_path / "m"),
                 EventLog(tmp_path / "e.jsonl")):
        assert isinstance(sink, Sink)
        sink.close()


def test_video_appears_only_when_closed(tmp_path):
    path = tmp_path / "out.mp4"
    with VideoFile(path, fps=10) as video:
        for i in range(5):
            video.write(np.full((48, 64, 3), i * 40, np.uint8))
        assert not path.exists()  # still being written under a temporary name
    assert path.exists() and video.frames == 5 and _frames_in(path) == 5
    assert not [p for p in os.listdir(tmp_path) if "partial" in p]


def test_video_closed_on_error_stays_valid(tmp_path):
    path = tmp_path / "out.avi"
    with pytest.raises(RuntimeError), VideoFile(path) as video:
        video.write(np.zeros((32, 32), np.uint8))  # gray is converted
        video.write(np.zeros((32, 32, 3), np.uint8))
        raise RuntimeError("stream dropped")
    assert cv2.VideoCapture(str(path)).read()[0]


def test_no_frames_no_file_and_tiny_frames_are_one_error(tmp_path):
    VideoFile(tmp_path / "x.mp4").close()
    assert not (tmp_path / "x.mp4").exists()
    video = VideoFile(tmp_path / "tiny.mp4")
    try:
        video.write(np.zeros((1, 1, 3), np.uint8))
        video.close()
    except OutputError as exc:
        assert "tiny.mp4" in str(exc) and "\n" not in str(exc)
    assert not [p for p in os.listdir(tmp_path) if "partial" in p]


def test_annotated_video_draws_the_layers(tmp_path):
    sink = AnnotatedVideoSink(tmp_path / "a.avi", fps=10, caption="test")
    tracks = _tracks((3, T, [10, 10, 40, 40]))
    for i in range(4):
        sink.write(_result(i, tracks))
    image = sink.render(_result(4, tracks))
    sink.close()
    assert _frames_in(tmp_path / "a.avi") == 4
    assert image[40, 20:30].any() and image[5, 5].any()  # box edge and caption band


def test_mot_tracks_sink_writes_reported_states_1_based(tmp_path):
    sink = MotTracksSink(tmp_path / "tracks.txt")
    sink.write(_result(0, _tracks((1, T, [0, 0, 10, 10]), (2, L, [5, 5, 9, 9]))))
    sink.write(_result(1, _tracks((1, R, [1, 0, 11, 10]))))
    assert (tmp_path / "tracks.txt").read_text().splitlines()[0].startswith("1,1,0.000,0.000,10.000")
    sink.close()
    boxes = read_mot_tracks(tmp_path / "tracks.txt")
    assert sorted(boxes) == [1, 2] and boxes[1].ids.tolist() == [1] and sink.rows == 2


def test_boxes_csv_one_row_per_frame(tmp_path):
    sink = BoxesCsvSink(tmp_path / "boxes.csv")
    sink.write(_result(0))
    sink.write(_result(1, _tracks((1, T, [10, 20, 40, 60]))))
    sink.write(_result(2, _tracks((1, R, [12, 20, 42, 60]))))
    sink.close()
    lines = (tmp_path / "boxes.csv").read_text().splitlines()
    assert lines == ["frame,x,y,w,h,score,ok,state",
                     "1,0.00,0.00,0.00,0.00,0.0000,0,locking",
                     "2,10.00,20.00,30.00,40.00,0.5000,1,tracking",
                     "3,12.00,20.00,30.00,40.00,0.5000,0,recovery"]
    assert (sink.rows, sink.ok_rows) == (3, 1)


def test_masks_written_numbered_at_frame_size(tmp_path):
    sink = MaskFolderSink(tmp_path / "masks")
    p = sink.write_mask(np.full((8, 8), 255, np.uint8), 0)
    assert p.name == "000001.png"
    assert cv2.imread(str(p), cv2.IMREAD_GRAYSCALE).min() == 255
    small = np.zeros((12, 16), np.uint8)
    small[:6, :8] = 255  # working resolution a quarter of the frame
    sink.write(_result(4, mask=small))
    full = cv2.imread(str(tmp_path / "masks" / "000005.png"), cv2.IMREAD_GRAYSCALE)
    assert full.shape == (48, 64) and full[:24, :32].min() == 255 and full[24:, 32:].max() == 0
    sink.write(_result(5))  # no mask: nothing written
    assert sink.frames == 2


def test_event_log_round_trip_and_flush_per_frame(tmp_path):
    path = tmp_path / "sub" / "events.jsonl"
    log = EventLog(path)
    box = np.array([1.5, 2, 3, 4], np.float32)
    log.write(_result(7, events=[Event(TRACK_LOST, 7, 0.28, 3,
                                       {"box": box, "n": np.int64(2), "bad": float("nan")})]))
    # flushed: readable before close
    record = json.loads(path.read_text().splitlines()[0])
    assert record == {"kind": TRACK_LOST, "phase": "update", "camera": "", "frame": 7,
                      "timestamp": 0.28, "track_id": 3,
                      "data": {"box": [1.5, 2.0, 3.0, 4.0], "n": 2, "bad": None}}
    log.write_events([Event(TRACK_ENDED, 9, 0.36, 3)])
    log.close()
    log.close()
    events = read_events(path)
    assert [e.kind for e in events] == [TRACK_LOST, TRACK_ENDED] and log.counts[TRACK_ENDED] == 1
    with pytest.raises(OutputError, match="closed"):
        log.log([])


def test_event_log_unwritable_folder(tmp_path):
    blocker = tmp_path / "file"
    blocker.write_text("x")
    with pytest.raises(OutputError, match="file"):
        EventLog(blocker / "events.jsonl")
