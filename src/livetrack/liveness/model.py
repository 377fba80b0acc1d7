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

from livetrack.errors import LivetrackError, ModelError
from livetrack.io.files import output_error, read_text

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
    path = folder / MODEL_FILE
    text = read_text(path, "model file", ModelError, "retrain the model")
    try:
        manifest = json.loads(text)
    except (json.JSONDecodeError, RecursionError) as exc:
        raise ModelError(f"{path}: unreadable ({exc}); retrain the model") from None
    if not isinstance(manifest, dict):
        raise ModelError(f"{path}: holds a JSON {type(manifest).__name__}, not an object with "
                         "kind, labels and preprocessing; retrain the model")
    kind = manifest.get("kind")
    if not isinstance(kind, str) or kind not in KINDS:
        raise ModelError(f"{path}: unknown model kind {kind!r}; "
                         f"expected one of {', '.join(KINDS)}")
    if manifest.get("labels") != list(LABELS):
        raise ModelError(f"{path}: label map {manifest.get('labels')!r} is not "
                         f"{list(LABELS)}; retrain the model")
    for key in ("preprocessing", "meta"):
        if not isinstance(manifest.get(key, {}), dict):
            raise ModelError(f"{path}: {key} is a JSON {type(manifest[key]).__name__}, not an "
                             "object; retrain the model")
    return manifest


def preprocessing_value(folder: str | Path, manifest: dict[str, Any], key: str, hint: Any,
                        low: float | None = None, high: float | None = None) -> Any:
    """``manifest["preprocessing"][key]`` checked against ``hint`` and ``[low, high]``.

    Loaders of every kind read their preprocessing through this, so a model file
    edited by hand (``"size": 0``, a list for a number) fails at load, naming
    the file, the key and what is allowed.

    Raises
    ------
    ModelError
        When the key is missing, of another kind (:func:`livetrack.params.value_problem`)
        or a number (or a list's number) outside ``[low, high]``.
    """
    from livetrack.params import describe_kind, value_problem

    path = Path(folder) / MODEL_FILE
    prep = manifest.get("preprocessing") or {}
    if key not in prep:
        raise ModelError(f"{path}: preprocessing lacks {key!r}; retrain the model")
    value = prep[key]
    allowed = describe_kind(hint)
    if low is not None or high is not None:
        allowed += f" in [{'-inf' if low is None else low:g}, {'inf' if high is None else high:g}]"
    numbers = value if isinstance(value, list | tuple) else [value]
    if value_problem(hint, value) is not None or any(
            (low is not None and v < low) or (high is not None and v > high)
            for v in numbers if isinstance(v, int | float) and not isinstance(v, bool)):
        raise ModelError(f"{path}: preprocessing.{key} = {value!r} is not {allowed}; "
                         "retrain the model")
    return value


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
    except LivetrackError as exc:  # preprocessing its own checks refuse
        raise ModelError(f"{folder / MODEL_FILE}: does not describe a usable {manifest['kind']} "
                         f"model ({exc}); retrain it") from None
    except Exception as exc:  # a corrupt payload file: name it, do not crash
        raise ModelError(f"{folder}: cannot load the {manifest['kind']} model ({exc}); "
                         "retrain it") from exc
