"""MOT evaluation costs in proportion to the rows, not to the largest frame number."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

from livetrack.apps.run import track_detections
from livetrack.eval.mot import evaluate_mot


def _spread(src: Path, dst: Path, factor: int) -> Path:
    lines = []
    for line in src.read_text().splitlines():
        frame, rest = line.split(",", 1)
        lines.append(f"{int(float(frame)) * factor},{rest}")
    dst.write_text("\n".join(lines) + "\n")
    return dst


def test_empty_frames_change_no_score(shared_data: Path, tmp_path: Path) -> None:
    seq = shared_data / "mot" / "mot15" / "ETH-Bahnhof"
    tracks = tmp_path / "tracks.txt"
    track_detections(seq / "det" / "det.txt", tracks)
    dense = evaluate_mot(seq / "gt" / "gt.txt", tracks, (640, 480))
    # the same boxes 10,007 frames apart: ten million frames, almost all empty
    sparse = evaluate_mot(_spread(seq / "gt" / "gt.txt", tmp_path / "gt.txt", 10_007),
                          _spread(tracks, tmp_path / "t.txt", 10_007), (640, 480))
    assert sparse["frames"] == 1000 * 10_007
    assert {k: v for k, v in sparse.items() if k not in ("frames", "sequence")} == {
        k: v for k, v in dense.items() if k not in ("frames", "sequence")}


def test_a_huge_frame_number_costs_nothing(tmp_path: Path) -> None:
    """A frame of 1e8 in the ground truth and 1e9 in a detection file: both commands end
    (the timeouts only stop a hang; they finish in about a second)."""
    gt = tmp_path / "gt.txt"
    gt.write_text("1,1,10,10,20,20,1,-1,-1,-1\n100000000,1,10,10,20,20,1,-1,-1,-1\n")
    done = subprocess.run([sys.executable, "-m", "livetrack", "eval", "mot", "--gt", str(gt),
                           "--tracks", str(gt), "--size", "64x64", "--json"],
                          capture_output=True, text=True, timeout=120)
    assert done.returncode == 0, done.stderr
    assert '"mota": 100.0' in done.stdout.replace("  ", " ")
    det = tmp_path / "det.txt"
    det.write_text("1,-1,10,10,20,20,0.9,-1,-1,-1\n1000000000,-1,10,10,20,20,0.9,-1,-1,-1\n")
    done = subprocess.run([sys.executable, "-m", "livetrack", "track-detections", str(det),
                           "--out", str(tmp_path / "t.txt")],
                          capture_output=True, text=True, timeout=120)
    assert done.returncode == 0, done.stderr
    assert "1000000000 frames, 2 detections" in done.stdout
