"""Tests of livetrack.liveness.registry: the classifier kinds ``livetrack methods`` documents."""

from livetrack.liveness.model import KINDS
from livetrack.liveness.registry import LIVENESS_MODELS
from livetrack.liveness.texture import train_texture


def test_one_entry_per_loadable_kind_pointing_at_its_trainer():
    assert LIVENESS_MODELS.names() == list(KINDS) == ["texture", "cnn"]
    assert LIVENESS_MODELS.factory("texture") is train_texture
    for name in LIVENESS_MODELS.names():
        assert LIVENESS_MODELS.summary(name)
        trainer = LIVENESS_MODELS.factory(name)
        assert trainer.__module__ == KINDS[name].partition(":")[0]  # beside the class that loads it
    params = {p.name: p for p in LIVENESS_MODELS.describe("cnn")}
    assert params["epochs"].default == 40 and params["epochs"].doc
