"""Output sinks: annotated video and mask folders, written so partial results stay valid.

A video is written under a temporary name and moved into place atomically when
the sink is closed (also when the run stops on an error), so a reader never
sees a half-written file under the final name.
"""

from __future__ import annotations

import os
from pathlib import Path

import cv2
import numpy as np

from livetrack.errors import SourceError


def ensure_dir(path: str | Path, what: str = "output folder") -> Path:
    """Create ``path`` (and parents) or raise a one-line error naming it."""
    p = Path(path)
    try:
        p.mkdir(parents=True, exist_ok=True)
        probe = p / ".livetrack-write-test"
        probe.write_bytes(b"")
        probe.unlink()
    except OSError as exc:
        raise SourceError(f"{p}: cannot write the {what} ({exc.strerror or exc}); choose another --out folder") from None
    return p


class VideoSink:
    """Write frames to an MP4 (``mp4v``) or AVI (``MJPG``) file, atomically on close.

    Parameters
    ----------
    path : str or Path
        Final file name; ``.mp4`` uses the mp4v codec, anything else MJPG.
    fps : float
        Frame rate written into the file.
    """

    def __init__(self, path: str | Path, fps: float = 25.0) -> None:
        self.path = Path(path)
        ensure_dir(self.path.parent)
        suffix = self.path.suffix.lower() or ".mp4"
        self._tmp = self.path.with_name(f".{self.path.stem}.partial{suffix}")
        self._fourcc = cv2.VideoWriter_fourcc(*("mp4v" if suffix == ".mp4" else "MJPG"))
        self.fps = float(fps) if fps and fps > 0 else 25.0
        self._writer: cv2.VideoWriter | None = None
        self._size: tuple[int, int] | None = None
        self.frames = 0

    def write(self, image: np.ndarray) -> None:
        """Append one BGR (or gray) uint8 frame; the first frame fixes the size."""
        if image.ndim == 2:
            image = cv2.cvtColor(image, cv2.COLOR_GRAY2BGR)
        size = (image.shape[1], image.shape[0])
        if self._writer is None:
            self._writer = cv2.VideoWriter(str(self._tmp), self._fourcc, self.fps, size)
            if not self._writer.isOpened():
                raise SourceError(f"{self.path}: cannot open a video writer here; check the folder is writable")
            self._size = size
        elif size != self._size:
            image = cv2.resize(image, self._size)
        self._writer.write(image)
        self.frames += 1

    def close(self) -> None:
        """Finish the file and move it to its final name (no file if no frame was written)."""
        if self._writer is not None:
            self._writer.release()
            self._writer = None
            os.replace(self._tmp, self.path)

    def __enter__(self) -> VideoSink:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()


class MaskFolderSink:
    """Write one PNG per frame, ``%06d.png`` with the frame's 1-based number."""

    def __init__(self, folder: str | Path) -> None:
        self.folder = ensure_dir(folder, "mask folder")
        self.frames = 0

    def write(self, mask: np.ndarray, index: int) -> Path:
        """Write ``mask`` for 0-based frame ``index`` and return its path."""
        path = self.folder / f"{index + 1:06d}.png"
        tmp = path.with_name(f".{path.name}")
        ok = cv2.imwrite(str(tmp), mask, [cv2.IMWRITE_PNG_COMPRESSION, 1])
        if not ok:
            raise SourceError(f"{path}: could not write mask image; check free disk space")
        os.replace(tmp, path)
        self.frames += 1
        return path

    def close(self) -> None:
        """Nothing to flush: each mask is complete when written."""
