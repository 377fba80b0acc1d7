"""One saved-model format for every liveness classifier.

A model is a folder holding ``model.json`` (kind, label map, preprocessing,
training summary) beside the kind's own payload files (an SVM for the texture
model, an ONNX network for the CNN).  :func:`load_model` reads the folder and
returns the right :class:`LivenessClassifier`; :meth:`LivenessClassifier.save`
writes it atomically (a temporary folder renamed into place), so an
interrupted save never leaves a half-written model.
"""

from __future__ import annotations

import json
import shutil
import tempfile
from abc import ABC, abstractmethod
from collections.abc import Sequence
from pathlib import Path
from typing import Any, ClassVar

import numpy as np

from livetrack.errors import ModelError
from livetrack.io.files import output_error

#: Class index -> label; index 1 is the bona fide ("real") class.
LABELS: tuple[str, str] = ("fake", "real")
REAL: int = 1
FAKE: int = 0
MODEL_FILE = "model.json"
FORMAT_VERSION = 1

#: kind -> "module:class" of the classifier that reads it.
KINDS: dict[str, str] = {
    "texture": "livetrack.liveness.texture:TextureClassifier",
    "cnn": "livetrack.liveness.net:CnnClassifier",
}


class LivenessClassifier(ABC):
    """A face-crop classifier that outputs the probability that a face is real.

    Subclasses set ``kind``, implement :meth:`predict_real`, write their own
    payload in :meth:`_save_payload` and read it back in :meth:`_load_payload`.

    Parameters
    ----------
    meta : dict
        Free-form metadata saved in ``model.json`` (training summary, ...).
    """

    kind: ClassVar[str] = ""

    def __init__(self, meta: dict[str, Any] | None = None) -> None:
        self.meta: dict[str, Any] = dict(meta or {})

    @abstractmethod
    def predict_real(self, crops: Sequence[np.ndarray]) -> np.ndarray:
        """Probability that each face crop is real.

        Parameters
        ----------
        crops : sequence of np.ndarray
            BGR ``uint8`` face crops of any size.

        Returns
        -------
        np.ndarray
            ``(N,)`` float64 in ``[0, 1]``; 1 means real (bona fide).
        """

    def predict(self, crops: Sequence[np.ndarray], threshold: float = 0.5) -> np.ndarray:
        """Class index per crop (1 real, 0 fake) at ``threshold`` on P(real)."""
        return (self.predict_real(crops) >= threshold).astype(np.int64)

    @abstractmethod
    def preprocessing(self) -> dict[str, Any]:
        """The preprocessing recorded in ``model.json`` (input size, colour space, ...)."""

    @abstractmethod
    def _save_payload(self, folder: Path) -> None:
        """Write the kind's own files into ``folder`` (which exists and is empty)."""

    @classmethod
    @abstractmethod
    def _load_payload(cls, folder: Path, manifest: dict[str, Any]) -> LivenessClassifier:
        """Build the classifier from ``folder`` and its parsed ``model.json``."""

    def save(self, folder: str | Path) -> Path:
        """Write the model folder atomically; an existing folder is replaced.

        Raises
        ------
        ModelError
            When the folder cannot be written.
        """
        folder = Path(folder)
        try:
            folder.parent.mkdir(parents=True, exist_ok=True)
            tmp = Path(tempfile.mkdtemp(prefix=f".{folder.name}.", dir=folder.parent))
        except OSError as exc:
            raise ModelError(f"{folder}: cannot write the model folder ({exc.strerror}); "
                             "choose a writable --out") from exc
        try:
            self._save_payload(tmp)
            manifest = {
                "format": FORMAT_VERSION,
                "kind": self.kind,
                "labels": list(LABELS),
                "positive": LABELS[REAL],
                "preprocessing": self.preprocessing(),
                "meta": self.meta,
            }
            (tmp / MODEL_FILE).write_text(json.dumps(manifest, indent=2, default=_jsonable))
            if folder.exists():
                if not (folder / MODEL_FILE).is_file() and any(folder.iterdir()):
                    raise ModelError(f"{folder}: exists and is not a livetrack model folder; "
                                     "choose another --out")
                shutil.rmtree(folder)
            tmp.rename(folder)
        except OSError as exc:  # a full disk, a read-only place: nothing half-written stays
            shutil.rmtree(tmp, ignore_errors=True)
            raise output_error(folder, "model folder", exc) from None
        except BaseException:
            shutil.rmtree(tmp, ignore_errors=True)
            raise
        return folder


def _jsonable(value: Any) -> Any:
    if isinstance(value, np.generic):
        return value.item()
    if isinstance(value, np.ndarray):
        return value.tolist()
    if isinstance(value, Path):
        return str(value)
    raise TypeError(f"not JSON serialisable: {type(value).__name__}")


def read_manifest(path: str | Path) -> dict[str, Any]:
    """Parse ``model.json`` of a model folder, with one-line errors."""
    folder = Path(path)
    hint = "train one with `livetrack liveness train DATA_DIR --model texture|cnn --out MODEL`"
    if not folder.exists():
        raise ModelError(f"{folder}: no such liveness model; {hint}")
    if not folder.is_dir() or not (folder / MODEL_FILE).is_file():
        raise ModelError(f"{folder}: not a liveness model folder (no {MODEL_FILE}); {hint}")
    try:
        manifest = json.loads((folder / MODEL_FILE).read_text())
    except (OSError, json.JSONDecodeError) as exc:
        raise ModelError(f"{folder / MODEL_FILE}: unreadable ({exc}); retrain the model") from exc
    kind = manifest.get("kind")
    if kind not in KINDS:
        raise ModelError(f"{folder / MODEL_FILE}: unknown model kind {kind!r}; "
                         f"expected one of {', '.join(KINDS)}")
    if list(manifest.get("labels", [])) != list(LABELS):
        raise ModelError(f"{folder / MODEL_FILE}: label map {manifest.get('labels')} is not "
                         f"{list(LABELS)}; retrain the model")
    return manifest


def load_model(path: str | Path) -> LivenessClassifier:
    """Load a model folder written by :meth:`LivenessClassifier.save`.

    Raises
    ------
    ModelError
        When the folder is missing, is not a model, or its payload is unreadable.
    """
    import importlib

    folder = Path(path)
    manifest = read_manifest(folder)
    module_name, _, attr = KINDS[manifest["kind"]].partition(":")
    cls = getattr(importlib.import_module(module_name), attr)
    try:
        return cls._load_payload(folder, manifest)
    except ModelError:
        raise
    except Exception as exc:  # a corrupt payload file: name it, do not crash
        raise ModelError(f"{folder}: cannot load the {manifest['kind']} model ({exc}); "
                         "retrain it") from exc
