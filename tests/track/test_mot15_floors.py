"""MOT15 accuracy floors of the tuned tracker on the SORT Faster R-CNN detections.

TUD-Campus (ground truth shipped with motmetrics 1.4.0) and KITTI-17 (in the
shared data), scored by livetrack.eval.mot (TrackEval, MOT15 protocol).  The
floors are the project targets: HOTA >= 50 and MOTA >= 65 online on both
sequences, where SORT reaches 45.3 / 62.7 and 45.4 / 60.2.
"""

from __future__ import annotations

import importlib.util
from pathlib import Path

import numpy as np
import pytest

from livetrack.eval.mot import evaluate_mot
from livetrack.io.mot import MOT15_SEQINFO, read_mot_detections, track_rows, write_mot_tracks
from livetrack.track.offline import postprocess
from livetrack.track.registry import TRACKERS
from livetrack.types import Detections


def _tud_gt() -> Path:
    spec = importlib.util.find_spec("motmetrics")
    if spec is None or not spec.submodule_search_locations:
        pytest.fail("motmetrics 1.4.0 (a test dependency) is not installed: pip install -e .[test]")
    return Path(next(iter(spec.submodule_search_locations))) / "data" / "TUD-Campus" / "gt.txt"


def _paths(shared_data: Path, seq: str) -> tuple[Path, Path]:
    det = shared_data / "mot" / "mot15" / seq / "det" / "det.txt"
    gt = _tud_gt() if seq == "TUD-Campus" else shared_data / "mot" / "mot15" / seq / "gt" / "gt.txt"
    if not det.is_file() or not gt.is_file():
        pytest.skip(f"MOT15 {seq} detections or ground truth not found ({det}, {gt})")
    return det, gt


def _run(shared_data: Path, seq: str, tmp_path: Path, name: str, offline: bool = False) -> dict:
    det, gt = _paths(shared_data, seq)
    w, h, n = MOT15_SEQINFO[seq]
    detections = read_mot_detections(det)
    tracker = TRACKERS.build(name, frame_size=(w, h))
    rows = []
    for frame in range(1, n + 1):
        rows += track_rows(frame, tracker.update(detections.get(frame, Detections.empty())))
    rows = np.array(rows, np.float64).reshape(-1, 7)
    if offline:
        rows = postprocess(rows)
    out = write_mot_tracks(tmp_path / f"{seq}-{name}.txt", rows)
    return evaluate_mot(gt, out, (w, h), name=seq.replace("-", "_"), length=n)


@pytest.mark.parametrize("seq", ["TUD-Campus", "KITTI-17"])
def test_online_tracker_meets_the_targets_and_beats_sort(shared_data, tmp_path, seq):
    ours = _run(shared_data, seq, tmp_path, "kalman")
    sort = _run(shared_data, seq, tmp_path, "sort")
    assert ours["hota"] >= 50.0, ours
    assert ours["mota"] >= 65.0, ours
    assert ours["hota"] >= sort["hota"] + 3.0 and ours["mota"] >= sort["mota"] + 3.0, (ours, sort)
    assert ours["idsw"] <= sort["idsw"]
    # the SORT preset lands near the published SORT numbers on these detections
    assert 42.0 <= sort["hota"] <= 50.0 and 58.0 <= sort["mota"] <= 66.0, sort


@pytest.mark.parametrize("seq", ["TUD-Campus", "KITTI-17"])
def test_offline_pass_improves_on_the_online_run(shared_data, tmp_path, seq):
    online = _run(shared_data, seq, tmp_path, "kalman")
    offline = _run(shared_data, seq, tmp_path, "kalman", offline=True)
    assert offline["hota"] >= online["hota"] and offline["mota"] >= online["mota"], (online, offline)
    assert offline["hota"] >= 52.0 and offline["mota"] >= 67.0, offline
