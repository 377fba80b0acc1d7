"""Tests of livetrack.catalog: every registry by kind."""

from livetrack.catalog import FAMILIES, KINDS, find
from livetrack.detect.registry import FACE_DETECTORS
from livetrack.liveness.registry import LIVENESS_MODELS
from livetrack.motion.registry import DEFAULT_MODEL, MODELS
from livetrack.track.registry import DEFAULT_TRACKER, TRACKERS
from livetrack.track.single.registry import DEFAULT_SINGLE_TRACKER, SINGLE_TRACKERS


def test_every_registry_once_with_its_default():
    assert KINDS == ("models", "trackers", "single", "faces", "liveness")
    assert [f.registry for f in FAMILIES.values()] == [
        MODELS, TRACKERS, SINGLE_TRACKERS, FACE_DETECTORS, LIVENESS_MODELS]
    assert [f.default for f in FAMILIES.values()] == [
        DEFAULT_MODEL, DEFAULT_TRACKER, DEFAULT_SINGLE_TRACKER, None, None]
    for kind, f in FAMILIES.items():
        assert f.kind == kind and f.title and f.singular and f.options
        assert f.default is None or f.default in f.registry


def test_find_searches_every_family_or_the_given_ones():
    assert [f.kind for f in find("kalman")] == ["trackers"]
    assert [f.kind for f in find("dcf")] == ["single"]
    assert [f.kind for f in find("kestrel")] == ["models"]
    assert find("kestrel", ("single",)) == [] and find("nope") == []
