"""Tests of livetrack.track.config: MultiTrackerConfig validation and its use by MultiTracker."""

from __future__ import annotations

import dataclasses

import pytest

from livetrack.errors import ConfigError
from livetrack.track import MultiTracker, MultiTrackerConfig
from livetrack.track.config import COST_NAMES
from livetrack.track.multi import COSTS
from livetrack.track.registry import TRACKERS


def test_defaults_are_valid_frozen_and_documented():
    c = MultiTrackerConfig()
    with pytest.raises(dataclasses.FrozenInstanceError):
        c.max_misses = 3  # type: ignore[misc]
    params = {p.name: p for p in TRACKERS.describe("kalman")}
    assert list(params) == [f.name for f in dataclasses.fields(MultiTrackerConfig)]
    for f in dataclasses.fields(MultiTrackerConfig):
        assert params[f.name].default == getattr(c, f.name)
        assert params[f.name].doc, f"{f.name} is not documented in the MultiTrackerConfig docstring"
    assert params["max_cost"].annotation == "float | None"


def test_cost_names_match_the_default_gates():
    assert tuple(COSTS) == COST_NAMES


@pytest.mark.parametrize(
    "kwargs, message",
    [
        (dict(min_hits=0), "MultiTracker min_hits=0 must be an integer >= 1"),
        (dict(min_hits=3, lock_window=2), "MultiTracker lock_window=2 must be >= min_hits=3"),
        (dict(high_score=0.4), "needs score_threshold <= high_score <= new_track_score"),
        (dict(frame_size=(0, 10)), "MultiTracker frame_size=(0, 10) must be positive"),
        (dict(backend="cuda"), "MultiTracker backend='cuda' must be 'auto', 'numpy' or 'numba'"),
        (dict(backend="numba", cost="centre"), "backend='numba' supports size='wh'"),
        (dict(dt=0.0), "Kalman dt=0.0 must be a positive finite number"),
        (dict(measurement_noise=(0.1, -1.0)), "Kalman measurement_noise"),
    ],
)
def test_invalid_values_raise_at_construction_and_on_replace(kwargs, message):
    with pytest.raises(ConfigError, match=message.replace("(", r"\(").replace(")", r"\)")):
        MultiTrackerConfig(**kwargs)
    with pytest.raises(ConfigError):
        dataclasses.replace(MultiTrackerConfig(), **kwargs)


def test_none_defaults_stay_none_so_that_replace_can_change_what_they_follow():
    c = MultiTrackerConfig()
    assert c.lock_window is None and MultiTracker(c).lock_window == c.min_hits == 2
    wider = dataclasses.replace(c, min_hits=5)  # lock_window follows min_hits
    assert MultiTracker(wider).lock_window == 5
    assert MultiTracker(cost="iou", max_cost=None).max_cost == COSTS["iou"]


def test_frame_size_is_normalised():
    assert MultiTrackerConfig(frame_size=[640.0, 480]).frame_size == (640, 480)
    assert MultiTracker(frame_size=[640.0, 480]).frame_size == (640, 480)


def test_numba_supported():
    assert MultiTrackerConfig().numba_supported
    assert MultiTrackerConfig(cost="iou").numba_supported
    for kwargs in (dict(size="area_aspect"), dict(cost="mahalanobis"), dict(gating=0.99),
                   dict(cost="iou", recovery_buffer=0.1)):
        assert not MultiTrackerConfig(**kwargs).numba_supported


def test_tracker_from_config_with_keyword_overrides():
    c = MultiTrackerConfig(max_misses=3, frame_size=(640, 480))
    tr = MultiTracker(c, min_hits=4, backend="numpy")
    assert tr.config == dataclasses.replace(c, min_hits=4, backend="numpy")
    assert (tr.max_misses, tr.min_hits, tr.lock_window, tr.frame_size, tr.backend) == (
        3, 4, 4, (640, 480), "numpy"
    )
    assert MultiTracker(c).config is c
    assert MultiTracker().config == MultiTrackerConfig()
    assert MultiTracker.config_class is MultiTrackerConfig


def test_tracker_rejects_unknown_names_and_other_configs():
    with pytest.raises(ConfigError) as info:
        MultiTracker(max_miss=3)
    text = str(info.value)
    assert text.startswith("MultiTracker has no parameter max_miss; valid: motion_model, dt,")
    assert all(f.name in text for f in dataclasses.fields(MultiTrackerConfig))
    with pytest.raises(ConfigError, match="is not a MultiTrackerConfig"):
        MultiTracker({"max_misses": 3})


def test_presets_build_the_config_they_document():
    for name in TRACKERS.names():
        tracker = TRACKERS.build(name)
        described = {p.name: p.default for p in TRACKERS.describe(name)}
        for field, default in described.items():
            assert getattr(tracker.config, field) == default, (name, field)
    assert TRACKERS.build("kalman_ca").config.motion_model == "ca"
    assert TRACKERS.build("kalman_rw").config.motion_model == "rw_va"
    assert TRACKERS.build("sort", size="wh").config.size == "wh"  # a preset default is overridable
