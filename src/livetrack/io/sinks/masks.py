"""Foreground masks as one PNG per frame (``%06d.png``, 1-based), each written atomically."""

from __future__ import annotations

from pathlib import Path

import cv2
import numpy as np

from livetrack.io.files import atomic_write_image, ensure_dir
from livetrack.types import FrameResult


class MaskFolderSink:
    """Pipeline sink: the detector's mask of every frame, at frame size, as a PNG.

    A frame without a mask (a detector that makes none) writes nothing.  Use
    :meth:`write_mask` to write a mask directly.

    Parameters
    ----------
    folder : str or Path
        Created if needed.
    """

    def __init__(self, folder: str | Path) -> None:
        self.folder = ensure_dir(folder, "mask folder")
        self.frames = 0

    def write_mask(self, mask: np.ndarray, index: int) -> Path:
        """Write ``mask`` for 0-based frame ``index`` and return its path."""
        path = self.folder / f"{index + 1:06d}.png"
        atomic_write_image(path, mask, "mask image", [cv2.IMWRITE_PNG_COMPRESSION, 1])
        self.frames += 1
        return path

    def write(self, result: FrameResult) -> None:
        """Write this frame's mask (resized to the frame when detection ran smaller)."""
        mask = result.full_mask()
        if mask is not None:
            self.write_mask(mask, result.frame.index)

    def close(self) -> None:
        """Nothing to flush: each mask is complete when written."""
