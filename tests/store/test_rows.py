"""Tests of livetrack.store.rows: an event's columns, its data as JSON, and rows read back."""

from __future__ import annotations

import json
from enum import Enum
from pathlib import Path

import numpy as np
import pytest

from livetrack.io.events import event_to_dict
from livetrack.store.rows import ROW_COLUMNS, event_row
from livetrack.types import Event


class Colour(Enum):
    RED = "red"


def test_analytics_keys_become_columns_and_absent_ones_normalise():
    e = Event("line_cross", 7, 0.28, 4, {
        "line": "gate", "direction": "in", "class_id": np.int32(2), "score": np.float32(0.5),
        "box": np.array([1.5, 2, 3, 4], np.float32), "snapshot": Path("snaps/4.jpg"),
        "speed_kmh": 31.0}, camera="")
    row = event_row(e, 1234.5, camera="north")
    assert tuple(row) == ROW_COLUMNS
    assert (row["camera"], row["kind"], row["phase"], row["track_id"], row["frame"]) == (
        "north", "line_cross", "instant", 4, 7)
    assert (row["zone"], row["line"], row["direction"], row["class_id"]) == ("", "gate", "in", 2)
    assert (row["x1"], row["y1"], row["x2"], row["y2"], row["score"]) == (1.5, 2.0, 3.0, 4.0, 0.5)
    assert (row["snapshot"], row["time"], row["video_ts"]) == ("snaps/4.jpg", 1234.5, 0.28)
    plain = event_row(Event("busy", 3), 0.0)
    assert (plain["zone"], plain["line"], plain["direction"], plain["track_id"]) == ("", "", "", -1)
    assert plain["class_id"] is None and plain["x1"] is None and plain["data"] == "{}"


@pytest.mark.parametrize("data", [
    {"box": np.array([1, 2, 3, 4]), "v": np.float64(2.5), "n": np.int64(3), "ok": np.bool_(True)},
    {"nan": float("nan"), "nested": {"inf": [float("inf"), 1.0]}, "s": (1, 2)},
    {"colour": Colour.RED, "path": Path("a/b.jpg"), 3: "int key", "tags": {"x"}},
    {"before": {"moving": True}, "after": {"moving": False, "arr": np.zeros(2, np.float32)}},
])
def test_data_json_is_what_the_json_lines_format_writes(data):
    e = Event("stationary", 1, 0.0, 1, data)
    assert json.loads(event_row(e, 0.0)["data"]) == event_to_dict(e)["data"]


@pytest.mark.parametrize("box", [[1, 2, 3], "1,2,3,4", [1, 2, "x", 4], [1, 2, float("nan"), 4], 5])
def test_a_malformed_box_leaves_the_corners_empty_but_keeps_the_data(box):
    row = event_row(Event("x", 1, 0.0, 1, {"box": box}), 0.0)
    assert (row["x1"], row["y1"], row["x2"], row["y2"]) == (None,) * 4
    assert "box" in json.loads(row["data"])


def test_unserialisable_data_is_a_type_error():
    with pytest.raises(TypeError, match="object is not JSON serialisable"):
        event_row(Event("x", 1, 0.0, 1, {"thing": object()}), 0.0)


def test_nan_timestamp_is_a_null_video_ts():
    assert event_row(Event("x", 1, float("nan")), 0.0)["video_ts"] is None
