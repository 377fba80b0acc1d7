"""Tests of livetrack.liveness.landmarks: Face Mesh on a real face, EAR on hand-made eyes."""

from __future__ import annotations

from pathlib import Path

import cv2
import numpy as np
import pytest

from livetrack.errors import ModelError
from livetrack.liveness.landmarks import (
    FACE_MESH_ENV,
    LEFT_EYE,
    N_LANDMARKS,
    RIGHT_EYE,
    FaceMesh,
    default_face_mesh_path,
    eye_aspect_ratio,
)
from livetrack.paths import DATA_ENV


@pytest.fixture(scope="module")
def mesh(shared_data: Path) -> FaceMesh:
    path = shared_data / "models" / "mediapipe" / "face_landmark.tflite"
    if not path.is_file():
        pytest.skip(f"Face Mesh model not found at {path}")
    return FaceMesh(path)


@pytest.fixture(scope="module")
def real_face(shared_data: Path):
    """image_T1.jpg, YuNet's face box and its five keypoints."""
    from livetrack.detect.faces import YuNetFaceDetector

    model = shared_data / "models" / "yunet" / "face_detection_yunet_2026may.onnx"
    image = cv2.imread(str(shared_data / "liveness" / "samples_c" / "image_T1.jpg"))
    if image is None or not model.is_file():
        pytest.skip("image_T1.jpg or the YuNet model is missing from the shared data")
    faces = YuNetFaceDetector(model).detect(image)
    assert len(faces) == 1
    return image, faces.xyxy[0], faces.keypoints[0]


def test_landmarks_on_real_face(mesh, real_face):
    image, box, keypoints = real_face
    points, score = mesh.landmarks(image, box)
    assert points.shape == (N_LANDMARKS, 3) and points.dtype == np.float32
    assert score > 0.9
    x1, y1, x2, y2 = box
    inside = (points[:, 0] >= x1) & (points[:, 0] <= x2) & (points[:, 1] >= y1) & (points[:, 1] <= y2)
    assert inside.mean() > 0.9  # measured 0.96: the jaw line grazes YuNet's box
    width = x2 - x1
    # YuNet's keypoints 0 and 1 are the right and left eye; the mean of each eye's six points
    for indices, k in ((RIGHT_EYE, 0), (LEFT_EYE, 1)):
        centre = points[list(indices), :2].mean(axis=0)
        assert np.linalg.norm(centre - keypoints[k]) < 0.1 * width  # measured 0.02 and 0.03
    ear = eye_aspect_ratio(points)
    assert 0.2 < ear < 0.45  # measured 0.325 on these open eyes


def test_no_face_gives_low_score(mesh):
    plain = np.full((480, 640, 3), 127, np.uint8)
    noise = np.random.default_rng(0).integers(0, 256, (480, 640, 3), dtype=np.uint8)
    box = np.array([100, 100, 300, 350])
    for image in (plain, noise):
        _, score = mesh.landmarks(image, box)
        assert 0.0 <= score < 0.1


def test_coordinates_follow_translation_and_scale(mesh, real_face):
    image, box, _ = real_face
    points, _ = mesh.landmarks(image, box)
    padded = cv2.copyMakeBorder(image, 50, 0, 30, 0, cv2.BORDER_CONSTANT)
    shifted, _ = mesh.landmarks(padded, box + np.array([30, 50, 30, 50], np.float32))
    np.testing.assert_allclose(shifted, points + np.array([30, 50, 0], np.float32), atol=0.01)
    big = cv2.resize(image, None, fx=2, fy=2, interpolation=cv2.INTER_LINEAR)
    doubled, _ = mesh.landmarks(big, box * 2)
    # resampling changes the crop slightly: measured at most 1.9 px on a 340 px face
    np.testing.assert_allclose(doubled[:, :2], points[:, :2] * 2, atol=0.02 * 2 * (box[2] - box[0]))


def test_face_at_frame_edge_and_gray(mesh, real_face):
    image, box, _ = real_face
    points, _ = mesh.landmarks(image, box)
    cut = image[:, 150:]  # the crop square now leaves the frame: border replicated
    edge, score = mesh.landmarks(cut, box - np.array([150, 0, 150, 0], np.float32))
    assert score > 0.9
    assert np.abs(edge[:, :2] + np.array([150, 0]) - points[:, :2]).max() < 8  # measured 3.8
    gray, score = mesh.landmarks(cv2.cvtColor(image, cv2.COLOR_BGR2GRAY), box)
    assert score > 0.9 and np.abs(gray[:, :2] - points[:, :2]).max() < 5  # measured 1.5


def test_empty_box_raises(mesh):
    with pytest.raises(ValueError, match="no area"):
        mesh.landmarks(np.zeros((100, 100, 3), np.uint8), np.array([10, 10, 10, 40]))


def _eyes(open_height: float, closed_height: float) -> np.ndarray:
    """Landmarks with a 30 px wide right eye of lid gap ``open_height`` and a left one of ``closed_height``."""
    pts = np.zeros((N_LANDMARKS, 3))

    def eye(x0: float, gap: float) -> np.ndarray:
        # p1 corner, p2 p3 upper lid, p4 corner, p5 p6 lower lid
        return np.array(
            [[x0, 0], [x0 + 10, -gap / 2], [x0 + 20, -gap / 2], [x0 + 30, 0],
             [x0 + 20, gap / 2], [x0 + 10, gap / 2]]
        )

    pts[list(RIGHT_EYE), :2] = eye(0, open_height)
    pts[list(LEFT_EYE), :2] = eye(60, closed_height)[[3, 2, 1, 0, 5, 4]]  # mirrored: p1 is inner
    return pts


def test_ear_math_open_and_closed():
    open_ear = eye_aspect_ratio(_eyes(10, 10))
    assert open_ear == pytest.approx(10 / 30)  # (10 + 10) / (2 * 30)
    closed_ear = eye_aspect_ratio(_eyes(1, 1))
    assert closed_ear == pytest.approx(1 / 30)
    assert open_ear / closed_ear == pytest.approx(10)
    # one eye open, one closed: the mean of the two
    assert eye_aspect_ratio(_eyes(10, 1)) == pytest.approx((10 / 30 + 1 / 30) / 2)
    # only x, y count; 2-column input works too
    assert eye_aspect_ratio(_eyes(10, 10)[:, :2]) == pytest.approx(open_ear)


def test_ear_rejects_bad_input():
    with pytest.raises(ValueError, match="468"):
        eye_aspect_ratio(np.zeros((68, 2)))
    with pytest.raises(ValueError, match="coincide"):
        eye_aspect_ratio(np.zeros((N_LANDMARKS, 2)))


def test_eye_indices():
    assert len(RIGHT_EYE) == len(LEFT_EYE) == 6
    assert len(set(RIGHT_EYE) | set(LEFT_EYE)) == 12


def test_missing_and_garbage_model_raise_model_error(tmp_path):
    missing = tmp_path / "face_landmark.tflite"
    with pytest.raises(ModelError) as info:
        FaceMesh(missing)
    message = str(info.value)
    assert str(missing) in message and "\n" not in message
    assert "--face-mesh" in message and FACE_MESH_ENV in message
    garbage = tmp_path / "garbage.tflite"
    garbage.write_bytes(b"not a tflite flatbuffer" * 50)
    with pytest.raises(ModelError, match="garbage.tflite"):
        FaceMesh(garbage)


def test_other_tflite_model_is_rejected(shared_data):
    iris = shared_data / "models" / "mediapipe" / "iris_landmark.tflite"
    if not iris.is_file():
        pytest.skip(f"{iris} is absent")
    with pytest.raises(ModelError, match="iris_landmark.tflite"):
        FaceMesh(iris)


def test_default_path(tmp_path, monkeypatch, shared_data):
    monkeypatch.delenv(FACE_MESH_ENV, raising=False)
    found = default_face_mesh_path()
    assert found is not None and found.name == "face_landmark.tflite"
    monkeypatch.setenv(FACE_MESH_ENV, str(tmp_path / "x.tflite"))
    assert default_face_mesh_path() == tmp_path / "x.tflite"
    with pytest.raises(ModelError, match="x.tflite"):
        FaceMesh()
    monkeypatch.delenv(FACE_MESH_ENV)
    monkeypatch.setenv(DATA_ENV, str(tmp_path))
    assert default_face_mesh_path() is None
    with pytest.raises(ModelError, match=FACE_MESH_ENV):
        FaceMesh()
