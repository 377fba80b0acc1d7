"""The CDnet counts against a hand-computed example, on a tiny sequence written here."""

import cv2
import numpy as np
import pytest

from livetrack.errors import DatasetError
from livetrack.eval.cdnet import confusion_counts, evaluate_sequence
from livetrack.motion.base import BackgroundModel


def test_confusion_counts_hand_example():
    gt = np.array([[0, 0, 50, 85, 170, 255, 255, 255]], np.uint8)
    pred = np.array([[0, 255, 255, 255, 255, 255, 127, 0]], np.uint8)
    # TP: gt 255 & pred 255 -> 1; FP: pred 255 on gt 0/50 -> 2 (85, 170 ignored);
    # FN: gt 255 & pred != 255 (127 is shadow = background) -> 2; TN: gt 0 & pred 0 -> 1
    assert confusion_counts(pred, gt) == (1, 2, 2, 1)


class Replay(BackgroundModel):
    """Returns pre-set masks in order (to test the protocol, not a model)."""

    name = "replay"

    def __init__(self, masks):
        super().__init__()
        self.masks = list(masks)
        self.calls = 0

    def _apply(self, image):
        m = self.masks[self.calls]
        self.calls += 1
        return m

    def _reset(self):
        self.calls = 0

    def background(self):
        return np.zeros((4, 4, 3), np.uint8)


def write_sequence(root, n=4, roi=(2, 3)):
    (root / "input").mkdir(parents=True)
    (root / "groundtruth").mkdir()
    gt = np.zeros((4, 4), np.uint8)
    gt[0, :2] = 255
    gt[1, 0] = 85
    gt[1, 1] = 50
    for k in range(1, n + 1):
        cv2.imwrite(str(root / "input" / f"in{k:06d}.jpg"), np.zeros((4, 4, 3), np.uint8))
        cv2.imwrite(str(root / "groundtruth" / f"gt{k:06d}.png"), gt)
    (root / "temporalROI.txt").write_text(f"{roi[0]} {roi[1]}\n")
    return root


def test_evaluate_sequence_counts_only_roi(tmp_path):
    seq = write_sequence(tmp_path / "seq")
    hit = np.zeros((4, 4), np.uint8)
    hit[0, 0] = 255  # one TP, one FN
    hit[1, 1] = 255  # FP on shadow ground truth
    hit[1, 0] = 255  # outside ROI: ignored
    wrong = np.full((4, 4), 255, np.uint8)  # frames outside the temporal ROI must not count
    model = Replay([wrong, hit, hit, wrong])
    r = evaluate_sequence(seq, model, "replay")
    assert model.calls == 3  # stops at the ROI's last frame
    # per frame: TP 1, FP 1, FN 1, TN = 14 valid - 3 = 12 (16 pixels minus one 85)
    assert (r.tp, r.fp, r.fn, r.tn) == (2, 2, 2, 24)
    assert r.precision == pytest.approx(0.5) and r.recall == pytest.approx(0.5)
    assert r.f_measure == pytest.approx(0.5)
    d = r.as_dict()
    assert list(d) == ["sequence", "method", "tp", "fp", "fn", "tn", "precision", "recall", "f_measure", "fps"]


def test_missing_roi_file(tmp_path):
    seq = write_sequence(tmp_path / "seq")
    (seq / "temporalROI.txt").unlink()
    with pytest.raises(DatasetError, match="temporalROI.txt: missing"):
        evaluate_sequence(seq, Replay([]))


def test_not_a_sequence(tmp_path):
    with pytest.raises(DatasetError, match="no input/in%06d.jpg"):
        evaluate_sequence(tmp_path, Replay([]))
    with pytest.raises(DatasetError, match="no such CDnet sequence folder"):
        evaluate_sequence(tmp_path / "nope", Replay([]))


def test_gap_in_frames(tmp_path):
    seq = write_sequence(tmp_path / "seq")
    (seq / "input" / "in000002.jpg").unlink()
    with pytest.raises(DatasetError, match="without gaps"):
        evaluate_sequence(seq, Replay([]))
