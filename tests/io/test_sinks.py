import os

import cv2
import numpy as np
import pytest

from livetrack.errors import SourceError
from livetrack.io.sinks import MaskFolderSink, VideoSink, ensure_dir


def test_video_appears_only_when_closed(tmp_path):
    path = tmp_path / "out.mp4"
    with VideoSink(path, fps=10) as sink:
        for i in range(5):
            sink.write(np.full((48, 64, 3), i * 40, np.uint8))
        assert not path.exists()  # still being written under a temporary name
    assert path.exists() and sink.frames == 5
    cap = cv2.VideoCapture(str(path))
    n = 0
    while cap.read()[0]:
        n += 1
    assert n == 5
    assert not [p for p in os.listdir(tmp_path) if "partial" in p]


def test_video_closed_on_error_stays_valid(tmp_path):
    path = tmp_path / "out.avi"
    with pytest.raises(RuntimeError):
        with VideoSink(path) as sink:
            sink.write(np.zeros((32, 32), np.uint8))  # gray is converted
            sink.write(np.zeros((32, 32, 3), np.uint8))
            raise RuntimeError("stream dropped")
    cap = cv2.VideoCapture(str(path))
    assert cap.read()[0]


def test_no_frames_no_file(tmp_path):
    VideoSink(tmp_path / "x.mp4").close()
    assert not (tmp_path / "x.mp4").exists()


def test_masks_written_numbered(tmp_path):
    sink = MaskFolderSink(tmp_path / "masks")
    p = sink.write(np.full((8, 8), 255, np.uint8), 0)
    assert p.name == "000001.png"
    assert cv2.imread(str(p), cv2.IMREAD_GRAYSCALE).min() == 255


def test_unwritable_folder(tmp_path):
    blocker = tmp_path / "file"
    blocker.write_text("x")
    with pytest.raises(SourceError, match="cannot write the output folder"):
        ensure_dir(blocker / "sub")
