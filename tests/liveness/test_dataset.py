from pathlib import Path

import cv2
import numpy as np
import pytest

from livetrack.errors import DatasetError
from livetrack.liveness.dataset import load_crops, stratified_split


def _write(folder: Path, n: int, value: int) -> None:
    folder.mkdir(parents=True, exist_ok=True)
    for i in range(n):
        cv2.imwrite(str(folder / f"{i}.png"), np.full((20, 16, 3), value + i, np.uint8))


def test_load_reads_both_classes_in_natural_order(tmp_path):
    _write(tmp_path / "real", 12, 100)
    _write(tmp_path / "fake", 3, 10)
    crops = load_crops(tmp_path)
    assert (crops.n_real, crops.n_fake) == (12, 3)
    real_names = [p.name for p, y in zip(crops.paths, crops.labels, strict=True) if y == 1]
    assert real_names[:3] == ["0.png", "1.png", "2.png"] and real_names[-1] == "11.png"
    assert crops.images[0].shape == (20, 16, 3)


def test_empty_missing_and_one_class_folders_name_the_fix(tmp_path):
    with pytest.raises(DatasetError, match="no such data folder"):
        load_crops(tmp_path / "nope")
    (tmp_path / "real").mkdir()
    with pytest.raises(DatasetError, match="no face crops"):
        load_crops(tmp_path)
    _write(tmp_path / "real", 2, 50)
    with pytest.raises(DatasetError, match=r"fake/ has no face crops.*--label fake"):
        load_crops(tmp_path)
    assert load_crops(tmp_path, require_both=False).n_real == 2


def test_corrupt_image_is_named(tmp_path):
    _write(tmp_path / "real", 2, 50)
    _write(tmp_path / "fake", 2, 10)
    (tmp_path / "fake" / "bad.png").write_bytes(b"not a png")
    with pytest.raises(DatasetError, match="bad.png"):
        load_crops(tmp_path)


def test_stratified_split_keeps_ratio_and_is_seeded():
    labels = np.array([1] * 99 + [0] * 98)
    tr, va = stratified_split(labels, 0.25, seed=0)
    assert len(np.intersect1d(tr, va)) == 0 and len(tr) + len(va) == 197
    assert labels[va].sum() == 25 and (labels[va] == 0).sum() == 24
    tr2, va2 = stratified_split(labels, 0.25, seed=0)
    np.testing.assert_array_equal(va, va2)
    assert not np.array_equal(va, stratified_split(labels, 0.25, seed=1)[1])
    with pytest.raises(DatasetError):
        stratified_split(labels, 1.0)
