"""``livetrack liveness gather|train|eval|run`` end to end on a few frames of the real videos."""

import json
from pathlib import Path

import cv2
import numpy as np
import pytest

from livetrack.cli import main


@pytest.fixture(scope="module")
def videos(shared_data: Path) -> Path:
    return shared_data / "liveness" / "videos_b"


@pytest.fixture(scope="module")
def gathered(videos: Path, tmp_path_factory) -> Path:
    out = tmp_path_factory.mktemp("crops")
    assert main(["liveness", "gather", str(videos / "real.mov"), "--out", str(out),
                 "--label", "real", "--skip", "10", "--quiet"]) == 0
    assert main(["liveness", "gather", str(videos / "fake.mp4"), "--out", str(out),
                 "--label", "fake", "--start", "30", "--end", "90", "--skip", "4",
                 "--quiet"]) == 0
    return out


@pytest.fixture(scope="module")
def texture_model(shared_data: Path, tmp_path_factory) -> Path:
    out = tmp_path_factory.mktemp("model") / "texture"
    assert main(["liveness", "train", str(shared_data / "liveness" / "crops_a"),
                 "--model", "texture", "--out", str(out), "--quiet"]) == 0
    return out


def test_gather_counts(gathered, capsys):
    assert len(list((gathered / "real").glob("*.png"))) == 20
    assert len(list((gathered / "fake").glob("*.png"))) == 15


def test_train_prints_the_report_and_saves_the_model(texture_model, capsys, shared_data, tmp_path):
    manifest = json.loads((texture_model / "model.json").read_text())
    assert manifest["kind"] == "texture" and manifest["meta"]["n_val"] == 49
    assert manifest["meta"]["validation"]["accuracy"] >= 0.99
    assert main(["liveness", "train", str(shared_data / "liveness" / "crops_a"), "--model",
                 "texture", "--out", str(tmp_path / "m"), "--json"]) == 0
    summary = json.loads(capsys.readouterr().out)
    assert summary["n_train"] == 148 and summary["validation"]["accuracy"] >= 0.99


def test_eval_json_keys(gathered, texture_model, capsys):
    assert main(["liveness", "eval", str(gathered), "--model", str(texture_model), "--json"]) == 0
    result = json.loads(capsys.readouterr().out)
    for key in ("accuracy", "apcer", "bpcer", "acer", "n_real", "n_fake"):
        assert key in result
    assert (result["n_real"], result["n_fake"]) == (20, 15)
    assert main(["liveness", "eval", str(gathered), "--model", str(texture_model)]) == 0
    assert "APCER" in capsys.readouterr().out


def test_run_writes_video_events_and_a_verdict(videos, texture_model, tmp_path, capsys):
    out = tmp_path / "run"
    assert main(["liveness", "run", str(videos / "fake.mp4"), "--model", str(texture_model),
                 "--out", str(out), "--max-frames", "40", "--json"]) == 0
    s = json.loads(capsys.readouterr().out)
    assert s["frames"] == 40 and s["verdict"] == "fake"
    assert (out / "liveness.mp4").stat().st_size > 0
    events = [json.loads(line) for line in (out / "events.jsonl").read_text().splitlines()]
    assert any(e["kind"] == "spoof_detected" for e in events)
    # two faces in the first frames: the presenter and the phone screen
    assert len([t for t in s["tracks"] if t["frames"] >= 10]) == 2


@pytest.mark.parametrize("argv, message", [
    (["eval", "{empty}", "--model", "{model}"], "no face crops"),
    (["train", "{one_class}", "--model", "texture", "--out", "{tmp}/m"], "fake/ has no face crops"),
    (["eval", "{one_class}", "--model", "{tmp}/absent"], "no such liveness model"),
    (["run", "{video}", "--model", "{tmp}/absent"], "no such liveness model"),
    (["run", "{video}", "--model", "none", "--face-model", "{tmp}/yunet.onnx"], "yunet.onnx"),
])
def test_errors_are_one_line_with_exit_2(argv, message, tmp_path, texture_model, videos, capsys):
    (tmp_path / "empty").mkdir()
    one = tmp_path / "one"
    (one / "real").mkdir(parents=True)
    for i in range(2):
        cv2.imwrite(str(one / "real" / f"{i}.png"), np.full((30, 30, 3), 100 + i, np.uint8))
    fill = {"empty": tmp_path / "empty", "model": texture_model, "one_class": one,
            "tmp": tmp_path, "video": videos / "real.mov"}
    args = ["liveness"] + [a.format(**{k: str(v) for k, v in fill.items()}) for a in argv]
    assert main(args) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and message in err[0]
