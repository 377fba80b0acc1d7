"""The ``livetrack`` command.

Each sub-command is a thin layer over a library function.  A
:class:`~livetrack.errors.LivetrackError` becomes one line on stderr and exit
code 2; any other exception is a bug and keeps its traceback.
"""

from __future__ import annotations

import argparse
import json
import os
import sys
from collections.abc import Sequence
from typing import Any

from livetrack import __version__
from livetrack.errors import ConfigError, LivetrackError
from livetrack.textvalues import parse_value


def parse_params(items: Sequence[str] | None) -> dict[str, Any]:
    """``["alpha=0.01", "k=3"]`` -> ``{"alpha": 0.01, "k": 3}``."""
    out: dict[str, Any] = {}
    for item in items or ():
        key, sep, value = item.partition("=")
        if not sep or not key.strip():
            raise ConfigError(f"--param {item!r}: expected NAME=VALUE, e.g. --param threshold=30")
        out[key.strip()] = parse_value(value)
    return out


def parse_size(text: str) -> tuple[int, int]:
    """``"320x240"`` -> ``(320, 240)``."""
    try:
        w, h = (int(v) for v in text.lower().split("x"))
    except ValueError:
        raise ConfigError(f"--size {text!r}: expected WIDTHxHEIGHT, e.g. 320x240") from None
    if w < 16 or h < 16:
        raise ConfigError(f"--size {text!r}: width and height must be at least 16")
    return w, h


# --------------------------------------------------------------------------- commands


def cmd_demo(args: argparse.Namespace) -> int:
    from livetrack.apps.demo import run_demo

    report = run_demo(args.out, method=args.method, progress=not args.quiet)
    s = report.summary
    print(f"demo: {s.frames} synthetic frames, {s.detector} + {s.tracker}, {s.fps:.0f} fps end to end")
    print(
        f"against exact ground truth: {report.coverage:.1%} of object boxes tracked (IoU >= 0.5), "
        f"{report.id_switches} identity switches over {report.objects} objects"
    )
    for name, path in s.outputs.items():
        print(f"{name + ':':<9}{path}")
    return 0


def cmd_methods(args: argparse.Namespace) -> int:
    from livetrack.motion.registry import DEFAULT_MODEL, MODELS

    names = [args.name] if args.name else MODELS.names()
    records = []
    for name in names:
        params = MODELS.describe(name)
        records.append(
            {
                "name": name,
                "summary": MODELS.summary(name),
                "default": name == DEFAULT_MODEL,
                "parameters": [
                    {"name": p.name, "default": p.default, "type": p.annotation, "doc": p.doc} for p in params
                ],
            }
        )
    if args.json:
        for r in records:
            print(json.dumps(r, default=str))
        return 0
    for r in records:
        star = "  (default)" if r["default"] else ""
        print(f"{r['name']}{star}: {r['summary']}")
        for p in r["parameters"]:
            doc = f"  {p['doc']}" if p["doc"] and args.name else ""
            print(f"    {p['name']}={p['default']!r}{doc}")
    return 0


def cmd_detect(args: argparse.Namespace) -> int:
    from livetrack.apps.detect import run_detect

    s = run_detect(
        args.source,
        args.method,
        args.out,
        params=parse_params(args.param),
        shadows=args.shadows,
        illumination=args.illumination,
        scene_cut=args.scene_cut,
        max_frames=args.max_frames,
        save_masks=not args.no_masks,
        progress=not args.quiet,
        colors=args.colors,
    )
    print(f"{s.frames} frames, {s.detections} detections, {s.model_fps:.0f} fps (model {s.method})")
    if s.video:
        print(f"annotated video: {s.video}")
    if s.masks:
        print(f"masks:           {s.masks}/")
    if s.error:
        print(f"livetrack: warning: {s.error}", file=sys.stderr)
    return 0


def cmd_eval_cdnet(args: argparse.Namespace) -> int:
    import cv2

    from livetrack.apps.progress import frame_bar
    from livetrack.eval.cdnet import evaluate_sequence
    from livetrack.io.cdnet import read_cdnet_sequence
    from livetrack.motion.registry import build_model

    cv2.setNumThreads(1)
    params = parse_params(args.param)
    for seq_dir in args.seq_dirs:  # every folder is checked before any work starts
        read_cdnet_sequence(seq_dir)
    if not args.json:
        print(f"{'sequence':<16}{'method':<18}{'TP':>10}{'FP':>10}{'FN':>10}{'TN':>11}"
              f"{'prec':>7}{'rec':>7}{'F':>7}{'fps':>8}")
    for seq_dir in args.seq_dirs:
        model = build_model(args.method, shadows=args.shadows, illumination=args.illumination,
                            scene_cut=args.scene_cut, **params)
        with frame_bar(None, f"eval {args.method}", not args.quiet) as bar:
            def tick(done: int, total: int, bar=bar) -> None:
                bar.total = total
                bar.update(1)

            r = evaluate_sequence(seq_dir, model, args.method, max_frames=args.max_frames, on_frame=tick)
        if args.json:
            print(json.dumps(r.as_dict()))
        else:
            print(f"{r.sequence:<16}{r.method:<18}{r.tp:>10}{r.fp:>10}{r.fn:>10}{r.tn:>11}"
                  f"{r.precision:>7.3f}{r.recall:>7.3f}{r.f_measure:>7.3f}{r.fps:>8.1f}")
        sys.stdout.flush()
    return 0


def cmd_bench_motion(args: argparse.Namespace) -> int:
    from livetrack.apps.bench_motion import format_table, run_motion_bench

    methods = args.methods.split(",") if args.methods else None
    rows = run_motion_bench(
        size=parse_size(args.size) if args.size else None,
        methods=methods,
        frames=args.frames,
        repeats=args.repeats,
        progress=not args.quiet,
    )
    if args.json:
        for row in rows:
            print(json.dumps(row))
    else:
        print(format_table(rows))
    return 0


# --------------------------------------------------------------------------- parser


def _model_options(p: argparse.ArgumentParser) -> None:
    p.add_argument("--param", action="append", metavar="NAME=VALUE", help="model parameter (repeatable)")
    p.add_argument("--shadows", action="store_true", help="mark shadows (HSV rule, Cucchiara et al. 2003)")
    p.add_argument("--illumination", action="store_true", help="compensate global illumination changes")
    p.add_argument("--scene-cut", action="store_true", help="re-learn after a scene cut (Nagasaka & Tanaka)")


def _lazy(p: argparse.ArgumentParser, module: str, prefix: str = "") -> None:
    """Let ``module`` define the options (``add_arguments``) and the action (``command``)."""
    import importlib

    mod = importlib.import_module(module)
    getattr(mod, f"add_{prefix}arguments")(p)
    p.set_defaults(func=getattr(mod, f"{prefix}command"))


def build_parser() -> argparse.ArgumentParser:
    from livetrack.motion.registry import DEFAULT_MODEL

    parser = argparse.ArgumentParser(prog="livetrack", description="Live object detection and tracking in video.")
    parser.add_argument("--version", action="version", version=f"livetrack {__version__}")
    sub = parser.add_subparsers(dest="command", required=True, metavar="COMMAND")

    p = sub.add_parser("demo", help="run the main job on the built-in synthetic scene")
    p.add_argument("--out", default="livetrack_demo", help="output folder (default: ./livetrack_demo)")
    p.add_argument("--method", default=DEFAULT_MODEL, help=f"background model (default: {DEFAULT_MODEL})")
    p.add_argument("--quiet", action="store_true", help="no progress bar")
    p.set_defaults(func=cmd_demo)

    p = sub.add_parser("methods", help="list background models and their parameters")
    p.add_argument("name", nargs="?", help="show one model with parameter docs")
    p.add_argument("--json", action="store_true", help="one JSON object per model")
    p.set_defaults(func=cmd_methods)

    p = sub.add_parser("detect", help="detect moving objects: masks and an annotated video")
    p.add_argument("source", help="video file, image folder or glob, camera index, rtsp/http URL, or 'synth'")
    p.add_argument("--method", default=DEFAULT_MODEL, help=f"background model (default: {DEFAULT_MODEL})")
    p.add_argument("--out", default="livetrack_out", help="output folder (default: ./livetrack_out)")
    p.add_argument("--max-frames", type=int, help="stop after N frames")
    p.add_argument("--no-masks", action="store_true", help="do not write per-frame mask PNGs")
    p.add_argument("--colors", metavar="TOML", help="HSV colour-rule classes instead of a background model "
                   "(example: src/livetrack/data/color_classes.toml)")
    p.add_argument("--quiet", action="store_true", help="no progress bar")
    _model_options(p)
    p.set_defaults(func=cmd_detect)

    p = sub.add_parser("run", help="the main job: detect and track every moving object")
    _lazy(p, "livetrack.apps.run")
    p = sub.add_parser("track-detections", help="multi-object tracking of a MOTChallenge detection file")
    _lazy(p, "livetrack.apps.run", prefix="track_detections_")

    p = sub.add_parser("track", help="follow one target: a given box or the first confirmed moving object")
    _lazy(p, "livetrack.apps.track")

    p = sub.add_parser("eval", help="benchmark protocols")
    esub = p.add_subparsers(dest="protocol", required=True, metavar="PROTOCOL")
    e = esub.add_parser("cdnet", help="CDnet 2014 pixel-level evaluation of a background model")
    e.add_argument("seq_dirs", nargs="+", metavar="SEQ_DIR", help="CDnet sequence folder(s)")
    e.add_argument("--method", default=DEFAULT_MODEL, help=f"background model (default: {DEFAULT_MODEL})")
    e.add_argument("--json", action="store_true", help="one JSON object per sequence")
    e.add_argument("--max-frames", type=int, help="evaluate only up to frame N (quick check)")
    e.add_argument("--quiet", action="store_true", help="no progress bar")
    _model_options(e)
    e.set_defaults(func=cmd_eval_cdnet)
    e = esub.add_parser("mot", help="MOTChallenge evaluation (HOTA, MOTA, IDF1, ...) through TrackEval")
    _lazy(e, "livetrack.apps.eval_mot")
    e = esub.add_parser("sot", help="one-pass single-object evaluation (OTB / VOT layouts)")
    _lazy(e, "livetrack.apps.eval_sot")

    p = sub.add_parser("liveness", help="face liveness: gather crops, train, evaluate, run live")
    lsub = p.add_subparsers(dest="step", required=True, metavar="STEP")
    for step, text in (("gather", "write face crops of a video to DIR/real or DIR/fake"),
                       ("train", "train a texture (LBP + SVM) or CNN liveness model"),
                       ("eval", "accuracy, APCER, BPCER, ACER of a model on labelled crops"),
                       ("run", "label every tracked face of a video or camera real / fake")):
        _lazy(lsub.add_parser(step, help=text), "livetrack.apps.liveness", prefix=f"{step}_")

    p = sub.add_parser("bench", help="speed benchmarks")
    bsub = p.add_subparsers(dest="suite", required=True, metavar="SUITE")
    b = bsub.add_parser("motion", help="fps of every background model on the same frames, one core")
    b.add_argument("--size", help="frame size WxH (default: CDnet highway 320x240 if present, else synthetic)")
    b.add_argument("--methods", help="comma-separated subset (default: all)")
    b.add_argument("--frames", type=int, default=200, help="frames per run (default: 200)")
    b.add_argument("--repeats", type=int, default=3, help="runs per model; the median is reported (default: 3)")
    b.add_argument("--json", action="store_true", help="one JSON object per model")
    b.add_argument("--quiet", action="store_true", help="no progress bar")
    b.set_defaults(func=cmd_bench_motion)
    b = bsub.add_parser("mot", help="multi-object tracker updates per second beside motpy (and norfair)")
    _lazy(b, "livetrack.apps.bench_mot")
    b = bsub.add_parser("sot", help="every single-object tracker on the SOT sequences beside OpenCV CSRT")
    _lazy(b, "livetrack.apps.bench_sot")
    return parser


def main(argv: Sequence[str] | None = None) -> int:
    """Entry point of the ``livetrack`` console script."""
    # FFmpeg and OpenCV print their own C-level complaints on corrupt input; the CLI
    # reports one line of its own instead (set these variables to see them).
    os.environ.setdefault("OPENCV_FFMPEG_LOGLEVEL", "-8")
    os.environ.setdefault("OPENCV_LOG_LEVEL", "FATAL")
    parser = build_parser()
    args = parser.parse_args(argv)
    try:
        return int(args.func(args) or 0)
    except LivetrackError as exc:
        print(f"livetrack: error: {exc}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print("livetrack: interrupted", file=sys.stderr)
        return 130
    except BrokenPipeError:
        return 0


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
