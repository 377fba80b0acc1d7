"""Face Mesh landmarks and the eye aspect ratio: the blink cue of the liveness workflow.

:class:`FaceMesh` runs MediaPipe's Face Mesh network (Kartynnik, Ablavatski,
Grishchenko, Grundmann, "Real-time Facial Surface Geometry from Monocular
Video on Mobile GPUs", CVPR Workshops 2019), the ``face_landmark.tflite``
model, through ``cv2.dnn.readNetFromTFLite``.  Given a face box from a face
detector it returns 468 3-D landmarks in image pixels and the network's
face-presence score.

Input, as in MediaPipe's ``face_landmark_cpu.pbtxt``: a 192 x 192 RGB crop
scaled to ``[0, 1]`` (fed NCHW here).  Measured on the liveness samples, the
videos' frames and the crops (63 faces), ``[0, 1]`` and ``[-1, 1]`` put the
eye centres equally close to YuNet's eye keypoints (median error 4-5 % of
the face width either way), so the pipeline's ``[0, 1]`` is used.  The
square crop's side is ``1 + margin`` times the longer side of the box:
MediaPipe enlarges its own, tighter BlazeFace box 1.5x, whereas YuNet's box
already spans forehead to chin, and 1.25x gave the smallest keypoint error
(1.0x, 1.5x and 1.75x were worse).  The crop is not rotated to level the
eyes (on these data that did not lower the error).

:func:`eye_aspect_ratio` is the EAR of Soukupová & Čech ("Real-Time Eye Blink
Detection using Facial Landmarks", CVWW 2016) on the six Face Mesh points per
eye in :data:`RIGHT_EYE` and :data:`LEFT_EYE`: it is about 0.2-0.35 for an
open eye and drops towards 0 during a blink.  EAR from a 2-D projection is
unreliable on faces turned towards profile.
"""

from __future__ import annotations

import os
from pathlib import Path

import cv2
import numpy as np

from livetrack.errors import ModelError
from livetrack.motion.base import as_uint8_image
from livetrack.paths import require_model_file, shared_data_dir

#: environment variable naming a Face Mesh ``face_landmark.tflite`` file
FACE_MESH_ENV = "LIVETRACK_FACE_MESH"
#: side of the network's square input in pixels
INPUT_SIZE = 192
#: landmarks per face
N_LANDMARKS = 468
#: Face Mesh indices of the subject's right eye (the image's left in a frontal
#: view) in EAR order p1..p6: p1 outer corner, p2 and p3 upper lid, p4 inner
#: corner, p5 and p6 lower lid (p2 above p6, p3 above p5)
RIGHT_EYE: tuple[int, ...] = (33, 160, 158, 133, 153, 144)
#: the subject's left eye, p1 inner corner, p4 outer corner, same lid order
LEFT_EYE: tuple[int, ...] = (362, 385, 387, 263, 373, 380)

_HOW_TO_PROVIDE = (
    f"pass --face-mesh PATH to MediaPipe's face_landmark.tflite (468 landmarks) or set "
    f"{FACE_MESH_ENV}"
)


def default_face_mesh_path() -> Path | None:
    """Where the Face Mesh model is looked for.

    Returns
    -------
    Path or None
        ``$LIVETRACK_FACE_MESH`` when set (even if missing, so that loading
        reports it), else ``shared_data_dir()/models/mediapipe/face_landmark.tflite``
        when that file exists, else None.
    """
    env = os.environ.get(FACE_MESH_ENV)
    if env:
        return Path(env).expanduser()
    path = shared_data_dir() / "models" / "mediapipe" / "face_landmark.tflite"
    return path if path.is_file() else None


def _sigmoid(x: float) -> float:
    # split by sign so that large |x| neither overflows nor loses precision
    if x >= 0:
        return 1.0 / (1.0 + float(np.exp(-x)))
    e = float(np.exp(x))
    return e / (1.0 + e)


class FaceMesh:
    """MediaPipe Face Mesh (Kartynnik et al., CVPRW 2019): 468 landmarks per face box.

    Parameters
    ----------
    model_path : str or Path or None
        MediaPipe's ``face_landmark.tflite``; None looks it up with
        :func:`default_face_mesh_path`.
    margin : float
        The network sees a square centred on the box whose side is
        ``1 + margin`` times the box's longer side (parts outside the frame are
        filled by replicating the border).

    Raises
    ------
    ModelError
        When the model is not found, unreadable, or not a Face Mesh model (its
        outputs are not 1404 landmark values and one face flag).
    """

    def __init__(self, model_path: str | Path | None = None, margin: float = 0.25) -> None:
        if margin < 0:
            raise ValueError(f"margin must be >= 0, got {margin}")
        if model_path is None:
            model_path = default_face_mesh_path()
            if model_path is None:
                where = shared_data_dir() / "models" / "mediapipe"
                raise ModelError(
                    f"no Face Mesh model found ({FACE_MESH_ENV} unset, no face_landmark.tflite "
                    f"in {where}); " + _HOW_TO_PROVIDE
                )
        self.model_path = Path(model_path)
        self.margin = float(margin)
        self._net, self._points_out, self._flag_out = _load_face_mesh(self.model_path)

    def landmarks(self, image: np.ndarray, box: np.ndarray) -> tuple[np.ndarray, float]:
        """Landmarks of the face in ``box``.

        Parameters
        ----------
        image : np.ndarray
            ``H x W x 3`` BGR or ``H x W`` gray uint8 frame.
        box : np.ndarray
            ``(4,)`` face box ``x1, y1, x2, y2`` in pixels (a face detector's).

        Returns
        -------
        points : np.ndarray
            ``(468, 3)`` float32: ``x, y`` in image pixels and ``z``, depth
            relative to the face centre in the same pixel scale (smaller is
            nearer the camera).
        score : float
            Face-presence probability in ``[0, 1]`` (sigmoid of the network's
            face flag): low when the crop holds no face, so the points are
            meaningless.

        Raises
        ------
        ValueError
            When the box has no area.
        """
        image = as_uint8_image(image, "Face Mesh")
        if image.ndim == 2:
            image = cv2.cvtColor(image, cv2.COLOR_GRAY2BGR)
        x1, y1, x2, y2 = (float(v) for v in np.asarray(box, np.float64).reshape(4))
        if not (x2 > x1 and y2 > y1):
            raise ValueError(f"Face Mesh: box {[x1, y1, x2, y2]} has no area")
        side = max(x2 - x1, y2 - y1) * (1.0 + self.margin)
        scale = side / INPUT_SIZE  # image pixels per input pixel
        left = (x1 + x2) / 2 - side / 2
        top = (y1 + y2) / 2 - side / 2
        # input pixel (u, v) samples image point (left + u * scale, top + v * scale)
        to_image = np.array([[scale, 0.0, left], [0.0, scale, top]])
        crop = cv2.warpAffine(
            image,
            to_image,
            (INPUT_SIZE, INPUT_SIZE),
            flags=cv2.INTER_LINEAR | cv2.WARP_INVERSE_MAP,
            borderMode=cv2.BORDER_REPLICATE,
        )
        blob = cv2.dnn.blobFromImage(crop, scalefactor=1.0 / 255.0, swapRB=True)
        self._net.setInput(blob)
        raw, flag = self._net.forward([self._points_out, self._flag_out])
        points = np.asarray(raw, np.float32).reshape(N_LANDMARKS, 3) * np.float32(scale)
        points[:, 0] += np.float32(left)
        points[:, 1] += np.float32(top)
        return points, _sigmoid(float(np.asarray(flag).reshape(-1)[0]))

    def __repr__(self) -> str:
        return f"FaceMesh(model_path={str(self.model_path)!r}, margin={self.margin})"


def _load_face_mesh(path: Path) -> tuple[cv2.dnn.Net, str, str]:
    """Read the network and find its landmark and face-flag outputs by their sizes."""
    require_model_file(path, "Face Mesh model", _HOW_TO_PROVIDE)
    try:
        net = cv2.dnn.readNetFromTFLite(str(path))
        names = list(net.getUnconnectedOutLayersNames())
        net.setInput(np.zeros((1, 3, INPUT_SIZE, INPUT_SIZE), np.float32))
        outs = net.forward(names)
    except cv2.error as exc:
        raise ModelError(
            f"Face Mesh model {path} is not a readable TFLite model; " + _HOW_TO_PROVIDE
        ) from exc
    sizes = {name: int(np.size(out)) for name, out in zip(names, outs, strict=True)}
    points = [n for n, size in sizes.items() if size == N_LANDMARKS * 3]
    flags = [n for n, size in sizes.items() if size == 1]
    if len(points) != 1 or len(flags) != 1:
        raise ModelError(
            f"Face Mesh model {path} has outputs of sizes {sorted(sizes.values())}, not "
            f"{N_LANDMARKS * 3} landmark values and one face flag; " + _HOW_TO_PROVIDE
        )
    return net, points[0], flags[0]


def eye_aspect_ratio(points: np.ndarray) -> float:
    """Eye aspect ratio (Soukupová & Čech, CVWW 2016), the mean over both eyes.

    For each eye, with its six points p1..p6 (:data:`RIGHT_EYE`, :data:`LEFT_EYE`)::

        EAR = (|p2 - p6| + |p3 - p5|) / (2 |p1 - p4|)

    Parameters
    ----------
    points : np.ndarray
        ``(468, 2)`` or ``(468, 3)`` Face Mesh landmarks (only ``x, y`` are used).

    Returns
    -------
    float
        About 0.2-0.35 for open eyes, near 0 for closed ones.

    Raises
    ------
    ValueError
        When ``points`` has the wrong shape or an eye's corners coincide.

    Examples
    --------
    >>> pts = np.zeros((468, 2))
    >>> for idx in (RIGHT_EYE, LEFT_EYE):
    ...     pts[list(idx)] = [[0, 0], [1, -1], [2, -1], [3, 0], [2, 1], [1, 1]]
    >>> round(eye_aspect_ratio(pts), 3)
    0.667
    """
    pts = np.asarray(points, np.float64)
    if pts.ndim != 2 or pts.shape[0] != N_LANDMARKS or pts.shape[1] not in (2, 3):
        raise ValueError(
            f"eye_aspect_ratio: expected ({N_LANDMARKS}, 2) or ({N_LANDMARKS}, 3) Face Mesh "
            f"points, got shape {pts.shape}"
        )
    eyes = pts[np.array([RIGHT_EYE, LEFT_EYE]), :2]  # (2 eyes, 6 points, xy)
    p1, p2, p3, p4, p5, p6 = (eyes[:, k] for k in range(6))
    width = np.linalg.norm(p1 - p4, axis=1)
    if np.any(width <= 0):
        raise ValueError("eye_aspect_ratio: an eye's corner points coincide")
    height = np.linalg.norm(p2 - p6, axis=1) + np.linalg.norm(p3 - p5, axis=1)
    return float(np.mean(height / (2.0 * width)))
