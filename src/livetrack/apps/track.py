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
state, and a caption) and ``boxes.csv`` with the header
``frame,x,y,w,h,score,ok,state``: ``frame`` 1-based, ``x,y,w,h`` in the same
0-based pixel convention as ``--init``, ``ok`` 0/1.  Both files are written
under temporary names, flushed every frame, and moved to their final names
when the run ends (also when it stops on an error), so a file under its final
name is always complete.
"""

from __future__ import annotations

import argparse
import csv
import itertools
import json
import os
import time
from dataclasses import asdict, dataclass
from pathlib import Path
from typing import Any, TextIO

import numpy as np

from livetrack.errors import ConfigError

#: BGR colours by state in the annotated video
STATE_COLOURS = {
    "tracking": (60, 220, 60),
    "lost": (40, 40, 230),
    "recovery": (0, 165, 255),
    "locking": (200, 200, 200),
}
CSV_HEADER = ("frame", "x", "y", "w", "h", "score", "ok", "state")


@dataclass
class TrackSummary:
    """What a ``livetrack track`` run produced."""

    source: str
    tracker: str
    mode: str
    frames: int
    ok_frames: int
    tracker_fps: float
    video: str | None
    boxes: str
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
    return np.array([x, y, x + w, y + h], dtype=np.float32)


class BoxWriter:
    """CSV rows ``frame,x,y,w,h,score,ok,state``, flushed per frame, atomically renamed on close.

    Parameters
    ----------
    path : str or Path
        Final file name; rows go to a hidden ``.partial`` file next to it until
        :meth:`close`.
    """

    def __init__(self, path: str | Path) -> None:
        from livetrack.io.sinks import ensure_dir

        self.path = Path(path)
        ensure_dir(self.path.parent)
        self._tmp = self.path.with_name(f".{self.path.stem}.partial{self.path.suffix}")
        self._file: TextIO | None = open(self._tmp, "w", newline="")  # noqa: SIM115
        self._csv = csv.writer(self._file)
        self._csv.writerow(CSV_HEADER)
        self.rows = 0

    def write(self, frame: int, box: np.ndarray, score: float, ok: bool, state: str) -> None:
        """One row for 0-based ``frame`` with an ``xyxy`` box (written as ``x,y,w,h``)."""
        if self._file is None:
            raise ConfigError(f"{self.path}: box file already closed")
        x1, y1, x2, y2 = (float(v) for v in np.asarray(box, dtype=np.float64).reshape(4))
        self._csv.writerow([frame + 1, f"{x1:.2f}", f"{y1:.2f}", f"{x2 - x1:.2f}",
                            f"{y2 - y1:.2f}", f"{score:.4f}", int(bool(ok)), state])
        self._file.flush()
        self.rows += 1

    def close(self) -> None:
        """Close the file and move it to its final name; safe to call twice."""
        if self._file is not None:
            self._file.close()
            self._file = None
            os.replace(self._tmp, self.path)


def annotate(image: np.ndarray, box: np.ndarray, state: str, score: float, frame: int,
             tracker: str) -> np.ndarray:
    """A copy of ``image`` with the box (unless LOCKING with no candidate) and a caption."""
    import cv2

    from livetrack.draw import draw_caption

    out = image.copy() if image.ndim == 3 else cv2.cvtColor(image, cv2.COLOR_GRAY2BGR)
    b = np.asarray(box, dtype=np.float64).reshape(4)
    if np.all(np.isfinite(b)) and b[2] > b[0] and b[3] > b[1]:
        x1, y1, x2, y2 = np.round(b).astype(int)
        cv2.rectangle(out, (x1, y1), (x2, y2), STATE_COLOURS.get(state, (255, 255, 255)), 2)
    draw_caption(out, f"{frame + 1} {tracker} {state} {score:.2f}")
    return out


def _target_tracker_class() -> Any:
    try:
        from livetrack.track.target import TargetTracker
    except ImportError as exc:
        raise ConfigError(
            "--auto/--recover need the lock/track/recover machine (livetrack.track.target), "
            f"which this build lacks ({exc}); use --init x,y,w,h"
        ) from None
    return TargetTracker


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
) -> TrackSummary:
    """Track one target through ``source``; write ``track.mp4`` and ``boxes.csv`` in ``out_dir``.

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

    Returns
    -------
    TrackSummary

    Raises
    ------
    ConfigError
        For an unknown tracker or parameter, a malformed or empty ``--init``
        box or one outside the first frame, both or neither of ``init`` and
        ``auto``, or ``auto`` without the lock / track / recover machine.
    SourceError
        When the source cannot be opened or the outputs cannot be written.
    """
    from livetrack.apps.progress import frame_bar
    from livetrack.io.sinks import VideoSink, ensure_dir
    from livetrack.io.sources import open_source
    from livetrack.track.single.base import check_box
    from livetrack.track.single.registry import DEFAULT_SINGLE_TRACKER, SINGLE_TRACKERS

    name = tracker or DEFAULT_SINGLE_TRACKER
    if (init is None) == (not auto):
        raise ConfigError("track: give exactly one of --init x,y,w,h and --auto")
    if auto and recover:
        raise ConfigError("track: --recover applies to --init; --auto always recovers")
    if max_frames is not None and max_frames < 1:
        raise ConfigError(f"--max-frames {max_frames}: must be at least 1")
    if detector is not None and not (auto or recover):
        raise ConfigError("--detector applies to --auto and --recover only")
    params = dict(params or {})
    box0 = parse_init_box(init) if isinstance(init, str) else init
    machine: Any = None
    single: Any = None
    if auto or recover:
        from livetrack.detect.motion import MotionDetector
        from livetrack.motion.registry import DEFAULT_MODEL

        cls = _target_tracker_class()
        SINGLE_TRACKERS.build(name, **params)  # unknown names / parameters fail first
        machine = cls(name, detector=MotionDetector(detector or DEFAULT_MODEL),
                      tracker_params=params or None)
        mode = "auto" if auto else "recover"
    else:
        single = SINGLE_TRACKERS.build(name, **params)
        mode = "init"
    out = ensure_dir(out_dir)
    video_path = out / "track.mp4"
    summary = TrackSummary(str(source), name, mode, 0, 0, 0.0,
                           str(video_path) if save_video else None, str(out / "boxes.csv"))
    elapsed = 0.0
    updates = 0
    with open_source(source) as src:
        first = src.read()
        if first is None:
            raise ConfigError(f"{source}: the source gave no frame; nothing to track")
        if box0 is not None:
            try:
                box0 = check_box(box0, first.image.shape, "--init")
            except ConfigError as exc:
                raise ConfigError(f"{exc}; --init takes x,y,w,h in pixels of the first frame") from None
        sink = VideoSink(video_path, fps=src.fps) if save_video else None
        writer = BoxWriter(out / "boxes.csv")
        try:
            with frame_bar(src.frame_count, f"track {name}", progress) as bar:
                for frame in itertools.chain([first], src):
                    if max_frames is not None and summary.frames >= max_frames:
                        break
                    image, k = frame.image, summary.frames
                    if k == 0 and box0 is not None:
                        if machine is not None:
                            r = machine.init(image, box0)
                            box, score, ok, state = r.box, r.score, r.ok, str(r.state)
                        else:
                            single.init(image, box0)
                            box, score, ok, state = box0, 1.0, True, "tracking"
                    else:
                        t0 = time.perf_counter()
                        r = (machine or single).update(image)
                        elapsed += time.perf_counter() - t0
                        updates += 1
                        box, score, ok = r.box, float(r.score), bool(r.ok)
                        if machine is not None:
                            state = str(r.state)
                        else:
                            state = "tracking" if ok else "lost"
                    writer.write(k, box, float(score), bool(ok), state)
                    if sink is not None:
                        sink.write(annotate(image, box, state, float(score), k, name))
                    summary.frames += 1
                    summary.ok_frames += int(bool(ok))
                    bar.update(1)
        finally:
            writer.close()
            if sink is not None:
                sink.close()
        summary.error = src.error
    summary.tracker_fps = updates / elapsed if elapsed > 0 else 0.0
    with open(out / "summary.json", "w") as f:
        json.dump(asdict(summary), f, indent=2)
    return summary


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
    )
    print(f"{s.frames} frames, target found in {s.ok_frames}, {s.tracker_fps:.0f} fps "
          f"(tracker {s.tracker}, {s.mode})")
    if s.video:
        print(f"annotated video: {s.video}")
    print(f"boxes:           {s.boxes}")
    if s.error:
        print(f"livetrack: warning: {s.error}", file=sys.stderr)
    return 0
