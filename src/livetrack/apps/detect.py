"""``livetrack detect``: run a background model over a source, write masks and an annotated video."""

from __future__ import annotations

import argparse
import sys
from collections.abc import Callable
from dataclasses import dataclass, fields
from pathlib import Path
from typing import Any

import numpy as np

from livetrack.apps.job import frame_total, run_job
from livetrack.apps.progress import warn
from livetrack.detect.color import ColorRuleDetector
from livetrack.detect.motion import MotionDetector
from livetrack.detect.scaled import parse_detect_size
from livetrack.draw import CaptionAnnotator, DetectionAnnotator, MaskAnnotator
from livetrack.io.files import ensure_dir
from livetrack.io.sinks import AnnotatedVideoSink, MaskFolderSink
from livetrack.io.sources import open_source
from livetrack.motion.registry import DEFAULT_MODEL, build_model
from livetrack.pipeline import Pipeline
from livetrack.textvalues import parse_params
from livetrack.types import Detections, Frame, FrameResult

#: called after each frame with the frame, its mask and its detections
FrameCallback = Callable[[Frame, np.ndarray, Detections], None]


@dataclass
class DetectSummary:
    """What a detection run produced (also written to ``summary.json``)."""

    source: str
    method: str
    frames: int
    detections: int
    model_fps: float
    video: str | None
    masks: str | None
    timings: dict[str, dict[str, float]]
    detect_size: Any = None
    error: str | None = None


def run_detect(
    source: str,
    method: str = DEFAULT_MODEL,
    out_dir: str | Path = "livetrack_out",
    *,
    params: dict[str, Any] | None = None,
    shadows: bool = False,
    illumination: bool = False,
    scene_cut: bool = False,
    max_frames: int | None = None,
    save_masks: bool = True,
    progress: bool = True,
    on_frame: FrameCallback | None = None,
    colors: str | Path | None = None,
    video: bool = True,
    detect_size: tuple[int, int] | int | None = None,
    reconnect: str | None = None,
) -> DetectSummary:
    """Detect moving objects in ``source`` and write ``annotated.mp4``, ``masks/`` and ``summary.json``.

    Parameters
    ----------
    source : str
        Any spec :func:`livetrack.io.sources.open_source` accepts.
    method : str
        Background model name (``livetrack methods``).
    out_dir : str or Path
        Output folder (created).
    params : dict, optional
        Model parameters.
    shadows, illumination, scene_cut : bool
        Model options (see :func:`livetrack.motion.registry.build_model`).
    max_frames : int, optional
        Stop after this many frames (live sources run until stopped otherwise).
    save_masks : bool
        Write one PNG mask per frame.
    progress : bool
        Show a progress bar with fps on stderr.
    on_frame : callable, optional
        Called as ``on_frame(frame, mask, detections)`` after each frame.
    colors : str or Path, optional
        A TOML file of HSV colour classes: run the colour-rule detector
        (:class:`~livetrack.detect.color.ColorRuleDetector`) instead of a
        background model.
    video : bool
        Write ``annotated.mp4``.
    detect_size : (int, int) or int, optional
        Run the detector at this working resolution (or height); boxes, the
        video and the masks stay at full resolution.
    reconnect : str, optional
        What the source does when it ends or drops: ``"auto"``, ``"always"`` or
        ``"never"`` (see :mod:`livetrack.io.stream`); default that of
        :func:`~livetrack.io.sources.open_source`.  Drops and reconnections are
        printed as ``livetrack: warning: ...`` lines on stderr.
    """
    out = ensure_dir(out_dir)
    detect_size = parse_detect_size(detect_size)
    labels: list[str] | None = None
    if colors is not None:
        detector: MotionDetector | ColorRuleDetector = ColorRuleDetector.from_toml(colors)
        labels = detector.class_names
        method = f"colors:{Path(colors).name}"
    else:
        model = build_model(
            method, shadows=shadows, illumination=illumination, scene_cut=scene_cut, **(params or {})
        )
        detector = MotionDetector(model)
    paths = {"video": out / "annotated.mp4", "masks": out / "masks"}
    with open_source(source, reconnect=reconnect, on_notice=warn) as src:
        sinks: list[Any] = []
        try:
            if save_masks:
                sinks.append(MaskFolderSink(paths["masks"]))
            if video:
                layers = [MaskAnnotator(),
                          DetectionAnnotator(thickness=2, colour=None, class_names=labels),
                          CaptionAnnotator(lambda r: f"{method}  frame {r.frame.index + 1}  "
                                                     f"objects {len(r.detections)}")]
                sinks.append(AnnotatedVideoSink(paths["video"], src.fps, annotators=layers))
        except BaseException:
            for sink in sinks:
                sink.close()
            raise

        def tick(result: FrameResult) -> None:
            if on_frame is not None:
                on_frame(result.frame, result.full_mask(), result.detections)

        pipe = Pipeline(src, detector, sinks=sinks, detect_size=detect_size)
        summary = run_job(pipe, summary_path=out / "summary.json",
                          meta={"source": str(source), "method": method,
                                "detect_size": detect_size},
                          outputs=paths, desc=f"detect {method}",
                          total=frame_total(src, max_frames), max_frames=max_frames,
                          progress=progress, on_frame=tick,
                          extra=lambda: {"model_fps": pipe.timings["detect"].fps})
    summary["video"] = summary["outputs"].get("video") if pipe.stats.frames else None
    summary["masks"] = summary["outputs"].get("masks") if save_masks and pipe.stats.frames else None
    names = {f.name for f in fields(DetectSummary)}
    return DetectSummary(**{k: v for k, v in summary.items() if k in names})


def command(args: argparse.Namespace) -> int:
    """Run ``livetrack detect`` and print the counts and where the outputs are."""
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
        video=not args.no_video,
        detect_size=args.detect_size,
        reconnect=getattr(args, "reconnect", None),
    )
    print(f"{s.frames} frames, {s.detections} detections, {s.model_fps:.0f} fps (model {s.method})")
    if s.video:
        print(f"annotated video: {s.video}")
    if s.masks:
        print(f"masks:           {s.masks}/")
    if s.error:
        print(f"livetrack: warning: {s.error}", file=sys.stderr)
    return 0
