from pathlib import Path

import cv2
import numpy as np
import pytest

from livetrack.errors import ConfigError, SourceError
from livetrack.liveness.gather import gather_faces


@pytest.fixture(scope="module")
def face_clip(shared_data: Path, tmp_path_factory) -> Path:
    """Eight frames: the real sample face drifting over a grey background, then two without it."""
    face = cv2.imread(str(shared_data / "liveness" / "samples_c" / "image_T1.jpg"))
    face = cv2.resize(face, (240, 320))
    path = tmp_path_factory.mktemp("clip") / "clip.avi"
    writer = cv2.VideoWriter(str(path), cv2.VideoWriter_fourcc(*"MJPG"), 10, (480, 360))
    for k in range(10):
        frame = np.full((360, 480, 3), 90, np.uint8)
        if k < 8:
            frame[20:340, 20 + 20 * k:260 + 20 * k] = face
        writer.write(frame)
    writer.release()
    return path


def test_gather_writes_the_largest_face_per_frame(face_clip, tmp_path):
    s = gather_faces(str(face_clip), tmp_path, "real", confidence=0.5)
    crops = sorted((tmp_path / "real").glob("*.png"))
    assert s.frames == 10 and s.examined == 10
    assert s.written == len(crops) == 8  # the two empty frames give none
    assert crops[0].name == "clip_000000.png"
    for path in crops:
        crop = cv2.imread(str(path))
        assert 80 < crop.shape[0] < 330 and 60 < crop.shape[1] < 250
    # a re-run replaces its own crops, a skip examines fewer frames
    s = gather_faces(str(face_clip), tmp_path, "real", skip=3, start=1, end=9)
    assert s.examined == 3 and s.written == 3
    assert len(list((tmp_path / "real").glob("*.png"))) == 8


def test_gather_on_the_real_video(shared_data, tmp_path):
    video = shared_data / "liveness" / "videos_b" / "real.mov"
    s = gather_faces(str(video), tmp_path, "real", skip=4, end=20)
    assert s.examined == 5 and s.written == 5


def test_gather_bad_arguments_and_sources(face_clip, tmp_path):
    with pytest.raises(ConfigError, match="--label"):
        gather_faces(str(face_clip), tmp_path, "spoof")
    with pytest.raises(ConfigError, match="--skip"):
        gather_faces(str(face_clip), tmp_path, "fake", skip=0)
    with pytest.raises(ConfigError, match="--confidence"):
        gather_faces(str(face_clip), tmp_path, "fake", confidence=2)
    with pytest.raises(SourceError, match="nope.mp4"):
        gather_faces(str(tmp_path / "nope.mp4"), tmp_path, "fake")
