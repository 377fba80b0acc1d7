"""Line counts on a real video against a count made by looking (docs/examples/road.toml)."""

from __future__ import annotations

from pathlib import Path

from livetrack.apps.run import run_track
from livetrack.store import open_store

ROAD = Path(__file__).resolve().parents[2] / "docs" / "examples" / "road.toml"
#: frames at which a car's bottom edge passes x = 420, read off every 8th frame by eye
LOOKED = [82, 129, 142, 216, 316]


def test_cars_crossing_the_line_on_the_road_clip(shared_data, tmp_path):
    video = shared_data / "videos" / "bgslibrary_video.avi"
    s = run_track(str(video), config=ROAD, out_dir=tmp_path / "road",
                  db=str(tmp_path / "events.sqlite"), progress=False, video=False)
    assert s.frames == 374
    with open_store(tmp_path / "events.sqlite", create=False) as store:
        crossings = store.events(kind="line_cross")
    assert [e.direction for e in crossings] == ["left_to_right"] * 5
    # measured 84, 130, 143, 218, 314: each within 3 frames of the looked-at crossing; the
    # look was every 8th frame, so 6 frames of slack
    assert all(abs(e.frame - f) <= 6 for e, f in zip(crossings, LOOKED, strict=True))
    assert len({e.track_id for e in crossings}) == 5  # five different cars
