"""livetrack.io.sot: OTB and VOT layouts, frame alignment, one-line errors."""

from __future__ import annotations

import json
from pathlib import Path

import cv2
import numpy as np
import pytest

from livetrack.errors import DatasetError
from livetrack.io.sot import read_sot_sequence, xywh_to_xyxy, xyxy_to_xywh


def _images(folder: Path, numbers, digits: int = 4, size=(48, 64)) -> None:
    folder.mkdir(parents=True, exist_ok=True)
    for n in numbers:
        img = np.full((*size, 3), (n * 10) % 256, np.uint8)
        cv2.imwrite(str(folder / f"{n:0{digits}d}.jpg"), img)


def _otb(root: Path, rows: list[str], n_images: int, cfg: dict | None = None) -> Path:
    _images(root / "img", range(1, n_images + 1))
    (root / "groundtruth_rect.txt").write_text("\n".join(rows) + "\n")
    if cfg is not None:
        (root / "cfg.json").write_text(json.dumps(cfg))
    return root


def test_otb_separators_and_one_based_conversion(tmp_path):
    root = _otb(tmp_path / "Seq", ["11\t21\t5\t7", "12,22,6,8", "13 23 7 9", "14, 24,\t8, 10"], 4)
    seq = read_sot_sequence(root)
    assert seq.name == "Seq" and seq.layout == "otb" and len(seq) == 4
    np.testing.assert_array_equal(seq.boxes[0], [10, 20, 15, 27])  # (x-1, y-1, x-1+w, y-1+h)
    np.testing.assert_array_equal(seq.boxes[3], [13, 23, 21, 33])
    assert seq.has_groundtruth.all() and seq.first_frame == 0
    assert seq.read_frame(2).shape == (48, 64, 3)


def test_otb_rows_without_newline_and_trailing_blank_lines(tmp_path):
    root = tmp_path / "S"
    _images(root / "img", range(1, 4))
    (root / "groundtruth_rect.txt").write_text("1,1,5,5\n2,2,5,5\n3,3,5,5\n\n\n")
    assert read_sot_sequence(root).has_groundtruth.sum() == 3
    (root / "groundtruth_rect.txt").write_text("1,1,5,5\n2,2,5,5")  # last line unterminated
    seq = read_sot_sequence(root)
    assert seq.has_groundtruth.tolist() == [True, True, False]


def test_otb_cfg_json_aligns_rows_with_start_and_end_frame(tmp_path):
    # Football1: 81 images, cfg.json endFrame 74, 74 rows -> images 75..81 have no ground truth.
    root = _otb(tmp_path / "F", ["1,1,4,4"] * 4, 6, {"startFrame": 1, "endFrame": 4})
    seq = read_sot_sequence(root)
    assert seq.has_groundtruth.tolist() == [True] * 4 + [False] * 2
    assert np.isnan(seq.boxes[4:]).all()
    # startFrame 3: row 1 belongs to image 3.
    root = _otb(tmp_path / "D", ["5,6,4,4", "6,6,4,4"], 5, {"startFrame": 3, "endFrame": 4})
    seq = read_sot_sequence(root)
    assert seq.has_groundtruth.tolist() == [False, False, True, True, False]
    assert seq.first_frame == 2
    np.testing.assert_array_equal(seq.boxes[2], [4, 5, 8, 9])


def test_otb_cfg_json_disagreeing_with_rows_is_an_error(tmp_path):
    root = _otb(tmp_path / "F", ["1,1,4,4"] * 3, 6, {"startFrame": 1, "endFrame": 4})
    with pytest.raises(DatasetError, match=r"3 rows but cfg.json evaluates frames 1..4"):
        read_sot_sequence(root)
    root = _otb(tmp_path / "G", ["1,1,4,4"] * 3, 3, {"startFrame": 1, "endFrame": 9})
    with pytest.raises(DatasetError, match="not within the images"):
        read_sot_sequence(root)


def test_zero_and_nan_rows_mean_no_groundtruth(tmp_path):
    root = _otb(tmp_path / "S", ["1,1,4,4", "0,0,0,0", "NaN,NaN,NaN,NaN", "2,2,4,4"], 4)
    assert read_sot_sequence(root).has_groundtruth.tolist() == [True, False, False, True]


def test_vot_polygon_bounding_rectangle_and_rectangles(tmp_path):
    root = tmp_path / "ball"
    _images(root / "imgs", range(1, 4), digits=8)
    (root / "groundtruth.txt").write_text(
        "492.0,463.0,539.0,463.0,539.0,417.0,492.0,417.0\n"
        "10.5,20.0,30.0,12.0,40.0,25.0,20.0,33.5\n"  # rotated polygon
        "3,4,10,20\n"  # 4-value VOT rectangle x,y,w,h (0-based)
    )
    seq = read_sot_sequence(root)
    assert seq.layout == "vot" and len(seq) == 3
    np.testing.assert_allclose(seq.boxes, [[492, 417, 539, 463], [10.5, 12, 40, 33.5], [3, 4, 13, 24]])


@pytest.mark.parametrize("folder", ["color", "."])
def test_vot_image_folders(tmp_path, folder):
    root = tmp_path / "v"
    _images(root / folder, range(1, 3), digits=8)
    (root / "groundtruth.txt").write_text("1,1,5,5\n2,2,5,5\n")
    assert len(read_sot_sequence(root)) == 2


def test_missing_folder_and_groundtruth(tmp_path):
    with pytest.raises(DatasetError, match="no such sequence folder"):
        read_sot_sequence(tmp_path / "nope")
    _images(tmp_path / "a" / "img", range(1, 3))
    with pytest.raises(DatasetError, match=r"no groundtruth_rect.txt \(OTB\) or groundtruth.txt"):
        read_sot_sequence(tmp_path / "a")


def test_no_images(tmp_path):
    root = tmp_path / "e"
    (root / "img").mkdir(parents=True)
    (root / "groundtruth_rect.txt").write_text("1,1,4,4\n")
    with pytest.raises(DatasetError, match=r"no numbered images"):
        read_sot_sequence(root)


def test_gap_in_frame_numbers(tmp_path):
    root = tmp_path / "g"
    _images(root / "img", [1, 2, 4, 5])
    (root / "groundtruth_rect.txt").write_text("1,1,4,4\n" * 4)
    with pytest.raises(DatasetError, match=r"frames missing after 0002.jpg \(next is 0004.jpg\)"):
        read_sot_sequence(root)


@pytest.mark.parametrize(
    ("line", "message"),
    [("1,2,x,4", "malformed ground-truth line"), ("1,2,3", "3 values"), ("1,2,-3,4", "negative")],
)
def test_malformed_line_names_file_and_line(tmp_path, line, message):
    root = _otb(tmp_path / "m", ["1,1,4,4", line, "1,1,4,4"], 3)
    with pytest.raises(DatasetError, match=message) as info:
        read_sot_sequence(root)
    text = str(info.value)
    assert "groundtruth_rect.txt:2:" in text and "\n" not in text


def test_vot_line_with_wrong_count(tmp_path):
    root = tmp_path / "v"
    _images(root / "color", range(1, 3), digits=8)
    (root / "groundtruth.txt").write_text("1,1,5,5\n1,2,3,4,5,6\n")
    with pytest.raises(DatasetError, match=r"groundtruth.txt:2: 6 values.*4 or 8"):
        read_sot_sequence(root)


def test_more_rows_than_frames(tmp_path):
    root = _otb(tmp_path / "r", ["1,1,4,4"] * 5, 3)
    with pytest.raises(DatasetError, match="5 ground-truth rows but only 3 frames"):
        read_sot_sequence(root)


def test_no_annotated_frame(tmp_path):
    root = _otb(tmp_path / "z", ["0,0,0,0"] * 2, 2)
    with pytest.raises(DatasetError, match="no frame has a ground-truth box"):
        read_sot_sequence(root)


def test_box_conversions_round_trip():
    b = np.array([[3.0, 4.0, 10.0, 20.0], [0.5, 1.5, 2.0, 3.0]])
    np.testing.assert_allclose(xyxy_to_xywh(xywh_to_xyxy(b)), b)
    np.testing.assert_allclose(xywh_to_xyxy([3, 4, 10, 20]), [3, 4, 13, 24])


def test_shared_sequences(shared_data):
    sot = shared_data / "sot"
    if not (sot / "otb" / "Football1").is_dir():
        pytest.skip(f"OTB sequences not found under {sot}")
    football = read_sot_sequence(sot / "otb" / "Football1")
    assert len(football) == 81 and football.has_groundtruth.sum() == 74
    assert football.has_groundtruth[:74].all()
    np.testing.assert_array_equal(football.boxes[0], [152, 104, 178, 147])  # 153,105,26,43
    crossing = read_sot_sequence(sot / "otb" / "Crossing")
    assert len(crossing) == 120 and crossing.has_groundtruth.all()
    human = read_sot_sequence(sot / "otb" / "Human3_first199")
    assert len(human) == 199 and human.has_groundtruth.all()
    ball = read_sot_sequence(sot / "vot2015" / "ball1")
    assert ball.layout == "vot" and len(ball) == 105 and ball.has_groundtruth.all()
    np.testing.assert_allclose(ball.boxes[0], [492, 417, 539, 463])
    assert ball.read_frame(0).shape == (720, 1280, 3)
