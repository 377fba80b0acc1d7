"""Tests of livetrack.draw: drawing functions and the annotator layers."""

from __future__ import annotations

import numpy as np
import pytest

from livetrack.draw import (
    CaptionAnnotator,
    DetectionAnnotator,
    LabelAnnotator,
    MaskAnnotator,
    TrackAnnotator,
    Trails,
    color_for,
    draw_tracks,
    render,
)
from livetrack.errors import ConfigError
from livetrack.types import Detections, Frame, FrameResult, Track, Tracks, TrackState


def _track(tid: int, state: TrackState, box) -> Track:
    return Track(tid, state, np.array(box, np.float32), np.zeros(2, np.float32), 0.9)


def test_draw_tracks_styles_and_trails():
    image = np.full((80, 120, 3), 40, np.uint8)
    before = image.copy()
    trails = Trails(length=30)
    for x in range(10, 50, 4):
        trails.update([_track(3, TrackState.TRACKING, [x, 40, x + 20, 60])])
    tracks = [_track(3, TrackState.TRACKING, [46, 40, 66, 60]),
              _track(4, TrackState.RECOVERY, [70, 5, 110, 35]),
              _track(5, TrackState.DELETED, [0, 0, 30, 30])]
    out = draw_tracks(image, tracks, trails, labels=False)
    assert np.array_equal(image, before) and out.shape == image.shape

    def is_colour(px, tid):
        return np.all(np.abs(px.astype(int) - color_for(tid)) <= 40, axis=-1)

    # solid box: the whole bottom edge between the corners; trail through past centres
    assert is_colour(out[60, 48:64], 3).all()
    assert is_colour(out[50, 22:28], 3).any()  # trail at y = 50 passes x = 20..56
    # dashed box: its bottom edge alternates colour and background
    edge = is_colour(out[35, 72:108], 4)
    assert 0.3 < edge.mean() < 0.8
    # deleted tracks are not drawn
    assert not is_colour(out[0:30, 0:30], 5).any()
    # gray input, labels on
    gray = draw_tracks(np.zeros((40, 40), np.uint8), [_track(1, TrackState.LOCKING, [5, 5, 30, 30])])
    assert gray.shape == (40, 40, 3) and gray.any()


def test_trails_forget_old_tracks():
    trails = Trails(length=3)
    trails.update([_track(1, TrackState.TRACKING, [0, 0, 2, 2])])
    for _ in range(3):
        trails.update([])
    assert 1 not in trails and len(trails) == 0
    with pytest.raises(ConfigError):
        Trails(0)



def test_draw_tracks_takes_columnar_tracks_too():
    rows = [_track(3, TrackState.TRACKING, [10, 10, 30, 30]),
            _track(4, TrackState.RECOVERY, [40, 10, 60, 30])]
    image = np.zeros((50, 80, 3), np.uint8)
    assert np.array_equal(draw_tracks(image, rows), draw_tracks(image, Tracks.from_tracks(rows)))


def test_annotator_layers_draw_what_the_result_holds():
    image = np.full((60, 80, 3), 30, np.uint8)
    mask = np.zeros((30, 40), np.uint8)  # half resolution
    mask[10:14, 2:6] = 255  # frame rows 20-27, columns 4-11
    tracks = Tracks.from_tracks([_track(2, TrackState.TRACKING, [40, 20, 70, 50])])
    dets = Detections(np.array([[5, 30, 25, 55]]), np.ones(1), np.array([1]))
    result = FrameResult(Frame(image, 0), dets, tracks, [], mask,
                         extras={"labels": {2: ("#2 real 0.90", (0, 255, 0))}})
    out = render(result, [MaskAnnotator(), DetectionAnnotator(colour=None, class_names=["a", "b"]),
                          TrackAnnotator(), LabelAnnotator(), CaptionAnnotator("cap")])
    assert np.array_equal(image, np.full((60, 80, 3), 30, np.uint8))  # input untouched
    assert out[24, 8, 2] > 100 and out[24, 8, 0] < 30  # mask scaled to the frame, tinted red
    assert np.all(out[55, 10] == color_for(1))  # detection box coloured by class
    assert np.all(out[50, 55] == (0, 255, 0))  # the label colour wins over the track's
    assert out[2, 2].sum() == 0  # caption band
    assert np.array_equal(render(result, []), image)
