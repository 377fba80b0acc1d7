"""Tests of livetrack.analytics.snapshots: the best view of a track goes with its events."""

from __future__ import annotations

import cv2
import numpy as np

from livetrack.analytics.snapshots import Snapshots
from livetrack.types import Detections, Event, Frame, FrameResult, Tracks, TrackState


def _result(index, box, state=TrackState.TRACKING, events=(), score=0.9):
    image = np.zeros((100, 160, 3), np.uint8)
    x1, y1, x2, y2 = (int(v) for v in box)
    image[y1:y2, x1:x2] = (0, 0, 50 + 40 * index)  # brighter red each frame
    tracks = Tracks(np.float32([box]), id=[7], state=Tracks.codes([state]), score=[score])
    return FrameResult(Frame(image, index, index / 25), Detections.empty(), tracks, list(events))


def test_events_get_the_best_crop_written_atomically(tmp_path):
    step = Snapshots(tmp_path, margin=0.0)
    step.update(_result(0, [10, 10, 30, 30]))
    step.update(_result(1, [10, 10, 50, 50]))  # bigger: the new best
    step.update(_result(2, [10, 10, 20, 20]))  # smaller: not kept
    step.update(_result(3, [10, 10, 60, 60], state=TrackState.RECOVERY))  # coasting: not kept
    cross = Event("line_cross", 4, 0.16, 7, {"line": "gate"}, camera="cam1")
    started = Event("track_started", 4, 0.16, 7)
    step.update(_result(4, [10, 10, 20, 20], events=[cross, started]))
    path = tmp_path / cross.data["snapshot"]
    assert cross.data["snapshot"] == "snapshots/cam1/line_cross_instant_000005_t7.jpg"
    crop = cv2.imread(str(path))
    assert crop.shape[:2] == (40, 40) and abs(int(crop[20, 20, 2]) - 90) <= 3  # frame 1's view
    assert "snapshot" not in started.data and step.written == 1
    assert not [p for p in path.parent.iterdir() if "partial" in p.name]


def test_region_events_get_a_crop_of_the_region_and_ended_tracks_are_forgotten(tmp_path):
    step = Snapshots(tmp_path)
    step.update(_result(0, [10, 10, 30, 30]))
    alarm = Event("abandoned", 1, 0.04, -1, {"box": [40.0, 40.0, 60.0, 70.0]}, phase="start")
    ended = Event("track_ended", 1, 0.04, 7)
    step.update(_result(1, [10, 10, 30, 30], events=[alarm, ended]))
    # the 20 x 30 region with 15 % margin on each side, floor / ceil to whole pixels
    assert cv2.imread(str(tmp_path / alarm.data["snapshot"])).shape[:2] == (40, 26)
    assert 7 not in step._best
