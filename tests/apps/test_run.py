"""Tests of livetrack.apps.run: ``livetrack run`` and ``livetrack track-detections``."""

from __future__ import annotations

import argparse
import json
from pathlib import Path

import cv2
import numpy as np
import pytest

from livetrack.apps.run import (
    DEFAULT_SCENE,
    MOTION_TRACKER_PARAMS,
    build_tracker,
    command,
    run_track,
    split_params,
    track_detections,
    track_detections_command,
    tracker_parameter_names,
)
from livetrack.cli.arguments import add_run_arguments as add_arguments
from livetrack.cli.arguments import add_track_detections_arguments
from livetrack.errors import ConfigError, DatasetError, LivetrackError, OutputError, SourceError
from livetrack.io.events import read_events
from livetrack.io.mot import read_mot_tracks
from livetrack.motion.registry import DEFAULT_MODEL
from livetrack.track.registry import DEFAULT_TRACKER, TRACKERS

SMALL = "synth:n_frames=60,n_objects=2,seed=1,empty_frames=10"


def _parse(add, argv: list[str]) -> argparse.Namespace:
    p = argparse.ArgumentParser(prog="livetrack")
    add(p)
    return p.parse_args(argv)


def _video_frames(path) -> int:
    cap = cv2.VideoCapture(str(path))
    n = 0
    while cap.read()[0]:
        n += 1
    return n


def test_defaults_are_the_registries_defaults():
    args = _parse(add_arguments, [])
    # None: run_track takes the camera's (with --config) or the registries' defaults
    assert args.source is None and args.detector is None and args.tracker is None
    assert "occluder=True" in DEFAULT_SCENE and "reenter=True" in DEFAULT_SCENE


def test_run_writes_the_four_outputs(tmp_path, capsys):
    out = tmp_path / "run"
    args = _parse(add_arguments, [SMALL, "--out", str(out), "--quiet", "--detector", "mog2"])
    assert command(args) == 0
    printed = capsys.readouterr().out
    assert "60 frames" in printed and "summary.json" in printed
    summary = json.loads((out / "summary.json").read_text())
    assert summary["frames"] == 60 and summary["detector"] == "mog2"
    assert summary["tracker"] == DEFAULT_TRACKER and summary["error"] is None
    assert summary["tracks"] >= 2 and summary["events"]["track_started"] >= 2
    assert summary["timings"]["detect"]["calls"] == 60 and summary["timings"]["total"]["fps"] > 0
    assert set(summary["outputs"]) == {"video", "tracks", "events"}
    assert _video_frames(out / "annotated.mp4") == 60
    tracks = read_mot_tracks(out / "tracks.txt")
    assert tracks and min(tracks) >= 1 and max(tracks) <= 60  # 1-based frames
    ids = set(np.concatenate([b.ids for b in tracks.values()]).tolist())
    events = read_events(out / "events.jsonl")
    started = {e.track_id for e in events if e.kind == "track_started"}
    ended = {e.track_id for e in events if e.kind == "track_ended"}
    assert ids <= started and started == ended  # every track ends (at the latest at the end)
    assert all(0 <= e.frame < 60 for e in events)
    assert not [p for p in out.iterdir() if p.name.startswith(".")]


def test_run_without_source_uses_the_builtin_scene(tmp_path, capsys):
    assert command(_parse(add_arguments, ["--out", str(tmp_path), "--quiet"])) == 0
    summary = json.loads((tmp_path / "summary.json").read_text())
    assert summary["source"] == DEFAULT_SCENE and summary["frames"] == 300
    assert summary["detector"] == DEFAULT_MODEL and summary["tracker"] == DEFAULT_TRACKER
    # 5 objects; the re-entering one comes back with a new id: a few more ids than objects
    assert 5 <= summary["tracks"] <= 12, summary["tracks"]
    assert summary["events"]["track_started"] == summary["events"]["track_ended"]
    assert summary["timings"]["total"]["calls"] == 300
    assert _video_frames(tmp_path / "annotated.mp4") == 300


def test_motion_tracker_defaults_and_overrides():
    trk = build_tracker(motion=True)
    assert all(getattr(trk, k) == v for k, v in MOTION_TRACKER_PARAMS.items())
    trk = build_tracker(motion=True, new_track_score=0.5)
    assert trk.new_track_score == 0.5 and trk.score_threshold == 0.0
    assert build_tracker().new_track_score == TRACKERS.build(DEFAULT_TRACKER).new_track_score
    for name in TRACKERS.names():  # presets forwarding **params accept them too
        build_tracker(name, motion=True)


def test_tracker_parameter_names_are_the_described_ones():
    import dataclasses

    from livetrack.track.config import MultiTrackerConfig

    fields = {f.name for f in dataclasses.fields(MultiTrackerConfig)}
    assert tracker_parameter_names("kalman") == fields
    assert tracker_parameter_names("sort") == fields
    assert tracker_parameter_names("kalman_ca") == fields - {"motion_model"}  # the preset fixes it
    for name in TRACKERS.names():
        assert tracker_parameter_names(name) == {p.name for p in TRACKERS.describe(name)}


def test_run_max_frames_and_params(tmp_path):
    s = run_track(SMALL, "mog2", out_dir=tmp_path, max_frames=15, progress=False, video=False,
                  params={"history": 50, "blobs.min_area": 30})
    assert s.frames == 15 and "video" not in s.outputs
    assert s.params == {"detector": {"history": 50}, "tracker": {}, "blobs": {"min_area": 30}}
    assert json.loads((tmp_path / "summary.json").read_text())["frames"] == 15


def test_split_params_routes_and_rejects():
    det, trk, blobs = split_params({"history": 50, "min_area": 20, "tracker.x": 1}, "mog2",
                                   DEFAULT_TRACKER)
    assert det == {"history": 50} and blobs == {"min_area": 20} and trk == {"x": 1}
    with pytest.raises(ConfigError, match="nosuch"):
        split_params({"nosuch": 1}, "mog2", DEFAULT_TRACKER)
    with pytest.raises(ConfigError, match="unknown prefix"):
        split_params({"foo.x": 1}, "mog2", DEFAULT_TRACKER)


@pytest.mark.parametrize(
    "kwargs, match",
    [
        ({"tracker": "nope"}, "unknown tracker 'nope'"),
        ({"detector": "nope"}, "unknown background model 'nope'"),
        ({"max_frames": -1}, "max-frames"),
    ],
)
def test_bad_names_are_one_line_errors(tmp_path, kwargs, match):
    with pytest.raises(LivetrackError, match=match) as info:
        run_track(SMALL, out_dir=tmp_path / "o", progress=False, **kwargs)
    assert "\n" not in str(info.value)
    assert not (tmp_path / "o").exists()  # nothing written before the inputs are checked


def test_unwritable_out_folder(tmp_path):
    blocker = tmp_path / "file"
    blocker.write_text("x")
    with pytest.raises(OutputError, match="cannot write") as info:
        run_track(SMALL, out_dir=blocker / "out", progress=False)
    assert "\n" not in str(info.value)


def test_mid_run_error_keeps_outputs_valid(tmp_path):
    frames = tmp_path / "frames"
    frames.mkdir()
    from livetrack.synth import SyntheticScene

    scene = SyntheticScene(n_frames=30, n_objects=2, seed=1, empty_frames=5)
    for i in range(30):
        cv2.imwrite(str(frames / f"{i:04d}.png"), scene.render(i)[0])
    (frames / "0020.png").write_bytes(b"not a png")
    out = tmp_path / "out"
    with pytest.raises(SourceError):
        run_track(str(frames), "mog2", out_dir=out, progress=False)
    summary = json.loads((out / "summary.json").read_text())
    assert summary["frames"] == 20 and summary["error"] and not summary["interrupted"]
    assert _video_frames(out / "annotated.mp4") == 20
    tracks = read_mot_tracks(out / "tracks.txt")
    assert max(tracks, default=0) <= 20
    read_events(out / "events.jsonl")  # every line parses


def test_ctrl_c_writes_summary(tmp_path):
    def stop(result):
        if result.frame.index == 9:
            raise KeyboardInterrupt

    with pytest.raises(KeyboardInterrupt):
        run_track(SMALL, "mog2", out_dir=tmp_path, progress=False, on_frame=stop)
    summary = json.loads((tmp_path / "summary.json").read_text())
    assert summary["interrupted"] and summary["frames"] == 10
    assert _video_frames(tmp_path / "annotated.mp4") == 10


# --------------------------------------------------------------------------- track-detections


def _write_dets(path, n_frames: int = 30) -> None:
    """Two boxes moving in opposite directions, plus a frame gap at 12."""
    lines = []
    for f in range(1, n_frames + 1):
        if f == 12:
            continue
        lines.append(f"{f},-1,{10 + 3 * f},50,20,40,0.97,-1,-1,-1")
        lines.append(f"{f},-1,{200 - 3 * f},120,24,44,0.95,-1,-1,-1")
    path.write_text("\n".join(lines) + "\n")


def test_track_detections_command(tmp_path, capsys):
    det = tmp_path / "det.txt"
    _write_dets(det)
    out = tmp_path / "res" / "tracks.txt"
    args = _parse(add_track_detections_arguments, [str(det), "--out", str(out)])
    assert args.tracker == DEFAULT_TRACKER
    assert track_detections_command(args) == 0
    assert "tracks" in capsys.readouterr().out
    tracks = read_mot_tracks(out)
    ids = set(np.concatenate([b.ids for b in tracks.values()]).tolist())
    assert len(ids) == 2  # two objects, no id switch across the gap
    assert max(tracks) <= 30
    for b in tracks.values():  # ids follow their own object: the upper box is the first one
        if len(b) == 2:
            assert b.ids[np.argmin(b.xyxy[:, 1])] == min(ids)


def test_track_detections_errors(tmp_path):
    det = tmp_path / "det.txt"
    det.write_text("1,-1,10,20,30,40,0.9,-1,-1,-1\n2,-1,ten,20,30,40,0.9,-1,-1,-1\n")
    with pytest.raises(DatasetError, match=r"det.txt:2") as info:
        track_detections(det, tmp_path / "t.txt")
    assert "\n" not in str(info.value) and not (tmp_path / "t.txt").exists()
    _write_dets(det)
    with pytest.raises(ConfigError, match="unknown tracker"):
        track_detections(det, tmp_path / "t.txt", "nope")
    blocker = tmp_path / "file"
    blocker.write_text("x")
    with pytest.raises(LivetrackError):
        track_detections(det, blocker / "t.txt")


def test_every_registered_tracker_runs(tmp_path):
    det = tmp_path / "det.txt"
    _write_dets(det, 15)
    for name in TRACKERS.names():
        r = track_detections(det, tmp_path / f"{name}.txt", name)
        assert r["frames"] == 15 and r["rows"] > 0, name


def _mot15_gt(shared_data, seq: str):
    if seq == "TUD-Campus":
        import motmetrics

        return Path(motmetrics.__file__).parent / "data" / "TUD-Campus" / "gt.txt"
    return shared_data / "mot" / "mot15" / seq / "gt" / "gt.txt"


@pytest.mark.parametrize("seq", ["TUD-Campus", "KITTI-17"])
def test_track_detections_on_mot15_meets_the_targets(shared_data, tmp_path, capsys, seq):
    """The CLI path (size and length from the sequence, every reported track written)
    reproduces the tuned tracker: HOTA >= 50 and MOTA >= 65 online, better offline."""
    from livetrack.eval.mot import evaluate_mot
    from livetrack.io.mot import MOT15_SEQINFO

    det = shared_data / "mot" / "mot15" / seq / "det" / "det.txt"
    gt = _mot15_gt(shared_data, seq)
    if not det.is_file() or not gt.is_file():
        pytest.skip(f"MOT15 {seq} detections or ground truth not found ({det}, {gt})")
    w, h, n = MOT15_SEQINFO[seq]
    scores = []
    for extra in ([], ["--offline"]):
        out = tmp_path / f"{seq}{''.join(extra)}.txt"
        args = _parse(add_track_detections_arguments, [str(det), "--out", str(out), *extra])
        assert track_detections_command(args) == 0
        assert f"{n} frames" in capsys.readouterr().out
        scores.append(evaluate_mot(gt, out, (w, h)))
    online, offline = scores
    assert online["hota"] >= 50.0 and online["mota"] >= 65.0, online
    assert offline["hota"] >= online["hota"] and offline["mota"] >= online["mota"], offline
