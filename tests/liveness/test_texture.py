"""Tests of livetrack.liveness.texture: colour-LBP + SVM liveness classifier."""

from __future__ import annotations

import cv2
import numpy as np
import pytest

from livetrack.errors import DatasetError, ModelError
from livetrack.liveness.dataset import stratified_split
from livetrack.liveness.model import FAKE, REAL, load_model
from livetrack.liveness.texture import PAYLOAD_FILE, TextureClassifier, train_texture


def synthetic_crops(n: int, seed: int) -> tuple[list[np.ndarray], np.ndarray]:
    """'Real' = sharp noise texture, 'fake' = the same kind of texture blurred (a recapture)."""
    rng = np.random.default_rng(seed)
    images, labels = [], []
    for i in range(n):
        crop = rng.integers(40, 216, (72, 60, 3)).astype(np.uint8)
        if i % 2:
            crop = cv2.GaussianBlur(crop, (0, 0), 1.5)
        images.append(crop)
        labels.append(FAKE if i % 2 else REAL)
    return images, np.asarray(labels)


@pytest.fixture(scope="module")
def trained(crops_a):
    train, val = stratified_split(crops_a.labels, 0.25, seed=0)
    model = train_texture([crops_a.images[i] for i in train], crops_a.labels[train], seed=0)
    return model, [crops_a.images[i] for i in val], crops_a.labels[val]


def test_crops_a_held_out_accuracy(trained):
    # Measured: 1.000 (49/49) on the seed-0 split; seeds 0..4 all 1.000.
    model, images, labels = trained
    proba = model.predict_real(images)
    accuracy = float(np.mean((proba >= 0.5).astype(np.int64) == labels))
    assert accuracy >= 0.99, f"held-out accuracy {accuracy:.3f} < 0.99"
    assert model.meta["cv_accuracy"] is not None and model.meta["cv_accuracy"] >= 0.95


def test_crops_a_probabilities(trained):
    model, images, labels = trained
    proba = model.predict_real(images)
    assert proba.shape == (len(images),) and proba.dtype == np.float64
    assert np.all((proba >= 0.0) & (proba <= 1.0))
    assert proba[labels == REAL].mean() > proba[labels == FAKE].mean() + 0.5
    np.testing.assert_array_equal(model.predict(images), (proba >= 0.5).astype(np.int64))


def test_save_load_round_trip_is_identical(trained, tmp_path):
    model, images, _ = trained
    folder = model.save(tmp_path / "texture")
    assert (folder / PAYLOAD_FILE).is_file()
    loaded = load_model(folder)
    assert isinstance(loaded, TextureClassifier)
    assert loaded.preprocessing() == model.preprocessing()
    assert loaded.meta["C"] == model.meta["C"]
    np.testing.assert_array_equal(loaded.predict_real(images), model.predict_real(images))


def test_synthetic_texture_is_learned_with_fixed_params():
    images, labels = synthetic_crops(24, seed=0)
    model = train_texture(images, labels, C=10.0, gamma="scale", seed=0,
                          color_spaces=("gray",), radii=(1, 2))
    assert model.meta["cv_accuracy"] is None and model.meta["C"] == 10.0
    assert model.n_features == 2 * 59
    test_images, test_labels = synthetic_crops(12, seed=1)
    proba = model.predict_real(test_images)
    assert np.all((proba >= 0.5) == (test_labels == REAL))
    assert model.predict_real([]).shape == (0,)


def test_grid_search_picks_from_the_grid_with_few_crops():
    images, labels = synthetic_crops(6, seed=2)  # 3 per class -> 3 folds
    model = train_texture(images, labels, seed=0, color_spaces=("gray",), radii=(1,))
    assert model.meta["cv_folds"] == 3
    assert model.meta["C"] in (1.0, 10.0, 100.0)
    assert 0.0 <= model.meta["cv_accuracy"] <= 1.0


def test_one_class_or_too_few_crops_raise():
    images, labels = synthetic_crops(6, seed=3)
    real_only = [im for im, y in zip(images, labels, strict=True) if y == REAL]
    with pytest.raises(DatasetError, match="3 real and 0 fake"):
        train_texture(real_only, np.full(len(real_only), REAL))
    keep = [0, 1, 2, 4]  # three real, one fake
    with pytest.raises(DatasetError, match="at least 2 of each"):
        train_texture([images[i] for i in keep], labels[keep])
    with pytest.raises(DatasetError, match="labels"):
        train_texture(images, labels[:-1])


def test_corrupt_or_tampered_payload_is_a_model_error(tmp_path):
    images, labels = synthetic_crops(8, seed=4)
    model = train_texture(images, labels, C=1.0, gamma="scale", color_spaces=("gray",),
                          radii=(1,))
    folder = model.save(tmp_path / "m")
    (folder / PAYLOAD_FILE).write_bytes(b"not a joblib file")
    with pytest.raises(ModelError, match="cannot load the texture model"):
        load_model(folder)
    (folder / PAYLOAD_FILE).unlink()
    with pytest.raises(ModelError, match="missing SVM payload"):
        load_model(folder)
