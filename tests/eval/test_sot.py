"""livetrack.eval.sot: the one-pass protocol on a hand-made sequence with hand-computed scores."""

from __future__ import annotations

import json
from pathlib import Path

import cv2
import numpy as np
import pytest

from livetrack.errors import ConfigError, DatasetError
from livetrack.eval.sot import (
    SUCCESS_THRESHOLDS,
    box_iou,
    center_error,
    evaluate_sot,
    load_otb_peer_scores,
    mean_row,
    precision_at,
    success_auc,
    success_curve,
)
from livetrack.io.sot import read_sot_sequence
from livetrack.track.single.base import SingleTracker, TrackResult

GT = [0.0, 0.0, 10.0, 10.0]  # xyxy; every annotated frame has this ground truth


class Scripted(SingleTracker):
    """Returns a scripted box per update and records what it was given."""

    name = "scripted"

    def __init__(self, script: list[tuple[list[float], bool]]) -> None:
        super().__init__()
        self.script = list(script)
        self.init_box: np.ndarray | None = None
        self.init_value = -1
        self.seen: list[int] = []

    def _init(self, image, box):
        self.init_box = box.copy()
        self.init_value = int(image[0, 0, 0])

    def _update(self, image):
        self.seen.append(int(image[0, 0, 0]))
        box, ok = self.script.pop(0)
        return TrackResult(np.asarray(box, np.float32), 1.0 if ok else 0.0, ok)


def _sequence(root: Path, rows: list[str]) -> Path:
    """OTB folder with one 40x40 image per row; image k is filled with 20*k (frame marker)."""
    (root / "img").mkdir(parents=True)
    for k in range(1, len(rows) + 1):
        cv2.imwrite(str(root / "img" / f"{k:04d}.jpg"), np.full((40, 40, 3), 20 * k, np.uint8))
    (root / "groundtruth_rect.txt").write_text("\n".join(rows) + "\n")
    return root


def test_box_iou_and_center_error_by_hand():
    a = np.array([[0, 0, 10, 10], [0, 0, 10, 10], [0, 0, 10, 10], [0, 0, 10, 10]], float)
    b = np.array([[5, 0, 15, 10], [0, 0, 10, 10], [20, 20, 30, 30], [np.nan] * 4])
    np.testing.assert_allclose(box_iou(a, b), [50 / 150, 1.0, 0.0, 0.0])
    np.testing.assert_allclose(center_error(a, b), [5.0, 0.0, np.hypot(20, 20), np.inf])


def test_success_curve_is_strictly_greater_and_auc_is_its_mean():
    assert len(SUCCESS_THRESHOLDS) == 21
    curve = success_curve(np.array([1.0, 0.0]))
    assert curve[0] == 0.5 and curve[-1] == 0.0  # 0 > 0 is false, 1 > 1 is false
    assert success_auc(np.array([1.0])) == pytest.approx(20 / 21)
    assert precision_at(np.array([20.0, 20.5, 3.0])) == pytest.approx(2 / 3)  # <= 20 px


def test_protocol_on_a_scripted_tracker(tmp_path):
    # Frame 1 has no ground truth (NaN row), frame 2 is the init frame, frame 5 is unannotated.
    rows = ["NaN,NaN,NaN,NaN", "1,1,10,10", "1,1,10,10", "1,1,10,10", "0,0,0,0", "1,1,10,10", "1,1,10,10"]
    root = _sequence(tmp_path / "Tiny", rows)
    script = [
        ([0, 0, 10, 10], True),  # frame 3: IoU 1, error 0
        ([0, 0, 10, 5.2], True),  # frame 4: IoU .52, error 2.4
        ([99, 99, 100, 100], True),  # frame 5: not scored
        ([30, 0, 40, 10], False),  # frame 6: lost, IoU 0, error 30 -- still counted
        ([0, 0, 10, 2.7], True),  # frame 7: IoU .27, error 3.65
    ]
    trk = Scripted(script)
    r = evaluate_sot(root, trk)
    np.testing.assert_array_equal(trk.init_box, GT)
    # The tracker was initialised on frame 2 and saw frames 3..7 in order (JPEG keeps flat values).
    assert abs(trk.init_value - 40) <= 2
    assert [round(v / 20) for v in trk.seen] == [3, 4, 5, 6, 7]
    np.testing.assert_allclose(r.ious, [1.0, 0.52, 0.0, 0.27])
    np.testing.assert_allclose(r.center_errors, [0.0, 2.4, 30.0, 3.65])
    # success: IoU 1 is above 20 thresholds, .52 above 11 (0..0.5), 0 above none, .27 above 6.
    assert r.auc == pytest.approx((20 + 11 + 0 + 6) / (21 * 4))
    assert r.precision20 == pytest.approx(3 / 4)
    assert r.mean_iou == pytest.approx((1 + 0.52 + 0 + 0.27) / 4)
    assert r.frames == 4 and r.updates == 5 and r.fps > 0
    assert r.scored.tolist() == [2, 3, 5, 6]
    assert r.ok.tolist() == [False, True, True, True, True, False, True]
    assert np.isnan(r.boxes[0]).all()
    assert r.sequence == "Tiny" and r.tracker == "scripted"
    d = r.as_dict()
    assert list(d) == ["sequence", "tracker", "auc", "precision20", "mean_iou", "fps"]
    json.dumps(d)


def test_max_frames_and_name(tmp_path):
    root = _sequence(tmp_path / "T", ["1,1,10,10"] * 6)
    trk = Scripted([([0, 0, 10, 10], True)] * 5)
    r = evaluate_sot(read_sot_sequence(root), trk, name="mine", max_frames=3)
    assert r.tracker == "mine" and r.frames == 2 and r.updates == 2 and r.auc == pytest.approx(20 / 21)
    with pytest.raises(ConfigError, match="max_frames"):
        evaluate_sot(root, Scripted([]), max_frames=1)


def test_bad_tracker_and_no_frame_to_track(tmp_path):
    root = _sequence(tmp_path / "T", ["1,1,10,10"] * 3)
    with pytest.raises(ConfigError, match="not a single-object tracker"):
        evaluate_sot(root, object())
    with pytest.raises(ConfigError, match="unknown single-object tracker"):
        evaluate_sot(root, "no-such-tracker")
    last_only = _sequence(tmp_path / "L", ["0,0,0,0", "0,0,0,0", "1,1,10,10"])
    with pytest.raises(DatasetError, match="no frame to track"):
        evaluate_sot(last_only, Scripted([]))


def test_mean_row_weights_fps_by_updates(tmp_path):
    root = _sequence(tmp_path / "T", ["1,1,10,10"] * 4)
    a = evaluate_sot(root, Scripted([([0, 0, 10, 10], True)] * 3))
    b = evaluate_sot(root, Scripted([([50, 50, 60, 60], True)] * 3))
    m = mean_row([a, b])
    assert m.auc == pytest.approx((a.auc + b.auc) / 2) and m.precision20 == pytest.approx(0.5)
    assert m.fps == pytest.approx(6 / (a.update_seconds + b.update_seconds))


def test_peer_scores_from_a_file(tmp_path):
    d = tmp_path / "OPE" / "XX" / "scores_tb100"
    d.mkdir(parents=True)
    curve = np.linspace(1, 0, 21).tolist()
    (d / "ALL.json").write_text(
        json.dumps({"successRateList": curve, "precisionList": list(range(51)),
                    "seqs": ["A", "B"], "overlapScores": [0.1, 0.2]})
    )
    s = load_otb_peer_scores(tmp_path / "OPE")["XX"]
    assert s.auc == pytest.approx(0.5) and s.precision20 == 20 and s.per_sequence_iou["B"] == 0.2
    (d / "ALL.json").write_text("{}")
    with pytest.raises(DatasetError, match="malformed OTB score file"):
        load_otb_peer_scores(tmp_path / "OPE")
    with pytest.raises(DatasetError, match="missing"):
        load_otb_peer_scores(tmp_path / "OPE", trackers=["YY"])


def test_published_otb100_scores(shared_data):
    root = shared_data / "sot" / "peer_results" / "otb_tracker_benchmark_jwlim" / "OPE"
    if not root.is_dir():
        pytest.skip(f"published OTB results not found under {root}")
    scores = load_otb_peer_scores(root, trackers=["TM", "MS", "KMS"])
    assert round(scores["TM"].auc, 3) == 0.332
    assert round(scores["MS"].auc, 3) == 0.236
    assert round(scores["KMS"].auc, 3) == 0.326
    assert "Crossing" in scores["TM"].per_sequence_iou
    assert len(load_otb_peer_scores(root)) == 34
