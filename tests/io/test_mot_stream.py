"""Large MOTChallenge files: read a block at a time, work and memory that follow the rows.

``iter_mot_detections`` streams a frame-ordered file; ``track-detections`` runs on that
stream (a file out of frame order is read whole instead) and gives the same tracks as the
whole-file reader.  The fast parser refuses a block with any odd line, and the line-by-line
parser then names it.
"""

from __future__ import annotations

import tracemalloc
from pathlib import Path

import numpy as np
import pytest

from livetrack.apps.run import track_detections
from livetrack.errors import DatasetError
from livetrack.io import mot
from livetrack.io.mot import UnsortedFramesError, iter_mot_detections, read_mot_detections


def _det_file(path: Path, frames: int, per_frame: int, seed: int = 0) -> Path:
    """Objects moving in straight lines, one row each per frame, in frame order."""
    rng = np.random.default_rng(seed)
    x0, y0 = rng.uniform(0, 600, per_frame), rng.uniform(0, 400, per_frame)
    v = rng.uniform(-2, 2, per_frame)
    lines = []
    for f in range(1, frames + 1):
        for k in range(per_frame):
            lines.append(f"{f},-1,{(x0[k] + v[k] * f) % 600:.2f},{y0[k]:.2f},30.0,60.0,"
                         f"{0.5 + 0.5 * rng.random():.3f},-1,-1,-1\n")
    path.write_text("".join(lines))
    return path


def test_stream_matches_the_whole_file_across_block_edges(tmp_path: Path, monkeypatch) -> None:
    det = _det_file(tmp_path / "det.txt", 300, 7)
    monkeypatch.setattr(mot, "BLOCK_BYTES", 1000)  # ~20 lines a block: frames span blocks
    whole = read_mot_detections(det)
    streamed = list(iter_mot_detections(det))
    assert [f for f, _ in streamed] == sorted(whole)
    for f, d in streamed:
        assert np.array_equal(d.xyxy, whole[f].xyxy) and np.array_equal(d.score, whole[f].score)


def test_stream_memory_is_bounded_by_a_block(tmp_path: Path, monkeypatch) -> None:
    det = _det_file(tmp_path / "det.txt", 4000, 10)  # ~2 MB of text, 40,000 rows
    monkeypatch.setattr(mot, "BLOCK_BYTES", 64 * 1024)
    tracemalloc.start()
    n = sum(len(d) for _, d in iter_mot_detections(det))
    peak = tracemalloc.get_traced_memory()[1]
    tracemalloc.stop()
    assert n == 40000
    # a block of 64 kB of text costs a few hundred kB parsed; the whole file ~ 10 MB
    assert peak < det.stat().st_size / 2, (peak, det.stat().st_size)


def test_out_of_order_file_is_refused_by_the_stream_and_read_whole(tmp_path: Path) -> None:
    det = _det_file(tmp_path / "det.txt", 120, 4)
    lines = det.read_text().splitlines(keepends=True)
    shuffled = tmp_path / "shuffled.txt"
    shuffled.write_text("".join(lines[40:] + lines[:40]))  # whole frames moved: same content
    with pytest.raises(UnsortedFramesError, match="not in ascending order"):
        list(iter_mot_detections(shuffled))
    a = track_detections(det, tmp_path / "a.txt")
    b = track_detections(shuffled, tmp_path / "b.txt")
    assert (tmp_path / "a.txt").read_bytes() == (tmp_path / "b.txt").read_bytes()
    assert a["rows"] == b["rows"] > 0


@pytest.mark.parametrize(("line", "what"), [
    ("7,-1,1e39,2,3,4,0.5", "beyond"),
    ("7,-1,1,2,3,-4,0.5", "negative box"),
    ("7,-1,1,2,3,4", "6 fields"),
    ("7,-1,1,2,x,4,0.5", "non-numeric"),
    ("7;-1;1;2;3;4;0.5", "fields, expected"),
])
def test_a_bad_line_deep_in_a_block_is_named(tmp_path: Path, line: str, what: str) -> None:
    det = _det_file(tmp_path / "det.txt", 50, 3)
    rows = det.read_text().splitlines()
    rows.insert(99, line)  # line 100
    det.write_text("\n".join(rows) + "\n")
    with pytest.raises(DatasetError, match=rf"det\.txt:100: .*{what}"):
        list(iter_mot_detections(det))


def test_not_utf8_is_one_clear_error(tmp_path: Path) -> None:
    det = tmp_path / "det.txt"
    det.write_bytes(b"1,-1,1,2,3,4,0.5\n\xff\xfe\x00binary\n")
    with pytest.raises(DatasetError, match="not UTF-8"):
        read_mot_detections(det)
