"""Tests of livetrack.io.mot: MOTChallenge readers, writers and sequence folders."""

from __future__ import annotations

import threading
from pathlib import Path

import numpy as np
import pytest

from livetrack.errors import DatasetError, OutputError
from livetrack.io.mot import (
    MOT15_SEQINFO,
    MotTrackWriter,
    find_mot_sequences,
    open_mot_sequence,
    read_mot_detections,
    read_mot_ground_truth,
    read_mot_rows,
    read_mot_tracks,
    read_seqinfo,
    track_rows,
    write_mot_tracks,
)
from livetrack.types import Track, TrackState


def _write(tmp_path: Path, text: str, name: str = "f.txt") -> Path:
    p = tmp_path / name
    p.write_text(text)
    return p


def test_read_detections_converts_xywh_and_groups_frames(tmp_path):
    p = _write(
        tmp_path,
        "2,-1,5,6,10,20,0.5,-1,-1,-1\n"
        "1,-1,10,20,30,40,0.9,-1,-1,-1\n"
        "\n"
        "2,-1,0,0,1,1,0.25,-1,-1,-1\n",
    )
    dets = read_mot_detections(p)
    assert list(dets) == [1, 2]
    np.testing.assert_allclose(dets[1].xyxy, [[10, 20, 40, 60]])
    np.testing.assert_allclose(dets[2].xyxy, [[5, 6, 15, 26], [0, 0, 1, 1]])
    np.testing.assert_allclose(dets[2].score, [0.5, 0.25])
    assert dets[2].class_id.tolist() == [0, 0]
    assert dets[1].xyxy.dtype == np.float32
    only = read_mot_detections(p, min_score=0.4)
    assert list(only) == [1, 2] and len(only[2]) == 1
    assert list(read_mot_detections(p, min_score=0.95)) == []


def test_whitespace_separated_lines_are_read(tmp_path):
    p = _write(tmp_path, "1 -1 1 2 3 4 0.5\n")
    np.testing.assert_allclose(read_mot_detections(p)[1].xyxy, [[1, 2, 4, 6]])


def test_empty_file_is_empty_result(tmp_path):
    p = _write(tmp_path, "")
    assert read_mot_detections(p) == {}
    assert read_mot_tracks(p) == {}
    assert read_mot_ground_truth(p) == {}
    assert read_mot_rows(p).shape == (0, 7)


@pytest.mark.parametrize(
    ("line", "words"),
    [
        ("1,-1,10,20,30", "5 fields"),
        ("1,-1,10,abc,30,40,0.9", "non-numeric"),
        ("1,-1,10,,30,40,0.9", "non-numeric"),
        ("1,-1,10,20,-3,40,0.9", "negative box"),
        ("0,-1,10,20,30,40,0.9", "frame"),
        ("1.5,-1,10,20,30,40,0.9", "frame"),
        ("1,-1,10,20,nan,40,0.9", "non-finite"),
    ],
)
def test_malformed_line_names_file_and_line(tmp_path, line, words):
    p = _write(tmp_path, f"1,-1,1,1,1,1,0.5\n{line}\n")
    with pytest.raises(DatasetError) as err:
        read_mot_detections(p)
    msg = str(err.value)
    assert f"{p}:2:" in msg and words in msg and "\n" not in msg


def test_tracks_need_non_negative_integer_ids(tmp_path):
    p = _write(tmp_path, "1,-1,1,1,1,1,0.5\n")
    assert len(read_mot_detections(p)[1]) == 1  # detections carry id -1
    with pytest.raises(DatasetError, match=r":1: an id"):
        read_mot_tracks(p)


def test_missing_file_is_dataset_error(tmp_path):
    with pytest.raises(DatasetError, match="no such"):
        read_mot_detections(tmp_path / "nope.txt")


def test_ground_truth_flag_zero_dropped_unless_asked(tmp_path):
    p = _write(tmp_path, "1,1,0,0,10,10,1,-1,-1,-1\n1,2,5,5,10,10,0,-1,-1,-1\n")
    assert read_mot_ground_truth(p)[1].ids.tolist() == [1]
    all_rows = read_mot_ground_truth(p, evaluated_only=False)[1]
    assert all_rows.ids.tolist() == [1, 2] and all_rows.score.tolist() == [1, 0]
    np.testing.assert_allclose(all_rows.xywh[1], [5, 5, 10, 10])


def test_write_then_read_round_trip(tmp_path):
    rows = [(2, 7, 1.5, 2.25, 10, 20, 0.75), (1, 3, 0, 0, 5, 5, 1.0), (1, 1, 3, 4, 5, 6, 0.5)]
    out = write_mot_tracks(tmp_path / "sub" / "tracks.txt", rows)
    lines = out.read_text().splitlines()
    assert lines[0] == "1,1,3.000,4.000,5.000,6.000,0.5,-1,-1,-1"  # sorted by frame then id
    assert len(lines) == 3 and all(len(x.split(",")) == 10 for x in lines)
    back = read_mot_tracks(out)
    assert back[1].ids.tolist() == [1, 3]
    np.testing.assert_allclose(back[2].xyxy, [[1.5, 2.25, 11.5, 22.25]])
    np.testing.assert_allclose(back[2].score, [0.75])
    np.testing.assert_allclose(read_mot_rows(out)[2], [2, 7, 1.5, 2.25, 10, 20, 0.75])
    assert not [f for f in out.parent.iterdir() if f.name != "tracks.txt"]  # no temp file left


def test_write_empty_and_array_rows(tmp_path):
    assert write_mot_tracks(tmp_path / "e.txt", []).read_text() == ""
    arr = np.array([[1, 1, 0, 0, 1, 1, 1, -1, -1, -1]], np.float64)
    assert read_mot_rows(write_mot_tracks(tmp_path / "a.txt", arr)).shape == (1, 7)


def test_write_rejects_bad_rows_and_keeps_old_file(tmp_path):
    target = write_mot_tracks(tmp_path / "t.txt", [(1, 1, 0, 0, 1, 1, 1)])
    before = target.read_text()
    for bad in (
        [(0, 1, 0, 0, 1, 1, 1)],
        [(1, -2, 0, 0, 1, 1, 1)],
        [(1, 1, 0, 0, -1, 1, 1)],
        [(1, 2, 3)],
    ):
        with pytest.raises(DatasetError, match="writing"):
            write_mot_tracks(target, bad)
    assert target.read_text() == before


def test_write_is_atomic_on_failure(tmp_path, monkeypatch):
    target = write_mot_tracks(tmp_path / "t.txt", [(1, 1, 0, 0, 1, 1, 1)])
    before = target.read_text()

    def boom(*a, **k):
        raise OSError("disk full")

    monkeypatch.setattr("livetrack.io.files.os.replace", boom)
    with pytest.raises(OutputError, match=r"t\.txt: cannot write the tracks file \(disk full\)"):
        write_mot_tracks(target, [(1, 1, 0, 0, 2, 2, 1), (2, 1, 0, 0, 2, 2, 1)])
    assert target.read_text() == before
    assert [f.name for f in tmp_path.iterdir()] == ["t.txt"]


def _track(i: int, box: list[float], score: float = 0.9) -> Track:
    return Track(i, TrackState.TRACKING, np.array(box, np.float32), np.zeros(2, np.float32), score)


def test_track_rows_converts_xyxy_to_xywh():
    assert track_rows(4, [_track(2, [10, 20, 40, 60], 0.5)]) == [
        (4, 2, 10.0, 20.0, 30.0, 40.0, 0.5)
    ]


def test_streaming_writer_flushes_each_frame(tmp_path):
    out = tmp_path / "live" / "tracks.txt"
    with MotTrackWriter(out) as w:
        w.write(1, [_track(1, [0, 0, 10, 10]), _track(2, [5, 5, 8, 9])])
        # Visible to another reader before close: the file holds whole frames.
        seen: list[dict] = []
        t = threading.Thread(target=lambda: seen.append(read_mot_tracks(out)))
        t.start()
        t.join()
        assert seen[0][1].ids.tolist() == [1, 2]
        w.write(2, [])
        w.write_rows([(3, 1, 1, 1, 10, 10, 0.8)])
        assert w.rows_written == 3 and w.last_frame == 3
    assert sorted(read_mot_tracks(out)) == [1, 3]
    with pytest.raises(DatasetError, match="closed"):
        w.write_rows([(4, 1, 1, 1, 1, 1, 1)])


def test_sequence_folder_and_seqinfo(tmp_path):
    seq = tmp_path / "SEQ-A"
    (seq / "gt").mkdir(parents=True)
    (seq / "det").mkdir()
    (seq / "gt" / "gt.txt").write_text("1,1,0,0,10,10,1,-1,-1,-1\n")
    (seq / "det" / "det.txt").write_text("3,-1,0,0,10,10,0.9,-1,-1,-1\n")
    (seq / "seqinfo.ini").write_text(
        "[Sequence]\nname=SEQ-A\nimWidth=320\nimHeight=240\nseqLength=5\n"
    )
    other = tmp_path / "KITTI-17" / "det"
    other.mkdir(parents=True)
    (other / "det.txt").write_text("1,-1,0,0,10,10,0.9,-1,-1,-1\n")
    (tmp_path / "notes").mkdir()
    seqs = find_mot_sequences(tmp_path)
    assert [s.name for s in seqs] == ["KITTI-17", "SEQ-A"]
    k, a = seqs
    assert k.size == MOT15_SEQINFO["KITTI-17"][:2] and k.length == 145 and not k.has_gt
    assert a.size == (320, 240) and a.length == 5 and a.has_gt
    assert a.frames() == range(1, 6)
    assert list(a.read_detections()) == [3]
    assert read_seqinfo(seq / "seqinfo.ini")["length"] == 5
    assert find_mot_sequences(seq)[0].name == "SEQ-A"
    (seq / "seqinfo.ini").write_text("[Sequence]\nimWidth=320\n")
    with pytest.raises(DatasetError, match="seqLength"):
        open_mot_sequence(seq)
    with pytest.raises(DatasetError, match="no <SEQ>"):
        find_mot_sequences(tmp_path / "notes")


def test_shared_mot15_detections(shared_data):
    root = shared_data / "mot" / "mot15"
    if not root.is_dir():
        pytest.skip(f"MOT15 detections not found under {root}")
    seqs = {s.name: s for s in find_mot_sequences(root)}
    for name, (_, _, length) in MOT15_SEQINFO.items():
        if name in seqs:
            dets = seqs[name].read_detections()
            assert max(dets) == length  # the last frame has detections in these files
            assert all((d.xyxy[:, 2:] >= d.xyxy[:, :2]).all() for d in dets.values())
    if "TUD-Campus" in seqs:
        assert sum(len(d) for d in seqs["TUD-Campus"].read_detections().values()) == 321
