"""``livetrack eval sot``, ``bench sot`` and ``track``: argument parsing, outputs, errors."""

from __future__ import annotations

import argparse
import csv
import json
from pathlib import Path

import cv2
import numpy as np
import pytest

from livetrack.apps import bench_sot, eval_sot, track
from livetrack.cli import arguments
from livetrack.errors import ConfigError, DatasetError

KEYS = ["sequence", "tracker", "auc", "precision20", "mean_iou", "fps"]


def _parser(module) -> argparse.ArgumentParser:
    """The parser of the sub-command whose handler is in ``module``."""
    add = {
        eval_sot: arguments.add_eval_sot_arguments,
        bench_sot: arguments.add_bench_sot_arguments,
        track: arguments.add_track_arguments,
    }[module]
    p = argparse.ArgumentParser()
    add(p)
    return p


def _moving_square(root: Path, n: int = 12, step: int = 3) -> Path:
    """OTB folder: a textured 20x20 square moving right by ``step`` px per frame."""
    rng = np.random.default_rng(3)
    patch = rng.integers(0, 256, (20, 20, 3), dtype=np.uint8)
    (root / "img").mkdir(parents=True)
    rows = []
    for k in range(n):
        img = np.full((80, 120, 3), 90, np.uint8)
        x = 10 + step * k
        img[30:50, x : x + 20] = patch
        cv2.imwrite(str(root / "img" / f"{k + 1:04d}.png"), img)
        rows.append(f"{x + 1},31,20,20")  # OTB rows are 1-based
    (root / "groundtruth_rect.txt").write_text("\n".join(rows) + "\n")
    return root


def test_eval_sot_json_rows(tmp_path, capsys):
    a = _moving_square(tmp_path / "A")
    b = _moving_square(tmp_path / "B", step=2)
    args = _parser(eval_sot).parse_args([str(a), str(b), "--tracker", "csrt", "--json", "--quiet"])
    assert eval_sot.command(args) == 0
    lines = capsys.readouterr().out.strip().splitlines()
    rows = [json.loads(line) for line in lines]
    assert [r["sequence"] for r in rows] == ["A", "B"]
    for r in rows:
        assert list(r) == KEYS and r["tracker"] == "csrt"
        assert r["auc"] > 0.6 and r["precision20"] == 1.0 and r["fps"] > 0


def test_eval_sot_table_has_a_mean_row_and_params(tmp_path, capsys):
    a = _moving_square(tmp_path / "A")
    args = _parser(eval_sot).parse_args(
        [str(a), "--tracker", "csrt", "--param", "legacy=true", "--quiet", "--max-frames", "5"]
    )
    eval_sot.command(args)
    lines = capsys.readouterr().out.strip().splitlines()
    assert lines[0].split()[:4] == ["sequence", "tracker", "frames", "AUC"]
    assert lines[1].split()[:3] == ["A", "csrt", "4"]
    assert lines[-1].split()[0] == "mean"


def test_eval_sot_checks_every_folder_and_the_tracker_first(tmp_path, capsys):
    a = _moving_square(tmp_path / "A")
    p = _parser(eval_sot)
    with pytest.raises(DatasetError, match="no such sequence folder"):
        eval_sot.command(p.parse_args([str(a), str(tmp_path / "missing"), "--tracker", "csrt"]))
    with pytest.raises(ConfigError, match="unknown single-object tracker"):
        eval_sot.command(p.parse_args([str(a), "--tracker", "nope"]))
    with pytest.raises(ConfigError, match="has no parameter zoom"):
        eval_sot.command(p.parse_args([str(a), "--tracker", "csrt", "--param", "zoom=2"]))
    assert capsys.readouterr().out == ""  # nothing evaluated before the errors


def test_bench_sot_reports_missing_trackers_and_csrt_ratio(tmp_path, monkeypatch, capsys):
    a = _moving_square(tmp_path / "A", n=6)
    # a registry whose entry points at a module that does not exist
    from livetrack.registry import Registry

    reg = Registry("single-object tracker")
    reg.add("csrt", "livetrack.track.single.opencv:OpenCVCSRT")
    reg.add("kcf", "livetrack.track.single.opencv:OpenCVKCF")
    reg.add("ghost", "livetrack.track.single.no_such_module:Ghost")
    reg.add("noclass", "livetrack.track.single.opencv:NoSuchClass")
    monkeypatch.setattr("livetrack.track.single.registry.SINGLE_TRACKERS", reg)
    args = _parser(bench_sot).parse_args(["--sequences", str(a), "--json", "--quiet"])
    assert bench_sot.command(args) == 0
    rows = {r["tracker"]: r for r in map(json.loads, capsys.readouterr().out.splitlines())}
    assert rows["ghost"]["status"] == "missing" and "does not exist" in rows["ghost"]["reason"]
    assert rows["noclass"]["status"] == "missing"
    assert rows["csrt"]["fps_ratio_csrt"] == 1.0 and rows["csrt"]["auc"]["A"] > 0.6
    assert rows["kcf"]["fps_ratio_csrt"] == pytest.approx(rows["kcf"]["fps"] / rows["csrt"]["fps"], rel=0.02)
    text = bench_sot.format_table(list(rows.values()))
    assert "missing: module livetrack.track.single.no_such_module" in text


def test_bench_sot_always_measures_csrt(tmp_path):
    a = _moving_square(tmp_path / "A", n=4)
    rows = bench_sot.run_sot_bench(["kcf"], [a])
    assert [r["tracker"] for r in rows] == ["kcf", "csrt"]


def test_track_init_writes_video_and_boxes(tmp_path, capsys):
    seq = _moving_square(tmp_path / "S")
    out = tmp_path / "out"
    args = _parser(track).parse_args(
        [str(seq / "img"), "--tracker", "csrt", "--init", "10,30,20,20", "--out", str(out), "--quiet"]
    )
    assert track.command(args) == 0
    assert "12 frames" in capsys.readouterr().out
    with open(out / "boxes.csv", newline="") as f:
        rows = list(csv.DictReader(f))
    assert list(rows[0]) == ["frame", "x", "y", "w", "h", "score", "ok", "state"]
    assert len(rows) == 12 and rows[0]["frame"] == "1"
    assert [float(rows[0][k]) for k in "xywh"] == [10, 30, 20, 20]  # x,y,w,h as given
    assert abs(float(rows[-1]["x"]) - (10 + 3 * 11)) <= 3 and rows[-1]["state"] == "tracking"
    assert (out / "track.mp4").stat().st_size > 0
    assert not list(out.glob(".*partial*"))  # temporary files renamed at close
    summary = json.loads((out / "summary.json").read_text())
    assert summary["frames"] == 12 and summary["mode"] == "init"


@pytest.mark.parametrize(
    ("init", "message"),
    [("200,10,20,20", "outside the 120x80 image"), ("10,10,0,5", "empty box"),
     ("1,2,3", "expected x,y,w,h")],
)
def test_track_bad_init_box_is_one_clear_error(tmp_path, init, message):
    seq = _moving_square(tmp_path / "S", n=3)
    args = _parser(track).parse_args([str(seq / "img"), "--init", init, "--out",
                                      str(tmp_path / "o"), "--quiet", "--tracker", "csrt"])
    with pytest.raises(ConfigError, match=message) as info:
        track.command(args)
    assert "\n" not in str(info.value)
    assert not (tmp_path / "o" / "boxes.csv").exists()


def test_track_needs_init_or_auto():
    p = _parser(track)
    with pytest.raises(SystemExit):
        p.parse_args(["x"])  # argparse: one of --init / --auto is required
    with pytest.raises(ConfigError, match="exactly one of"):
        track.run_track("synth", "csrt", init=None, auto=False)


def test_track_auto_locks_on_a_moving_object(tmp_path):
    s = track.run_track("synth:n_frames=60,seed=1", "csrt", tmp_path / "o", auto=True,
                        save_video=False, progress=False)
    with open(tmp_path / "o" / "boxes.csv", newline="") as f:
        states = [r["state"] for r in csv.DictReader(f)]
    assert s.frames == 60 and states[0] == "locking" and "tracking" in states
