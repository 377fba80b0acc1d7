"""Tests of livetrack.liveness.net: LivenessNet in torch, its ONNX export run by cv2.dnn."""

from __future__ import annotations

import subprocess
import sys

import cv2
import numpy as np
import pytest

from livetrack.errors import ConfigError, DatasetError, ModelError
from livetrack.liveness.dataset import stratified_split
from livetrack.liveness.model import FAKE, REAL, load_model
from livetrack.liveness.net import (
    MEAN,
    ONNX_FILE,
    STD,
    CnnClassifier,
    TrainHistory,
    build_livenessnet,
    export_onnx,
    plot_history,
    preprocess,
    train_cnn,
)


def _synthetic_crops(n_per_class: int, seed: int = 0) -> tuple[list[np.ndarray], np.ndarray]:
    """Real = smooth shaded blobs; fake = the same with a fine stripe pattern (a screen's moire)."""
    rng = np.random.default_rng(seed)
    yy, xx = np.mgrid[0:60, 0:48].astype(np.float32)
    crops, labels = [], []
    for label in (REAL, FAKE):
        for _ in range(n_per_class):
            base = 90 + 60 * np.exp(-((xx - 24) ** 2 + (yy - 30) ** 2) / rng.uniform(150, 300))
            img = np.repeat(base[..., None], 3, axis=2) + rng.normal(0, 4, (60, 48, 3))
            if label == FAKE:
                img += 40 * np.sin(xx * rng.uniform(2.0, 2.6))[..., None]
            crops.append(np.clip(img, 0, 255).astype(np.uint8))
            labels.append(label)
    return crops, np.asarray(labels)


@pytest.fixture(scope="module")
def tiny_model():
    """A LivenessNet trained for 2 epochs on synthetic crops (seconds), and its crops."""
    torch = pytest.importorskip("torch")
    crops, labels = _synthetic_crops(12)
    clf, history = train_cnn(crops, labels, epochs=2, batch_size=8, seed=1)
    return torch, clf, history, crops, labels


def test_module_imports_without_torch():
    code = ("import sys; import livetrack.liveness.net, livetrack.liveness.model; "
            "assert 'torch' not in sys.modules, 'torch imported'")
    subprocess.run([sys.executable, "-c", code], check=True)


def test_missing_torch_is_a_model_error_with_the_fix(monkeypatch):
    monkeypatch.setitem(sys.modules, "torch", None)  # `import torch` raises ImportError
    with pytest.raises(ModelError, match=r"pip install 'livetrack\[train\]'"):
        build_livenessnet()
    crops, labels = _synthetic_crops(3)
    with pytest.raises(ModelError, match=r"livetrack\[train\]"):
        train_cnn(crops, labels, epochs=1)


@pytest.mark.parametrize("size", [32, 64])
def test_builds_and_outputs_two_logits(size):
    torch = pytest.importorskip("torch")
    model = build_livenessnet(size).eval()
    with torch.no_grad():
        out = model(torch.zeros(5, 3, size, size))
    assert tuple(out.shape) == (5, 2)
    convs = [m for m in model if isinstance(m, torch.nn.Conv2d)]
    assert [c.out_channels for c in convs] == [16, 16, 32, 32]
    assert sum(isinstance(m, torch.nn.BatchNorm2d) for m in model) == 4
    assert sum(isinstance(m, torch.nn.Dropout) for m in model) == 3


def test_bad_build_arguments():
    with pytest.raises(ConfigError, match="size"):
        build_livenessnet(48)
    with pytest.raises(ConfigError, match="width"):
        build_livenessnet(32, width=0)
    with pytest.raises(ConfigError, match="dropout"):
        build_livenessnet(32, dropout=1.0)


def test_preprocess_layout_and_normalisation():
    crop = np.zeros((50, 40, 3), np.uint8)
    crop[..., 2] = 255  # pure red in BGR
    blob = preprocess([crop, crop[:20, :10]], size=32)
    assert blob.shape == (2, 3, 32, 32) and blob.dtype == np.float32
    np.testing.assert_allclose(blob[0, 0], (1 - MEAN[0]) / STD[0], rtol=1e-6)  # R first
    np.testing.assert_allclose(blob[0, 2], (0 - MEAN[2]) / STD[2], rtol=1e-6)
    np.testing.assert_allclose(blob[1], blob[0], rtol=1e-6)  # enlarging keeps a flat colour
    with pytest.raises(ConfigError, match="crop 0"):
        preprocess([crop.astype(np.float32)])


def test_one_class_is_a_dataset_error():
    crops, labels = _synthetic_crops(5)
    with pytest.raises(DatasetError, match="fake"):
        train_cnn(crops[:5], labels[:5], epochs=1)
    one_fake = np.r_[np.arange(5), 5]
    with pytest.raises(DatasetError, match="at least 2"):
        train_cnn([crops[i] for i in one_fake], labels[one_fake], epochs=1)
    with pytest.raises(DatasetError, match="labels"):
        train_cnn(crops, labels[:-1], epochs=1)


def test_short_training_on_a_crops_a_subset_learns(crops_a):
    pytest.importorskip("torch")
    train, val = stratified_split(crops_a.labels, 0.25, seed=0)
    rng = np.random.default_rng(0)
    train = np.r_[rng.choice(train[crops_a.labels[train] == REAL], 20, replace=False),
                  rng.choice(train[crops_a.labels[train] == FAKE], 20, replace=False)]
    seen = []
    clf, history = train_cnn([crops_a.images[i] for i in train], crops_a.labels[train],
                             val_images=[crops_a.images[i] for i in val],
                             val_labels=crops_a.labels[val], epochs=10, seed=0,
                             progress=lambda epoch, metrics: seen.append((epoch, metrics)))
    assert [e for e, _ in seen] == list(range(10))
    assert set(seen[0][1]) == {"train_loss", "train_acc", "val_loss", "val_acc"}
    assert len(history.val_acc) == 10 and history.val_acc[history.best_epoch] == max(history.val_acc)
    acc = float(np.mean(clf.predict([crops_a.images[i] for i in val]) == crops_a.labels[val]))
    assert acc == pytest.approx(history.val_acc[history.best_epoch])  # cv2.dnn agrees with torch
    # Measured on the 49 val crops (chance 0.5): 1.00 kept and 1.00 at the last epoch, for 5
    # subsets x 3 seeds; 5 epochs were not enough (last epoch 0.67-1.00 over those runs).
    assert acc >= 0.9
    assert history.val_acc[-1] >= 0.85  # not only the val-picked epoch


def test_full_crops_a_split_reaches_99_percent(crops_a):
    """The issue's floor (the thesis reports 99 %); val also picks the epoch, as in the thesis."""
    pytest.importorskip("torch")
    train, val = stratified_split(crops_a.labels, 0.25, seed=0)
    clf, history = train_cnn([crops_a.images[i] for i in train], crops_a.labels[train],
                             val_images=[crops_a.images[i] for i in val],
                             val_labels=crops_a.labels[val], seed=0)
    acc = float(np.mean(clf.predict([crops_a.images[i] for i in val]) == crops_a.labels[val]))
    assert acc >= 0.99
    assert history.train_acc[-1] >= 0.95


def test_cv2_dnn_matches_torch():
    torch = pytest.importorskip("torch")
    crops, _ = _synthetic_crops(6, seed=3)
    for size in (32, 64):
        torch.manual_seed(size)
        model = build_livenessnet(size)
        for m in model.modules():  # non-trivial batch-norm statistics
            if isinstance(m, torch.nn.BatchNorm1d | torch.nn.BatchNorm2d):
                m.running_mean.uniform_(-0.5, 0.5)
                m.running_var.uniform_(0.5, 2.0)
        model.eval()
        clf = CnnClassifier(export_onnx(model, size), size=size)
        blob = preprocess(crops, size)
        with torch.no_grad():
            ref = model(torch.from_numpy(blob)).numpy()
        np.testing.assert_allclose(clf.logits(crops), ref, atol=1e-4, rtol=0)
        p_real = torch.softmax(torch.from_numpy(ref).double(), 1)[:, REAL].numpy()
        np.testing.assert_allclose(clf.predict_real(crops), p_real, atol=1e-5)
        one_at_a_time = np.concatenate([clf.logits([c]) for c in crops])  # batch 1 == batch N
        np.testing.assert_allclose(one_at_a_time, ref, atol=1e-4, rtol=0)


def test_predict_real_shape_and_range(tiny_model):
    _, clf, _, crops, labels = tiny_model
    p = clf.predict_real(crops)
    assert p.shape == (len(crops),) and p.dtype == np.float64
    assert np.all((p >= 0) & (p <= 1))
    assert clf.predict_real([]).shape == (0,)
    gray = cv2.cvtColor(crops[0], cv2.COLOR_BGR2GRAY)
    assert clf.predict_real([gray]).shape == (1,)


def test_save_load_round_trip(tiny_model, tmp_path):
    _, clf, history, crops, _ = tiny_model
    folder = clf.save(tmp_path / "cnn")
    assert (folder / ONNX_FILE).is_file()
    loaded = load_model(folder)
    assert isinstance(loaded, CnnClassifier)
    assert loaded.preprocessing() == clf.preprocessing()
    assert loaded.preprocessing()["color"] == "RGB" and loaded.preprocessing()["layout"] == "NCHW"
    assert loaded.meta["training"]["best_epoch"] == history.best_epoch == 1  # no val: last epoch
    np.testing.assert_array_equal(loaded.predict_real(crops), clf.predict_real(crops))


def test_corrupt_onnx_is_a_model_error(tiny_model, tmp_path):
    _, clf, _, _, _ = tiny_model
    folder = clf.save(tmp_path / "cnn")
    (folder / ONNX_FILE).write_bytes(b"not an onnx network")
    with pytest.raises(ModelError, match=ONNX_FILE):
        load_model(folder)
    (folder / ONNX_FILE).unlink()
    with pytest.raises(ModelError, match=ONNX_FILE):
        load_model(folder)


def test_training_is_deterministic_and_keeps_best_val_epoch():
    pytest.importorskip("torch")
    crops, labels = _synthetic_crops(8)
    val, val_labels = _synthetic_crops(4, seed=5)
    runs = [train_cnn(crops, labels, val_images=val, val_labels=val_labels, epochs=3,
                      batch_size=8, seed=7) for _ in range(2)]
    (a, ha), (b, hb) = runs
    assert ha.train_loss == hb.train_loss and ha.val_acc == hb.val_acc
    np.testing.assert_array_equal(a.logits(val), b.logits(val))
    key = [(acc, -loss) for acc, loss in zip(ha.val_acc, ha.val_loss, strict=True)]
    assert ha.best_epoch == key.index(max(key))  # ties keep the earlier epoch
    kept_acc = float(np.mean(a.predict(val) == val_labels))
    assert kept_acc == pytest.approx(ha.val_acc[ha.best_epoch])


def test_plot_history_writes_a_png(tmp_path):
    pytest.importorskip("matplotlib")
    history = TrainHistory(train_loss=[0.7, 0.4, 0.2], train_acc=[0.5, 0.8, 0.9],
                           val_loss=[0.6, 0.5, 0.4], val_acc=[0.6, 0.7, 0.9], best_epoch=2)
    out = plot_history(history, tmp_path / "sub" / "history.png")
    assert out == tmp_path / "sub" / "history.png"
    image = cv2.imread(str(out))
    assert image is not None and image.shape[0] > 100 and image.shape[1] > 100
    assert [p.name for p in out.parent.iterdir()] == ["history.png"]  # no temp file left
    with pytest.raises(ConfigError, match="empty"):
        plot_history(TrainHistory(), tmp_path / "empty.png")
