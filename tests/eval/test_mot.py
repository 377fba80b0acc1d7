"""Tests of livetrack.eval.mot: the MOT15 protocol through TrackEval."""

from __future__ import annotations

import os
from pathlib import Path

import numpy as np
import pytest

from livetrack.errors import DatasetError
from livetrack.eval.mot import COMBINED, METRIC_KEYS, evaluate_mot, evaluate_mot_folder
from livetrack.io.mot import read_mot_rows, write_mot_tracks

# Two objects, three frames.  Tracker: id 1 follows A on frames 1-2, then A is
# covered by a new id 3 on frame 3 (one id switch); id 2 follows B on frames 1-2
# (frame 1 shifted by 1 px: IoU 90/110) and misses it on frame 3 (one FN); id 4
# is a false positive on frame 2.
GT = """\
1,1,0,0,10,10,1,-1,-1,-1
1,2,100,0,10,10,1,-1,-1,-1
2,1,0,0,10,10,1,-1,-1,-1
2,2,100,0,10,10,1,-1,-1,-1
3,1,0,0,10,10,1,-1,-1,-1
3,2,100,0,10,10,1,-1,-1,-1
"""
TRACKS = [
    (1, 1, 0, 0, 10, 10, 1.0),
    (1, 2, 101, 0, 10, 10, 1.0),
    (2, 1, 0, 0, 10, 10, 1.0),
    (2, 2, 100, 0, 10, 10, 1.0),
    (2, 4, 200, 200, 10, 10, 1.0),
    (3, 3, 0, 0, 10, 10, 1.0),
]


@pytest.fixture
def tiny(tmp_path: Path) -> tuple[Path, Path]:
    gt = tmp_path / "TINY" / "gt" / "gt.txt"
    gt.parent.mkdir(parents=True)
    gt.write_text(GT)
    return gt, write_mot_tracks(tmp_path / "tracks" / "TINY.txt", TRACKS)


def _hota_by_hand() -> float:
    # For IoU thresholds <= 0.8 the shifted box matches: 5 TP, 1 FN, 1 FP; association
    # scores TPA/(TPA+FNA+FPA): (A,1) 2/3 twice, (A,3) 1/3, (B,2) 2/3 twice.
    # Above 0.8 it does not: 4 TP, 2 FN, 2 FP; (B,2) becomes 1/(1+2+1) once.
    iou = 90 / 110
    alphas = np.arange(0.05, 0.99, 0.05)
    low = np.sqrt(5 / 7 * ((4 / 3 + 1 / 3 + 4 / 3) / 5))
    high = np.sqrt(4 / 8 * ((4 / 3 + 1 / 3 + 1 / 4) / 4))
    return float(np.mean(np.where(alphas <= iou, low, high))) * 100


def test_hand_computed_tiny_case(tiny):
    gt, tracks = tiny
    r = evaluate_mot(gt, tracks, (640, 480))
    assert r["sequence"] == "TINY"
    assert set(METRIC_KEYS) <= set(r)
    assert r["idsw"] == 1 and r["fp"] == 1 and r["fn"] == 1
    assert r["gt_dets"] == 6 and r["gt_ids"] == 2 and r["tracker_ids"] == 4 and r["frames"] == 3
    assert r["mota"] == pytest.approx(100 * (1 - (1 + 1 + 1) / 6))  # 50.0
    assert r["motp"] == pytest.approx(100 * (4 + 90 / 110) / 5)
    # IDF1: A <-> 1 and B <-> 2 give IDTP 4 of 6 gt and 6 tracker boxes.
    assert r["idf1"] == pytest.approx(100 * 2 * 4 / (6 + 6))
    assert (r["mt"], r["pt"], r["ml"]) == (1, 1, 0)  # A 3/3, B 2/3 of its frames
    assert r["hota"] == pytest.approx(_hota_by_hand())
    assert isinstance(r["idsw"], int) and isinstance(r["mota"], float)


def test_perfect_tracks_score_100_and_ids_need_not_match(tmp_path, tiny):
    gt, _ = tiny
    rows = read_mot_rows(gt, kind="ground truth")
    rows[:, 1] += 40  # other id numbers, same identities
    r = evaluate_mot(gt, write_mot_tracks(tmp_path / "p.txt", rows), (640, 480), name="perfect")
    assert r["sequence"] == "perfect"
    for key in ("hota", "deta", "assa", "mota", "motp", "idf1"):
        assert r[key] == pytest.approx(100.0)
    assert r["idsw"] == 0 and r["mt"] == 2


def test_flag_zero_ground_truth_is_dropped_mot15_semantics(tmp_path):
    gt = tmp_path / "gt.txt"
    gt.write_text("1,1,0,0,10,10,1,-1,-1,-1\n1,2,50,50,10,10,0,-1,-1,-1\n")
    on_ignored = write_mot_tracks(
        tmp_path / "a.txt", [(1, 1, 0, 0, 10, 10, 1), (1, 2, 50, 50, 10, 10, 1)]
    )
    r = evaluate_mot(gt, on_ignored, (100, 100))
    # MOT15 has no distractor removal: a box on a flag-0 object is a plain false positive.
    assert r["gt_dets"] == 1 and r["fp"] == 1 and r["mota"] == pytest.approx(0.0)


def test_tracker_frames_past_length_and_duplicate_ids_are_errors(tmp_path, tiny):
    gt, tracks = tiny
    with pytest.raises(DatasetError, match="frame 3 but sequence TINY has 2 frames"):
        evaluate_mot(gt, tracks, (640, 480), length=2)
    dup = write_mot_tracks(tmp_path / "dup.txt", [(1, 5, 0, 0, 10, 10, 1), (1, 5, 1, 1, 10, 10, 1)])
    with pytest.raises(DatasetError, match="id 5 appears twice in frame 1"):
        evaluate_mot(gt, dup, (640, 480))


def test_empty_tracks_file(tmp_path, tiny):
    gt, _ = tiny
    r = evaluate_mot(gt, write_mot_tracks(tmp_path / "none.txt", []), (640, 480))
    assert r["fn"] == 6 and r["mota"] == 0.0 and r["hota"] == 0.0 and r["ml"] == 2


def test_seqinfo_beside_ground_truth_gives_length(tmp_path, tiny):
    gt, tracks = tiny
    (gt.parent.parent / "seqinfo.ini").write_text(
        "[Sequence]\nname=TINY\nimWidth=64\nimHeight=64\nseqLength=10\n"
    )
    extra = read_mot_rows(tracks).tolist() + [[9, 8, 0, 0, 5, 5, 1]]
    r = evaluate_mot(gt, write_mot_tracks(tmp_path / "x.txt", extra))
    assert r["frames"] == 10 and r["fp"] == 2


def test_folder_combined_is_trackeval_combination(tmp_path, tiny):
    gt, _ = tiny
    root = tmp_path / "split"
    for name in ("SEQ-A", "SEQ-B"):
        d = root / name / "gt"
        d.mkdir(parents=True)
        (d / "gt.txt").write_text(GT)
    (root / "NO-GT" / "det").mkdir(parents=True)
    (root / "NO-GT" / "det" / "det.txt").write_text("1,-1,0,0,1,1,1\n")
    tracks_dir = tmp_path / "out"
    write_mot_tracks(tracks_dir / "SEQ-A.txt", TRACKS)
    perfect = read_mot_rows(gt, kind="ground truth")
    write_mot_tracks(tracks_dir / "SEQ-B.txt", perfect)
    res = evaluate_mot_folder(root, tracks_dir, size=(640, 480))
    assert list(res) == ["SEQ-A", "SEQ-B", COMBINED]
    a, b, c = res["SEQ-A"], res["SEQ-B"], res[COMBINED]
    assert a["mota"] == pytest.approx(50.0) and b["mota"] == pytest.approx(100.0)
    assert c["gt_dets"] == 12 and c["idsw"] == 1
    assert c["mota"] == pytest.approx(100 * (1 - 3 / 12))
    assert c["mt"] == a["mt"] + b["mt"]
    # HOTA combines TP-weighted association, not the mean of per-sequence HOTA.
    assert a["hota"] < c["hota"] < b["hota"]
    assert c["hota"] != pytest.approx((a["hota"] + b["hota"]) / 2, abs=1e-6)
    # The callable form gives the same numbers without files.
    by_func = evaluate_mot_folder(root, lambda seq: TRACKS if seq.name == "SEQ-A" else perfect)
    assert by_func[COMBINED]["hota"] == pytest.approx(c["hota"])
    only = evaluate_mot_folder(root, tracks_dir, size=(640, 480), sequences=["SEQ-B"])
    assert list(only) == ["SEQ-B", COMBINED]
    with pytest.raises(DatasetError, match="NO-GT"):
        evaluate_mot_folder(root, tracks_dir, sequences=["NO-GT"])
    (tracks_dir / "SEQ-B.txt").unlink()
    with pytest.raises(DatasetError, match="SEQ-B.txt"):
        evaluate_mot_folder(root, tracks_dir)


@pytest.mark.filterwarnings("ignore::Warning")
def test_agrees_with_motmetrics_on_tud_campus(monkeypatch):
    mm = pytest.importorskip("motmetrics")
    if not hasattr(np, "asfarray"):  # motmetrics 1.4.0 calls np.asfarray, removed in numpy 2
        monkeypatch.setattr(
            np, "asfarray", lambda a, dtype=np.float64: np.asarray(a, dtype), raising=False
        )
    data = Path(os.path.dirname(mm.__file__)) / "data" / "TUD-Campus"
    gt, test = data / "gt.txt", data / "test.txt"
    ours = evaluate_mot(gt, test, (640, 480), name="TUD-Campus")
    acc = mm.utils.compare_to_groundtruth(
        mm.io.loadtxt(gt, fmt="mot15-2D", min_confidence=1),
        mm.io.loadtxt(test, fmt="mot15-2D"),
        "iou",
        distth=0.5,
    )
    ref = mm.metrics.create().compute(
        acc, metrics=["mota", "motp", "idf1", "num_switches"], name="x"
    )
    assert ours["mota"] == pytest.approx(100 * ref["mota"].iloc[0], abs=0.5)
    assert ours["idf1"] == pytest.approx(100 * ref["idf1"].iloc[0], abs=0.5)
    assert ours["motp"] == pytest.approx(
        100 * (1 - ref["motp"].iloc[0]), abs=0.5
    )  # distance vs IoU
    assert ours["idsw"] == int(ref["num_switches"].iloc[0])
    # motmetrics' published values for this pair (its README): MOTA 52.6 %, IDF1 55.8 %.
    assert ours["mota"] == pytest.approx(52.6, abs=0.1) and ours["idf1"] == pytest.approx(
        55.8, abs=0.1
    )


def test_kitti17_ground_truth_against_itself(shared_data, tmp_path):
    gt = shared_data / "mot" / "mot15" / "KITTI-17" / "gt" / "gt.txt"
    if not gt.is_file():
        pytest.skip(f"KITTI-17 ground truth not found at {gt}")
    rows = read_mot_rows(gt, kind="ground truth")
    considered = rows[rows[:, 6] != 0]
    r = evaluate_mot(gt, write_mot_tracks(tmp_path / "k.txt", considered), (1224, 370))
    assert r["sequence"] == "KITTI-17" and r["frames"] == 145
    assert r["hota"] == pytest.approx(100.0) and r["mota"] == pytest.approx(100.0)
    assert r["gt_dets"] == len(considered) == 683
    res = evaluate_mot_folder(
        shared_data / "mot" / "mot15", lambda seq: considered, sequences=["KITTI-17"]
    )
    assert list(res) == ["KITTI-17", COMBINED] and res[COMBINED]["idf1"] == pytest.approx(100.0)


def test_mot15_sequences_with_ground_truth(shared_data):
    from livetrack.eval.mot import evaluate_mot15, mot15_sequences

    root = shared_data / "mot" / "mot15"
    seqs = {s.name: s for s in mot15_sequences(root)}
    if "KITTI-17" not in seqs:
        pytest.skip(f"MOT15 KITTI-17 ground truth not found under {root}")
    pytest.importorskip("motmetrics")
    # the shared data may hold more sequences with ground truth (ETH-*, KITTI-13, ADL-Rundle-8)
    assert {"KITTI-17", "TUD-Campus"} <= set(seqs)
    tud = seqs["TUD-Campus"]
    assert tud.gt_path.parts[-3:] == ("data", "TUD-Campus", "gt.txt")  # inside motmetrics
    assert tud.det_path.is_file() and tud.length == 71 and tud.size == (640, 480)

    def considered(seq):
        rows = read_mot_rows(seq.gt_path, kind="ground truth")
        return rows[rows[:, 6] != 0]

    res = evaluate_mot15(considered, data_root=root, sequences=["KITTI-17", "TUD-Campus"])
    assert list(res) == ["KITTI-17", "TUD-Campus", COMBINED]
    assert res[COMBINED]["hota"] == pytest.approx(100.0)
    assert res[COMBINED]["gt_dets"] == 683 + 359

    # Detections as tracks, one id per box: no association, so AssA is low, DetA is not.
    def det_as_tracks(seq):
        rows = read_mot_rows(seq.det_path, kind="detections")
        rows[:, 1] = np.arange(1, len(rows) + 1)
        return rows

    only = evaluate_mot15(det_as_tracks, data_root=root, sequences=["TUD-Campus"])
    assert list(only) == ["TUD-Campus", COMBINED]
    assert only["TUD-Campus"]["assa"] < 10 < only["TUD-Campus"]["deta"]
    with pytest.raises(DatasetError, match="PETS09-S2L1"):
        evaluate_mot15(considered, data_root=root, sequences=["PETS09-S2L1"])
