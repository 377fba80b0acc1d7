"""Tests of ``livetrack eval mot`` (livetrack.apps.eval_mot) through its own parser."""

from __future__ import annotations

import argparse
import json

import pytest

from livetrack.apps.eval_mot import command
from livetrack.cli.arguments import add_eval_mot_arguments as add_arguments
from livetrack.errors import ConfigError, DatasetError, LivetrackError
from livetrack.io.mot import write_mot_tracks

GT = (
    "1,1,0,0,10,10,1,-1,-1,-1\n2,1,0,0,10,10,1,-1,-1,-1\n"
    "1,2,50,0,10,10,1,-1,-1,-1\n2,2,50,0,10,10,1,-1,-1,-1\n"
)
# Object 2 changes id on frame 2: one id switch, MOTA 1 - 1/4.
TRACKS = [
    (1, 1, 0, 0, 10, 10, 1),
    (2, 1, 0, 0, 10, 10, 1),
    (1, 2, 50, 0, 10, 10, 1),
    (2, 3, 50, 0, 10, 10, 1),
]
KEYS = {"hota", "deta", "assa", "mota", "motp", "idf1", "idsw", "mt", "ml"}


def _parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(prog="livetrack eval mot")
    add_arguments(p)
    return p


@pytest.fixture
def folder(tmp_path):
    root = tmp_path / "mot"
    for name in ("SEQ-A", "SEQ-B"):
        (root / name / "gt").mkdir(parents=True)
        (root / name / "gt" / "gt.txt").write_text(GT)
        write_mot_tracks(tmp_path / "tracks" / f"{name}.txt", TRACKS)
    return root, tmp_path / "tracks"


def test_single_sequence_json(folder, capsys):
    root, tracks = folder
    args = _parser().parse_args(
        [
            "--gt",
            str(root / "SEQ-A" / "gt" / "gt.txt"),
            "--tracks",
            str(tracks / "SEQ-A.txt"),
            "--size",
            "64x48",
            "--json",
        ]
    )
    assert command(args) == 0
    out = capsys.readouterr().out.strip().splitlines()
    assert len(out) == 1
    rec = json.loads(out[0])
    assert KEYS <= set(rec) and all(k == k.lower() for k in rec)
    assert rec["sequence"] == "SEQ-A" and rec["idsw"] == 1
    assert rec["mota"] == pytest.approx(75.0)


def test_single_sequence_table(folder, capsys):
    root, tracks = folder
    args = _parser().parse_args(
        [
            "--gt",
            str(root / "SEQ-A" / "gt" / "gt.txt"),
            "--tracks",
            str(tracks / "SEQ-A.txt"),
            "--name",
            "x",
        ]
    )
    assert command(args) == 0
    head, row = capsys.readouterr().out.strip().splitlines()
    assert head.split() == [
        "sequence",
        "HOTA",
        "DetA",
        "AssA",
        "MOTA",
        "MOTP",
        "IDF1",
        "IDSW",
        "MT",
        "ML",
        "FP",
        "FN",
    ]
    assert row.split()[0] == "x" and row.split()[4] == "75.0" and row.split()[7] == "1"


def test_folder_form_prints_sequences_and_combined(folder, capsys):
    root, tracks = folder
    assert (
        command(_parser().parse_args(["--folder", str(root), "--tracks", str(tracks), "--json"]))
        == 0
    )
    recs = [json.loads(x) for x in capsys.readouterr().out.strip().splitlines()]
    assert [r["sequence"] for r in recs] == ["SEQ-A", "SEQ-B", "COMBINED"]
    assert recs[-1]["idsw"] == 2 and recs[-1]["mota"] == pytest.approx(75.0)
    assert (
        command(
            _parser().parse_args(
                ["--folder", str(root), "--tracks", str(tracks), "--sequences", "SEQ-B"]
            )
        )
        == 0
    )
    lines = capsys.readouterr().out.strip().splitlines()
    assert [x.split()[0] for x in lines[1:]] == ["SEQ-B", "COMBINED"]


def test_errors_are_livetrack_errors(folder, tmp_path):
    root, tracks = folder
    gt = str(root / "SEQ-A" / "gt" / "gt.txt")
    with pytest.raises(ConfigError, match="--size"):
        command(
            _parser().parse_args(
                ["--gt", gt, "--tracks", str(tracks / "SEQ-A.txt"), "--size", "64"]
            )
        )
    with pytest.raises(DatasetError, match="no such"):
        command(_parser().parse_args(["--gt", gt, "--tracks", str(tmp_path / "missing.txt")]))
    bad = tmp_path / "bad.txt"
    bad.write_text("1,1,0,0,10\n")
    with pytest.raises(DatasetError, match=r"bad.txt:1:"):
        command(_parser().parse_args(["--gt", gt, "--tracks", str(bad)]))
    with pytest.raises(ConfigError, match="--folder and --mot15 only"):
        command(_parser().parse_args(["--gt", gt, "--tracks", str(bad), "--sequences", "A"]))
    with pytest.raises(ConfigError, match="--gt only"):
        command(
            _parser().parse_args(["--folder", str(root), "--tracks", str(tracks), "--length", "3"])
        )
    with pytest.raises(LivetrackError):
        command(
            _parser().parse_args(["--folder", str(tmp_path / "nowhere"), "--tracks", str(tracks)])
        )
    with pytest.raises(SystemExit):  # argparse: exactly one of --gt / --folder
        _parser().parse_args(["--gt", gt, "--folder", str(root), "--tracks", str(tracks)])


def test_mot15_form(shared_data, tmp_path, capsys):
    from livetrack.eval.mot import mot15_sequences
    from livetrack.io.mot import read_mot_rows

    seqs = [s for s in mot15_sequences(shared_data / "mot" / "mot15") if s.name == "KITTI-17"]
    if not seqs:
        pytest.skip("MOT15 KITTI-17 ground truth absent")
    rows = read_mot_rows(seqs[0].gt_path, kind="ground truth")
    write_mot_tracks(tmp_path / "KITTI-17.txt", rows[rows[:, 6] != 0])
    args = _parser().parse_args(
        ["--mot15", "--tracks", str(tmp_path), "--sequences", "KITTI-17", "--json"]
    )
    assert command(args) == 0
    recs = [json.loads(x) for x in capsys.readouterr().out.strip().splitlines()]
    assert [r["sequence"] for r in recs] == ["KITTI-17", "COMBINED"] and recs[0][
        "hota"
    ] == pytest.approx(100.0)
    with pytest.raises(ConfigError, match="--size"):
        command(_parser().parse_args(["--mot15", "--tracks", str(tmp_path), "--size", "64x64"]))
