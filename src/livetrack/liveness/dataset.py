"""Face-crop datasets for liveness: read a ``real/`` + ``fake/`` folder, split it.

The layout is the seed thesis' (chapter 7, after Rosebrock's LivenessNet
tutorial): one folder per class holding face crops as image files.  Crops are
written by :func:`livetrack.liveness.gather.gather_faces`.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np

from livetrack.errors import DatasetError
from livetrack.io.images import read_image
from livetrack.liveness.model import FAKE, LABELS, REAL

IMAGE_SUFFIXES = (".png", ".jpg", ".jpeg", ".bmp", ".tif", ".tiff", ".webp")


@dataclass
class CropSet:
    """Face crops with labels (1 real, 0 fake) and the files they came from."""

    images: list[np.ndarray]
    labels: np.ndarray
    paths: list[Path]

    def __len__(self) -> int:
        return len(self.images)

    def subset(self, index: np.ndarray | list[int]) -> CropSet:
        """The crops at ``index`` (positions)."""
        index = np.asarray(index, dtype=np.int64)
        return CropSet([self.images[i] for i in index], self.labels[index],
                       [self.paths[i] for i in index])

    @property
    def n_real(self) -> int:
        return int(np.sum(self.labels == REAL))

    @property
    def n_fake(self) -> int:
        return int(np.sum(self.labels == FAKE))


def _image_files(folder: Path) -> list[Path]:
    return sorted(
        (p for p in folder.iterdir() if p.suffix.lower() in IMAGE_SUFFIXES and p.is_file()),
        key=lambda p: (len(p.stem), p.stem),
    )


def load_crops(data_dir: str | Path, *, require_both: bool = True) -> CropSet:
    """Read every crop under ``data_dir/real`` and ``data_dir/fake``.

    Parameters
    ----------
    data_dir : str or Path
        Folder with ``real/`` and ``fake/`` subfolders of images.
    require_both : bool
        Demand crops of both classes (training does; evaluation of one class
        does not).

    Raises
    ------
    DatasetError
        When the folder is missing, a class folder is missing or empty, or an
        image cannot be decoded.
    """
    root = Path(data_dir)
    if not root.is_dir():
        raise DatasetError(f"{root}: no such data folder; it must hold real/ and fake/ "
                           "(write them with `livetrack liveness gather`)")
    images: list[np.ndarray] = []
    labels: list[int] = []
    paths: list[Path] = []
    missing = []
    for label in (REAL, FAKE):
        folder = root / LABELS[label]
        files = _image_files(folder) if folder.is_dir() else []
        if not files:
            missing.append(LABELS[label])
            continue
        for path in files:
            images.append(read_image(path, error=DatasetError, fix="delete or replace it"))
            labels.append(label)
            paths.append(path)
    if len(missing) == 2:
        raise DatasetError(f"{root}: no face crops in real/ or fake/; gather some with "
                           "`livetrack liveness gather VIDEO --out DIR --label real|fake`")
    if missing and require_both:
        raise DatasetError(f"{root}: {missing[0]}/ has no face crops, and training needs both "
                           f"classes; gather some with `livetrack liveness gather VIDEO --out "
                           f"{root} --label {missing[0]}`")
    return CropSet(images, np.asarray(labels, np.int64), paths)


def stratified_split(labels: np.ndarray, val_fraction: float = 0.25,
                     seed: int = 0) -> tuple[np.ndarray, np.ndarray]:
    """Split indices into train and validation, keeping the class ratio.

    Parameters
    ----------
    labels : np.ndarray
        ``(N,)`` class per sample.
    val_fraction : float
        Share of each class held out (0.25: the thesis' 75/25 split).
    seed : int
        Seed of the shuffle, so a split is reproducible.

    Returns
    -------
    train, val : np.ndarray
        Sorted integer indices.
    """
    if not 0.0 < val_fraction < 1.0:
        raise DatasetError(f"validation fraction {val_fraction}: must be between 0 and 1")
    labels = np.asarray(labels)
    rng = np.random.default_rng(seed)
    train, val = [], []
    for cls in np.unique(labels):
        idx = np.flatnonzero(labels == cls)
        rng.shuffle(idx)
        n_val = int(round(len(idx) * val_fraction))
        if len(idx) >= 2:
            n_val = min(max(n_val, 1), len(idx) - 1)
        val.append(idx[:n_val])
        train.append(idx[n_val:])
    return np.sort(np.concatenate(train)), np.sort(np.concatenate(val))
