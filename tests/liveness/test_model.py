import json
from pathlib import Path

import numpy as np
import pytest

from livetrack.errors import ModelError
from livetrack.liveness import model as model_module
from livetrack.liveness.model import LivenessClassifier, load_model


class MeanBrightness(LivenessClassifier):
    """A toy classifier for the format tests: P(real) = mean brightness / 255."""

    kind = "toy"

    def __init__(self, scale: float = 1.0, meta=None):
        super().__init__(meta)
        self.scale = scale

    def predict_real(self, crops):
        return np.array([np.clip(c.mean() / 255 * self.scale, 0, 1) for c in crops])

    def preprocessing(self):
        return {"scale": self.scale}

    def _save_payload(self, folder: Path) -> None:
        (folder / "toy.txt").write_text(str(self.scale))

    @classmethod
    def _load_payload(cls, folder: Path, manifest):
        return cls(float((folder / "toy.txt").read_text()), manifest["meta"])


@pytest.fixture
def toy_kind(monkeypatch):
    monkeypatch.setitem(model_module.KINDS, "toy", f"{__name__}:MeanBrightness")
    import sys

    sys.modules.setdefault(__name__, sys.modules[MeanBrightness.__module__])


def test_save_load_round_trip_and_replace(tmp_path, toy_kind):
    crops = [np.full((8, 8, 3), v, np.uint8) for v in (10, 200)]
    m = MeanBrightness(0.8, {"note": np.float32(1.5)})
    folder = m.save(tmp_path / "m")
    manifest = json.loads((folder / "model.json").read_text())
    assert manifest["kind"] == "toy" and manifest["labels"] == ["fake", "real"]
    assert manifest["meta"]["note"] == 1.5
    back = load_model(folder)
    np.testing.assert_allclose(back.predict_real(crops), m.predict_real(crops))
    MeanBrightness(0.5).save(folder)  # replacing a model folder is allowed
    assert load_model(folder).scale == 0.5
    assert [p.name for p in tmp_path.iterdir()] == ["m"]  # no temporary folder left


def test_save_refuses_to_replace_a_foreign_folder(tmp_path, toy_kind):
    (tmp_path / "data").mkdir()
    (tmp_path / "data" / "keep.txt").write_text("precious")
    with pytest.raises(ModelError, match="not a livetrack model folder"):
        MeanBrightness().save(tmp_path / "data")
    assert (tmp_path / "data" / "keep.txt").read_text() == "precious"


def test_missing_and_broken_models_are_one_line_errors(tmp_path, toy_kind):
    with pytest.raises(ModelError, match=r"no such liveness model.*liveness train"):
        load_model(tmp_path / "absent")
    (tmp_path / "empty").mkdir()
    with pytest.raises(ModelError, match="no model.json"):
        load_model(tmp_path / "empty")
    bad = tmp_path / "bad"
    bad.mkdir()
    (bad / "model.json").write_text("{nope")
    with pytest.raises(ModelError, match="unreadable"):
        load_model(bad)
    (bad / "model.json").write_text(json.dumps({"kind": "svm9000", "labels": ["fake", "real"]}))
    with pytest.raises(ModelError, match="unknown model kind"):
        load_model(bad)
    folder = MeanBrightness().save(tmp_path / "m")
    (folder / "toy.txt").write_text("garbage")
    with pytest.raises(ModelError, match="cannot load the toy model"):
        load_model(folder)
