"""Tests of the ``livetrack`` command (livetrack.cli): parsing, dispatch, error policy, startup."""

import ast
import importlib
import json
import os
import subprocess
import sys
from pathlib import Path

import pytest

import livetrack
from livetrack import cli
from livetrack.cli import COMMANDS, build_parser, main
from livetrack.errors import ConfigError
from livetrack.motion.registry import MODELS
from livetrack.track.registry import TRACKERS
from livetrack.track.single.registry import SINGLE_TRACKERS

SRC = Path(livetrack.__file__).resolve().parents[1]
APPS = Path(livetrack.__file__).resolve().parent / "apps"
HEAVY = ("numpy", "cv2")


def _python(*args: str) -> subprocess.CompletedProcess:
    """Run this interpreter on the livetrack under test (not an installed copy)."""
    env = dict(os.environ, PYTHONPATH=os.pathsep.join([str(SRC), os.environ.get("PYTHONPATH", "")]))
    return subprocess.run([sys.executable, *args], capture_output=True, text=True, env=env,
                          timeout=120)


def _imported(importtime_stderr: str) -> set[str]:
    """Top-level packages of the modules an ``-X importtime`` run imported."""
    return {line.rsplit("|", 1)[-1].strip().split(".")[0]
            for line in importtime_stderr.splitlines() if line.startswith("import time:")}


def _help(capsys, *argv: str) -> str:
    with pytest.raises(SystemExit) as exc:
        main([*argv, "--help"])
    assert exc.value.code == 0
    return capsys.readouterr().out


@pytest.mark.parametrize("argv", [["--version"], ["--help"], ["run", "--help"], ["track", "--help"]])
def test_startup_imports_neither_numpy_nor_opencv(argv):
    proc = _python("-X", "importtime", "-m", "livetrack", *argv)
    assert proc.returncode == 0, proc.stderr
    imported = _imported(proc.stderr)
    assert "livetrack" in imported  # the parse of -X importtime output works
    assert not imported & set(HEAVY), sorted(imported & set(HEAVY))
    assert ("livetrack 0.1.0" if argv == ["--version"] else "usage: livetrack") in proc.stdout


def test_every_sub_command_parses_and_helps_without_numpy_or_opencv():
    script = (
        "import contextlib, io, sys\n"
        "from livetrack.cli import COMMANDS, build_parser\n"
        "for cmd in COMMANDS:\n"
        "    with contextlib.redirect_stdout(io.StringIO()), contextlib.suppress(SystemExit):\n"
        "        build_parser().parse_args([*cmd.path, '--help'])\n"
        "print(len(COMMANDS), sorted(m for m in sys.modules if m.split('.')[0] in ('numpy', 'cv2')))\n"
    )
    proc = _python("-c", script)
    assert proc.returncode == 0, proc.stderr
    assert proc.stdout.split() == [str(len(COMMANDS)), "[]"]


def test_every_command_has_a_handler_in_apps():
    paths = [c.path for c in COMMANDS]
    assert len(set(paths)) == len(paths)
    parser = build_parser()
    for cmd in COMMANDS:
        assert cmd.handler.startswith("livetrack.apps."), cmd.handler
        assert callable(cli.load_handler(cmd.handler)), cmd.handler
        # the parser routes the words to this handler (required arguments satisfied by dummies)
        words = {"gt": ["--gt", "g", "--tracks", "t"], "train": ["d", "--model", "texture",
                 "--out", "o"], "run": ["s", "--model", "m"], "gather": ["v", "--out", "o",
                 "--label", "real"], "eval": ["d", "--model", "m"]}
        extra = {("track",): ["s", "--auto"], ("track-detections",): ["d", "--out", "o"],
                 ("detect",): ["s"], ("eval", "cdnet"): ["s"], ("eval", "sot"): ["s"],
                 ("eval", "mot"): words["gt"], ("liveness", "gather"): words["gather"],
                 ("liveness", "train"): words["train"], ("liveness", "eval"): words["eval"],
                 ("liveness", "run"): words["run"], ("events",): ["db"],
                 ("counts",): ["db", "--by", "hour"], ("report",): ["db", "--out", "o"],
                 ("batch",): ["v", "--out", "o"]}.get(
                     cmd.path, [])
        assert parser.parse_args([*cmd.path, *extra]).handler == cmd.handler


def test_apps_never_import_the_cli_nor_define_arguments():
    for path in sorted(APPS.glob("*.py")):
        tree = ast.parse(path.read_text())
        for node in ast.walk(tree):
            if isinstance(node, ast.ImportFrom):
                assert not (node.module or "").startswith("livetrack.cli"), path.name
            elif isinstance(node, ast.Import):
                assert not any(a.name.startswith("livetrack.cli") for a in node.names), path.name
            elif isinstance(node, ast.FunctionDef):
                assert not (node.name.startswith("add_") and node.name.endswith("arguments")), (
                    f"{path.name}: {node.name} belongs in livetrack.cli.arguments")


def test_cli_defaults_match_the_apps():
    from livetrack.apps.run import DEFAULT_OUT
    from livetrack.cli.arguments import RUN_OUT

    assert RUN_OUT == DEFAULT_OUT


def test_run_help_names_the_trackers_and_background_models(capsys):
    out = " ".join(_help(capsys, "run").split())  # argparse wraps the help text
    for name in TRACKERS.names() + MODELS.names():
        assert f" {name}," in out or f" {name} " in out, name
    out = " ".join(_help(capsys, "track-detections").split())
    assert all(f" {name}" in out for name in TRACKERS.names())


def test_track_help_names_the_single_object_trackers(capsys):
    out = " ".join(_help(capsys, "track").split())
    for name in SINGLE_TRACKERS.names():
        assert f" {name}," in out or f" {name} " in out, name
    out = " ".join(_help(capsys, "eval", "sot").split())
    assert all(f" {name}" in out for name in SINGLE_TRACKERS.names())


def test_liveness_options_come_from_the_registries(capsys):
    from livetrack.detect.registry import FACE_DETECTOR_CHOICES
    from livetrack.liveness.registry import LIVENESS_MODELS

    out = _help(capsys, "liveness", "train")
    assert "{" + ",".join(LIVENESS_MODELS.names()) + "}" in out
    out = _help(capsys, "liveness", "gather")
    assert "{" + ",".join(FACE_DETECTOR_CHOICES) + "}" in out


def test_library_error_is_one_line_exit_2(monkeypatch, capsys):
    def handler(args):
        raise ConfigError("--thing 'x': use y")

    monkeypatch.setattr(cli, "load_handler", lambda target: handler)
    assert main(["methods"]) == 2
    captured = capsys.readouterr()
    assert captured.err == "livetrack: error: --thing 'x': use y\n" and captured.out == ""


def test_ctrl_c_exits_130(monkeypatch, capsys):
    def handler(args):
        raise KeyboardInterrupt

    monkeypatch.setattr(cli, "load_handler", lambda target: handler)
    assert main(["methods"]) == 130
    assert capsys.readouterr().err.strip() == (
        "livetrack: stopped by Ctrl-C; what was written so far is complete")


@pytest.mark.parametrize("name, code", [("SIGTERM", 143), ("SIGHUP", 129)])
def test_stop_signals_unwind_like_ctrl_c(monkeypatch, capsys, name, code):
    import os
    import signal
    import time

    seen = []

    def handler(args):
        try:
            os.kill(os.getpid(), getattr(signal, name))
            time.sleep(5)  # the handler raises before this ends
        except KeyboardInterrupt:
            seen.append("unwound")  # a job's finally blocks run: outputs closed, summary written
            raise

    monkeypatch.setattr(cli, "load_handler", lambda target: handler)
    sig = getattr(signal, name)
    inherited = signal.signal(sig, signal.SIG_DFL)  # a harness may run us with SIGHUP ignored
    try:
        assert main(["methods"]) == code
    finally:
        signal.signal(sig, inherited)
    assert seen == ["unwound"]
    assert capsys.readouterr().err.strip() == (
        f"livetrack: stopped by {name}; what was written so far is complete")


def test_signal_handlers_are_put_back(monkeypatch):
    import signal

    before = signal.getsignal(signal.SIGTERM)
    monkeypatch.setattr(cli, "load_handler", lambda target: lambda args: 0)
    assert main(["methods"]) == 0
    assert signal.getsignal(signal.SIGTERM) is before


def test_a_bug_keeps_its_traceback(monkeypatch):
    def handler(args):
        raise RuntimeError("bug")

    monkeypatch.setattr(cli, "load_handler", lambda target: handler)
    with pytest.raises(RuntimeError, match="bug"):
        main(["methods"])


def test_handler_is_imported_only_when_its_command_runs(monkeypatch, capsys):
    loaded = []
    real = importlib.import_module

    def spy(name, *a, **k):
        loaded.append(name)
        return real(name, *a, **k)

    monkeypatch.setattr(cli.importlib, "import_module", spy)
    assert main(["methods", "--kind", "liveness"]) == 0
    assert loaded[0] == "livetrack.apps.methods"  # the registries load the entries afterwards
    assert not [n for n in loaded[1:] if n.startswith("livetrack.apps")]
    assert "texture" in capsys.readouterr().out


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
    assert "against exact ground truth" in out and "analytics against the scene's script" in out
    coverage = float(out.split("ground truth: ")[1].split("%")[0])
    assert coverage > 90.0, out  # measured 97.8 on scene seeds 0-3
    for name in ("annotated.mp4", "tracks.txt", "events.jsonl", "summary.json", "frame.jpg"):
        assert (out_dir / "street" / name).exists(), name
    assert (out_dir / "events.sqlite").is_file() and "livetrack events" in out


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
