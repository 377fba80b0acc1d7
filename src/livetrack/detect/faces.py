"""Face detection behind one interface: YuNet (a small CNN) or Viola-Jones Haar cascades.

Every face detector returns :class:`livetrack.types.Detections` with boxes in
``xyxy`` float pixels clipped to the image, a score in ``[0, 1]``, class id 0,
rows sorted by score (best first), and -- for YuNet -- five keypoints per face.

- :class:`YuNetFaceDetector` runs YuNet (Wu, Feng, Jia, Yu, "YuNet: A Tiny
  Millisecond-level Face Detector", Machine Intelligence Research 2023) through
  ``cv2.FaceDetectorYN``.  It needs the ONNX file of the OpenCV model zoo
  (``face_detection_yunet_*.onnx``), found by :func:`default_yunet_path`.
  Keypoints are, in YuNet's own order: right eye, left eye, nose tip, right
  mouth corner, left mouth corner (the subject's right: the eye on the image's
  left in a frontal view).
- :class:`HaarFaceDetector` runs the boosted cascade of Haar-like features of
  Viola & Jones ("Rapid Object Detection using a Boosted Cascade of Simple
  Features", CVPR 2001) with the frontal-face cascade shipped inside the
  OpenCV wheel, so it needs no file from the user.  It has no keypoints.

:func:`build_face_detector` picks one by name (``"auto"``: YuNet when a model
file is found, else Haar); :data:`FACE_DETECTORS` (defined in the light
:mod:`livetrack.detect.registry`) is the registry that ``livetrack methods``
documents.  :func:`largest_face` and :func:`crop_face` are the helpers the
liveness workflow uses to gather one face per frame.
"""

from __future__ import annotations

import math
import os
from abc import ABC, abstractmethod
from pathlib import Path
from typing import ClassVar

import cv2
import numpy as np

from livetrack.detect.registry import FACE_DETECTOR_CHOICES, FACE_DETECTORS
from livetrack.errors import ConfigError, ModelError
from livetrack.motion.base import as_uint8_image
from livetrack.paths import require_model_file, shared_data_dir
from livetrack.types import Detections

#: environment variable naming a YuNet ``.onnx`` file
FACE_MODEL_ENV = "LIVETRACK_FACE_MODEL"
#: how to provide a YuNet model, appended to every model error
_HOW_TO_PROVIDE = (
    f"pass --face-model PATH to a YuNet .onnx (face_detection_yunet_*.onnx from the OpenCV "
    f"model zoo) or set {FACE_MODEL_ENV}, or use --face-detector haar"
)
#: Haar score squashing: ``sigmoid((level_weight - centre) / scale)``, see HaarFaceDetector
HAAR_WEIGHT_CENTRE = 3.5
HAAR_WEIGHT_SCALE = 1.0


def default_yunet_path() -> Path | None:
    """Where the YuNet model is looked for.

    Returns
    -------
    Path or None
        ``$LIVETRACK_FACE_MODEL`` when set (even if that file is missing, so
        that building the detector reports it), else the last file by name of
        ``shared_data_dir()/models/yunet/*.onnx`` (the zoo names end in a date,
        so that is the newest), else None.
    """
    env = os.environ.get(FACE_MODEL_ENV)
    if env:
        return Path(env).expanduser()
    candidates = sorted((shared_data_dir() / "models" / "yunet").glob("*.onnx"))
    return candidates[-1] if candidates else None


def _downscale(image: np.ndarray, max_side: int) -> tuple[np.ndarray, np.ndarray]:
    """Shrink ``image`` so that its longer side is at most ``max_side``.

    Returns the (possibly shrunk) image and the ``(2,)`` float32 factors
    ``(small width / width, small height / height)`` that map input pixels to it.
    """
    h, w = image.shape[:2]
    longer = max(h, w)
    if max_side <= 0 or longer <= max_side:
        return image, np.ones(2, np.float32)
    size = (max(1, round(w * max_side / longer)), max(1, round(h * max_side / longer)))
    small = cv2.resize(image, size, interpolation=cv2.INTER_AREA)
    return small, np.array([size[0] / w, size[1] / h], np.float32)


def _finish(
    xyxy: np.ndarray, score: np.ndarray, keypoints: np.ndarray | None, shape: tuple[int, ...]
) -> Detections:
    """Clip boxes to the image, clip scores to [0, 1], sort by score descending."""
    h, w = shape[:2]
    if len(xyxy) == 0:
        out = Detections.empty()
        if keypoints is not None:
            out.keypoints = np.zeros((0, keypoints.shape[1], 2), np.float32)
        return out
    xyxy = np.asarray(xyxy, np.float32).reshape(-1, 4).copy()
    np.clip(xyxy[:, 0::2], 0, w, out=xyxy[:, 0::2])
    np.clip(xyxy[:, 1::2], 0, h, out=xyxy[:, 1::2])
    score = np.clip(np.asarray(score, np.float32).reshape(-1), 0.0, 1.0)
    order = np.argsort(-score, kind="stable")
    keep = order[(xyxy[order, 2] > xyxy[order, 0]) & (xyxy[order, 3] > xyxy[order, 1])]
    return Detections(
        xyxy[keep],
        score[keep],
        np.zeros(len(keep), np.int32),
        keypoints=None if keypoints is None else keypoints[keep],
    )


class FaceDetector(ABC):
    """A face detector: ``detect(image) -> Detections``.

    Subclasses set :attr:`name` (their registry name) and implement :meth:`detect`.
    """

    #: registry name
    name: ClassVar[str]

    @abstractmethod
    def detect(self, image: np.ndarray) -> Detections:
        """Find the faces in one image.

        Parameters
        ----------
        image : np.ndarray
            ``H x W x 3`` BGR or ``H x W`` gray, uint8.

        Returns
        -------
        Detections
            Boxes ``xyxy`` float32 clipped to the image, scores in ``[0, 1]``,
            class id 0, sorted by score descending; ``keypoints`` ``(N, 5, 2)``
            for detectors that find them, else None.
        """

    def __repr__(self) -> str:
        return f"{type(self).__name__}()"


class YuNetFaceDetector(FaceDetector):
    """YuNet face detector (Wu et al., Machine Intelligence Research 2023) via ``cv2.FaceDetectorYN``.

    Parameters
    ----------
    model_path : str or Path or None
        YuNet ``.onnx`` file (``face_detection_yunet_*.onnx`` of the OpenCV model
        zoo); None looks it up with :func:`default_yunet_path`.
    confidence : float
        Minimum face score in ``[0, 1]``.
    nms : float
        IoU above which the weaker of two overlapping faces is suppressed.
    top_k : int
        Most faces kept (before non-maximum suppression, as YuNet counts).
    max_side : int
        Frames whose longer side exceeds this many pixels are shrunk to it for
        detection and the boxes scaled back (YuNet's cost grows with the pixel
        count; faces under about ``10 * longer / max_side`` pixels are then
        missed). 0 disables shrinking.

    Raises
    ------
    ConfigError
        For a parameter out of its range.
    ModelError
        When no model is found, or the file is missing, unreadable or not a
        YuNet ONNX model; the message names the path and how to provide one.
    """

    name: ClassVar[str] = "yunet"

    def __init__(
        self,
        model_path: str | Path | None = None,
        confidence: float = 0.6,
        nms: float = 0.3,
        top_k: int = 50,
        max_side: int = 640,
    ) -> None:
        if not 0.0 <= confidence <= 1.0:
            raise ConfigError(f"YuNet face detector: confidence={confidence!r} must lie in [0, 1]")
        if not 0.0 <= nms <= 1.0:
            raise ConfigError(f"YuNet face detector: nms={nms!r} must lie in [0, 1]")
        if top_k < 1:
            raise ConfigError(f"YuNet face detector: top_k={top_k!r} must be at least 1")
        if max_side < 0:
            raise ConfigError(
                f"YuNet face detector: max_side={max_side!r} must be >= 0 (0: no shrinking)"
            )
        if model_path is None:
            model_path = default_yunet_path()
            if model_path is None:
                where = shared_data_dir() / "models" / "yunet"
                raise ModelError(
                    f"no YuNet face model found ({FACE_MODEL_ENV} unset, no *.onnx in {where}); "
                    + _HOW_TO_PROVIDE
                )
        self.model_path = Path(model_path)
        self.confidence = float(confidence)
        self.nms = float(nms)
        self.top_k = int(top_k)
        self.max_side = int(max_side)
        self._detector = _create_yunet(self.model_path, self.confidence, self.nms, self.top_k)
        self._input_size: tuple[int, int] | None = None

    def detect(self, image: np.ndarray) -> Detections:
        image = as_uint8_image(image, "YuNet face detector")
        if image.ndim == 2:
            image = cv2.cvtColor(image, cv2.COLOR_GRAY2BGR)
        small, factor = _downscale(image, self.max_side)
        size = (small.shape[1], small.shape[0])
        if size != self._input_size:
            self._detector.setInputSize(size)
            self._input_size = size
        _, faces = self._detector.detect(np.ascontiguousarray(small))
        if faces is None or len(faces) == 0:
            return _finish(np.zeros((0, 4)), np.zeros(0), np.zeros((0, 5, 2)), image.shape)
        faces = np.asarray(faces, np.float32).reshape(-1, 15)
        xyxy = faces[:, :4].reshape(-1, 2, 2) / factor
        xyxy[:, 1] += xyxy[:, 0]  # x, y, w, h -> x1, y1, x2, y2
        keypoints = faces[:, 4:14].reshape(-1, 5, 2) / factor
        return _finish(xyxy.reshape(-1, 4), faces[:, 14], keypoints, image.shape)

    def __repr__(self) -> str:
        return (
            f"YuNetFaceDetector(model_path={str(self.model_path)!r}, confidence={self.confidence}, "
            f"nms={self.nms}, top_k={self.top_k}, max_side={self.max_side})"
        )


def _create_yunet(path: Path, confidence: float, nms: float, top_k: int) -> cv2.FaceDetectorYN:
    """``cv2.FaceDetectorYN.create`` with every failure turned into a one-line ModelError."""
    require_model_file(path, "YuNet face model", _HOW_TO_PROVIDE)
    try:
        detector = cv2.FaceDetectorYN.create(str(path), "", (320, 320), confidence, nms, top_k)
    except cv2.error as exc:
        raise ModelError(
            f"YuNet face model {path} is not a readable YuNet ONNX model; " + _HOW_TO_PROVIDE
        ) from exc
    if detector is None:
        raise ModelError(f"YuNet face model {path} could not be loaded; " + _HOW_TO_PROVIDE)
    return detector


class HaarFaceDetector(FaceDetector):
    """Viola-Jones boosted Haar cascade (CVPR 2001) with a cascade shipped in the OpenCV wheel.

    The image is converted to gray and searched with ``detectMultiScale3``
    (histogram equalisation first found fewer faces on the liveness videos, so
    it is not applied).  The score is
    the final stage's sum of weak-classifier votes (OpenCV's ``levelWeights``
    with ``outputRejectLevels=True``) squashed by a logistic,
    ``1 / (1 + exp(-(w - 3.5) / 1.0))``.  Measured on the liveness videos and
    samples with the default cascade, windows that YuNet confirms as faces had
    ``w`` of 5.1 / 7.0 / 10.4 (10th / 50th / 90th percentile; scores 0.83 /
    0.97 / 1.0) and the other windows 0.5 / 1.9 / 3.9 (scores 0.05 / 0.17 /
    0.6), so the centre 3.5 sits between the two groups.

    Parameters
    ----------
    cascade : str
        File name of a cascade in ``cv2.data.haarcascades`` (such as
        ``haarcascade_frontalface_alt2.xml``) or a path to a cascade XML file.
    scale_factor : float
        Ratio between successive search scales (> 1; smaller is slower and finds more).
    min_neighbors : int
        Overlapping raw windows needed to keep a detection (higher: fewer false faces).
    min_size : int
        Smallest face side searched, in pixels of the input image.
    max_side : int
        Frames whose longer side exceeds this are shrunk to it for detection
        and the boxes scaled back. 0 disables shrinking.
    min_score : float
        Detections whose squashed score is below this are dropped (0 keeps all).

    Raises
    ------
    ConfigError
        For a parameter out of its range.
    ModelError
        When the cascade file is missing or not a cascade.
    """

    name: ClassVar[str] = "haar"

    def __init__(
        self,
        cascade: str = "haarcascade_frontalface_default.xml",
        scale_factor: float = 1.1,
        min_neighbors: int = 5,
        min_size: int = 30,
        max_side: int = 640,
        min_score: float = 0.0,
    ) -> None:
        if scale_factor <= 1.0:
            raise ConfigError(f"Haar face detector: scale_factor={scale_factor!r} must be > 1")
        if min_neighbors < 0:
            raise ConfigError(f"Haar face detector: min_neighbors={min_neighbors!r} must be >= 0")
        if min_size < 1:
            raise ConfigError(f"Haar face detector: min_size={min_size!r} must be at least 1 pixel")
        if max_side < 0:
            raise ConfigError(
                f"Haar face detector: max_side={max_side!r} must be >= 0 (0: no shrinking)"
            )
        if not 0.0 <= min_score <= 1.0:
            raise ConfigError(f"Haar face detector: min_score={min_score!r} must lie in [0, 1]")
        path = Path(cascade)
        if not path.is_file():
            path = Path(cv2.data.haarcascades) / cascade
        if not path.is_file():
            raise ModelError(
                f"Haar cascade {cascade!r} not found (neither a file nor in {cv2.data.haarcascades}); "
                "pass the name of one shipped with OpenCV, e.g. haarcascade_frontalface_default.xml"
            )
        self._classifier = cv2.CascadeClassifier(str(path))
        if self._classifier.empty():
            raise ModelError(
                f"Haar cascade {path} could not be loaded; pass an OpenCV cascade XML file"
            )
        self.cascade = cascade
        self.cascade_path = path
        self.scale_factor = float(scale_factor)
        self.min_neighbors = int(min_neighbors)
        self.min_size = int(min_size)
        self.max_side = int(max_side)
        self.min_score = float(min_score)

    def detect(self, image: np.ndarray) -> Detections:
        image = as_uint8_image(image, "Haar face detector")
        gray = image if image.ndim == 2 else cv2.cvtColor(image, cv2.COLOR_BGR2GRAY)
        small, factor = _downscale(gray, self.max_side)
        side = max(1, math.floor(self.min_size * float(factor.min())))
        rects, _, weights = self._classifier.detectMultiScale3(
            small,
            scaleFactor=self.scale_factor,
            minNeighbors=self.min_neighbors,
            minSize=(side, side),
            outputRejectLevels=True,
        )
        rects = np.asarray(rects, np.float32).reshape(-1, 4)
        if len(rects) == 0:
            return Detections.empty()
        xyxy = rects.reshape(-1, 2, 2) / factor
        xyxy[:, 1] += xyxy[:, 0]  # x, y, w, h -> x1, y1, x2, y2
        xyxy = xyxy.reshape(-1, 4)
        score = haar_score(np.asarray(weights, np.float64).reshape(-1))
        keep = score >= self.min_score
        return _finish(xyxy[keep], score[keep], None, image.shape)

    def __repr__(self) -> str:
        return (
            f"HaarFaceDetector(cascade={self.cascade!r}, scale_factor={self.scale_factor}, "
            f"min_neighbors={self.min_neighbors}, min_size={self.min_size}, "
            f"max_side={self.max_side}, min_score={self.min_score})"
        )


def haar_score(level_weights: np.ndarray) -> np.ndarray:
    """Squash Haar cascade ``levelWeights`` into ``[0, 1]`` scores.

    ``sigmoid((w - HAAR_WEIGHT_CENTRE) / HAAR_WEIGHT_SCALE)``; see
    :class:`HaarFaceDetector` for the measurements behind the constants.

    Examples
    --------
    >>> [round(float(s), 2) for s in haar_score(np.array([3.5, 7.0]))]
    [0.5, 0.97]
    """
    w = np.asarray(level_weights, np.float64)
    return (1.0 / (1.0 + np.exp(-(w - HAAR_WEIGHT_CENTRE) / HAAR_WEIGHT_SCALE))).astype(np.float32)


def build_face_detector(
    name: str = "auto",
    model_path: str | Path | None = None,
    confidence: float | None = None,
) -> FaceDetector:
    """Build a face detector by name.

    Parameters
    ----------
    name : str
        ``"yunet"``, ``"haar"`` or ``"auto"`` (YuNet when ``model_path`` is
        given or :func:`default_yunet_path` finds a file, else Haar).
    model_path : str or Path or None
        YuNet ``.onnx`` file (ignored by Haar).
    confidence : float or None
        Minimum score (YuNet's ``confidence``, Haar's ``min_score``); None keeps
        each detector's default.

    Returns
    -------
    FaceDetector

    Raises
    ------
    ConfigError
        For an unknown name (the message lists the choices) or a bad parameter.
    ModelError
        When YuNet's model file is missing, unreadable or not ONNX.
    """
    if name not in FACE_DETECTOR_CHOICES:
        raise ConfigError(
            f"unknown face detector {name!r}; choose one of: {', '.join(FACE_DETECTOR_CHOICES)}"
        )
    if name == "auto":
        name = "yunet" if model_path is not None or default_yunet_path() is not None else "haar"
    params: dict[str, object] = {}
    if name == "yunet":
        params["model_path"] = model_path
        if confidence is not None:
            params["confidence"] = confidence
    elif confidence is not None:
        params["min_score"] = confidence
    return FACE_DETECTORS.build(name, **params)


def largest_face(faces: Detections) -> int | None:
    """Index of the face with the largest box area, or None when there is none.

    Examples
    --------
    >>> largest_face(Detections(np.array([[0, 0, 10, 10], [0, 0, 20, 5], [5, 5, 30, 30]])))
    2
    >>> largest_face(Detections.empty()) is None
    True
    """
    if len(faces) == 0:
        return None
    return int(np.argmax(faces.area))


def crop_face(image: np.ndarray, box: np.ndarray, margin: float = 0.0) -> np.ndarray:
    """Copy the pixels of one face box out of an image.

    Parameters
    ----------
    image : np.ndarray
        ``H x W`` or ``H x W x C`` image.
    box : np.ndarray
        ``(4,)`` box ``x1, y1, x2, y2`` in pixels.
    margin : float
        Relative enlargement on each side: ``0.1`` adds 10 % of the box's width
        left and right and 10 % of its height above and below.

    Returns
    -------
    np.ndarray
        A copy of the enlarged box clipped to the image (outer pixel edges
        rounded outwards).

    Raises
    ------
    ValueError
        When the box (after clipping) holds no pixel, or ``margin < 0``.

    Examples
    --------
    >>> crop_face(np.zeros((100, 100, 3), np.uint8), np.array([10, 20, 30, 60]), 0.5).shape
    (80, 40, 3)
    """
    if margin < 0:
        raise ValueError(f"crop_face: margin must be >= 0, got {margin}")
    x1, y1, x2, y2 = (float(v) for v in np.asarray(box, np.float64).reshape(4))
    dx, dy = (x2 - x1) * margin, (y2 - y1) * margin
    h, w = image.shape[:2]
    left = max(0, math.floor(x1 - dx))
    top = max(0, math.floor(y1 - dy))
    right = min(w, math.ceil(x2 + dx))
    bottom = min(h, math.ceil(y2 + dy))
    if right <= left or bottom <= top or x2 <= x1 or y2 <= y1:
        raise ValueError(
            f"crop_face: box {[x1, y1, x2, y2]} holds no pixel of the {w}x{h} image"
        )
    return image[top:bottom, left:right].copy()
