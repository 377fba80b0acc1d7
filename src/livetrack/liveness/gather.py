"""Gather face crops from a video into a ``real/`` or ``fake/`` training folder.

The seed thesis' data step (chapter 7, after Rosebrock's ``gather_examples``):
read a video of the user's real face, or of a photo / screen replay of it,
detect faces, keep the largest face of every N-th frame above a confidence,
clip it to the image and write it as a PNG under ``OUT/<label>/``.  File
names carry the source's name and the frame number, so crops from several
videos can share a folder and a re-run replaces its own crops only.
"""

from __future__ import annotations

import re
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path

from livetrack.detect.faces import FaceDetector, build_face_detector, crop_face, largest_face
from livetrack.errors import ConfigError
from livetrack.io.files import atomic_write_image, ensure_dir
from livetrack.io.sources import open_source
from livetrack.liveness.model import LABELS


@dataclass
class GatherSummary:
    """What :func:`gather_faces` did."""

    source: str
    label: str
    folder: str
    frames: int
    examined: int
    written: int
    error: str | None = None


def _stem(source: str) -> str:
    name = Path(str(source)).stem or str(source)
    return re.sub(r"[^A-Za-z0-9_.-]+", "_", name).strip("_") or "source"


def gather_faces(
    source: str,
    out_dir: str | Path,
    label: str,
    *,
    skip: int = 1,
    confidence: float = 0.5,
    detector: FaceDetector | None = None,
    start: int = 0,
    end: int | None = None,
    margin: float = 0.0,
    max_crops: int | None = None,
    on_frame: Callable[[int, int], None] | None = None,
    reconnect: str | None = None,
    on_notice: Callable[[str], None] | None = None,
) -> GatherSummary:
    """Write the largest face of every ``skip``-th frame of ``source`` as a PNG.

    Parameters
    ----------
    source : str
        Video file, image folder, camera index or stream URL (see
        :func:`livetrack.io.sources.open_source`).
    out_dir : str or Path
        Dataset folder; crops go to ``out_dir/label/``.
    label : str
        ``"real"`` or ``"fake"``.
    skip : int
        Examine one frame in ``skip`` (1: every frame).
    confidence : float
        Minimum face-detector score.
    detector : FaceDetector, optional
        Defaults to :func:`livetrack.detect.faces.build_face_detector` ("auto").
    start, end : int
        Examine frames ``start <= index < end`` only (0-based; ``end`` None: to
        the end), e.g. to leave out a stretch where someone else is in view.
    margin : float
        Enlarge each face box by this fraction of its size on every side
        before cropping (0: the detector's box, clipped to the image).
    max_crops : int, optional
        Stop after writing this many crops.
    on_frame : callable, optional
        Called as ``on_frame(frame_index, written_so_far)`` after each frame.
    reconnect : str, optional
        What the source does when it ends or drops (``"auto"``, ``"always"``,
        ``"never"``; see :mod:`livetrack.io.stream`).
    on_notice : callable, optional
        Told one line per drop and reconnection of a live source.

    Returns
    -------
    GatherSummary
        Counts; ``error`` is set when the source ended early on a read error.

    Raises
    ------
    ConfigError
        For a bad label, skip, confidence, margin, start / end or max_crops.
    SourceError
        When the source cannot be opened or a crop cannot be written.
    """
    if label not in LABELS:
        raise ConfigError(f"--label {label!r}: must be one of {', '.join(LABELS)}")
    if skip < 1:
        raise ConfigError(f"--skip {skip}: must be 1 or more (1 examines every frame)")
    if not 0.0 <= confidence <= 1.0:
        raise ConfigError(f"--confidence {confidence}: must be between 0 and 1")
    if not 0.0 <= margin <= 10.0:  # also refuses NaN
        raise ConfigError(f"--margin {margin}: must be a fraction of the box in [0, 10]")
    if start < 0 or (end is not None and end < start):
        raise ConfigError(f"--start {start} --end {end}: need 0 <= start <= end")
    if max_crops is not None and max_crops < 1:
        raise ConfigError(f"--max-crops {max_crops}: must be 1 or more (leave it out for no limit)")
    detector = detector or build_face_detector("auto")
    folder = ensure_dir(Path(out_dir) / label, "crop folder")
    stem = _stem(source)
    frames = examined = written = 0
    with open_source(source, reconnect=reconnect, on_notice=on_notice) as frames_in:
        for frame in frames_in:
            index = frame.index
            frames += 1
            if end is not None and index >= end:
                break
            if index >= start and (index - start) % skip == 0:
                examined += 1
                faces = detector.detect(frame.image)
                faces = faces[faces.score >= confidence]
                best = largest_face(faces)
                if best is not None:
                    crop = crop_face(frame.image, faces.xyxy[best], margin=margin)
                    atomic_write_image(folder / f"{stem}_{index:06d}.png", crop, "face crop")
                    written += 1
            if on_frame is not None:
                on_frame(index, written)
            if max_crops is not None and written >= max_crops:
                break
        error = frames_in.error
    return GatherSummary(str(source), label, str(folder), frames, examined, written, error)
