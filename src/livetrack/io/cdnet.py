"""Reader of the CDnet 2014 sequence layout (Goyette et al., CVPRW 2012; Wang et al., CVPRW 2014).

A sequence folder holds ``input/in%06d.jpg``, ``groundtruth/gt%06d.png``,
``temporalROI.txt`` ("first last", 1-based, inclusive) and ``ROI.bmp``.
Ground-truth values: 0 static, 50 shadow, 85 outside ROI, 170 unknown, 255 motion.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import cv2
import numpy as np

from livetrack.errors import DatasetError
from livetrack.io.files import read_text
from livetrack.io.images import read_image

GT_STATIC, GT_SHADOW, GT_OUTSIDE, GT_UNKNOWN, GT_MOTION = 0, 50, 85, 170, 255


@dataclass(frozen=True)
class CdnetSequence:
    """One CDnet sequence on disk.

    Attributes
    ----------
    root : Path
        The sequence folder.
    inputs : list[Path]
        Input frames in order (frame ``k`` is ``inputs[k - 1]``).
    roi_first, roi_last : int
        The temporal ROI, 1-based inclusive frame numbers.
    """

    root: Path
    inputs: list[Path]
    roi_first: int
    roi_last: int

    @property
    def name(self) -> str:
        """``category/sequence`` when the parent looks like a category, else the folder name."""
        return self.root.name

    def groundtruth_path(self, frame_number: int) -> Path:
        """Path of the ground truth of 1-based ``frame_number``."""
        return self.root / "groundtruth" / f"gt{frame_number:06d}.png"

    def read_groundtruth(self, frame_number: int, shape: tuple[int, ...] | None = None) -> np.ndarray:
        """Ground truth of 1-based ``frame_number`` as a uint8 gray image.

        ``shape``: the ``(height, width)`` it must have (that of the input frame);
        another size is a :class:`DatasetError` naming the file and the frame.
        """
        path = self.groundtruth_path(frame_number)
        gt = read_image(path, cv2.IMREAD_GRAYSCALE, error=DatasetError,
                        fix=f"the ground truth of frame {frame_number} is missing or corrupt, "
                            "re-download the CDnet sequence")
        if shape is not None and gt.shape != tuple(shape[:2]):
            raise DatasetError(
                f"{path}: ground truth of frame {frame_number} is {gt.shape[1]}x{gt.shape[0]} but "
                f"the input frame is {shape[1]}x{shape[0]}; the mask must match its frame, "
                "re-download the CDnet sequence"
            )
        return gt


def read_cdnet_sequence(seq_dir: str | Path) -> CdnetSequence:
    """Open a CDnet 2014 sequence folder and validate its layout.

    Raises
    ------
    DatasetError
        When the folder, its ``input/`` frames, ``groundtruth/`` or
        ``temporalROI.txt`` are missing or malformed.
    """
    root = Path(seq_dir)
    if not root.is_dir():
        raise DatasetError(f"{root}: no such CDnet sequence folder; pass a folder with input/, groundtruth/, temporalROI.txt")
    inputs = sorted((root / "input").glob("in*.jpg"))
    if not inputs:
        raise DatasetError(f"{root}: no input/in%06d.jpg frames; is this a CDnet sequence folder?")
    if not (root / "groundtruth").is_dir():
        raise DatasetError(f"{root}: no groundtruth/ folder; CDnet evaluation needs the ground-truth masks")
    roi_file = root / "temporalROI.txt"
    text = read_text(roi_file, "temporal ROI file", DatasetError,
                     "it should hold the evaluated frame range, e.g. '470 1700'")
    try:
        first, last = (int(v) for v in text.split()[:2])
    except ValueError:
        raise DatasetError(f"{roi_file}: expected two integers 'first last', got {text[:40]!r}") from None
    if not 1 <= first <= last:
        raise DatasetError(f"{roi_file}: invalid range {first} {last}")
    if last > len(inputs):
        raise DatasetError(f"{root}: temporalROI ends at frame {last} but only {len(inputs)} input frames exist")
    expected = [root / "input" / f"in{k:06d}.jpg" for k in range(1, len(inputs) + 1)]
    if inputs != expected:
        missing = sorted(set(expected) - set(inputs))
        raise DatasetError(f"{root}: input frames are not numbered 1..{len(inputs)} without gaps (first missing: {missing[0].name if missing else '?'})")
    return CdnetSequence(root, inputs, first, last)
