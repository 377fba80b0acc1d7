"""The options of every ``livetrack`` sub-command: pure argparse, nothing heavy imported.

One ``add_<command>_arguments(parser)`` per sub-command.  Defaults and the names
listed in the help come from the registries (:mod:`livetrack.motion.registry`,
:mod:`livetrack.track.registry`, :mod:`livetrack.track.single.registry`,
:mod:`livetrack.detect.registry`, :mod:`livetrack.liveness.registry`) and
:mod:`livetrack.catalog`, which import neither numpy nor OpenCV, so that
``livetrack --help`` and ``livetrack run --help`` start fast.  Names are listed in
the help rather than enforced with ``choices``: an unknown name reaches the
library, whose one-line error lists the choices (exit code 2).  Every numeric
option takes its ``type=`` from :mod:`livetrack.cli.values` (the range is
checked at parse time, one line naming the option, the value and the range),
and so does every ``--out`` (a folder must not be an existing file, a file not
an existing folder).
"""

from __future__ import annotations

import argparse

from livetrack.catalog import FAMILIES, KINDS
from livetrack.cli.values import (
    float_range,
    int_range,
    non_negative_float,
    non_negative_int,
    out_file,
    out_folder,
    port,
    positive_int,
    probability,
)
from livetrack.detect.registry import FACE_DETECTOR_AUTO, FACE_DETECTOR_CHOICES
from livetrack.liveness.registry import LIVENESS_MODELS
from livetrack.motion.registry import DEFAULT_MODEL, MODELS
from livetrack.registry import Registry
from livetrack.store.times import BUCKETS
from livetrack.track.registry import DEFAULT_TRACKER, TRACKERS
from livetrack.track.single.registry import DEFAULT_SINGLE_TRACKER, SINGLE_TRACKERS

#: ``livetrack run --out`` default: ``livetrack.apps.run.DEFAULT_OUT``, spelt here because that
#: module imports numpy
RUN_OUT = "livetrack_run"
#: ``--reconnect`` choices: ``livetrack.io.frame_source.RECONNECT_MODES``, spelt here because
#: that module imports OpenCV
RECONNECT = ("auto", "always", "never")


def _names(registry: Registry) -> str:
    return ", ".join(registry.names())


def _model_help(what: str = "background model") -> str:
    return f"{what}: {_names(MODELS)} (default: {DEFAULT_MODEL}; see `livetrack methods --kind models`)"


def _tracker_help() -> str:
    return (f"multi-object tracker: {_names(TRACKERS)} (default: {DEFAULT_TRACKER}; "
            "see `livetrack methods --kind trackers`)")


def _single_help() -> str:
    return (f"single-object tracker: {_names(SINGLE_TRACKERS)} (default: {DEFAULT_SINGLE_TRACKER}; "
            "see `livetrack methods --kind single`)")


def _model_options(p: argparse.ArgumentParser) -> None:
    """``--param`` and the options every background model takes (see ``build_model``)."""
    p.add_argument("--param", action="append", metavar="NAME=VALUE", help="model parameter (repeatable)")
    p.add_argument("--shadows", action="store_true", help="mark shadows (HSV rule, Cucchiara et al. 2003)")
    p.add_argument("--illumination", action="store_true", help="compensate global illumination changes")
    p.add_argument("--scene-cut", action="store_true", help="re-learn after a scene cut (Nagasaka & Tanaka)")


def _face_options(p: argparse.ArgumentParser) -> None:
    """``--face-detector``, ``--face-model`` and ``--confidence``."""
    p.add_argument("--face-detector", default="auto", choices=FACE_DETECTOR_CHOICES,
                   help=f"{FACE_DETECTOR_AUTO} (default); haar is OpenCV's Viola-Jones cascade; "
                        "see `livetrack methods --kind faces`")
    p.add_argument("--face-model", metavar="ONNX",
                   help="YuNet model file (default: $LIVETRACK_FACE_MODEL or the shared data's)")
    p.add_argument("--confidence", type=probability, default=0.6,
                   help="minimum face-detector score in [0, 1] (default: 0.6)")


# --------------------------------------------------------------------------- main jobs


def _reconnect_option(p: argparse.ArgumentParser) -> None:
    """``--reconnect never|always|auto``: what a source does when it ends or drops."""
    p.add_argument("--reconnect", choices=RECONNECT, default="auto",
                   help="when the source ends or drops: auto (default) ends a finite file (also "
                        "one served over HTTP) and reconnects a live stream or camera with "
                        "backoff; always reopens on any end (a file loops); never ends the "
                        "run at the first end or drop")


def _detect_size_option(p: argparse.ArgumentParser, what: str = "the detector") -> None:
    p.add_argument("--detect-size", metavar="WxH|H",
                   help=f"run {what} on a downscaled copy of each frame (e.g. 320x180, or a "
                        "height such as 180); boxes, tracks and outputs stay at full resolution")


def add_demo_arguments(p: argparse.ArgumentParser) -> None:
    """Options of ``livetrack demo``."""
    p.add_argument("--out", default="livetrack_demo", type=out_folder,
                   help="output folder (default: ./livetrack_demo)")
    p.add_argument("--method", default=None,
                   help=_model_help() + "; default: the example deployment file's")
    p.add_argument("--quiet", action="store_true", help="no progress bar")


def add_methods_arguments(p: argparse.ArgumentParser) -> None:
    """Options of ``livetrack methods``."""
    kinds = "; ".join(f"{k}: {f.title}" for k, f in FAMILIES.items())
    p.add_argument("name", nargs="?", metavar="NAME",
                   help="show one entry with parameter docs (every registry is searched)")
    p.add_argument("--kind", choices=KINDS, help=f"list one registry only ({kinds})")
    p.add_argument("--json", action="store_true", help="one JSON object per entry, with a kind field")


def add_detect_arguments(p: argparse.ArgumentParser) -> None:
    """Options of ``livetrack detect``."""
    p.add_argument("source", help="video file, image folder or glob, camera index, rtsp/http URL, or 'synth'")
    p.add_argument("--method", default=DEFAULT_MODEL, help=_model_help())
    p.add_argument("--out", default="livetrack_out", type=out_folder,
                   help="output folder (default: ./livetrack_out)")
    p.add_argument("--max-frames", type=non_negative_int, help="stop after N frames")
    _reconnect_option(p)
    p.add_argument("--no-masks", action="store_true", help="do not write per-frame mask PNGs")
    p.add_argument("--no-video", action="store_true", help="do not write annotated.mp4")
    _detect_size_option(p)
    p.add_argument("--colors", metavar="TOML", help="HSV colour-rule classes instead of a background model "
                   "(example: src/livetrack/data/color_classes.toml)")
    p.add_argument("--quiet", action="store_true", help="no progress bar")
    _model_options(p)


def add_run_arguments(p: argparse.ArgumentParser) -> None:
    """Options of ``livetrack run``."""
    p.add_argument("source", nargs="?", default=None,
                   help="video file, image folder or glob, camera index, rtsp/http URL or "
                        "'synth:...' (default: the camera's source in --config, else the "
                        "built-in synthetic scene)")
    p.add_argument("--config", metavar="TOML",
                   help="deployment file: the camera's pipeline, zones, lines, calibration and "
                        "analytics (example: src/livetrack/data/site_example.toml)")
    p.add_argument("--camera", metavar="ID", help="which camera of --config (default: the first)")
    p.add_argument("--detector", default=None,
                   help=_model_help() + "; with --config, the camera's")
    p.add_argument("--tracker", default=None, help=_tracker_help() + "; with --config, the camera's")
    p.add_argument("--out", default=None, type=out_folder,
                   help=f"output folder (default: ./{RUN_OUT}, or <output.folder>/<camera> "
                        "with --config)")
    p.add_argument("--db", metavar="URL",
                   help="event store: a SQLite file or postgresql://user@host/db (default: "
                        "events.sqlite in the output folder, or the deployment's output.db)")
    p.add_argument("--no-db", action="store_true", help="do not write the event store")
    p.add_argument("--max-frames", type=non_negative_int, help="stop after N frames")
    _reconnect_option(p)
    p.add_argument("--param", action="append", metavar="NAME=VALUE",
                   help="stage parameter, optionally prefixed detector. / tracker. / blobs. "
                        "(repeatable)")
    p.add_argument("--no-video", action="store_true", help="do not write annotated.mp4")
    _detect_size_option(p)
    p.add_argument("--quiet", action="store_true", help="no progress bar")


def add_batch_arguments(p: argparse.ArgumentParser) -> None:
    """Options of ``livetrack batch``."""
    p.add_argument("inputs", nargs="+", metavar="INPUT",
                   help="video files, folders (searched for videos and image sequences), globs "
                        "or 'synth:...' scenes; one task per file")
    p.add_argument("--out", required=True, metavar="DIR", type=out_folder,
                   help="output folder: DIR/<input name>/ per file (the files `livetrack run` "
                        "writes), DIR/batch.json, DIR/events.sqlite")
    p.add_argument("--config", metavar="TOML",
                   help="deployment file: the pipeline, zones, lines and analytics of every file")
    p.add_argument("--camera", metavar="ID", help="which camera of --config (default: the first)")
    p.add_argument("--detector", default=None, help=_model_help())
    p.add_argument("--tracker", default=None, help=_tracker_help())
    p.add_argument("--param", action="append", metavar="NAME=VALUE",
                   help="stage parameter, as for `livetrack run` (repeatable)")
    _detect_size_option(p)
    p.add_argument("--ray", metavar="ADDRESS",
                   help="run on the Ray cluster at HOST:PORT (as `ray start --head` prints it); "
                        "default: worker processes on this machine")
    p.add_argument("--workers", type=positive_int, default=None,
                   help="worker processes (local) or tasks at once (Ray); default: every core")
    p.add_argument("--db", metavar="URL",
                   help="event store: SQLite file or postgresql://... (default DIR/events.sqlite)")
    p.add_argument("--no-db", action="store_true", help="do not write the event store")
    p.add_argument("--segment-frames", type=non_negative_int, default=9000, metavar="N",
                   help="cut files longer than 1.5*N frames into segments of about N, run in "
                        "parallel and stitched (default 9000; 0: never cut)")
    p.add_argument("--warmup", type=non_negative_int, default=250, metavar="N",
                   help="frames each later segment runs before its counted part (default 250)")
    p.add_argument("--video", action="store_true",
                   help="also write annotated.mp4 (files that are not cut)")
    p.add_argument("--force", action="store_true", help="redo files whose outputs are complete")
    p.add_argument("--quiet", action="store_true", help="no progress bar")


def add_serve_arguments(p: argparse.ArgumentParser) -> None:
    """Options of ``livetrack serve``."""
    p.add_argument("sources", nargs="*", metavar="SOURCE",
                   help="video file, image folder, camera index, rtsp/http URL or 'synth:...', "
                        "one camera each (default: the cameras of --config, else the example "
                        "deployment: the synthetic street with zones and lines)")
    p.add_argument("--config", metavar="TOML",
                   help="deployment file: cameras, their pipelines and analytics; changes made "
                        "in the browser are saved back to it")
    p.add_argument("--host", default="127.0.0.1",
                   help="address to listen on (default 127.0.0.1, this machine only; any other "
                        "address requires a token)")
    p.add_argument("--port", type=port, default=8080, help="port, 0-65535 (default 8080)")
    p.add_argument("--token", default=None,
                   help="the token clients must send (default: none on loopback, a random one "
                        "printed at start otherwise)")
    p.add_argument("--out", default=None, metavar="DIR", type=out_folder,
                   help="output folder: snapshots, the event store, the deployment file the "
                        "browser writes (default: the deployment's output.folder)")
    p.add_argument("--db", metavar="URL",
                   help="event store: SQLite file or postgresql://... (default: the "
                        "deployment's output.db)")
    p.add_argument("--no-db", action="store_true", help="keep no event store")
    p.add_argument("--speed", type=non_negative_float, default=1.0,
                   help="playback speed of files and synthetic scenes (1 = real time, 0 = as "
                        "fast as possible; live sources are never paced)")
    _detect_size_option(p)
    p.add_argument("--ray", metavar="ADDRESS",
                   help="run each camera as a Ray actor on the cluster at HOST:PORT (as `ray "
                        "start --head` prints it); use a PostgreSQL --db every node reaches")


def add_track_detections_arguments(p: argparse.ArgumentParser) -> None:
    """Options of ``livetrack track-detections``."""
    p.add_argument("det_txt", metavar="DET_TXT", help="MOTChallenge detection file (det.txt)")
    p.add_argument("--out", required=True, metavar="TRACKS_TXT", type=out_file,
                   help="tracks file to write")
    p.add_argument("--tracker", default=DEFAULT_TRACKER, help=_tracker_help())
    p.add_argument("--param", action="append", metavar="NAME=VALUE",
                   help="tracker parameter (repeatable)")
    p.add_argument("--frames", type=non_negative_int,
                   help="sequence length (default: seqinfo.ini / known MOT15 length, else the last "
                        "frame with a detection)")
    p.add_argument("--size", metavar="WxH",
                   help="image size (default: from seqinfo.ini or the known MOT15 sequences)")
    p.add_argument("--offline", action="store_true",
                   help="offline pass: interpolate gaps, drop short tracks")


def add_track_arguments(p: argparse.ArgumentParser) -> None:
    """Options of ``livetrack track``."""
    p.add_argument("source", help="video file, image folder or glob, camera index, URL, or 'synth'")
    p.add_argument("--tracker", default=DEFAULT_SINGLE_TRACKER, help=_single_help())
    how = p.add_mutually_exclusive_group(required=True)
    how.add_argument("--init", metavar="X,Y,W,H",
                     help="the target's box on the first frame, pixels (0-based corner, size)")
    how.add_argument("--auto", action="store_true",
                     help="lock onto the first persistent moving object, track it, recover it")
    p.add_argument("--recover", action="store_true",
                   help="with --init: search for the target again after it is lost")
    p.add_argument("--detector", metavar="METHOD",
                   help=_model_help("background model of the motion detector for --auto/--recover"))
    p.add_argument("--param", action="append", metavar="NAME=VALUE",
                   help="tracker parameter (repeatable)")
    p.add_argument("--out", default="livetrack_track", type=out_folder,
                   help="output folder (default: ./livetrack_track)")
    p.add_argument("--max-frames", type=non_negative_int, help="stop after N frames")
    _reconnect_option(p)
    p.add_argument("--no-video", action="store_true", help="write boxes.csv only")
    _detect_size_option(p, "the motion detector of --auto/--recover")
    p.add_argument("--quiet", action="store_true", help="no progress bar")


# --------------------------------------------------------------------------- event store

_DB_HELP = ("the event store: a SQLite file (or a job's output folder holding events.sqlite), "
            "sqlite:///path, or postgresql://user@host:port/db")
_TIME_HELP = "ISO 8601 (2026-12-17T08:00, UTC unless an offset is given) or epoch seconds"


def _event_filters(p: argparse.ArgumentParser) -> None:
    """The filters ``events`` and ``counts`` share."""
    p.add_argument("db", metavar="DB", help=_DB_HELP)
    p.add_argument("--camera", metavar="C", help="events of this camera only")
    p.add_argument("--kind", metavar="K", help="events of this kind only (line_cross, zone_enter, ...)")
    p.add_argument("--phase", choices=("start", "update", "end", "instant"),
                   help="events of this phase only")
    p.add_argument("--zone", metavar="Z", help="events of this zone only")
    p.add_argument("--line", metavar="L", help="events of this line only")
    p.add_argument("--class", dest="class_id", type=int_range(-1), metavar="N",
                   help="events of this class id only")
    p.add_argument("--since", metavar="T", help=f"events at or after T: {_TIME_HELP}")
    p.add_argument("--until", metavar="T", help=f"events before T: {_TIME_HELP}")


def add_events_arguments(p: argparse.ArgumentParser) -> None:
    """Options of ``livetrack events``."""
    _event_filters(p)
    p.add_argument("--track", dest="track_id", type=int_range(-1), metavar="ID",
                   help="events of this track only")
    p.add_argument("--limit", type=non_negative_int, metavar="N",
                   help="at most N events (the oldest)")
    fmt = p.add_mutually_exclusive_group()
    fmt.add_argument("--json", action="store_true",
                     help="one JSON object per event (every column and the data dict)")
    fmt.add_argument("--csv", action="store_true", help="CSV with a header line")


def add_counts_arguments(p: argparse.ArgumentParser) -> None:
    """Options of ``livetrack counts``."""
    _event_filters(p)
    p.add_argument("--by", required=True, choices=tuple(BUCKETS),
                   help="bucket width: 15min, hour or day (UTC)")
    fmt = p.add_mutually_exclusive_group()
    fmt.add_argument("--csv", action="store_true", help="CSV with a header line")
    fmt.add_argument("--json", action="store_true", help="one JSON object per bucket")


def add_report_arguments(p: argparse.ArgumentParser) -> None:
    """Options of ``livetrack report``."""
    p.add_argument("db", metavar="DB", help=_DB_HELP)
    p.add_argument("--out", required=True, metavar="DIR", type=out_folder,
                   help="folder for the PNGs and index.html")
    p.add_argument("--by", default="hour", choices=tuple(BUCKETS),
                   help="bucket width of the count plots (default: hour)")
    p.add_argument("--camera", metavar="C", help="one camera only")
    p.add_argument("--since", metavar="T", help=f"events at or after T: {_TIME_HELP}")
    p.add_argument("--until", metavar="T", help=f"events before T: {_TIME_HELP}")


# --------------------------------------------------------------------------- eval


def add_eval_cdnet_arguments(p: argparse.ArgumentParser) -> None:
    """Options of ``livetrack eval cdnet``."""
    p.add_argument("seq_dirs", nargs="+", metavar="SEQ_DIR", help="CDnet sequence folder(s)")
    p.add_argument("--method", default=DEFAULT_MODEL, help=_model_help())
    p.add_argument("--json", action="store_true", help="one JSON object per sequence")
    p.add_argument("--max-frames", type=positive_int,
                   help="evaluate only up to frame N (quick check)")
    p.add_argument("--quiet", action="store_true", help="no progress bar")
    _model_options(p)


def add_eval_mot_arguments(p: argparse.ArgumentParser) -> None:
    """Options of ``livetrack eval mot``."""
    src = p.add_mutually_exclusive_group(required=True)
    src.add_argument("--gt", metavar="GT_TXT",
                     help="ground truth of one sequence (frame,id,x,y,w,h,flag,...)")
    src.add_argument("--folder", metavar="ROOT", help="MOTChallenge folder with <SEQ>/gt/gt.txt")
    src.add_argument("--mot15", action="store_true",
                     help="the MOT15 sequences with ground truth (KITTI-17 from the shared data, "
                          "TUD-Campus from motmetrics)")
    p.add_argument("--tracks", required=True, metavar="TRACKS",
                   help="tracker output: a file with --gt, a folder of <SEQ>.txt with --folder or --mot15")
    p.add_argument("--size", metavar="WxH", help="image size (default: seqinfo.ini or the MOT15 table)")
    p.add_argument("--name", help="sequence name with --gt (default: <SEQ> of <SEQ>/gt/gt.txt)")
    p.add_argument("--length", type=positive_int,
                   help="frames in the sequence with --gt (default: seqinfo.ini, else last frame)")
    p.add_argument("--sequences", help="comma-separated subset of sequences with --folder or --mot15")
    p.add_argument("--json", action="store_true", help="one JSON object per row")


def add_eval_sot_arguments(p: argparse.ArgumentParser) -> None:
    """Options of ``livetrack eval sot``."""
    p.add_argument("seq_dirs", nargs="+", metavar="SEQ_DIR",
                   help="OTB (img/, groundtruth_rect.txt) or VOT (color/, groundtruth.txt) "
                        "sequence folder(s)")
    p.add_argument("--tracker", default=DEFAULT_SINGLE_TRACKER, help=_single_help())
    p.add_argument("--param", action="append", metavar="NAME=VALUE",
                   help="tracker parameter (repeatable)")
    p.add_argument("--max-frames", type=positive_int,
                   help="track only the first N frames (quick check)")
    p.add_argument("--json", action="store_true", help="one JSON object per sequence")
    p.add_argument("--quiet", action="store_true", help="no progress bar")


# --------------------------------------------------------------------------- liveness


def add_liveness_gather_arguments(p: argparse.ArgumentParser) -> None:
    """Options of ``livetrack liveness gather``."""
    p.add_argument("source", metavar="VIDEO", help="video file, image folder, camera index or URL")
    p.add_argument("--out", required=True, metavar="DIR", type=out_folder,
                   help="dataset folder (crops go to DIR/LABEL/)")
    p.add_argument("--label", required=True, choices=("real", "fake"), help="class of the faces")
    p.add_argument("--skip", type=positive_int, default=1,
                   help="examine one frame in N (default: 1)")
    p.add_argument("--start", type=non_negative_int, default=0,
                   help="first frame to examine (0-based)")
    p.add_argument("--end", type=non_negative_int, help="stop before this frame (0-based)")
    p.add_argument("--margin", type=float_range(0.0, 10.0), default=0.0,
                   help="enlarge each face box by this fraction per side, 0-10 (default: 0)")
    p.add_argument("--max-crops", type=positive_int, help="stop after writing N crops")
    _reconnect_option(p)
    p.add_argument("--quiet", action="store_true", help="no progress bar")
    _face_options(p)


def add_liveness_train_arguments(p: argparse.ArgumentParser) -> None:
    """Options of ``livetrack liveness train``."""
    p.add_argument("data_dir", metavar="DATA_DIR", help="folder with real/ and fake/ face crops")
    p.add_argument("--model", required=True, choices=LIVENESS_MODELS.names(),
                   help="texture: LBP + SVM; cnn: small CNN (pip install 'livetrack[train]'); "
                        "see `livetrack methods --kind liveness`")
    p.add_argument("--out", required=True, metavar="MODEL", type=out_folder,
                   help="model folder to write")
    p.add_argument("--val-dir", metavar="DIR", help="held-out crops (default: a split of DATA_DIR)")
    p.add_argument("--val-fraction", type=float_range(0.0, 1.0, lo_open=True, hi_open=True),
                   default=0.25,
                   help="share held out when no --val-dir is given (default: 0.25)")
    p.add_argument("--seed", type=non_negative_int, default=0,
                   help="seed of the split and the training")
    p.add_argument("--epochs", type=positive_int, help="CNN epochs")
    p.add_argument("--size", type=int, choices=(32, 64), help="CNN input size")
    p.add_argument("--json", action="store_true", help="print the summary as JSON")
    p.add_argument("--quiet", action="store_true", help="no progress bar")


def add_liveness_eval_arguments(p: argparse.ArgumentParser) -> None:
    """Options of ``livetrack liveness eval``."""
    p.add_argument("data_dir", metavar="DATA_DIR", help="folder with real/ and/or fake/ face crops")
    p.add_argument("--model", required=True, metavar="MODEL",
                   help="model folder from `train`, or 'minifasnet' (scores tight crops: "
                        "it loses the context it was trained on)")
    p.add_argument("--threshold", type=probability, default=0.5,
                   help="P(real) threshold in [0, 1] (default: 0.5)")
    p.add_argument("--json", action="store_true",
                   help="one JSON object: accuracy, apcer, bpcer, acer, n_real, n_fake, confusion")


def add_liveness_run_arguments(p: argparse.ArgumentParser) -> None:
    """Options of ``livetrack liveness run``."""
    p.add_argument("source", metavar="SOURCE", help="video file, image folder, camera index or URL")
    p.add_argument("--model", required=True, metavar="MODEL",
                   help="model folder from `train`, 'minifasnet' (MiniVision's pretrained pair, "
                        "or PATH to a folder of its ONNX files), or 'none' for motion cues only")
    p.add_argument("--out", metavar="DIR", type=out_folder,
                   help="write liveness.mp4 and events.jsonl here")
    p.add_argument("--face-mesh", metavar="TFLITE",
                   help="Face Mesh model for blinks (default: $LIVETRACK_FACE_MESH or the shared data's)")
    p.add_argument("--no-blinks", action="store_true", help="skip the blink cue (no Face Mesh)")
    p.add_argument("--window", type=positive_int, default=45,
                   help="frames per decision (default: 45)")
    p.add_argument("--min-frames", type=positive_int, default=10,
                   help="frames before a track is judged (default: 10)")
    p.add_argument("--max-frames", type=non_negative_int, help="stop after N frames")
    _reconnect_option(p)
    p.add_argument("--no-video", action="store_true", help="events only")
    _detect_size_option(p, "the face detector")
    p.add_argument("--json", action="store_true", help="print the summary as JSON")
    p.add_argument("--quiet", action="store_true", help="no progress bar")
    _face_options(p)


# --------------------------------------------------------------------------- bench


def add_bench_motion_arguments(p: argparse.ArgumentParser) -> None:
    """Options of ``livetrack bench motion``."""
    p.add_argument("--size", help="frame size WxH (default: CDnet highway 320x240 if present, else synthetic)")
    p.add_argument("--methods", help=f"comma-separated subset of {_names(MODELS)} (default: all)")
    p.add_argument("--frames", type=positive_int, default=200, help="frames per run (default: 200)")
    p.add_argument("--repeats", type=positive_int, default=3,
                   help="runs per model; the median is reported (default: 3)")
    p.add_argument("--json", action="store_true", help="one JSON object per model")
    p.add_argument("--quiet", action="store_true", help="no progress bar")


def add_bench_mot_arguments(p: argparse.ArgumentParser) -> None:
    """Options of ``livetrack bench mot``."""
    p.add_argument("--repeats", type=positive_int, default=5,
                   help="runs per tracker; the median is reported (default: 5)")
    p.add_argument("--workloads", default="synthetic,mot15",
                   help="comma-separated: synthetic, mot15 (default: both)")
    p.add_argument("--peers", default="motpy,norfair",
                   help="comma-separated peers, or 'none' (default: motpy,norfair)")
    p.add_argument("--tracker", default="kalman",
                   help=f"livetrack multi-object tracker: {_names(TRACKERS)} (default: kalman)")
    p.add_argument("--frames", type=positive_int, default=500,
                   help="frames of the synthetic workload (default: 500)")
    p.add_argument("--json", action="store_true", help="one JSON object per row")


def add_bench_sot_arguments(p: argparse.ArgumentParser) -> None:
    """Options of ``livetrack bench sot``."""
    p.add_argument("--trackers",
                   help=f"comma-separated subset of {_names(SINGLE_TRACKERS)} (default: all; csrt "
                        "is always measured as the speed reference)")
    p.add_argument("--sequences", nargs="+", metavar="SEQ_DIR",
                   help="sequence folders (default: the four shared OTB/VOT sequences)")
    p.add_argument("--max-frames", type=positive_int,
                   help="track only the first N frames (quick check)")
    p.add_argument("--json", action="store_true", help="one JSON object per tracker")
    p.add_argument("--quiet", action="store_true", help="no per-sequence progress on stderr")


def add_bench_pipeline_arguments(p: argparse.ArgumentParser) -> None:
    """Options of ``livetrack bench pipeline``."""
    p.add_argument("--sizes", help="comma-separated frame sizes WxH (default: 640x360,1280x720,"
                                   "1920x1080)")
    p.add_argument("--frames", type=positive_int, default=200, help="frames per clip (default: 200)")
    p.add_argument("--repeats", type=positive_int, default=3,
                   help="runs per row; the median is reported (default: 3)")
    p.add_argument("--detect-height", type=int_range(16), default=180,
                   help="working height of the --detect-size rows (default: 180)")
    p.add_argument("--workdir", metavar="DIR", type=out_folder,
                   help="keep the generated clips and outputs here (default: a temporary folder)")
    p.add_argument("--json", action="store_true", help="one JSON object per size")
    p.add_argument("--quiet", action="store_true", help="no progress bar")
