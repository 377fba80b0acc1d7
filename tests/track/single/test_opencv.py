"""livetrack.track.single.opencv: OpenCV peers behind the SingleTracker interface."""

from __future__ import annotations

import cv2
import numpy as np
import pytest

from livetrack.errors import ConfigError
from livetrack.eval.sot import box_iou, evaluate_sot
from livetrack.track.single.opencv import (
    OpenCVCSRT,
    OpenCVKCF,
    OpenCVMedianFlow,
    OpenCVMIL,
    OpenCVMOSSE,
)
from livetrack.track.single.registry import SINGLE_TRACKERS


def _scene(shift: int) -> np.ndarray:
    """A textured 30x30 square on a smooth background, moved right by ``shift`` px."""
    rng = np.random.default_rng(0)
    yy, xx = np.mgrid[0:120, 0:160]
    img = np.dstack([(xx + yy) % 256, (2 * xx) % 256, (3 * yy) % 256]).astype(np.uint8) // 4
    patch = rng.integers(0, 256, (30, 30, 3), dtype=np.uint8)
    img[40:70, 40 + shift : 70 + shift] = patch
    return img


@pytest.mark.parametrize("cls", [OpenCVCSRT, OpenCVKCF, OpenCVMedianFlow])
def test_follows_a_translating_square(cls):
    trk = cls()
    trk.init(_scene(0), [40, 40, 70, 70])
    for step in range(1, 6):
        r = trk.update(_scene(2 * step))
    assert r.box.dtype == np.float32 and r.box.shape == (4,)
    assert r.ok and r.score == 1.0
    assert box_iou(r.box[None], np.array([[50, 40, 80, 70]]))[0] > 0.6


def test_mil_keeps_the_box_size():
    # MIL drifts on this tiny synthetic scene (Haar features on 30x30 noise); it is a peer, so
    # only the wrapper's contract is checked: fixed-size boxes, float32 xyxy, ok while found.
    trk = OpenCVMIL()
    trk.init(_scene(0), [40, 40, 70, 70])
    r = trk.update(_scene(2))
    assert r.ok and r.box.dtype == np.float32
    np.testing.assert_allclose(r.box[2:] - r.box[:2], [30, 30])


class _FakeCv:
    """Stands in for a cv2 tracker: found, found, lost, zero-size rectangle, raises cv2.error."""

    def __init__(self):
        self.replies = [(True, (12, 13, 20, 30)), (True, (14, 13, 20, 30)), (False, (0, 0, 0, 0)),
                        (True, (5, 5, 0, 0)), None]

    def init(self, image, rect):
        self.rect = rect

    def update(self, image):
        reply = self.replies.pop(0)
        if reply is None:
            raise cv2.error("boom")
        return reply


def test_wrapper_converts_rects_and_keeps_the_last_box_when_lost():
    fake = _FakeCv()
    trk = OpenCVMOSSE()
    trk._create = lambda: fake
    trk.init(_scene(0), [10.4, 12.6, 30.4, 42.6])
    assert fake.rect == (10, 13, 20, 30)  # rounded xyxy -> x, y, w, h
    first = trk.update(_scene(0))
    np.testing.assert_array_equal(first.box, [12, 13, 32, 43])
    second = trk.update(_scene(0))
    assert second.ok and second.score == 1.0
    for _ in range(3):  # lost, empty rectangle, OpenCV exception: last good box, not ok
        r = trk.update(_scene(0))
        assert not r.ok and r.score == 0.0
        np.testing.assert_array_equal(r.box, [14, 13, 34, 43])


def test_registry_names_and_interface_errors():
    for name, cls in [("csrt", OpenCVCSRT), ("kcf", OpenCVKCF), ("mil", OpenCVMIL)]:
        trk = SINGLE_TRACKERS.build(name)
        assert isinstance(trk, cls) and trk.name == name
    assert isinstance(SINGLE_TRACKERS.build("csrt", legacy=True), OpenCVCSRT)
    with pytest.raises(ConfigError, match="call init"):
        OpenCVCSRT().update(_scene(0))
    with pytest.raises(ConfigError, match="outside"):
        OpenCVCSRT().init(_scene(0), [200, 200, 220, 220])
    with pytest.raises(ConfigError, match="empty box"):
        OpenCVKCF().init(_scene(0), [10, 10, 10, 30])


def test_box_partly_outside_the_image_is_clipped():
    trk = OpenCVCSRT()
    trk.init(_scene(0), [-10, 30, 50, 80])
    r = trk.update(_scene(0))
    assert np.isfinite(r.box).all()


def test_csrt_auc_floor_on_crossing(shared_data):
    seq = shared_data / "sot" / "otb" / "Crossing"
    if not (seq / "img").is_dir():
        pytest.skip(f"OTB Crossing not found under {seq}")
    # Full sequence: AUC .698 with OpenCV 5.1 defaults; the first 40 frames are easier.
    r = evaluate_sot(seq, OpenCVCSRT(), max_frames=40)
    assert r.frames == 39
    assert r.auc > 0.6 and r.precision20 > 0.9
