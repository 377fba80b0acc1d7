"""MiniFASNet: the context-patch geometry, one-line model errors, the context path of the
judge, and the pretrained pair on a subsample of the four liveness videos of two people."""

from pathlib import Path

import cv2
import numpy as np
import pytest

from livetrack.errors import ModelError
from livetrack.liveness.detector import score_faces
from livetrack.liveness.minifasnet import (
    MINIFASNET_ENV,
    MODELS,
    MiniFASNetClassifier,
    context_box,
    context_patch,
    default_minifasnet_dir,
)

# --------------------------------------------------------------------------- geometry


@pytest.mark.parametrize("box, scale, size, expected", [
    # room around the box: scaled about its centre
    ((400, 200, 500, 320), 2.7, (960, 540), (315, 98, 585, 422)),
    ((400, 200, 500, 320), 4.0, (960, 540), (250, 20, 650, 500)),
    # leaves the frame at the top: shifted down by what sticks out, same size
    ((400, 10, 500, 130), 2.7, (960, 540), (315, 0, 585, 324)),
    # leaves the frame at the left and at the bottom: shifted right and up
    ((5, 400, 105, 520), 2.7, (960, 540), (0, 215, 270, 539)),
    # right edge: the right side ends on the last column
    ((900, 200, 955, 260), 4.0, (960, 540), (739, 110, 959, 350)),
    # 4x the box is taller than the frame: the factor drops to (540 - 1) / 150
    ((400, 200, 500, 350), 4.0, (960, 540), (270, 0, 629, 539)),
])
def test_context_box_known_boxes(box, scale, size, expected):
    assert context_box(box, scale, *size) == expected


def test_context_box_keeps_the_aspect_and_stays_inside():
    rng = np.random.default_rng(0)
    for _ in range(500):
        w, h = int(rng.integers(60, 1000)), int(rng.integers(60, 1000))
        bw, bh = rng.uniform(10, w / 2), rng.uniform(10, h / 2)
        x, y = rng.uniform(-bw / 2, w - bw / 2), rng.uniform(-bh / 2, h - bh / 2)
        scale = float(rng.choice([2.7, 4.0]))
        left, top, right, bottom = context_box((x, y, x + bw, y + bh), scale, w, h)
        assert 0 <= left <= right <= w - 1 and 0 <= top <= bottom <= h - 1
        factor = min((h - 1) / bh, (w - 1) / bw, scale)
        # the same factor on both sides (integer truncation moves each edge by < 1 px)
        assert abs((right - left) - factor * bw) <= 2 and abs((bottom - top) - factor * bh) <= 2
        if factor < scale:  # reduced: the patch spans the frame in the limiting direction
            assert right - left >= w - 3 or bottom - top >= h - 3


def test_context_patch_is_the_resized_frame_patch():
    image = np.random.default_rng(1).integers(0, 256, (540, 960, 3), np.uint8)
    patch = context_patch(image, (5, 400, 105, 520), 2.7)
    assert patch.shape == (80, 80, 3) and patch.dtype == np.uint8
    expected = cv2.resize(image[215:540, 0:271], (80, 80))
    np.testing.assert_array_equal(patch, expected)


# --------------------------------------------------------------------------- errors


def _one_line(exc: pytest.ExceptionInfo) -> str:
    text = str(exc.value)
    assert "\n" not in text
    return text


def test_missing_folder_and_file_are_one_line_model_errors(tmp_path):
    with pytest.raises(ModelError) as exc:
        MiniFASNetClassifier(tmp_path / "absent")
    assert str(tmp_path / "absent") in _one_line(exc) and "not found" in str(exc.value)
    (tmp_path / "empty").mkdir()
    with pytest.raises(ModelError) as exc:
        MiniFASNetClassifier(tmp_path / "empty")
    text = _one_line(exc)
    assert str(tmp_path / "empty" / "MiniFASNetV2.onnx") in text and "--model PATH" in text
    with pytest.raises(ModelError, match="choose one or both of MiniFASNetV2, MiniFASNetV1SE"):
        MiniFASNetClassifier(tmp_path / "empty", models=["MiniFASNetV3"])


@pytest.mark.parametrize("payload", [b"", b"not an onnx file\n" * 50, bytes(range(256)) * 20],
                         ids=["empty", "text", "bytes"])
def test_corrupt_onnx_is_a_one_line_model_error(tmp_path, payload):
    (tmp_path / "MiniFASNetV2.onnx").write_bytes(payload)
    with pytest.raises(ModelError) as exc:
        MiniFASNetClassifier(tmp_path, models=["MiniFASNetV2"])
    text = _one_line(exc)
    assert str(tmp_path / "MiniFASNetV2.onnx") in text and "not a readable MiniFASNet" in text


def test_another_network_is_refused(tmp_path, shared_data):
    yunet = sorted((shared_data / "models" / "yunet").glob("*.onnx"))
    if not yunet:
        pytest.skip(f"no YuNet model under {shared_data / 'models' / 'yunet'}")
    (tmp_path / "MiniFASNetV1SE.onnx").write_bytes(yunet[-1].read_bytes())
    with pytest.raises(ModelError) as exc:
        MiniFASNetClassifier(tmp_path, models="MiniFASNetV1SE")
    assert str(tmp_path / "MiniFASNetV1SE.onnx") in _one_line(exc)


def test_default_folder_follows_the_environment(monkeypatch, tmp_path):
    monkeypatch.setenv(MINIFASNET_ENV, str(tmp_path))
    assert default_minifasnet_dir() == tmp_path
    monkeypatch.delenv(MINIFASNET_ENV)
    assert default_minifasnet_dir().parts[-2:] == ("models", "minifasnet")


def test_cli_missing_model_is_one_line_exit_2(monkeypatch, tmp_path, capsys):
    from livetrack.cli import main

    monkeypatch.setenv(MINIFASNET_ENV, str(tmp_path))
    code = main(["liveness", "run", "synth", "--model", "minifasnet", "--face-detector", "haar",
                 "--no-blinks", "--max-frames", "1", "--quiet"])
    err = capsys.readouterr().err.strip()
    assert code == 2 and "\n" not in err
    assert err.startswith("livetrack: error: MiniFASNet model") and "MiniFASNetV2.onnx" in err


# --------------------------------------------------------------------------- the context path


class _ContextStub:
    """Records what the judge hands a context classifier."""

    def __init__(self):
        self.calls = []

    def predict_real_frame(self, image, boxes):
        self.calls.append((image.shape, np.asarray(boxes).copy()))
        return np.full(len(boxes), 0.25)


class _CropStub:
    def __init__(self):
        self.shapes = []

    def predict_real(self, crops):
        self.shapes += [c.shape for c in crops]
        return np.full(len(crops), 0.75)


def test_score_faces_gives_a_context_classifier_the_frame_and_others_the_crops():
    image = np.zeros((120, 200, 3), np.uint8)
    boxes = np.array([[10, 20, 50, 80], [100, 10, 130, 40]], np.float32)
    ctx, crop = _ContextStub(), _CropStub()
    np.testing.assert_array_equal(score_faces(ctx, image, boxes), [0.25, 0.25])
    (shape, seen), = ctx.calls
    assert shape == (120, 200, 3)
    np.testing.assert_array_equal(seen, boxes)
    np.testing.assert_array_equal(score_faces(crop, image, boxes), [0.75, 0.75])
    assert crop.shapes == [(60, 40, 3), (30, 30, 3)]


def test_the_monitor_hands_the_whole_frame_to_a_context_classifier():
    from livetrack.liveness.detector import LivenessMonitor
    from livetrack.types import Detections

    class OneFace:
        name = "stub"

        def detect(self, image):
            return Detections(np.array([[60, 40, 120, 110]], np.float32),
                              np.array([0.9], np.float32), np.zeros(1, np.int32))

    ctx = _ContextStub()
    monitor = LivenessMonitor(ctx, OneFace(), min_frames=1, tracker_params={"backend": "numpy"})
    image = np.random.default_rng(2).integers(0, 256, (180, 240, 3), np.uint8)
    for i in range(4):
        faces, _ = monitor.process(image, i)
    assert ctx.calls and all(shape == (180, 240, 3) for shape, _ in ctx.calls)
    assert faces and faces[0].p_real == 0.25


# --------------------------------------------------------------------------- the real networks


@pytest.fixture(scope="module")
def model_dir(shared_data: Path) -> Path:
    folder = shared_data / "models" / "minifasnet"
    if not all((folder / m.file).is_file() for m in MODELS.values()):
        pytest.skip(f"MiniFASNet ONNX files not found under {folder}")
    return folder


@pytest.fixture(scope="module")
def pair(model_dir: Path) -> MiniFASNetClassifier:
    return MiniFASNetClassifier(model_dir)


def test_batch_single_crop_and_one_network(pair, model_dir):
    image = np.random.default_rng(3).integers(0, 256, (300, 400, 3), np.uint8)
    boxes = np.array([[50, 60, 130, 160], [250, 100, 330, 200], [0, 0, 40, 50]], np.float32)
    soft = pair.softmax_frame(image, boxes)
    assert soft.shape == (3, 3)
    np.testing.assert_allclose(soft.sum(axis=1), 2.0, atol=1e-6)
    one_by_one = np.concatenate([pair.predict_real_frame(image, b[None]) for b in boxes])
    np.testing.assert_allclose(pair.predict_real_frame(image, boxes), one_by_one, atol=1e-5)
    np.testing.assert_array_equal(pair.predict_frame(image, boxes), soft.argmax(1) == 1)
    v2 = MiniFASNetClassifier(model_dir, models=["MiniFASNetV2"])
    p = v2.predict_real_frame(image, boxes)
    assert p.shape == (3,) and np.all((p >= 0) & (p <= 1))
    assert pair.predict_real_frame(image, np.zeros((0, 4))).shape == (0,)
    crops = pair.predict_real([image[60:160, 50:130], image])
    assert crops.shape == (2,) and np.all((crops >= 0) & (crops <= 1))
    with pytest.raises(ModelError, match="nothing to save"):
        pair.save(model_dir.parent.parent / "never_written")


def test_cli_names_resolve_to_the_pair(model_dir, monkeypatch):
    from livetrack.apps.liveness import open_classifier

    monkeypatch.setenv(MINIFASNET_ENV, str(model_dir))
    assert len(open_classifier("minifasnet").models) == 2
    assert open_classifier(model_dir).folder == model_dir


#: every 10th frame, at most this many frames with a face per video
STEP, MAX_FRAMES = 10, 40


def _subsample(path: Path, detector, pair) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Frame index, argmax verdict (True = real) and P(real) of the largest face."""
    from livetrack.detect.faces import largest_face

    cap = cv2.VideoCapture(str(path))
    index, verdict, p_real = [], [], []
    i = 0
    while len(index) < MAX_FRAMES:
        ok = cap.grab()
        if not ok:
            break
        if i % STEP == 0:
            _, frame = cap.retrieve()
            faces = detector.detect(frame)
            best = largest_face(faces)
            if best is not None:
                soft = pair.softmax_frame(frame, faces.xyxy[best:best + 1])[0]
                index.append(i)
                verdict.append(soft.argmax() == 1)
                p_real.append(soft[1] / 2)
        i += 1
    cap.release()
    return np.array(index), np.array(verdict), np.array(p_real)


# Share of frames called real (argmax of the summed softmaxes, largest YuNet face) that
# benchmarks/minifasnet_table.py measured on every frame (AMD EPYC, OpenCV 5.1.0):
# B real 0.72, B fake from frame 27 0.00, T real 0.93, T fake 0.00 -- nothing tuned on these
# videos.  This subsample (every 10th frame, <= 40 frames with a face) gave 0.85 (20 frames),
# 0.00 (7), 0.95 (40) and 0.00 (40).  The floors of the real videos (0.50, 0.75) sit about 0.2
# below the full-video shares; the ceilings of the fakes allow 1 frame of 7 and 4 of 40.
BOUNDS = {
    "videos_b/real.mov": ("real", 0.50, 1.00),
    "videos_b/fake.mp4": ("fake", 0.00, 0.15),
    "videos_t/real.mp4": ("real", 0.75, 1.00),
    "videos_t/fake.mp4": ("fake", 0.00, 0.10),
}


@pytest.mark.slow
def test_majority_right_on_the_four_videos_of_two_unseen_people(shared_data, pair):
    from livetrack.detect.faces import build_face_detector

    detector = build_face_detector("yunet")
    for video, (truth, low, high) in BOUNDS.items():
        path = shared_data / "liveness" / video
        if not path.is_file():
            pytest.skip(f"liveness video {path} not found")
        index, verdict, _ = _subsample(path, detector, pair)
        if video == "videos_b/fake.mp4":  # frames 0-26: the presenter's own face is the largest
            verdict = verdict[index >= 27]
        assert len(verdict) >= 5, video
        share = float(verdict.mean())
        assert (share > 0.5) == (truth == "real"), (video, share)
        assert low <= share <= high, (video, share)
