"""``livetrack liveness gather|train|eval|run``: the face-liveness workflow of the seed thesis.

- ``gather VIDEO --out DIR --label real|fake``: the largest face of every
  ``--skip``-th frame written as a PNG under ``DIR/<label>/``.
- ``train DATA_DIR --model texture|cnn --out MODEL``: a held-out split (75/25
  by default, or ``--val-dir``), a classification report, the model folder
  (``model.json`` with the label map and preprocessing, plus ``svm.joblib`` or
  ``net.onnx``), and for the CNN ``history.png`` with its loss / accuracy curves.
- ``eval DATA_DIR --model MODEL [--json]``: accuracy, APCER, BPCER, ACER and
  the confusion matrix on every crop of ``DATA_DIR``.
- ``run SOURCE --model MODEL [--out DIR]``: faces tracked, label and score drawn
  on each, per-track decisions fused with motion cues, ``spoof_detected``
  events written to ``events.jsonl``.  ``MODEL`` is a model folder from
  ``train``, ``minifasnet`` (MiniVision's pretrained pair,
  :mod:`livetrack.liveness.minifasnet`) or a folder holding its ONNX files.
"""

from __future__ import annotations

import argparse
import json
import sys
import time
from dataclasses import asdict, dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING, Any

from livetrack.errors import ConfigError

if TYPE_CHECKING:
    from livetrack.liveness.model import LivenessClassifier

# --------------------------------------------------------------------------- face detector options


def face_detector_from(args: argparse.Namespace):
    from livetrack.detect.faces import build_face_detector

    name = getattr(args, "face_detector", "auto")
    model = getattr(args, "face_model", None)
    if model and name == "auto":
        name = "yunet"
    return build_face_detector(name, model_path=model)


# --------------------------------------------------------------------------- gather


def gather_command(args: argparse.Namespace) -> int:
    from livetrack.apps.progress import frame_bar, warn
    from livetrack.liveness.gather import gather_faces

    detector = face_detector_from(args)
    with frame_bar(None, f"gather {args.label}", enabled=not args.quiet) as bar:
        def tick(index: int, written: int) -> None:
            bar.update(1)
            bar.set_postfix(crops=written, refresh=False)

        s = gather_faces(args.source, args.out, args.label, skip=args.skip,
                         confidence=args.confidence, detector=detector, start=args.start,
                         end=args.end, margin=args.margin, max_crops=args.max_crops, on_frame=tick,
                         reconnect=getattr(args, "reconnect", None), on_notice=warn)
    print(f"{s.written} {s.label} face crops written to {s.folder} "
          f"({s.examined} of {s.frames} frames examined, face detector {detector.name})")
    if s.error:
        print(f"livetrack: warning: {s.error}", file=sys.stderr)
    return 0


# --------------------------------------------------------------------------- train


@dataclass
class TrainSummary:
    """What ``livetrack liveness train`` produced."""

    kind: str
    model: str
    n_train: int
    n_val: int
    seconds: float
    validation: dict[str, Any]
    report: str
    plot: str | None = None
    extra: dict[str, Any] = field(default_factory=dict)


def train_model(
    data_dir: str | Path,
    kind: str,
    out: str | Path,
    *,
    val_dir: str | Path | None = None,
    val_fraction: float = 0.25,
    seed: int = 0,
    epochs: int | None = None,
    size: int | None = None,
    progress: bool = False,
) -> TrainSummary:
    """Train a liveness model on ``data_dir/{real,fake}`` and save it to ``out``.

    Parameters
    ----------
    data_dir : str or Path
        Training crops (``real/`` and ``fake/``).
    kind : str
        ``"texture"`` (LBP + SVM) or ``"cnn"`` (needs the ``[train]`` extra).
    out : str or Path
        Model folder to write (replaced if it is a model folder already).
    val_dir : str or Path, optional
        Held-out crops; without it a stratified ``val_fraction`` of ``data_dir``
        is held out (seeded by ``seed``).
    epochs, size : int, optional
        CNN training length and input size (defaults of :func:`train_cnn`).
    progress : bool
        Show a progress bar (CNN epochs).
    """
    from livetrack.eval.liveness import liveness_scores
    from livetrack.liveness.dataset import load_crops, stratified_split

    if kind not in ("texture", "cnn"):
        raise ConfigError(f"--model {kind!r}: choose texture or cnn")
    data = load_crops(data_dir)
    if val_dir is not None:
        train, val = data, load_crops(val_dir)
        split = {"val_dir": str(val_dir)}
    else:
        tr, va = stratified_split(data.labels, val_fraction, seed)
        train, val = data.subset(tr), data.subset(va)
        split = {"val_fraction": val_fraction, "seed": seed}
    t0 = time.perf_counter()
    plot = None
    extra: dict[str, Any] = {}
    if kind == "texture":
        from livetrack.liveness.texture import train_texture

        model = train_texture(train.images, train.labels, seed=seed)
    else:
        from livetrack.liveness.net import plot_history, train_cnn

        options: dict[str, Any] = {"seed": seed}
        if epochs is not None:
            options["epochs"] = epochs
        if size is not None:
            options["size"] = size
        bar = None
        if progress:
            from tqdm import tqdm

            bar = tqdm(total=options.get("epochs"), desc="train cnn", unit="epoch", leave=False)

        def tick(epoch: int, metrics: dict) -> None:
            if bar is not None:
                bar.update(1)
                bar.set_postfix({k: f"{v:.3f}" for k, v in metrics.items()
                                 if isinstance(v, float)}, refresh=False)

        try:
            model, history = train_cnn(train.images, train.labels, val_images=val.images,
                                       val_labels=val.labels, progress=tick, **options)
        finally:
            if bar is not None:
                bar.close()
        extra["history"] = asdict(history)
    seconds = time.perf_counter() - t0
    scores = liveness_scores(val.labels, model.predict_real(val.images))
    model.meta.update({
        "trained_on": str(data_dir), "n_train": len(train), "n_val": len(val), "split": split,
        "validation": scores.as_dict(), "train_seconds": round(seconds, 2),
    })
    folder = model.save(out)
    if kind == "cnn":
        plot = str(plot_history(history, folder / "history.png"))
    return TrainSummary(kind, str(folder), len(train), len(val), seconds, scores.as_dict(),
                        scores.report(), plot, extra)


def train_command(args: argparse.Namespace) -> int:
    s = train_model(args.data_dir, args.model, args.out, val_dir=args.val_dir,
                    val_fraction=args.val_fraction, seed=args.seed, epochs=args.epochs,
                    size=args.size, progress=not args.quiet and not args.json)
    if args.json:
        out = asdict(s)
        out.pop("report")
        print(json.dumps(out))
        return 0
    print(f"trained {s.kind} model on {s.n_train} crops in {s.seconds:.1f} s; "
          f"held out {s.n_val}:")
    print(s.report)
    print(f"model: {s.model}")
    if s.plot:
        print(f"training curves: {s.plot}")
    return 0


# --------------------------------------------------------------------------- model


def open_classifier(model: str | Path) -> LivenessClassifier:
    """The liveness classifier that ``--model`` names.

    Parameters
    ----------
    model : str or Path
        ``"minifasnet"``: MiniVision's pretrained pair from
        :func:`~livetrack.liveness.minifasnet.default_minifasnet_dir`; a folder
        holding ``MiniFASNetV2.onnx`` / ``MiniFASNetV1SE.onnx`` (and no
        ``model.json``): that pair; anything else: a model folder written by
        ``train`` (:func:`~livetrack.liveness.model.load_model`).

    Raises
    ------
    ModelError
        When the model cannot be found or read (one line naming the path).
    """
    from livetrack.liveness.minifasnet import MODEL_NAME, MiniFASNetClassifier, is_minifasnet_dir
    from livetrack.liveness.model import MODEL_FILE, load_model

    if str(model).lower() == MODEL_NAME and not Path(model).exists():
        return MiniFASNetClassifier()
    if is_minifasnet_dir(model) and not (Path(model) / MODEL_FILE).is_file():
        return MiniFASNetClassifier(model)
    return load_model(model)


# --------------------------------------------------------------------------- eval


def evaluate_model(data_dir: str | Path, model_path: str | Path, threshold: float = 0.5):
    """Score every crop of ``data_dir`` with the model at ``model_path``."""
    from livetrack.eval.liveness import liveness_scores
    from livetrack.liveness.dataset import load_crops

    model = open_classifier(model_path)
    data = load_crops(data_dir, require_both=False)
    return liveness_scores(data.labels, model.predict_real(data.images), threshold)


def eval_command(args: argparse.Namespace) -> int:
    s = evaluate_model(args.data_dir, args.model, args.threshold)
    if args.json:
        print(json.dumps(s.as_dict()))
    else:
        print(s.report())
    return 0


# --------------------------------------------------------------------------- run


@dataclass
class RunSummary:
    """What ``livetrack liveness run`` produced (``summary.json`` when there is an ``--out``)."""

    source: str
    frames: int
    verdict: str
    tracks: list[dict[str, Any]]
    events: int
    fps: float
    video: str | None
    event_log: str | None
    timings: dict[str, dict[str, float]] = field(default_factory=dict)
    error: str | None = None


def run_liveness(
    source: str,
    model_path: str | Path | LivenessClassifier | None,
    out: str | Path | None = None,
    *,
    face_detector=None,
    face_mesh: str | Path | None | bool = None,
    confidence: float = 0.6,
    window: int = 45,
    min_frames: int = 10,
    max_frames: int | None = None,
    save_video: bool = True,
    progress: bool = False,
    detect_size: tuple[int, int] | int | None = None,
    reconnect: str | None = None,
) -> RunSummary:
    """Run the liveness monitor over ``source`` (see :class:`LivenessMonitor`).

    ``model_path``: what :func:`open_classifier` reads (a ``train`` model folder,
    ``"minifasnet"``, a folder of MiniFASNet ONNX files), a classifier already
    built, or None for the motion cues alone.
    ``face_mesh``: a Face Mesh model path, ``None`` for the default one when it
    is found (blinks are skipped when it is not), or ``False`` to skip blinks.
    ``fps`` in the result counts face detection, tracking and judging (not
    decoding or writing the video).  ``reconnect``: what the source does when it
    ends or drops (``"auto"``, ``"always"``, ``"never"``; see :mod:`livetrack.io.stream`).
    """
    from livetrack.apps.job import frame_total, run_job
    from livetrack.apps.progress import warn
    from livetrack.detect.faces import build_face_detector
    from livetrack.detect.scaled import parse_detect_size
    from livetrack.draw import LabelAnnotator
    from livetrack.io.files import ensure_dir
    from livetrack.io.sinks import AnnotatedVideoSink, EventLog
    from livetrack.io.sources import open_source
    from livetrack.liveness.detector import LivenessMonitor
    from livetrack.liveness.model import LivenessClassifier

    detect_size = parse_detect_size(detect_size)
    if model_path is None or isinstance(model_path, LivenessClassifier):
        classifier = model_path
    else:
        classifier = open_classifier(model_path)
    mesh = None
    if face_mesh is not False:
        from livetrack.liveness.landmarks import FaceMesh, default_face_mesh_path

        path = face_mesh if face_mesh is not None else default_face_mesh_path()
        if path is not None:
            mesh = FaceMesh(path)
    detector = face_detector or build_face_detector("auto")
    with open_source(source, reconnect=reconnect, on_notice=warn) as src:
        monitor = LivenessMonitor(classifier, detector, face_mesh=mesh, window=window,
                                  fps=src.fps, min_frames=min_frames, confidence=confidence)
        sinks: list[Any] = []
        log = video = None
        folder = None
        if out is not None:
            folder = ensure_dir(out)
            log = EventLog(folder / "events.jsonl")
            sinks.append(log)
            if save_video:
                try:
                    video = AnnotatedVideoSink(folder / "liveness.mp4", src.fps,
                                               annotators=[LabelAnnotator("labels")])
                except BaseException:
                    log.close()
                    raise
                sinks.append(video)
        pipe = monitor.pipeline(src, sinks, detect_size=detect_size)

        def work_fps() -> float:
            seconds = sum(pipe.timings[k].total_s for k in ("detect", "track", "analytics"))
            return pipe.stats.frames / seconds if seconds > 0 else 0.0

        summary = run_job(
            pipe, summary_path=None if folder is None else folder / "summary.json",
            meta={"source": str(source),
                  "model": None if model_path is None else (
                      repr(model_path) if classifier is model_path else str(model_path)),
                  "face_detector": monitor.faces.name, "detect_size": detect_size},
            outputs={} if folder is None else {"video": folder / "liveness.mp4",
                                               "events": folder / "events.jsonl"},
            desc="liveness", total=frame_total(src, max_frames), max_frames=max_frames,
            progress=progress,
            extra=lambda: {"verdict": monitor.verdict(),
                           "face_tracks": [asdict(t) for t in monitor.tracks()],
                           "work_fps": round(work_fps(), 2)},
        )
    return RunSummary(
        str(source), pipe.stats.frames, summary["verdict"], summary["face_tracks"],
        0 if log is None else log.count, work_fps(),
        str(video.path) if video is not None and video.video.frames else None,
        str(log.path) if log is not None else None, summary["timings"], summary["error"],
    )


def run_command(args: argparse.Namespace) -> int:
    model = None if str(args.model).lower() == "none" else args.model
    s = run_liveness(args.source, model, args.out, face_detector=face_detector_from(args),
                     face_mesh=False if args.no_blinks else args.face_mesh,
                     confidence=args.confidence, window=args.window, min_frames=args.min_frames,
                     max_frames=args.max_frames, save_video=not args.no_video,
                     progress=not args.quiet and not args.json,
                     detect_size=getattr(args, "detect_size", None),
                     reconnect=getattr(args, "reconnect", None))
    if args.json:
        print(json.dumps(asdict(s)))
        return 0
    print(f"{s.frames} frames at {s.fps:.1f} fps: verdict {s.verdict.upper()}")
    for t in s.tracks:
        print(f"  face #{t['track_id']}: frames {t['first_frame']}-{t['last_frame']} "
              f"({t['frames']} seen) -> {t['label']} (mean fused P(real) {t['mean_score']:.2f})")
    if s.video:
        print(f"annotated video: {s.video}")
    if s.event_log:
        print(f"events ({s.events}): {s.event_log}")
    if s.error:
        print(f"livetrack: warning: {s.error}", file=sys.stderr)
    return 0
