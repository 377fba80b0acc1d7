"""Bad inputs on the command line as a user gives them: one ``error:`` line, exit code 2.

Each class of fault a user found (issue 16, "Reliability") has one subprocess case, run as
``python -m livetrack ...`` (exit code 2, exactly one stderr line naming the input, outputs
valid afterwards), and its other cases in-process through :func:`livetrack.cli.main`:

- tracebacks instead of one line (1x1 frames, non-UTF-8 TOML / JSON / temporalROI.txt,
  a liveness model.json that is a list or whose kind is a list, --out of the wrong kind,
  out-of-range counts, a MOT coordinate of 1e39);
- nonsense that was accepted (a text file as a video, --max-frames -1, --max-crops -1,
  --threshold 5);
- messages that did not name the input (--param blobs.min_area=abc, a CDnet mask of the
  wrong size, an OTB box outside the image, a liveness model of size 0);
- two stderr lines where one was promised (an image folder with a corrupt JPEG).
"""

from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

import cv2
import numpy as np
import pytest

import livetrack
from livetrack.cli import main

SRC = Path(livetrack.__file__).resolve().parents[1]


# --------------------------------------------------------------------------- inputs


def _jpeg(seed: int) -> bytes:
    image = np.random.default_rng(seed).integers(0, 255, (48, 64, 3), dtype=np.uint8)
    return cv2.imencode(".jpg", image)[1].tobytes()


@pytest.fixture(scope="module")
def bad(tmp_path_factory) -> dict[str, Path]:
    """Small bad inputs, written once."""
    root = tmp_path_factory.mktemp("bad")
    paths: dict[str, Path] = {"root": root}

    tiny = root / "tiny"  # 1x1-pixel frames
    tiny.mkdir()
    for i in range(3):
        cv2.imwrite(str(tiny / f"{i:04d}.png"), np.full((1, 1, 3), 40 * i, np.uint8))
    paths["tiny"] = tiny

    corrupt = root / "corrupt"  # frame 2 of 4 is a JPEG cut in half
    corrupt.mkdir()
    for i in range(4):
        data = _jpeg(i)
        (corrupt / f"{i:04d}.jpg").write_bytes(data[: len(data) // 2] if i == 2 else data)
    paths["corrupt"] = corrupt

    (root / "notes").write_text("a plain text file, not a video\n" * 20)
    paths["notes"] = root / "notes"
    (root / "binary.toml").write_bytes(b"\xff\xfe[[camera]]\x00\x01")
    paths["binary_toml"] = root / "binary.toml"
    (root / "blobs.toml").write_text(
        "[[camera]]\nsource = 'synth:n_frames=3'\n[camera.detector]\nmethod = 'framediff'\n"
        "blobs = { min_area = 'abc' }\n")
    paths["blobs_toml"] = root / "blobs.toml"
    (root / "det.txt").write_text("1,-1,10,10,20,20,0.9\n2,-1,1e39,10,20,20,0.9\n")
    paths["det"] = root / "det.txt"
    (root / "folder_out").mkdir()
    paths["folder_out"] = root / "folder_out"
    (root / "file_out").write_text("not a folder")
    paths["file_out"] = root / "file_out"

    crops = root / "crops"  # a liveness data folder
    for label, grey in (("real", 150), ("fake", 60)):
        (crops / label).mkdir(parents=True)
        for i in range(2):
            cv2.imwrite(str(crops / label / f"{i}.png"), np.full((24, 24, 3), grey + i, np.uint8))
    paths["crops"] = crops
    manifest = {"format": 1, "kind": "texture", "labels": ["fake", "real"], "positive": "real",
                "preprocessing": {"feature": "lbp_u2_color", "input": "bgr_uint8", "size": 64,
                                  "color_spaces": ["ycrcb", "hsv"], "radii": [1, 2, 3],
                                  "points": 8, "grid": [1, 1], "n_features": 1062},
                "meta": {}}
    models = {
        "model_list": [manifest],
        "model_kind_list": dict(manifest, kind=["texture"]),
        "model_size0": dict(manifest, preprocessing=dict(manifest["preprocessing"], size=0)),
    }
    for name, content in models.items():
        (root / name).mkdir()
        (root / name / "model.json").write_text(json.dumps(content))
        (root / name / "svm.joblib").write_bytes(b"")
        paths[name] = root / name
    (root / "model_binary").mkdir()
    (root / "model_binary" / "model.json").write_bytes(b"\xff\xd8\xff\xe0 not json")
    paths["model_binary"] = root / "model_binary"

    cdnet = root / "cdnet"  # frame 3's mask is 20x20, the frames 40x32
    (cdnet / "input").mkdir(parents=True)
    (cdnet / "groundtruth").mkdir()
    for k in range(1, 5):
        cv2.imwrite(str(cdnet / "input" / f"in{k:06d}.jpg"), np.zeros((32, 40, 3), np.uint8))
        cv2.imwrite(str(cdnet / "groundtruth" / f"gt{k:06d}.png"),
                    np.zeros((20, 20) if k == 3 else (32, 40), np.uint8))
    (cdnet / "temporalROI.txt").write_text("2 4\n")
    paths["cdnet"] = cdnet
    cdnet_bin = root / "cdnet_binary_roi"  # a non-UTF-8 temporalROI.txt
    (cdnet_bin / "input").mkdir(parents=True)
    (cdnet_bin / "groundtruth").mkdir()
    cv2.imwrite(str(cdnet_bin / "input" / "in000001.jpg"), np.zeros((32, 40, 3), np.uint8))
    (cdnet_bin / "temporalROI.txt").write_bytes(b"\xff\xfe1\x001")
    paths["cdnet_binary_roi"] = cdnet_bin

    otb = root / "otb"  # line 3 puts the target at (500, 500) in a 64x48 image
    (otb / "img").mkdir(parents=True)
    for i in range(1, 6):
        image = np.zeros((48, 64, 3), np.uint8)
        image[10 + i:30 + i, 10:30] = 200
        cv2.imwrite(str(otb / "img" / f"{i:04d}.jpg"), image)
    (otb / "groundtruth_rect.txt").write_text(
        "11,12,20,20\n11,13,20,20\n500,500,20,20\n11,15,20,20\n11,16,20,20\n")
    paths["otb"] = otb
    return paths


def _cli(capsys, *argv: object) -> tuple[int, str, str]:
    """``livetrack ARGV`` in-process: the exit code (argparse's too), stdout, stderr."""
    try:
        code = main([str(a) for a in argv])
    except SystemExit as exc:
        code = exc.code
    out, err = capsys.readouterr()
    return code, out, err


def _subprocess(*argv: object, cwd: Path) -> subprocess.CompletedProcess:
    env = dict(os.environ, PYTHONPATH=os.pathsep.join([str(SRC), os.environ.get("PYTHONPATH", "")]))
    return subprocess.run([sys.executable, "-m", "livetrack", *map(str, argv)], cwd=cwd, env=env,
                          capture_output=True, text=True, timeout=120)


def _one_line(code: int, err: str, *words: object) -> str:
    """Exit code 2 and exactly one stderr line holding every word; that line."""
    lines = err.strip().splitlines()
    assert code == 2, err
    assert len(lines) == 1, err
    assert "Traceback" not in err and "warning" not in err.lower(), err
    for word in words:
        assert str(word) in lines[0], (word, lines[0])
    return lines[0]


# --------------------------------------------------------------------------- tracebacks


def test_tiny_frames_are_one_line_in_a_real_process(bad, tmp_path):
    proc = _subprocess("detect", bad["tiny"], "--method", "framediff", "--no-video", "--quiet",
                       "--out", tmp_path / "out", cwd=tmp_path)
    _one_line(proc.returncode, proc.stderr, bad["tiny"], "1x1", "16x16")
    assert proc.stdout == ""


@pytest.mark.parametrize("case, argv, words", [
    ("tiny frames, video on", ["run", "{tiny}", "--detector", "framediff", "--no-db", "--quiet",
                               "--out", "{out}"], ["{tiny}", "1x1"]),
    ("binary deployment TOML", ["run", "--config", "{binary_toml}", "--out", "{out}"],
     ["{binary_toml}", "not UTF-8"]),
    ("binary colour TOML", ["detect", "synth:n_frames=2", "--colors", "{binary_toml}",
                            "--out", "{out}", "--quiet"], ["{binary_toml}", "not UTF-8"]),
    ("binary model.json", ["liveness", "eval", "{crops}", "--model", "{model_binary}"],
     ["model.json", "not UTF-8"]),
    ("binary temporalROI.txt", ["eval", "cdnet", "{cdnet_binary_roi}", "--quiet"],
     ["temporalROI.txt", "not UTF-8"]),
    ("model.json a list", ["liveness", "eval", "{crops}", "--model", "{model_list}"],
     ["model.json", "list"]),
    ("model kind a list", ["liveness", "eval", "{crops}", "--model", "{model_kind_list}"],
     ["model.json", "kind", "['texture']"]),
    ("train --out a file", ["liveness", "train", "{crops}", "--model", "texture",
                            "--out", "{file_out}"], ["--out", "{file_out}", "not a folder"]),
    ("track-detections --out a folder", ["track-detections", "{det}", "--out", "{folder_out}"],
     ["--out", "{folder_out}", "not a file"]),
    ("gather --margin -2", ["liveness", "gather", "{tiny}", "--out", "{out}", "--label", "real",
                            "--margin", "-2"], ["--margin", "-2", "[0, 10]"]),
    ("bench motion --repeats 0", ["bench", "motion", "--repeats", "0"],
     ["--repeats", "0", ">= 1"]),
    ("bench motion --frames 0", ["bench", "motion", "--frames", "0"], ["--frames", "0", ">= 1"]),
    ("MOT coordinate 1e39", ["track-detections", "{det}", "--out", "{out}/tracks.txt"],
     ["{det}:2", "1e39"]),
    ("track --init 1e39", ["track", "synth:n_frames=3", "--init", "1e39,0,5,5", "--quiet",
                           "--out", "{out}"], ["--init", "1e39", "1e7"]),
])
def test_what_raised_a_traceback_is_one_line(bad, tmp_path, capsys, case, argv, words):
    fill = {**{k: str(v) for k, v in bad.items()}, "out": str(tmp_path / "out")}
    code, _, err = _cli(capsys, *(a.format(**fill) for a in argv))
    _one_line(code, err, *(w.format(**fill) for w in words))
    if "tracks.txt" in " ".join(argv):
        assert not (tmp_path / "out" / "tracks.txt").exists()  # nothing half-written


# --------------------------------------------------------------------------- accepted nonsense


def test_threshold_outside_zero_one_is_refused_in_a_real_process(bad, tmp_path):
    proc = _subprocess("liveness", "eval", bad["crops"], "--model", bad["model_list"],
                       "--threshold", "5", cwd=tmp_path)
    _one_line(proc.returncode, proc.stderr, "--threshold", "5", "[0, 1]")


@pytest.mark.parametrize("case, argv, words", [
    ("text file as a video", ["detect", "{notes}", "--out", "{out}", "--quiet"],
     ["{notes}", "video"]),
    ("detect --max-frames -1", ["detect", "synth", "--max-frames", "-1"],
     ["--max-frames", "-1", ">= 0"]),
    ("run --max-frames -1", ["run", "--max-frames", "-1"], ["--max-frames", "-1", ">= 0"]),
    ("track --max-frames -1", ["track", "synth", "--auto", "--max-frames", "-1"],
     ["--max-frames", "-1"]),
    ("liveness run --max-frames -1", ["liveness", "run", "synth", "--model", "none",
                                      "--max-frames", "-1"], ["--max-frames", "-1"]),
    ("gather --max-crops -1", ["liveness", "gather", "{tiny}", "--out", "{out}", "--label",
                               "real", "--max-crops", "-1"], ["--max-crops", "-1", ">= 1"]),
    ("gather --confidence 2", ["liveness", "gather", "{tiny}", "--out", "{out}", "--label",
                               "real", "--confidence", "2"], ["--confidence", "2", "[0, 1]"]),
    ("eval --threshold nan", ["liveness", "eval", "{crops}", "--model", "{model_list}",
                              "--threshold", "nan"], ["--threshold", "nan"]),
    ("train --val-fraction 1", ["liveness", "train", "{crops}", "--model", "texture", "--out",
                                "{out}", "--val-fraction", "1"], ["--val-fraction", "(0, 1)"]),
    ("batch --workers 0", ["batch", "synth", "--out", "{out}", "--workers", "0"],
     ["--workers", "0"]),
    ("serve --port 70000", ["serve", "--port", "70000"], ["--port", "70000", "65535"]),
    ("events --limit -3", ["events", "{out}/e.sqlite", "--limit", "-3"], ["--limit", "-3"]),
])
def test_nonsense_is_refused(bad, tmp_path, capsys, case, argv, words):
    fill = {**{k: str(v) for k, v in bad.items()}, "out": str(tmp_path / "out")}
    code, out, err = _cli(capsys, *(a.format(**fill) for a in argv))
    _one_line(code, err, *(w.format(**fill) for w in words))


# --------------------------------------------------------------------------- naming the input


def test_a_param_of_the_wrong_kind_is_named_in_a_real_process(tmp_path):
    proc = _subprocess("run", "synth:n_frames=3", "--detector", "framediff", "--no-db",
                       "--quiet", "--param", "blobs.min_area=abc", "--out", tmp_path / "o",
                       cwd=tmp_path)
    _one_line(proc.returncode, proc.stderr, "min_area", "'abc'", "an integer")


@pytest.mark.parametrize("case, argv, words", [
    ("detector param", ["detect", "synth:n_frames=2", "--method", "framediff", "--param",
                        "threshold=abc", "--out", "{out}"], ["threshold", "'abc'", "a number"]),
    ("tracker param nan", ["run", "synth:n_frames=2", "--detector", "framediff", "--no-db",
                           "--param", "tracker.max_misses=nan", "--out", "{out}"],
     ["max_misses", "nan", "finite"]),
    ("int param 2.5", ["run", "synth:n_frames=2", "--detector", "framediff", "--no-db",
                       "--param", "median_size=2.5", "--out", "{out}"],
     ["median_size", "2.5", "whole number"]),
    ("blobs in a deployment file", ["run", "--config", "{blobs_toml}", "--no-db", "--out",
                                    "{out}"], ["min_area", "'abc'", "an integer"]),
    ("a kernel of 1e9 pixels", ["run", "synth:n_frames=2", "--detector", "framediff", "--no-db",
                                "--param", "blobs.open_size=1e9", "--out", "{out}"],
     ["open_size", "1000000000", "[0, 99]"]),
    ("a model's sample count", ["detect", "synth:n_frames=2", "--method", "kde", "--param",
                                "n_samples=1000000", "--out", "{out}"],
     ["n_samples=1000000", "[1, 500]"]),
    ("CDnet mask of the wrong size", ["eval", "cdnet", "{cdnet}", "--method", "framediff",
                                      "--quiet"], ["gt000003.png", "frame 3", "20x20", "40x32"]),
    ("OTB box outside the image", ["eval", "sot", "{otb}", "--tracker", "ncc", "--quiet"],
     ["groundtruth_rect.txt:3", "outside the 64x48 image"]),
    ("liveness model of size 0", ["liveness", "eval", "{crops}", "--model", "{model_size0}"],
     ["model.json", "size", "0", "[4, 1024]"]),
])
def test_messages_name_the_input(bad, tmp_path, capsys, case, argv, words):
    fill = {**{k: str(v) for k, v in bad.items()}, "out": str(tmp_path / "out")}
    code, _, err = _cli(capsys, *(a.format(**fill) for a in argv))
    _one_line(code, err, *(w.format(**fill) for w in words))


# --------------------------------------------------------------------------- one line, not two


def test_a_corrupt_jpeg_is_one_line_and_the_outputs_stay_valid(bad, tmp_path):
    out = tmp_path / "out"
    proc = _subprocess("run", bad["corrupt"], "--detector", "framediff", "--no-db", "--quiet",
                       "--out", out, cwd=tmp_path)
    _one_line(proc.returncode, proc.stderr, bad["corrupt"] / "0002.jpg", "corrupt")
    summary = json.loads((out / "summary.json").read_text())
    assert summary["frames"] == 2 and "0002.jpg" in summary["error"]
    rows = (out / "tracks.txt").read_text().splitlines()
    assert all(len(row.split(",")) == 10 for row in rows)  # whole MOTChallenge lines only
    cap = cv2.VideoCapture(str(out / "annotated.mp4"))
    assert cap.isOpened() and cap.read()[0]  # the video of the two good frames plays
    cap.release()


@pytest.mark.parametrize("argv", [
    ["detect", "{corrupt}", "--method", "framediff", "--quiet", "--out", "{out}"],
    ["track", "{corrupt}", "--init", "10,10,20,20", "--quiet", "--out", "{out}"],
    ["liveness", "gather", "{corrupt}", "--out", "{out}", "--label", "real", "--quiet",
     "--face-detector", "haar"],
])
def test_a_corrupt_jpeg_is_one_line_for_every_job(bad, tmp_path, capfd, argv):
    fill = {**{k: str(v) for k, v in bad.items()}, "out": str(tmp_path / "out")}
    try:
        code = main([a.format(**fill) for a in argv])
    except SystemExit as exc:
        code = exc.code
    err = capfd.readouterr().err  # descriptor 2: what libjpeg itself would print shows here
    _one_line(code, err, "0002.jpg", "Premature end of JPEG file")
