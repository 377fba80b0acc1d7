"""Tests of livetrack.scenarios: the exact truth of the scripted street scene."""

from __future__ import annotations

import numpy as np
import pytest

from livetrack.errors import ConfigError
from livetrack.scenarios import Crossing, Visit, get_scenario, line_crossings, zone_visits
from livetrack.synth import SceneConfig, SyntheticScene

STREET = get_scenario("street")
NAMES = {a.name: i for i, a in enumerate(STREET.actors)}


def test_homography_maps_the_calibration_points():
    img = STREET.to_image(np.array(STREET.world_points))
    assert np.allclose(img, STREET.image_points, atol=1e-6)


def test_speeds_are_the_scripted_ones():
    assert STREET.speed_kmh(NAMES["car_a"], 50) == pytest.approx(36.0)
    assert STREET.speed_kmh(NAMES["car_b"], 50) == pytest.approx(54.0)
    assert STREET.speed_kmh(NAMES["waiter"], 250) == 0.0  # standing in the zone
    assert STREET.speed_kmh(NAMES["car_a"], 10) is None  # not there yet


def test_crossings_zones_stops_drops():
    gate = line_crossings(STREET, *STREET.lines["gate"])
    assert [(c.actor, c.frame, c.direction) for c in gate] == [
        (NAMES["car_b"], 54, "b_to_a"), (NAMES["car_a"], 81, "a_to_b"),
        (NAMES["dropper"], 286, "b_to_a")]
    assert line_crossings(STREET, *STREET.lines["crossing"]) == [
        Crossing(NAMES["walker"], 145, "a_to_b")]
    waits = [v for v in zone_visits(STREET, STREET.zones["wait"]) if v.actor == NAMES["waiter"]]
    assert waits == [Visit(NAMES["waiter"], 178, 350)]
    assert STREET.still(NAMES["waiter"]) == [(200, 325)]
    assert STREET.left_behind() == [(NAMES["bag"], NAMES["dropper"], 260)]
    assert STREET.removed() == [(NAMES["parcel"], 201)]


def test_a_crossing_beyond_the_segment_end_does_not_count():
    a, b = STREET.lines["crossing"]
    short = ((a[0], a[1]), (a[0] + 10.0, b[1]))  # ends before the walker's path
    assert line_crossings(STREET, *short) == []


def test_the_scene_renders_the_actors_where_the_script_puts_them():
    scene = SyntheticScene(scenario="street", n_frames=500, seed=0)
    _, truth = scene.render(250)
    k = NAMES["waiter"]
    ground = STREET.ground_path(k, 251)[250]
    box = truth.boxes[truth.ids == k][0]
    assert abs(0.5 * (box[0] + box[2]) - ground[0]) <= 1 and abs(box[3] - ground[1]) <= 1.5
    scaled = SyntheticScene(scenario="street", n_frames=300, width=640, height=480)
    _, big = scaled.render(250)
    assert np.allclose(big.boxes[big.ids == k][0], 2 * box, atol=3)


def test_unknown_scenario_is_one_line():
    with pytest.raises(ConfigError, match="unknown scenario 'nope'; choose one of: street"):
        SceneConfig(scenario="nope")
