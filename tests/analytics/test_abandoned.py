"""Tests of livetrack.analytics.abandoned against the street scenario's exact script."""

from __future__ import annotations

import numpy as np
import pytest

from livetrack.analytics.abandoned import AbandonedConfig, AbandonedObjects
from livetrack.errors import ConfigError
from livetrack.synth import SyntheticScene
from livetrack.track.assignment import iou_matrix


@pytest.fixture(scope="module")
def street_run():
    """The street scene through motion detection, tracking and the abandoned-object step."""
    import livetrack as lt

    class EndEvents:  # a sink that keeps the end-of-stream events
        def __init__(self):
            self.events = []

        def write(self, result):
            pass

        def write_events(self, events):
            self.events.extend(events)

        def close(self):
            pass

    scene = SyntheticScene(scenario="street", n_frames=500, seed=0)
    step = AbandonedObjects(AbandonedConfig(seconds=5.0))
    end = EndEvents()
    pipe = lt.Pipeline(scene.frames(), lt.MotionDetector(),
                       lt.MultiTracker.for_motion(frame_size=(320, 240)), [step], [end])
    results = list(pipe.frames())
    events = [e for r in results for e in r.events if e.kind in ("abandoned", "removed")]
    events += [e for e in end.events if e.kind in ("abandoned", "removed")]
    return scene, results, events


def test_the_bag_left_behind_is_abandoned_with_its_owner(street_run):
    scene, results, events = street_run
    (bag, owner, dropped), = scene.scenario.left_behind()
    (alarm,) = [e for e in events if e.kind == "abandoned" and e.phase == "start"]
    # raised after the bag has been static for the configured 5 s (125 frames) once the
    # short-term background has taken it: measured 192 frames after the drop
    assert dropped + 125 <= alarm.frame <= dropped + 260, alarm.frame
    truth = scene.render(alarm.frame)[1]
    bag_box = truth.boxes[truth.ids == bag]
    assert iou_matrix(np.float32([alarm.data["box"]]), bag_box)[0, 0] > 0.5
    # the owner is the track that followed the person who dropped it
    before = results[dropped - 5]
    person = scene.render(dropped - 5)[1]
    iou = iou_matrix(before.tracks.xyxy, person.boxes[person.ids == owner])[:, 0]
    assert alarm.data["owner"] == alarm.track_id == int(before.tracks.id[np.argmax(iou)])
    assert alarm.data["edge_ratio"] > 1.0


def test_the_parcel_taken_away_is_removed_and_the_waiter_raises_nothing(street_run):
    scene, _, events = street_run
    (parcel, gone), = scene.scenario.removed()
    starts = [e for e in events if e.phase == "start"]
    assert sorted(e.kind for e in starts) == ["abandoned", "removed"]  # not the waiter
    (removed,) = [e for e in starts if e.kind == "removed"]
    assert gone + 125 <= removed.frame <= gone + 260 and removed.data["owner"] == -1
    x1, y1, x2, y2 = removed.data["box"]
    still = scene.scenario.ground_path(parcel, 1)[0]  # the parcel's ground point
    assert x1 - 2 <= still[0] <= x2 + 2 and y1 - 2 <= still[1] <= y2 + 4


def test_every_alarm_ends_once(street_run):
    _, results, events = street_run
    starts = {e.data["alarm"] for e in events if e.phase == "start"}
    ends = [e for e in events if e.phase == "end"]
    assert sorted(e.data["alarm"] for e in ends) == sorted(starts)
    bag_alarm = next(e.data["alarm"] for e in events if e.kind == "abandoned")
    assert next(e for e in ends if e.data["alarm"] == bag_alarm).data["reason"] == "end_of_stream"
    assert results[-1].extras["abandoned"]  # the bag is still there in the last frame


@pytest.mark.parametrize("bad", [dict(seconds=0), dict(long_rate=0.1, short_rate=0.05),
                                 dict(width=8), dict(match_iou=0)])
def test_bad_parameters_are_one_line_errors(bad):
    with pytest.raises(ConfigError, match="abandoned objects: ") as info:
        AbandonedConfig(**bad)
    assert "\n" not in str(info.value)
