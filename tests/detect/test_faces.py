"""Tests of livetrack.detect.faces.

"Rendered" scenes paste the real face of ``samples_c/image_T1.jpg`` at a known
position and scale onto a synthetic background (``livetrack.synth``), so the
face box is known exactly: YuNet's box on the source image, moved and scaled
with the paste.  Measured floors (YuNet IoU 0.86-0.98, Haar 0.72 against the
YuNet-style box: Haar's boxes are square and lower) are set with a margin.
"""

from __future__ import annotations

from pathlib import Path

import cv2
import numpy as np
import pytest

from livetrack.detect.faces import (
    FACE_DETECTORS,
    FACE_MODEL_ENV,
    HaarFaceDetector,
    YuNetFaceDetector,
    build_face_detector,
    crop_face,
    default_yunet_path,
    haar_score,
    largest_face,
)
from livetrack.errors import ConfigError, ModelError
from livetrack.paths import DATA_ENV
from livetrack.synth import SyntheticScene
from livetrack.types import Detections

H, W = 480, 640
#: the part of image_T1.jpg (640 high, 480 wide) pasted: the face with some hair and shoulders
PATCH = (60, 40, 420, 440)  # x1, y1, x2, y2


def _iou(a: np.ndarray, b: np.ndarray) -> float:
    x1, y1 = max(a[0], b[0]), max(a[1], b[1])
    x2, y2 = min(a[2], b[2]), min(a[3], b[3])
    inter = max(0.0, x2 - x1) * max(0.0, y2 - y1)
    union = (a[2] - a[0]) * (a[3] - a[1]) + (b[2] - b[0]) * (b[3] - b[1]) - inter
    return float(inter / union)


@pytest.fixture(scope="module")
def yunet(shared_data: Path) -> YuNetFaceDetector:
    path = shared_data / "models" / "yunet" / "face_detection_yunet_2026may.onnx"
    if not path.is_file():
        pytest.skip(f"YuNet model not found at {path}")
    return YuNetFaceDetector(path)


@pytest.fixture(scope="module")
def haar() -> HaarFaceDetector:
    return HaarFaceDetector()


@pytest.fixture(scope="module")
def samples(shared_data: Path) -> dict[str, np.ndarray]:
    folder = shared_data / "liveness" / "samples_c"
    images = {p.stem: cv2.imread(str(p)) for p in sorted(folder.glob("image_*.jpg"))}
    if len(images) != 3:
        pytest.skip(f"liveness samples not found in {folder}")
    return images


@pytest.fixture(scope="module")
def background() -> np.ndarray:
    """A textured synthetic scene background with no face in it."""
    _, truth = SyntheticScene(width=W, height=H, n_objects=1, seed=3, empty_frames=5).render(0)
    return truth.background.copy()


@pytest.fixture(scope="module")
def face_source(samples: dict[str, np.ndarray], yunet: YuNetFaceDetector):
    """The patch to paste and its face box in patch coordinates (YuNet's on the source)."""
    image = samples["image_T1"]
    faces = yunet.detect(image)
    assert len(faces) == 1
    x1, y1, x2, y2 = PATCH
    box = faces.xyxy[0] - np.array([x1, y1, x1, y1], np.float32)
    return image[y1:y2, x1:x2], box


def _render(background, face_source, placements):
    """Paste the face at ``(scale, x, y)`` placements; return the image and the face boxes."""
    patch, box = face_source
    canvas = background.copy()
    boxes = []
    for scale, x, y in placements:
        p = cv2.resize(patch, None, fx=scale, fy=scale, interpolation=cv2.INTER_AREA)
        canvas[y : y + p.shape[0], x : x + p.shape[1]] = p
        boxes.append(box * scale + np.array([x, y, x, y], np.float32))
    return canvas, np.array(boxes)


PLACEMENTS = [(0.3, 40, 30), (0.5, 60, 40), (0.8, 300, 60), (0.6, 400, 200)]


@pytest.mark.parametrize("placement", PLACEMENTS)
def test_yunet_finds_rendered_face(background, face_source, yunet, placement):
    image, boxes = _render(background, face_source, [placement])
    faces = yunet.detect(image)
    assert len(faces) == 1
    assert _iou(faces.xyxy[0], boxes[0]) > 0.75
    assert 0.6 <= faces.score[0] <= 1.0
    assert faces.class_id.tolist() == [0]
    assert faces.keypoints is not None and faces.keypoints.shape == (1, 5, 2)


@pytest.mark.parametrize("placement", PLACEMENTS[1:3])
def test_haar_finds_rendered_face(background, face_source, haar, placement):
    image, boxes = _render(background, face_source, [placement])
    faces = haar.detect(image)
    assert len(faces) == 1
    assert _iou(faces.xyxy[0], boxes[0]) > 0.55
    assert 0.0 <= faces.score[0] <= 1.0
    assert faces.keypoints is None


def test_two_faces_sorted_by_score_and_largest(background, face_source, yunet):
    image, boxes = _render(background, face_source, [(0.3, 40, 30), (0.8, 300, 60)])
    faces = yunet.detect(image)
    assert len(faces) == 2
    assert np.all(np.diff(faces.score) <= 0)
    big = largest_face(faces)
    assert big is not None and _iou(faces.xyxy[big], boxes[1]) > 0.75


def test_yunet_keypoint_order(face_source, background, yunet):
    """Right eye (image left), left eye, nose, right and left mouth corner, as YuNet returns them."""
    image, boxes = _render(background, face_source, [(0.8, 300, 60)])
    kp = yunet.detect(image).keypoints[0]
    x1, y1, x2, y2 = boxes[0]
    assert np.all((kp[:, 0] > x1) & (kp[:, 0] < x2) & (kp[:, 1] > y1) & (kp[:, 1] < y2))
    right_eye, left_eye, nose, mouth_r, mouth_l = kp
    assert right_eye[0] < left_eye[0] and mouth_r[0] < mouth_l[0]
    assert max(right_eye[1], left_eye[1]) < nose[1] < min(mouth_r[1], mouth_l[1])


def test_no_face_on_background_noise_or_plain(background, yunet, haar):
    noise = np.random.default_rng(0).integers(0, 256, (H, W, 3), dtype=np.uint8)
    plain = np.full((H, W, 3), 127, np.uint8)
    for image in (background, noise, plain):
        for detector in (yunet, haar):
            faces = detector.detect(image)
            assert len(faces) == 0
            assert faces.xyxy.shape == (0, 4)
    assert yunet.detect(plain).keypoints.shape == (0, 5, 2)


def test_haar_needs_no_model_file_and_rejects_plain_gray(haar):
    assert len(haar.detect(np.full((H, W), 90, np.uint8))) == 0


def test_downscale_maps_boxes_back(background, face_source, yunet):
    """A 2x frame detected at 640 gives the 1x frame's boxes, doubled."""
    image, _ = _render(background, face_source, [(0.5, 60, 40)])
    small = yunet.detect(image)
    big = yunet.detect(cv2.resize(image, None, fx=2, fy=2, interpolation=cv2.INTER_CUBIC))
    assert len(small) == len(big) == 1
    np.testing.assert_allclose(big.xyxy, small.xyxy * 2, atol=1.5)
    np.testing.assert_allclose(big.keypoints, small.keypoints * 2, atol=1.5)


def test_downscale_close_to_full_size_on_real_frame(shared_data, yunet):
    video = shared_data / "liveness" / "videos_b" / "real.mov"
    cap = cv2.VideoCapture(str(video))
    ok, frame = cap.read()
    cap.release()
    if not ok:
        pytest.skip(f"cannot read {video}")
    full = YuNetFaceDetector(yunet.model_path, max_side=0).detect(frame)
    fast = yunet.detect(frame)  # 960x540 is detected at 640x360
    assert len(full) == len(fast) == 1
    # YuNet's box itself moves a little with scale: measured 5.5 px on a 165 px face
    assert np.abs(full.xyxy - fast.xyxy).max() < 0.06 * (full.xyxy[0, 2] - full.xyxy[0, 0])
    assert _iou(full.xyxy[0], fast.xyxy[0]) > 0.9


def test_yunet_one_face_on_each_sample_and_video_frame(shared_data, samples, yunet):
    for name, image in samples.items():
        faces = yunet.detect(image)
        assert len(faces) == 1, name
        assert faces.score[0] > 0.8
        h, w = image.shape[:2]
        assert np.all(faces.xyxy[:, [0, 2]] <= w) and np.all(faces.xyxy >= 0)
    cap = cv2.VideoCapture(str(shared_data / "liveness" / "videos_b" / "real.mov"))
    ok, frame = cap.read()
    cap.release()
    assert ok
    assert len(yunet.detect(frame)) == 1


def test_gray_input(samples, yunet, haar):
    gray = cv2.cvtColor(samples["image_T1"], cv2.COLOR_BGR2GRAY)
    assert len(yunet.detect(gray)) == 1
    assert len(haar.detect(gray)) >= 1


def test_boxes_clipped_to_image(samples, yunet):
    image = samples["image_T1"][:300, :250]  # the face runs off the right and bottom edges
    faces = yunet.detect(image)
    assert len(faces) == 1
    assert faces.xyxy[0, 2] == 250 and faces.xyxy[0, 3] == 300  # YuNet's raw box: 260 x 318


def test_bad_image_is_rejected(yunet):
    with pytest.raises(ModelError, match="uint8"):
        yunet.detect(np.zeros((10, 10, 3), np.float32))


def test_haar_score_monotone_in_unit_range():
    s = haar_score(np.array([-5.0, 0.0, 3.5, 7.0, 50.0]))
    assert s.dtype == np.float32 and np.all(np.diff(s) > 0)
    assert s[2] == pytest.approx(0.5) and 0 <= s[0] and s[-1] <= 1


def test_largest_face():
    assert largest_face(Detections.empty()) is None
    faces = Detections(np.array([[0, 0, 10, 10], [0, 0, 30, 2], [5, 5, 20, 20]]), [0.9, 0.8, 0.7])
    assert largest_face(faces) == 2


def test_crop_face_copy_margin_and_clipping():
    image = np.arange(100 * 120, dtype=np.int32).reshape(100, 120) % 251
    image = image.astype(np.uint8)
    crop = crop_face(image, np.array([10, 20, 30, 60]))
    np.testing.assert_array_equal(crop, image[20:60, 10:30])
    crop[:] = 0
    assert image[20:60, 10:30].any()  # a copy, not a view
    assert crop_face(image, np.array([10, 20, 30, 60]), margin=0.5).shape == (80, 40)
    edge = crop_face(image, np.array([-10.0, 90.0, 15.5, 130.0]), margin=0.1)
    assert edge.shape == (14, 19)  # x: 0..ceil(15.5 + 2.55), y: floor(90 - 4)..100
    color = crop_face(np.zeros((50, 50, 3), np.uint8), np.array([1, 1, 5, 5]))
    assert color.shape == (4, 4, 3)


@pytest.mark.parametrize("box", [[10, 10, 10, 20], [200, 10, 230, 20], [20, 10, 10, 30]])
def test_crop_face_empty_box_raises(box):
    with pytest.raises(ValueError, match="no pixel"):
        crop_face(np.zeros((50, 100), np.uint8), np.array(box))


def test_missing_model_raises_model_error_naming_path(tmp_path):
    path = tmp_path / "nope.onnx"
    with pytest.raises(ModelError) as info:
        YuNetFaceDetector(path)
    message = str(info.value)
    assert str(path) in message and "\n" not in message
    assert "--face-model" in message and FACE_MODEL_ENV in message and "haar" in message
    with pytest.raises(ModelError, match="nope.onnx"):
        build_face_detector("auto", model_path=path)


def test_garbage_model_raises_model_error_naming_path(tmp_path):
    path = tmp_path / "garbage.onnx"
    path.write_bytes(b"this is not an onnx model\n" * 40)
    with pytest.raises(ModelError) as info:
        build_face_detector("yunet", model_path=path)
    assert str(path) in str(info.value) and "\n" not in str(info.value)
    with pytest.raises(ModelError, match="folder"):
        YuNetFaceDetector(tmp_path)


def test_default_path_env_and_auto_fallback(tmp_path, monkeypatch, shared_data):
    monkeypatch.setenv(FACE_MODEL_ENV, str(tmp_path / "env.onnx"))
    assert default_yunet_path() == tmp_path / "env.onnx"
    with pytest.raises(ModelError, match="env.onnx"):
        build_face_detector()  # auto with an explicit but missing model: an error, not Haar
    monkeypatch.delenv(FACE_MODEL_ENV)
    found = default_yunet_path()
    assert found is not None and found.suffix == ".onnx"
    assert isinstance(build_face_detector(), YuNetFaceDetector)
    monkeypatch.setenv(DATA_ENV, str(tmp_path))  # a data folder without models
    assert default_yunet_path() is None
    assert isinstance(build_face_detector("auto"), HaarFaceDetector)
    with pytest.raises(ModelError, match=FACE_MODEL_ENV):
        build_face_detector("yunet")


def test_unknown_name_and_bad_parameter_raise_config_error():
    with pytest.raises(ConfigError) as info:
        build_face_detector("retinaface")
    assert all(name in str(info.value) for name in ("auto", "yunet", "haar"))
    with pytest.raises(ConfigError, match="confidence|min_score"):
        build_face_detector("haar", confidence=1.5)


def test_confidence_reaches_detectors(shared_data):
    assert build_face_detector("haar", confidence=0.4).min_score == 0.4
    assert build_face_detector("yunet", confidence=0.8).confidence == 0.8


def test_registry_describes_both():
    assert FACE_DETECTORS.names() == ["yunet", "haar"]
    yunet_params = {p.name: p for p in FACE_DETECTORS.describe("yunet")}
    assert yunet_params["confidence"].default == 0.6 and yunet_params["max_side"].doc
    haar_params = {p.name for p in FACE_DETECTORS.describe("haar")}
    assert {"scale_factor", "min_neighbors", "min_size", "max_side"} <= haar_params
    assert FACE_DETECTORS.summary("haar")
