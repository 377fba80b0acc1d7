"""MiniFASNet: MiniVision's pretrained, person-independent face anti-spoofing pair, run by cv2.dnn.

Two small CNNs of MiniVision's Silent-Face-Anti-Spoofing project [1]_ --
``MiniFASNetV2`` and ``MiniFASNetV1SE`` (the V1 network with squeeze-and-excitation
blocks [3]_), both MobileFaceNet-style [2]_ -- trained by MiniVision on their own
data, so they were never fitted to the people livetrack is run on.  Each sees a
patch of the *frame around* the face box, not a tight face crop: the context
(screen bezel, moiré, the hand holding a phone) is much of what they look at.

Input of each network (the ``models/minifasnet/README.md`` of the shared data):

1. the face box ``x, y, w, h`` scaled about its centre by the model's factor
   (:data:`MODELS`: 2.7 for V2, 4.0 for V1SE), keeping the box's aspect;
2. where the scaled box is larger than the frame, the factor is reduced to
   ``min((H - 1) / h, (W - 1) / w, factor)``; where it then leaves the frame it is
   shifted back inside (:func:`context_box`, MiniVision's ``CropImage``);
3. that patch resized to 80x80, BGR, ``float32`` 0-255 (no scaling, no mean), NCHW.

Each network outputs 3 logits; class 1 is real, classes 0 and 2 are attacks.  The
pair's decision sums the two softmaxes; P(real) here is the summed class-1
probability divided by the number of networks, so one network alone works too.

The networks need no file in the package: they are read from a folder holding
``MiniFASNetV2.onnx`` and ``MiniFASNetV1SE.onnx`` (:func:`default_minifasnet_dir`:
``$LIVETRACK_MINIFASNET``, else ``shared_data_dir()/models/minifasnet``).

References
----------
.. [1] MiniVision, "Silent-Face-Anti-Spoofing", github.com/minivision-ai/
   Silent-Face-Anti-Spoofing, 2020 (Apache-2.0; ONNX export by
   github.com/yakhyo/face-anti-spoofing).
.. [2] S. Chen, Y. Liu, X. Gao and Z. Han, "MobileFaceNets: Efficient CNNs for
   Accurate Real-Time Face Verification on Mobile Devices", CCBR 2018.
.. [3] J. Hu, L. Shen and G. Sun, "Squeeze-and-Excitation Networks", CVPR 2018.
"""

from __future__ import annotations

import os
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any, ClassVar

import cv2
import numpy as np

from livetrack.errors import ModelError
from livetrack.liveness.model import REAL, LivenessClassifier
from livetrack.paths import require_model_file, shared_data_dir

#: environment variable naming the folder of the two ONNX files
MINIFASNET_ENV = "LIVETRACK_MINIFASNET"
#: the name ``livetrack liveness run --model`` takes for the default folder
MODEL_NAME = "minifasnet"
#: side of the square network input, pixels
INPUT_SIZE = 80
#: logits per network (class 1 is real)
N_CLASSES = 3


@dataclass(frozen=True)
class MiniFASNetModel:
    """One network of the pair: its ONNX file name and its box scale factor."""

    name: str
    file: str
    scale: float


#: name -> network; the pair in the order the decision sums them
MODELS: dict[str, MiniFASNetModel] = {
    "MiniFASNetV2": MiniFASNetModel("MiniFASNetV2", "MiniFASNetV2.onnx", 2.7),
    "MiniFASNetV1SE": MiniFASNetModel("MiniFASNetV1SE", "MiniFASNetV1SE.onnx", 4.0),
}

_HOW_TO_PROVIDE = (
    f"pass --model PATH to a folder holding {' and '.join(m.file for m in MODELS.values())} "
    f"(models/minifasnet of the shared data) or set {MINIFASNET_ENV}"
)


def default_minifasnet_dir() -> Path:
    """Where the MiniFASNet ONNX files are looked for.

    Returns
    -------
    Path
        ``$LIVETRACK_MINIFASNET`` when set, else ``shared_data_dir()/models/minifasnet``
        (it may not exist; building the classifier reports that).
    """
    env = os.environ.get(MINIFASNET_ENV)
    if env:
        return Path(env).expanduser()
    return shared_data_dir() / "models" / MODEL_NAME


def is_minifasnet_dir(path: str | Path) -> bool:
    """True when ``path`` is a folder holding at least one of the :data:`MODELS` ONNX files."""
    folder = Path(path)
    return folder.is_dir() and any((folder / m.file).is_file() for m in MODELS.values())


def context_box(box: Sequence[float] | np.ndarray, scale: float, width: int,
                height: int) -> tuple[int, int, int, int]:
    """The frame patch a MiniFASNet network sees around a face box (MiniVision's ``CropImage``).

    The box is scaled by ``scale`` about its centre, the factor first reduced to
    ``min((height - 1) / h, (width - 1) / w, scale)`` so that the patch fits in
    the frame, and the patch is then shifted (never shrunk further) to lie inside
    ``[0, width - 1] x [0, height - 1]``.  Both sides are scaled by the same
    factor, so the patch keeps the box's aspect (up to the integer truncation).

    Parameters
    ----------
    box : sequence of float
        ``x1, y1, x2, y2`` face box in pixels.
    scale : float
        Scale factor of the network (:data:`MODELS`).
    width, height : int
        Frame size in pixels.

    Returns
    -------
    tuple of int
        ``left, top, right, bottom``, inclusive pixel indices: the patch is
        ``image[top:bottom + 1, left:right + 1]``.

    Examples
    --------
    >>> context_box([40, 40, 60, 60], 2.0, 100, 100)  # room around: scaled 2x about the centre
    (30, 30, 70, 70)
    >>> context_box([0, 40, 20, 60], 2.0, 100, 100)   # at the left edge: shifted right
    (0, 30, 40, 70)
    >>> context_box([10, 10, 90, 90], 4.0, 100, 100)  # too large: factor reduced to 99/80
    (0, 0, 99, 99)
    """
    x1, y1, x2, y2 = (float(v) for v in np.asarray(box, np.float64).reshape(4))
    box_w, box_h = max(x2 - x1, 1.0), max(y2 - y1, 1.0)
    scale = min((height - 1) / box_h, (width - 1) / box_w, float(scale))
    new_w, new_h = box_w * scale, box_h * scale
    cx, cy = x1 + box_w / 2, y1 + box_h / 2
    left, top = cx - new_w / 2, cy - new_h / 2
    right, bottom = cx + new_w / 2, cy + new_h / 2
    if left < 0:
        right -= left
        left = 0.0
    if top < 0:
        bottom -= top
        top = 0.0
    if right > width - 1:
        left -= right - (width - 1)
        right = float(width - 1)
    if bottom > height - 1:
        top -= bottom - (height - 1)
        bottom = float(height - 1)
    return int(left), int(top), int(right), int(bottom)


def context_patch(image: np.ndarray, box: Sequence[float] | np.ndarray, scale: float,
                  size: int = INPUT_SIZE) -> np.ndarray:
    """The ``size x size`` BGR patch of :func:`context_box` (``cv2.resize``, bilinear)."""
    h, w = image.shape[:2]
    left, top, right, bottom = context_box(box, scale, w, h)
    patch = image[max(top, 0):bottom + 1, max(left, 0):right + 1]
    return cv2.resize(patch, (size, size))


def _softmax(logits: np.ndarray) -> np.ndarray:
    z = logits - logits.max(axis=1, keepdims=True)
    e = np.exp(z)
    return e / e.sum(axis=1, keepdims=True)


def _as_bgr(image: np.ndarray) -> np.ndarray:
    from livetrack.motion.base import as_uint8_image

    image = as_uint8_image(image, "MiniFASNet liveness classifier")
    return cv2.cvtColor(image, cv2.COLOR_GRAY2BGR) if image.ndim == 2 else image


def _read_net(path: Path) -> Any:
    """``cv2.dnn.readNetFromONNX`` checked to give 3 logits, every failure one ModelError line."""
    require_model_file(path, "MiniFASNet model", _HOW_TO_PROVIDE)
    try:
        net = cv2.dnn.readNetFromONNX(str(path))
        net.setInput(np.zeros((1, 3, INPUT_SIZE, INPUT_SIZE), np.float32))
        out = np.asarray(net.forward())
    except cv2.error as exc:
        raise ModelError(f"MiniFASNet model {path} is not a readable MiniFASNet ONNX network "
                         f"(cv2.dnn: {_last_line(exc)}); {_HOW_TO_PROVIDE}") from None
    if out.size != N_CLASSES:
        raise ModelError(f"MiniFASNet model {path} gives an output of shape {out.shape} for a "
                         f"1x3x{INPUT_SIZE}x{INPUT_SIZE} input, not {N_CLASSES} logits; "
                         + _HOW_TO_PROVIDE)
    return net


def _last_line(exc: Exception) -> str:
    lines = [line.strip() for line in str(exc).strip().splitlines() if line.strip()]
    return lines[-1] if lines else type(exc).__name__


class MiniFASNetClassifier(LivenessClassifier):
    """MiniVision's pretrained MiniFASNet pair (see the module docstring for [1]_-[3]_).

    A *context* classifier: :meth:`predict_real_frame` takes the whole frame and the
    face boxes (what :class:`livetrack.liveness.detector.LivenessJudge` gives it);
    :meth:`predict_real` on tight face crops treats each crop as the frame and its
    whole extent as the box, which loses most of the networks' value.

    Parameters
    ----------
    folder : str or Path or None
        Folder holding the ONNX files; None uses :func:`default_minifasnet_dir`.
    models : sequence of str
        Which networks of :data:`MODELS` to run (one or both); P(real) is the mean
        of their class-1 softmax probabilities (the pair's summed softmax / 2).

    Raises
    ------
    ModelError
        When a file is missing, unreadable or not a 3-logit ONNX network, or a name
        is not in :data:`MODELS`; one line naming the file and how to provide it.

    Notes
    -----
    From Python, with the shared data in place::

        clf = MiniFASNetClassifier()                    # or MiniFASNetClassifier(models=["MiniFASNetV2"])
        p_real = clf.predict_real_frame(frame, faces.xyxy)  # (N,) P(real), the frame's BGR pixels
        LivenessMonitor(clf, build_face_detector("yunet"))  # per-track fusion, as `liveness run`
    """

    kind: ClassVar[str] = MODEL_NAME

    def __init__(self, folder: str | Path | None = None,
                 models: Sequence[str] = tuple(MODELS)) -> None:
        super().__init__({"source": "MiniVision Silent-Face-Anti-Spoofing (pretrained)"})
        names = [models] if isinstance(models, str) else list(models)
        unknown = [n for n in names if n not in MODELS]
        if not names or unknown:
            raise ModelError(f"MiniFASNet models {unknown or names!r}: choose one or both of "
                             f"{', '.join(MODELS)}")
        self.folder = Path(folder) if folder is not None else default_minifasnet_dir()
        if not self.folder.is_dir():
            problem = "is a file, not a folder" if self.folder.exists() else "not found"
            raise ModelError(f"MiniFASNet model folder {self.folder} {problem}; {_HOW_TO_PROVIDE}")
        self.models = tuple(MODELS[n] for n in dict.fromkeys(names))
        self._nets = [_read_net(self.folder / m.file) for m in self.models]

    def softmax_frame(self, image: np.ndarray, boxes: np.ndarray | Sequence[Sequence[float]]
                      ) -> np.ndarray:
        """Summed softmax of the networks per face box.

        Parameters
        ----------
        image : np.ndarray
            The whole ``H x W x 3`` BGR (or gray) ``uint8`` frame.
        boxes : array-like
            ``(N, 4)`` face boxes ``x1, y1, x2, y2`` in the frame's pixels.

        Returns
        -------
        np.ndarray
            ``(N, 3)`` float64, each row summing to the number of networks; column
            1 is real, the argmax of a row the pair's decision.
        """
        image = _as_bgr(image)
        boxes = np.asarray(boxes, np.float64).reshape(-1, 4)
        total = np.zeros((len(boxes), N_CLASSES), np.float64)
        if not len(boxes):
            return total
        for model, net in zip(self.models, self._nets, strict=True):
            patches = np.stack([context_patch(image, b, model.scale) for b in boxes])
            net.setInput(np.ascontiguousarray(patches.transpose(0, 3, 1, 2), np.float32))
            logits = np.asarray(net.forward(), np.float64).reshape(len(boxes), N_CLASSES)
            total += _softmax(logits)
        return total

    def predict_real_frame(self, image: np.ndarray,
                           boxes: np.ndarray | Sequence[Sequence[float]]) -> np.ndarray:
        """P(real) per face box: the networks' summed class-1 softmax over their number.

        Parameters
        ----------
        image : np.ndarray
            The whole BGR ``uint8`` frame (the networks look around the face).
        boxes : array-like
            ``(N, 4)`` face boxes ``x1, y1, x2, y2``.

        Returns
        -------
        np.ndarray
            ``(N,)`` float64 in ``[0, 1]``; 1 means real.
        """
        return self.softmax_frame(image, boxes)[:, REAL] / len(self.models)

    def predict_frame(self, image: np.ndarray,
                      boxes: np.ndarray | Sequence[Sequence[float]]) -> np.ndarray:
        """The networks' own decision per face box: 1 (real) where the argmax of the summed
        softmax is class 1, else 0.

        With three classes this calls real more often than P(real) >= 0.5 does: class 1
        wins as soon as it beats each attack class, which can be below half.
        """
        return (self.softmax_frame(image, boxes).argmax(axis=1) == REAL).astype(np.int64)

    def predict_real(self, crops: Sequence[np.ndarray]) -> np.ndarray:
        """P(real) per tight crop, each crop taken as the frame and its extent as the box.

        The networks were trained on the frame around the face; prefer
        :meth:`predict_real_frame`.
        """
        out = np.empty(len(crops), np.float64)
        for i, crop in enumerate(crops):
            h, w = crop.shape[:2]
            out[i] = self.predict_real_frame(crop, [[0, 0, w, h]])[0]
        return out

    def preprocessing(self) -> dict[str, Any]:
        """The input of each network (see the module docstring)."""
        return {"size": INPUT_SIZE, "colour": "bgr", "range": [0, 255],
                "context_scales": {m.name: m.scale for m in self.models},
                "folder": str(self.folder)}

    def _save_payload(self, folder: Path) -> None:
        raise ModelError(f"the MiniFASNet pair is pretrained and read from {self.folder}; "
                         "there is nothing to save: pass --model minifasnet or --model "
                         "FOLDER_OF_ITS_ONNX_FILES instead")

    @classmethod
    def _load_payload(cls, folder: Path, manifest: dict[str, Any]) -> MiniFASNetClassifier:
        return cls(folder)

    def __repr__(self) -> str:
        return (f"MiniFASNetClassifier(folder={str(self.folder)!r}, "
                f"models={tuple(m.name for m in self.models)!r})")
