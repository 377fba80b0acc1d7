"""Tests of livetrack.track.single.registry: the entries and build_single_tracker."""

from __future__ import annotations

import pytest

from livetrack.errors import ConfigError, ModelError
from livetrack.registry import Entry
from livetrack.track.single.base import SingleTracker, TrackResult
from livetrack.track.single.registry import (
    DEFAULT_SINGLE_TRACKER,
    SINGLE_TRACKERS,
    build_single_tracker,
)


class Still(SingleTracker):
    """A tracker that reports its initial box."""

    name = "still"

    def _init(self, image, box):
        self.box = box

    def _update(self, image):
        return TrackResult(self.box, 1.0, True)


class Buggy(SingleTracker):
    """A tracker whose constructor has a bug."""

    def __init__(self, size: int = 3) -> None:
        super().__init__()
        self.missing_attribute  # noqa: B018 - the bug: AttributeError

    def _init(self, image, box):
        pass

    def _update(self, image):
        pass


def test_every_entry_is_documented_and_the_default_is_registered():
    assert DEFAULT_SINGLE_TRACKER in SINGLE_TRACKERS
    for name in SINGLE_TRACKERS.names():
        assert SINGLE_TRACKERS.summary(name)
        for p in SINGLE_TRACKERS.describe(name):
            assert p.doc, f"{name}.{p.name} has no docstring entry"


def test_build_single_tracker_from_an_instance_or_a_name():
    still = Still()
    assert build_single_tracker(still, None, "t") is still
    assert build_single_tracker("ncc", {"search_factor": 3.0}, "t").search_factor == 3.0
    with pytest.raises(ConfigError, match="tracker_params apply only"):
        build_single_tracker(still, {"x": 1}, "t")
    with pytest.raises(ConfigError, match="t: tracker must be a SingleTracker or a registry name"):
        build_single_tracker(3, None, "t")
    with pytest.raises(ConfigError, match="unknown single-object tracker 'nope'"):
        build_single_tracker("nope", None, "t")
    with pytest.raises(ConfigError, match="tracker_params=3 must be a dict"):
        build_single_tracker("ncc", 3, "t")
    with pytest.raises(ConfigError, match="no parameter bogus"):
        build_single_tracker("ncc", {"bogus": 1}, "t")


def test_a_missing_module_is_a_model_error_but_a_constructor_bug_propagates(monkeypatch):
    entries = SINGLE_TRACKERS._entries
    monkeypatch.setitem(entries, "absent", Entry("absent", "livetrack.no_such_module:Tracker"))
    monkeypatch.setitem(entries, "buggy", Entry("buggy", f"{__name__}:Buggy"))
    with pytest.raises(ModelError, match="'absent' .* is not available"):
        build_single_tracker("absent", None, "t")
    with pytest.raises(AttributeError, match="missing_attribute"):
        build_single_tracker("buggy", None, "t")
