"""Video outputs: a raw frame writer and the annotated-video pipeline sink.

:class:`VideoFile` encodes frames with OpenCV (``.mp4``: mp4v, else MJPG) under
a temporary name and moves the file into place when closed, so a reader never
finds a half-written video under the final name.  OpenCV's encoder does not
report a failed write, so the writer watches the free space itself: when less
than :data:`VIDEO_RESERVE_BYTES` (plus the container's index) is left, it
finishes the file while it still can and raises :class:`OutputError`; and a
file that does not open again when closed is removed, never moved into place.  :class:`AnnotatedVideoSink`
draws a stack of annotator layers (:mod:`livetrack.draw`) on each frame and
writes it.  This module implements no paper.
"""

from __future__ import annotations

import os
import shutil
import tempfile
from collections.abc import Sequence
from pathlib import Path

import cv2
import numpy as np

from livetrack.draw import (
    DEFAULT_TRAIL_LENGTH,
    Annotator,
    CaptionAnnotator,
    DetectionAnnotator,
    TrackAnnotator,
    render,
)
from livetrack.errors import OutputError
from livetrack.io.files import Closeable, ensure_dir, output_error
from livetrack.types import FrameResult

#: Free bytes the video writer keeps on the disk: below this (plus ~64 bytes a frame
#: for the MP4 index written at close) it finishes the video and stops the job.
VIDEO_RESERVE_BYTES = 2 * 1024 * 1024
#: Frames between two free-space checks.
SPACE_CHECK_EVERY = 10
#: Smallest frame side the messages ask for (mp4v refuses a side of 1; the pipeline takes 16).
MIN_VIDEO_SIDE = 16


class VideoFile(Closeable):
    """Write frames to an MP4 (``mp4v``) or AVI (``MJPG``) file, atomically on close.

    Parameters
    ----------
    path : str or Path
        Final file name; ``.mp4`` uses the mp4v codec, anything else MJPG.
    fps : float
        Frame rate written into the file.

    Raises
    ------
    OutputError
        When the folder is not writable or the encoder cannot write these frames.
    """

    def __init__(self, path: str | Path, fps: float = 25.0) -> None:
        self.path = Path(path)
        ensure_dir(self.path.parent)
        suffix = self.path.suffix.lower() or ".mp4"
        self._suffix = suffix
        self._fourcc = cv2.VideoWriter_fourcc(*("mp4v" if suffix == ".mp4" else "MJPG"))
        self.fps = float(fps) if fps and fps > 0 else 25.0
        self._writer: cv2.VideoWriter | None = None
        self._tmp: Path | None = None
        self._size: tuple[int, int] | None = None
        self.frames = 0

    def write(self, image: np.ndarray) -> None:
        """Append one BGR (or gray) uint8 frame; the first frame fixes the size."""
        if image.ndim == 2:
            image = cv2.cvtColor(image, cv2.COLOR_GRAY2BGR)
        size = (image.shape[1], image.shape[0])
        if self._writer is None:
            try:
                fd, name = tempfile.mkstemp(prefix=f".{self.path.stem}.",
                                            suffix=f".partial{self._suffix}", dir=self.path.parent)
                os.close(fd)
            except OSError as exc:
                raise output_error(self.path, "video", exc) from None
            self._tmp = Path(name)
            self._writer = cv2.VideoWriter(str(self._tmp), self._fourcc, self.fps, size)
            self._size = size
            if not self._writer.isOpened():
                self._discard()
                if min(size) < MIN_VIDEO_SIDE:
                    raise OutputError(f"{self.path}: the video encoder cannot write {size[0]}x"
                                      f"{size[1]} frames; use frames of at least "
                                      f"{MIN_VIDEO_SIDE}x{MIN_VIDEO_SIDE} or turn the video off")
                raise OutputError(f"{self.path}: cannot open a video writer for {size[0]}x"
                                  f"{size[1]} frames here; check the folder is writable")
        elif size != self._size:
            image = cv2.resize(image, self._size)
        self._writer.write(image)
        self.frames += 1
        if self.frames % SPACE_CHECK_EVERY == 0:
            self._check_space()

    def _check_space(self) -> None:
        """Finish the file and raise while the disk still has room for its index."""
        try:
            free = shutil.disk_usage(self.path.parent).free
        except OSError:
            return
        if free >= VIDEO_RESERVE_BYTES + 64 * self.frames:
            return
        frames = self.frames
        self.close()
        raise OutputError(f"{self.path}: the disk is nearly full ({free // 1024} kB left); the "
                          f"video was finished after {frames} frames; free some disk space")

    def _discard(self) -> None:
        if self._writer is not None:
            self._writer.release()
            self._writer = None
        if self._tmp is not None:
            self._tmp.unlink(missing_ok=True)
            self._tmp = None

    def close(self) -> None:
        """Finish the file and move it to its final name (no file if no frame was written)."""
        if self._writer is None:
            return
        self._writer.release()
        self._writer = None
        tmp, self._tmp = self._tmp, None
        assert tmp is not None
        if not tmp.is_file() or tmp.stat().st_size == 0:
            tmp.unlink(missing_ok=True)
            w, h = self._size or (0, 0)
            raise OutputError(f"{self.path}: the video encoder wrote nothing for {w}x{h} frames; "
                              f"use frames of at least {MIN_VIDEO_SIDE}x{MIN_VIDEO_SIDE} pixels "
                              "or turn the video off")
        if not _opens(tmp):
            tmp.unlink(missing_ok=True)
            raise OutputError(f"{self.path}: the video could not be finished (is the disk "
                              "full?); free some disk space or turn the video off")
        try:
            os.chmod(tmp, 0o644)
            os.replace(tmp, self.path)
        except OSError as exc:
            tmp.unlink(missing_ok=True)
            raise output_error(self.path, "video", exc) from None



def _opens(path: Path) -> bool:
    """Whether OpenCV reads a first frame of the finished file (its index was written)."""
    cap = cv2.VideoCapture(str(path))
    try:
        return cap.isOpened() and cap.read()[0]
    finally:
        cap.release()


class AnnotatedVideoSink:
    """Pipeline sink: the video with annotator layers drawn on every frame.

    Parameters
    ----------
    path : str or Path
        Output video (``.mp4`` mp4v, else MJPG), written atomically on close.
    fps : float
        Frame rate written into the file.
    annotators : sequence of Annotator, optional
        The layers, drawn in order.  Default: thin grey detections (unless
        ``detections=False``), tracks with ids and trails, and a caption
        (unless ``caption is None``).
    trail_length : int
        Centres kept per track for its trail (default layers only).
    detections : bool
        Draw the raw detections (default layers only).
    caption : str or None
        Head of the default caption (followed by frame number and counts);
        ``None`` for no caption.
    """

    def __init__(
        self,
        path: str | Path,
        fps: float = 25.0,
        *,
        annotators: Sequence[Annotator] | None = None,
        trail_length: int = DEFAULT_TRAIL_LENGTH,
        detections: bool = True,
        caption: str | None = "",
    ) -> None:
        if annotators is None:
            layers: list[Annotator] = [DetectionAnnotator()] if detections else []
            layers.append(TrackAnnotator(trail_length))
            if caption is not None:
                layers.append(CaptionAnnotator(caption))
            annotators = layers
        self.annotators = list(annotators)
        self.video = VideoFile(path, fps)
        self.path = self.video.path

    def render(self, result: FrameResult) -> np.ndarray:
        """The annotated image of one frame (annotators keep state such as trails)."""
        return render(result, self.annotators)

    def write(self, result: FrameResult) -> None:
        """Draw and append one frame."""
        self.video.write(self.render(result))

    def close(self) -> None:
        """Finish the video (moved to its final name)."""
        self.video.close()
