"""``livetrack track``: follow one target through a video, writing an annotated video and its boxes.

``livetrack track SOURCE --tracker NAME (--init x,y,w,h | --auto) [--out DIR]``

- ``--init x,y,w,h``: the target's box on the first frame in pixels (0-based
  top-left corner, width and height, as ``cv2.selectROI`` returns it); the
  chosen single-object tracker follows it (``state`` is ``tracking`` while the
  tracker reports ``ok``, ``lost`` otherwise).  With ``--recover`` the tracker
  runs inside the lock / track / recover machine
  (:class:`livetrack.track.target.TargetTracker`) instead, which searches for
  the target again after it is lost.
- ``--auto``: no box is given; the lock / track / recover machine locks onto
  the first moving object that a background-subtraction detector
  (:class:`livetrack.detect.motion.MotionDetector`, model ``--detector``) sees
  persist, tracks it and recovers it after occlusion.

Outputs in ``--out``: ``track.mp4`` (each frame with the box, coloured by
state, and a caption), ``boxes.csv`` with the header
``frame,x,y,w,h,score,ok,state`` (``frame`` 1-based, ``x,y,w,h`` in the same
0-based pixel convention as ``--init``, ``ok`` 0/1, ``state`` one of
``locking``, ``tracking``, ``recovery``; written whole lines at a time, flushed
every frame), ``events.jsonl`` (the target's lock, loss and recovery) and
``summary.json``.  The job is a :class:`~livetrack.pipeline.Pipeline`: the
motion detector (for ``--auto`` / ``--recover``) is its detector stage and the
machine (:class:`~livetrack.track.target.TargetStage`) its tracker stage.
"""

from __future__ import annotations

import argparse
import itertools
from dataclasses import dataclass, fields
from pathlib import Path
from typing import Any

import numpy as np

from livetrack.errors import ConfigError
from livetrack.types import FrameResult


@dataclass
class TrackSummary:
    """What a ``livetrack track`` run produced (also written to ``summary.json``)."""

    source: str
    tracker: str
    mode: str
    frames: int
    ok_frames: int
    tracker_fps: float
    video: str | None
    boxes: str
    timings: dict[str, dict[str, float]]
    detect_size: Any = None
    error: str | None = None


def parse_init_box(text: str) -> np.ndarray:
    """``"x,y,w,h"`` (pixels) -> float32 ``xyxy``; a ConfigError for anything else.

    Examples
    --------
    >>> parse_init_box("10,20,30,40").tolist()
    [10.0, 20.0, 40.0, 60.0]
    """
    parts = [p for p in text.replace(" ", ",").split(",") if p]
    try:
        x, y, w, h = (float(p) for p in parts)
    except ValueError:
        raise ConfigError(
            f"--init {text!r}: expected x,y,w,h in pixels, e.g. --init 120,80,40,60"
        ) from None
    if not np.all(np.isfinite([x, y, w, h])):
        raise ConfigError(f"--init {text!r}: x, y, w, h must be finite numbers")
    if max(abs(x), abs(y), abs(w), abs(h)) > 1e7:  # float32 holds pixels exactly below that
        raise ConfigError(f"--init {text!r}: x, y, w, h must be pixels within +-1e7")
    return np.array([x, y, x + w, y + h], dtype=np.float32)


def _caption(name: str):
    def caption(result: FrameResult) -> str:
        r = result.extras.get("target")
        if r is None:
            return f"{result.frame.index + 1} {name}"
        return f"{result.frame.index + 1} {name} {r.state.value} {r.score:.2f}"

    return caption


def run_track(
    source: str,
    tracker: str | None = None,
    out_dir: str | Path = "livetrack_track",
    *,
    init: str | np.ndarray | None = None,
    auto: bool = False,
    recover: bool = False,
    params: dict[str, Any] | None = None,
    detector: str | None = None,
    max_frames: int | None = None,
    save_video: bool = True,
    progress: bool = True,
    detect_size: tuple[int, int] | int | None = None,
    reconnect: str | None = None,
) -> TrackSummary:
    """Track one target through ``source``; write ``track.mp4``, ``boxes.csv`` and the rest.

    Parameters
    ----------
    source : str
        Any spec :func:`livetrack.io.sources.open_source` accepts.
    tracker : str, optional
        Single-object tracker name (default
        :data:`~livetrack.track.single.registry.DEFAULT_SINGLE_TRACKER`).
    out_dir : str or Path
        Output folder.
    init : str or np.ndarray, optional
        ``"x,y,w,h"`` (pixels) or an ``xyxy`` array: the target on the first frame.
    auto : bool
        Lock automatically with :class:`livetrack.track.target.TargetTracker`.
    recover : bool
        With ``init``: run inside the lock / track / recover machine.
    params : dict, optional
        Tracker constructor parameters.
    detector : str, optional
        Background model of the motion detector used by ``auto`` / ``recover``.
    max_frames : int, optional
        Stop after this many frames.
    save_video : bool
        Write the annotated video.
    progress : bool
        Show a progress bar on stderr.
    detect_size : (int, int) or int, optional
        Working resolution of the motion detector (``auto`` / ``recover``).
    reconnect : str, optional
        What the source does when it ends or drops: ``"auto"``, ``"always"`` or
        ``"never"`` (see :mod:`livetrack.io.stream`); default that of
        :func:`~livetrack.io.sources.open_source`.  Drops and reconnections are
        printed as ``livetrack: warning: ...`` lines on stderr.

    Returns
    -------
    TrackSummary

    Raises
    ------
    ConfigError
        For an unknown tracker or parameter, a malformed or empty ``--init``
        box or one outside the first frame, or both or neither of ``init`` and
        ``auto``.
    SourceError, OutputError
        When the source cannot be opened or the outputs cannot be written.
    """
    from livetrack.apps.job import run_job
    from livetrack.apps.progress import warn
    from livetrack.detect.scaled import parse_detect_size
    from livetrack.draw import CaptionAnnotator, TrackAnnotator
    from livetrack.io.files import ensure_dir
    from livetrack.io.sinks import AnnotatedVideoSink, BoxesCsvSink, EventLog
    from livetrack.io.sources import open_source
    from livetrack.pipeline import Pipeline
    from livetrack.track.single.base import check_box
    from livetrack.track.single.registry import DEFAULT_SINGLE_TRACKER, SINGLE_TRACKERS
    from livetrack.track.target import TargetStage, TargetTracker

    name = tracker or DEFAULT_SINGLE_TRACKER
    if (init is None) == (not auto):
        raise ConfigError("track: give exactly one of --init x,y,w,h and --auto")
    if auto and recover:
        raise ConfigError("track: --recover applies to --init; --auto always recovers")
    if max_frames is not None and max_frames < 1:
        raise ConfigError(f"--max-frames {max_frames}: must be at least 1")
    if detector is not None and not (auto or recover):
        raise ConfigError("--detector applies to --auto and --recover only")
    detect_size = parse_detect_size(detect_size)
    params = dict(params or {})
    box0 = parse_init_box(init) if isinstance(init, str) else init
    motion = None
    if auto or recover:
        from livetrack.detect.motion import MotionDetector
        from livetrack.motion.registry import DEFAULT_MODEL

        SINGLE_TRACKERS.build(name, **params)  # unknown names / parameters fail first
        motion = MotionDetector(detector or DEFAULT_MODEL)
        machine: Any = TargetTracker(name, tracker_params=params or None)
        mode = "auto" if auto else "recover"
    else:
        machine = SINGLE_TRACKERS.build(name, **params)
        mode = "init"
    with open_source(source, reconnect=reconnect, on_notice=warn) as src:
        first = src.read()
        if first is None:
            raise ConfigError(f"{source}: the source gave no frame; nothing to track")
        if box0 is not None:
            try:
                box0 = check_box(box0, first.image.shape, "--init")
            except ConfigError as exc:
                raise ConfigError(f"{exc}; --init takes x,y,w,h in pixels of the first frame") from None
        out = ensure_dir(out_dir)
        paths = {"boxes": out / "boxes.csv", "events": out / "events.jsonl"}
        if save_video:
            paths["video"] = out / "track.mp4"
        stage = TargetStage(machine, init_box=box0)
        boxes = BoxesCsvSink(paths["boxes"])
        sinks: list[Any] = [boxes]
        try:
            sinks.append(EventLog(paths["events"]))
            if save_video:
                sinks.append(AnnotatedVideoSink(
                    paths["video"], src.fps,
                    annotators=[TrackAnnotator(0, labels=False, colour_by="state"),
                                CaptionAnnotator(_caption(name))]))
        except BaseException:
            for sink in sinks:
                sink.close()
            raise
        pipe = Pipeline(itertools.chain([first], src), motion, stage, sinks=sinks,
                        detect_size=detect_size)
        summary = run_job(
            pipe, summary_path=out / "summary.json",
            meta={"source": str(source), "tracker": name, "mode": mode,
                  "detect_size": detect_size},
            outputs=paths, desc=f"track {name}", total=src.frame_count, max_frames=max_frames,
            progress=progress, source=src,
            extra=lambda: {"ok_frames": boxes.ok_rows,
                           "tracker_fps": round(pipe.timings["track"].fps, 2),
                           "video": str(paths["video"]) if save_video else None,
                           "boxes": str(paths["boxes"])},
        )
    keys = {f.name for f in fields(TrackSummary)}
    return TrackSummary(**{k: v for k, v in summary.items() if k in keys})


def command(args: argparse.Namespace) -> int:
    """Run ``livetrack track`` and print where the outputs are."""
    import sys

    from livetrack.textvalues import parse_params

    s = run_track(
        args.source,
        args.tracker,
        args.out,
        init=args.init,
        auto=args.auto,
        recover=getattr(args, "recover", False),
        params=parse_params(getattr(args, "param", None)),
        detector=getattr(args, "detector", None),
        max_frames=getattr(args, "max_frames", None),
        save_video=not getattr(args, "no_video", False),
        progress=not getattr(args, "quiet", False),
        detect_size=getattr(args, "detect_size", None),
        reconnect=getattr(args, "reconnect", None),
    )
    print(f"{s.frames} frames, target found in {s.ok_frames}, {s.tracker_fps:.0f} fps "
          f"(tracker {s.tracker}, {s.mode})")
    if s.video:
        print(f"annotated video: {s.video}")
    print(f"boxes:           {s.boxes}")
    if s.error:
        print(f"livetrack: warning: {s.error}", file=sys.stderr)
    return 0
