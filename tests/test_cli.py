import json

import pytest

from livetrack.cli import main, parse_params, parse_size, parse_value
from livetrack.errors import ConfigError


def test_parse_value_and_params():
    assert parse_value("3") == 3 and parse_value("0.25") == 0.25
    assert parse_value("True") is True and parse_value("none") is None and parse_value("abc") == "abc"
    assert parse_params(["a=1", "b=x"]) == {"a": 1, "b": "x"}
    with pytest.raises(ConfigError, match="expected NAME=VALUE"):
        parse_params(["oops"])


def test_parse_size():
    assert parse_size("320x240") == (320, 240)
    with pytest.raises(ConfigError):
        parse_size("big")


def test_methods_lists_every_model(capsys):
    from livetrack.motion.registry import MODELS

    assert main(["methods", "--json"]) == 0
    records = [json.loads(line) for line in capsys.readouterr().out.splitlines()]
    assert [r["name"] for r in records] == MODELS.names()
    assert sum(r["default"] for r in records) == 1


def test_unknown_method_is_one_line_exit_2(capsys):
    assert main(["detect", "synth:n_frames=5", "--method", "nope", "--quiet"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "unknown background model 'nope'" in err[0]


def test_missing_source_is_one_line_exit_2(tmp_path, capsys):
    assert main(["detect", str(tmp_path / "missing.avi"), "--out", str(tmp_path / "o"), "--quiet"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "missing.avi" in err[0]


def test_detect_on_synthetic_writes_outputs(tmp_path, capsys):
    out = tmp_path / "run"
    code = main(["detect", "synth:n_frames=40,n_objects=3", "--method", "mog2", "--out", str(out), "--quiet"])
    assert code == 0
    assert (out / "annotated.mp4").exists()
    assert len(list((out / "masks").glob("*.png"))) == 40
    summary = json.loads((out / "summary.json").read_text())
    assert summary["frames"] == 40 and summary["detections"] > 0
    assert "annotated video" in capsys.readouterr().out


def test_bad_param_is_config_error(tmp_path, capsys):
    code = main(["detect", "synth:n_frames=5", "--method", "mog2", "--param", "nosuch=1", "--quiet",
                 "--out", str(tmp_path)])
    assert code == 2
    assert "has no parameter nosuch" in capsys.readouterr().err


def test_eval_cdnet_json(highway_dir, capsys):
    assert main(["eval", "cdnet", str(highway_dir), "--method", "kestrel", "--json", "--max-frames", "600",
                 "--quiet"]) == 0
    rec = json.loads(capsys.readouterr().out.strip())
    assert list(rec) == ["sequence", "method", "tp", "fp", "fn", "tn", "precision", "recall", "f_measure", "fps"]
    assert rec["sequence"] == "highway" and rec["method"] == "kestrel"
    assert 0.85 < rec["f_measure"] < 1 and rec["tp"] > 0


def test_demo_scores_against_truth(tmp_path, capsys):
    out_dir = tmp_path / "demo"
    assert main(["demo", "--out", str(out_dir), "--quiet"]) == 0
    out = capsys.readouterr().out
    assert "against exact ground truth" in out
    coverage = float(out.split("ground truth: ")[1].split("%")[0])
    assert coverage > 80.0, out  # measured 85.8
    for name in ("annotated.mp4", "tracks.txt", "events.jsonl", "summary.json"):
        assert (out_dir / name).exists(), name


def test_detect_with_colour_rules_on_image_folder(tmp_path, capsys):
    import cv2
    import numpy as np

    from livetrack.detect.color import EXAMPLE_CLASS_FILE

    folder = tmp_path / "frames"
    folder.mkdir()
    for i in range(3):
        img = np.full((120, 160, 3), 90, np.uint8)
        cv2.rectangle(img, (20 + 10 * i, 30), (50 + 10 * i, 90), (0, 0, 220), -1)  # a red shirt
        cv2.imwrite(str(folder / f"{i:03d}.png"), img)
    out = tmp_path / "run"
    assert main(["detect", str(folder), "--colors", str(EXAMPLE_CLASS_FILE), "--out", str(out), "--quiet"]) == 0
    summary = json.loads((out / "summary.json").read_text())
    assert summary["frames"] == 3 and summary["detections"] == 3
    assert summary["method"] == "colors:color_classes.toml"
