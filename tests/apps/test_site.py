"""Tests of livetrack.apps.site and ``livetrack run --config``: a deployment file's camera."""

from __future__ import annotations

import json

import pytest

from livetrack.apps.run import run_track
from livetrack.apps.site import build_stages
from livetrack.config import example_config_path, load_config, parse_config
from livetrack.errors import ConfigError
from livetrack.store import open_store


def test_the_example_builds_every_step_in_order():
    cam = load_config(example_config_path()).cameras[0]
    names = [type(s).__name__ for s in build_stages(cam, None).analytics]
    assert names == ["ZoneAnalytics", "LineAnalytics", "StationaryAnalytics", "SpeedAnalytics",
                     "SpeedOnEvents", "AbandonedObjects", "HeatmapAnalytics"]


def _camera(extra: str):
    text = f'[[camera]]\nid = "c"\nsource = "synth"\n{extra}'
    import tomllib

    return parse_config(tomllib.loads(text), "site.toml").cameras[0]


@pytest.mark.parametrize(("extra", "match"), [
    ('[[camera.zone]]\nname = "z"\npolygon = [[0, 0], [10, 10], [10, 0], [0, 10]]\n',
     r"site.toml: camera\[0\]\.zone\[0\]: .*intersect"),
    ('[[camera.zone]]\nname = "z"\npolygon = [[0, 0], [10, 0], [20, 0]]\n',
     r"camera\[0\]\.zone\[0\]: "),
    ('[[camera.zone]]\nname = "z"\npolygn = [[0, 0], [10, 0], [0, 10]]\n',
     r"camera\[0\]\.zone\[0\]\.polygn is not a known key; did you mean 'polygon'"),
    ('[[camera.line]]\nname = "l"\na = [5, 5]\nb = [5, 5]\n', r"camera\[0\]\.line\[0\]: "),
    ('[camera.calibration]\nimage_points = [[0, 0], [1, 1], [2, 2], [0, 5]]\n'
     'world_points = [[0, 0], [1, 0], [1, 1], [0, 1]]\n', r"camera\[0\]\.calibration: .*collinear"),
    ('[camera.calibration]\nimage_points = [[0, 0], [100, 0], [100, 50], [0, 50]]\n'
     'world_points = [[0, 0], [20, 0], [20, 10], [0, 10]]\n'
     '[camera.calibration.speed]\nlimits = [{ zone = "nowhere", limit_kmh = 30 }]\n',
     r"zone 'nowhere' is not a zone of this camera"),
    ('[camera.abandoned]\nseconds = -1\n', r"camera\[0\]\.abandoned: abandoned objects: seconds"),
    ('[camera.snapshots]\nsize = 3\n', r"snapshots\.size is not a known key"),
    ('[[camera.zone]]\nname = "z"\npolygon = [[0, 0], [10, 0], [0, 10]]\n'
     '[[camera.zone]]\nname = "z"\npolygon = [[0, 0], [20, 0], [0, 20]]\n',
     r"site.toml: camera\[0\]: .*'z' is used twice"),
])
def test_bad_analytics_tables_are_one_line_naming_file_and_key(extra, match):
    with pytest.raises(ConfigError, match=match) as info:
        build_stages(_camera(extra), None)
    assert "\n" not in str(info.value)


def test_run_with_the_example_into_postgresql(tmp_path, postgres_url):
    s = run_track(None, config=example_config_path(), out_dir=tmp_path / "street",
                  db=postgres_url, progress=False, video=False, max_frames=160)
    assert s.camera == "street" and s.db.startswith("postgresql://") and "@" in s.db
    with open_store(postgres_url, create=False) as store:
        gate = store.events(kind="line_cross", line="gate")
    # car_b westbound (script frame 54) and car_a eastbound (81) within the first 160 frames
    assert sorted((e.direction, e.camera) for e in gate) == [("eastbound", "street"),
                                                              ("westbound", "street")]
    summary = json.loads((tmp_path / "street" / "summary.json").read_text())
    assert summary["db"] == s.db and summary["frames"] == 160


def test_run_repeated_on_the_same_database_adds_nothing(tmp_path):
    db = str(tmp_path / "events.sqlite")
    for _ in range(2):
        run_track("synth:scenario=street,n_frames=120", config=example_config_path(),
                  out_dir=tmp_path / "o", db=db, progress=False, video=False)
    with open_store(db, create=False) as store:
        stored = store.events()
    logged = (tmp_path / "o" / "events.jsonl").read_text().splitlines()
    assert len(stored) == len(logged) > 0  # the second run's events were all already stored


def test_run_without_config_still_fills_a_store(tmp_path):
    s = run_track("synth:n_frames=40,n_objects=2,seed=1", out_dir=tmp_path, progress=False,
                  video=False)
    assert s.db and (tmp_path / "events.sqlite").is_file()
    with open_store(tmp_path / "events.sqlite", create=False) as store:
        assert {e.kind for e in store.events()} >= {"track_started"}
    with pytest.raises(ConfigError, match="--camera needs --config"):
        run_track(out_dir=tmp_path, camera="x", progress=False)
    with pytest.raises(ConfigError, match="no camera 'nope'"):
        run_track(out_dir=tmp_path, config=example_config_path(), camera="nope", progress=False)
