"""The fused per-video decision on another person's videos (the issue's cross-person check)."""

from pathlib import Path

import cv2
import pytest

from livetrack.detect.faces import build_face_detector
from livetrack.liveness.detector import LivenessMonitor
from livetrack.liveness.landmarks import FaceMesh
from livetrack.liveness.texture import train_texture


@pytest.fixture(scope="module")
def texture(crops_a):
    return train_texture(crops_a.images, crops_a.labels, seed=0)


def _monitor_video(path: Path, classifier) -> LivenessMonitor:
    monitor = LivenessMonitor(classifier, build_face_detector("yunet"), face_mesh=FaceMesh(),
                              fps=15.0)
    cap = cv2.VideoCapture(str(path))
    index = 0
    while True:
        ok, frame = cap.read()
        if not ok:
            break
        monitor.process(frame, index, index / 15.0)
        index += 1
    cap.release()
    return monitor


@pytest.mark.slow
@pytest.mark.parametrize("use_classifier", [True, False], ids=["texture+cues", "cues-only"])
def test_fused_verdict_is_right_for_both_videos_of_another_person(shared_data, texture,
                                                                  use_classifier):
    videos = shared_data / "liveness" / "videos_b"
    classifier = texture if use_classifier else None
    real = _monitor_video(videos / "real.mov", classifier)
    fake = _monitor_video(videos / "fake.mp4", classifier)
    assert real.verdict() == "real"
    assert fake.verdict() == "fake"
    # the phone-screen face (the longest track of fake.mp4) is judged fake over most frames
    phone = max(fake.tracks(), key=lambda t: t.frames)
    assert phone.label == "fake" and phone.votes["fake"] > 0.8 * phone.frames
    (only,) = [t for t in real.tracks() if t.frames >= 10]
    assert only.label == "real"
