"""``livetrack detect``: run a background model over a source, write masks and an annotated video."""

from __future__ import annotations

import argparse
import json
import sys
import time
from collections.abc import Callable
from dataclasses import asdict, dataclass
from pathlib import Path
from typing import Any

import numpy as np

from livetrack.apps.progress import frame_bar
from livetrack.detect.color import ColorRuleDetector
from livetrack.detect.motion import MotionDetector
from livetrack.draw import draw_caption, draw_detections, overlay_mask
from livetrack.io.sinks import MaskFolderSink, VideoSink, ensure_dir
from livetrack.io.sources import open_source
from livetrack.motion.registry import DEFAULT_MODEL, build_model
from livetrack.textvalues import parse_params
from livetrack.types import Detections, Frame

#: called after each frame with the frame, its mask and its detections
FrameCallback = Callable[[Frame, np.ndarray, Detections], None]


@dataclass
class DetectSummary:
    """What a detection run produced."""

    source: str
    method: str
    frames: int
    detections: int
    model_fps: float
    video: str | None
    masks: str | None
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
    """
    out = ensure_dir(out_dir)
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
    video_path = out / "annotated.mp4"
    masks = MaskFolderSink(out / "masks") if save_masks else None
    n_frames = n_det = 0
    model_time = 0.0
    with open_source(source) as src:
        total = src.frame_count if max_frames is None else min(max_frames, src.frame_count or max_frames)
        with VideoSink(video_path, src.fps) as video, frame_bar(total, f"detect {method}", progress) as bar:
            for frame in src:
                t0 = time.perf_counter()
                dets = detector.detect(frame.image)
                model_time += time.perf_counter() - t0
                mask = detector.last_mask
                names = None if labels is None else [labels[k] for k in dets.class_id]
                view = draw_detections(overlay_mask(frame.image, mask), dets, names)
                draw_caption(view, f"{method}  frame {frame.index + 1}  objects {len(dets)}")
                video.write(view)
                if masks is not None:
                    masks.write(mask, frame.index)
                if on_frame is not None:
                    on_frame(frame, mask, dets)
                n_frames += 1
                n_det += len(dets)
                bar.update(1)
                if n_frames and model_time > 0:
                    bar.set_postfix(model_fps=f"{n_frames / model_time:.0f}", refresh=False)
                if max_frames is not None and n_frames >= max_frames:
                    break
        error = getattr(src, "error", None)
    summary = DetectSummary(
        source=str(source),
        method=method,
        frames=n_frames,
        detections=n_det,
        model_fps=n_frames / model_time if model_time > 0 else 0.0,
        video=str(video_path) if n_frames else None,
        masks=str(out / "masks") if masks is not None and n_frames else None,
        error=error,
    )
    tmp = out / ".summary.json"
    tmp.write_text(json.dumps(asdict(summary), indent=2) + "\n")
    tmp.replace(out / "summary.json")
    return summary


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
    )
    print(f"{s.frames} frames, {s.detections} detections, {s.model_fps:.0f} fps (model {s.method})")
    if s.video:
        print(f"annotated video: {s.video}")
    if s.masks:
        print(f"masks:           {s.masks}/")
    if s.error:
        print(f"livetrack: warning: {s.error}", file=sys.stderr)
    return 0
