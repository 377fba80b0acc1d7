"""Readers of the OTB and VOT single-object tracking sequence layouts.

One job: turn a sequence folder into a :class:`SotSequence` (frame paths plus
one ``xyxy`` ground-truth box per frame, NaN where the frame has none), checking
the layout so that an evaluation never starts on a broken folder.

Layouts
-------
OTB (Wu, Lim & Yang, "Online Object Tracking: A Benchmark", CVPR 2013; "Object
Tracking Benchmark", TPAMI 2015)
    ``img/%04d.jpg`` and ``groundtruth_rect.txt`` with one ``x,y,w,h`` row per
    frame: 1-based integer pixel coordinates of the top-left pixel, separated by
    commas, tabs or spaces.  The OTB toolkit (``tracker_benchmark``'s
    ``cfg.json``/``configSeqs.m``) pairs row ``k`` with image number
    ``startFrame + k - 1`` and evaluates frames ``startFrame..endFrame`` only;
    images after ``endFrame`` (Football1: 81 images, ``endFrame`` 74, 74 rows)
    carry no ground truth.  Without a ``cfg.json`` rows start at the first image.
    ``x, y, w, h`` becomes ``xyxy = (x - 1, y - 1, x - 1 + w, y - 1 + h)``: the
    0-based, x2/y2-exclusive convention of livetrack (``cv2.boundingRect``).
VOT (Kristan et al., "The Visual Object Tracking VOT2015 challenge results",
ICCVW 2015)
    ``color/%08d.jpg`` (``imgs/`` or the folder itself in some copies) and
    ``groundtruth.txt`` with one comma-separated line per frame: an 8-value
    polygon ``x1,y1,...,x4,y4`` (its axis-aligned bounding rectangle is used:
    ``min``/``max`` of the vertices, which are continuous 0-based coordinates)
    or a 4-value rectangle ``x,y,w,h`` (0-based, as the VOT toolkit writes it).

A row of zeros, or with a non-finite value (``NaN``), marks a frame without
ground truth (OTB and VOT both use them for an invisible target): that frame
gets a NaN box and is skipped by the evaluation.
"""

from __future__ import annotations

import re
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from livetrack.errors import DatasetError
from livetrack.io.files import read_json, read_text
from livetrack.io.images import read_image

IMAGE_SUFFIXES = (".jpg", ".jpeg", ".png", ".bmp")
_OTB_GT = ("groundtruth_rect.txt", "groundtruth_rect.1.txt")
_VOT_GT = "groundtruth.txt"
_SPLIT = re.compile(r"[,\s]+")


@dataclass(frozen=True)
class SotSequence:
    """One single-object tracking sequence on disk.

    Attributes
    ----------
    root : Path
        The sequence folder.
    name : str
        The folder name (``Crossing``, ``ball1``, ...).
    frames : list[Path]
        Every image of the sequence, in order.
    boxes : np.ndarray
        ``(len(frames), 4)`` float64 ground truth ``xyxy`` (0-based pixels, x2/y2
        exclusive); rows of NaN for frames without ground truth.
    layout : str
        ``"otb"`` or ``"vot"``.
    groundtruth_file : Path
        The file the boxes were read from.
    gt_offset : int
        Index of the frame that line 1 of the file describes (``cfg.json``'s
        ``startFrame`` offset; 0 without one).
    """

    root: Path
    name: str
    frames: list[Path]
    boxes: np.ndarray
    layout: str
    groundtruth_file: Path
    gt_offset: int = 0

    def __len__(self) -> int:
        return len(self.frames)

    @property
    def has_groundtruth(self) -> np.ndarray:
        """``(len(frames),)`` bool: which frames carry a ground-truth box."""
        return np.all(np.isfinite(self.boxes), axis=1)

    @property
    def first_frame(self) -> int:
        """0-based index of the first frame with ground truth (where trackers start)."""
        return int(np.flatnonzero(self.has_groundtruth)[0])

    def check_inside(self, width: int, height: int) -> None:
        """Check that every ground-truth box overlaps a ``width x height`` image (the
        frames' size): a box wholly outside it is a mistake in the file.

        Raises
        ------
        DatasetError
            Naming the ground-truth file, the line and the box.
        """
        gt = self.boxes
        with np.errstate(invalid="ignore"):  # NaN rows (no ground truth) are never outside
            outside = (gt[:, 2] <= 0) | (gt[:, 3] <= 0) | (gt[:, 0] >= width) | (gt[:, 1] >= height)
        if outside.any():
            i = int(np.flatnonzero(outside)[0])
            line = i - self.gt_offset + 1
            x1, y1, x2, y2 = gt[i].tolist()
            raise DatasetError(
                f"{self.groundtruth_file}:{line}: the box of {self.frames[i].name} "
                f"(x1,y1,x2,y2 = {x1:g},{y1:g},{x2:g},{y2:g}) lies wholly outside the "
                f"{width}x{height} image; fix that line (an invisible target is a row of zeros)"
            )

    def read_frame(self, index: int) -> np.ndarray:
        """Frame ``index`` (0-based) as a uint8 BGR image (gray sequences are expanded)."""
        return read_image(self.frames[index], error=DatasetError, fix="re-download the sequence")


def _numbered_frames(folder: Path) -> list[Path]:
    """Images of ``folder`` ordered by number, checking that the numbering has no gaps."""
    numbered: list[tuple[int, Path]] = []
    for path in folder.iterdir():
        if path.suffix.lower() in IMAGE_SUFFIXES and path.stem.isdigit():
            numbered.append((int(path.stem), path))
    numbered.sort()
    if not numbered:
        return []
    numbers = np.array([n for n, _ in numbered])
    gaps = np.flatnonzero(np.diff(numbers) != 1)
    if gaps.size:
        k = int(gaps[0])
        if numbers[k + 1] == numbers[k]:
            raise DatasetError(
                f"{folder}: two images share frame number {numbers[k]} "
                f"({numbered[k][1].name}, {numbered[k + 1][1].name}); keep one"
            )
        raise DatasetError(
            f"{folder}: frames missing after {numbered[k][1].name} (next is "
            f"{numbered[k + 1][1].name}); the sequence needs every frame, re-download it"
        )
    return [p for _, p in numbered]


def _parse_rows(path: Path, allowed: tuple[int, ...]) -> list[np.ndarray]:
    """Numbers of each non-empty line of ``path``; one-line DatasetError on a bad line."""
    text = read_text(path, "ground-truth file", DatasetError, "expected one box per line")
    lines = text.splitlines()
    while lines and not lines[-1].strip():
        lines.pop()
    want = " or ".join(str(n) for n in allowed)
    rows = []
    for number, line in enumerate(lines, start=1):
        fields = [f for f in _SPLIT.split(line.strip()) if f]
        try:
            values = np.array([float(f) for f in fields], dtype=np.float64)
        except ValueError:
            raise DatasetError(
                f"{path}:{number}: malformed ground-truth line {line.strip()[:60]!r}; "
                f"expected {want} numbers separated by commas, tabs or spaces"
            ) from None
        if values.size not in allowed:
            raise DatasetError(
                f"{path}:{number}: {values.size} values in {line.strip()[:60]!r}; "
                f"expected {want} numbers per line"
            )
        rows.append(values)
    return rows


def _rect_rows_to_xyxy(rows: list[np.ndarray], path: Path, one_based: bool) -> np.ndarray:
    """``x,y,w,h`` (or 8-value polygon) rows -> ``(N, 4)`` xyxy with NaN for 'no ground truth'."""
    out = np.full((len(rows), 4), np.nan)
    for i, values in enumerate(rows):
        if not np.all(np.isfinite(values)) or not np.any(values):
            continue  # NaN or all-zero row: target not annotated in this frame
        if values.size == 8:
            xs, ys = values[0::2], values[1::2]
            box = np.array([xs.min(), ys.min(), xs.max(), ys.max()])
            if box[2] <= box[0] or box[3] <= box[1]:
                continue  # a degenerate polygon carries no box
        else:
            x, y, w, h = values
            if w < 0 or h < 0:
                raise DatasetError(
                    f"{path}:{i + 1}: negative width or height in {values.tolist()}; "
                    "expected x,y,w,h with w, h >= 0"
                )
            if w == 0 or h == 0:
                continue
            if one_based:
                x, y = x - 1.0, y - 1.0
            box = np.array([x, y, x + w, y + h])
        out[i] = box
    return out


def _otb_range(root: Path, n_images: int, first_number: int) -> tuple[int, int] | None:
    """``(startFrame, endFrame)`` image numbers from ``cfg.json`` when present."""
    cfg = root / "cfg.json"
    if not cfg.is_file():
        return None
    data = read_json(cfg, "OTB sequence settings", DatasetError, "fix it or remove it")
    try:
        start, end = data["startFrame"], data["endFrame"]
        if not all(isinstance(v, int) and not isinstance(v, bool) for v in (start, end)):
            raise TypeError("not integers")
    except (KeyError, TypeError):
        raise DatasetError(
            f"{cfg}: expected a JSON object with integer startFrame and endFrame; "
            "fix it or remove it to align ground-truth rows with the first image"
        ) from None
    last_number = first_number + n_images - 1
    if not first_number <= start <= end <= last_number:
        raise DatasetError(
            f"{cfg}: frames {start}..{end} are not within the images "
            f"{first_number}..{last_number} of {root}"
        )
    return start, end


def read_sot_sequence(seq_dir: str | Path) -> SotSequence:
    """Open an OTB or VOT sequence folder, validate it and read its ground truth.

    Parameters
    ----------
    seq_dir : str or Path
        An OTB folder (``img/``, ``groundtruth_rect.txt``, optional ``cfg.json``)
        or a VOT folder (``color/``, ``imgs/`` or images in the folder itself,
        ``groundtruth.txt``).

    Returns
    -------
    SotSequence
        Frames and ``xyxy`` boxes (NaN rows for frames without ground truth).

    Raises
    ------
    DatasetError
        For a missing folder or ground-truth file, no images, gaps in the frame
        numbering, a malformed ground-truth line (named by file and line
        number), more ground-truth rows than frames, or no annotated frame.

    Examples
    --------
    >>> seq = read_sot_sequence("../shared/data/sot/otb/Football1")  # doctest: +SKIP
    >>> len(seq), int(seq.has_groundtruth.sum())  # doctest: +SKIP
    (81, 74)
    """
    root = Path(seq_dir)
    if not root.is_dir():
        raise DatasetError(
            f"{root}: no such sequence folder; pass an OTB folder (img/, groundtruth_rect.txt) "
            "or a VOT folder (color/, groundtruth.txt)"
        )
    otb_gt = next((root / n for n in _OTB_GT if (root / n).is_file()), None)
    if otb_gt is not None:
        layout, gt_file, folders = "otb", otb_gt, [root / "img"]
    elif (root / _VOT_GT).is_file():
        layout, gt_file = "vot", root / _VOT_GT
        folders = [root / "color", root / "imgs", root / "img", root]
    else:
        raise DatasetError(
            f"{root}: no groundtruth_rect.txt (OTB) or groundtruth.txt (VOT); "
            "is this a tracking sequence folder?"
        )
    frames: list[Path] = []
    for folder in folders:
        if folder.is_dir():
            frames = _numbered_frames(folder)
            if frames:
                break
    if not frames:
        where = "img/" if layout == "otb" else "color/, imgs/ or the folder itself"
        raise DatasetError(f"{root}: no numbered images (e.g. 0001.jpg) in {where}")

    if layout == "otb":
        rows = _parse_rows(gt_file, (4,))
        gt = _rect_rows_to_xyxy(rows, gt_file, one_based=True)
        first_number = int(frames[0].stem)
        span = _otb_range(root, len(frames), first_number)
        if span is not None and span[1] - span[0] + 1 != len(rows):
            raise DatasetError(
                f"{gt_file}: {len(rows)} rows but cfg.json evaluates frames {span[0]}..{span[1]} "
                f"({span[1] - span[0] + 1}); one row per evaluated frame is needed"
            )
        offset = 0 if span is None else span[0] - first_number
    else:
        rows = _parse_rows(gt_file, (4, 8))
        gt = _rect_rows_to_xyxy(rows, gt_file, one_based=False)
        offset = 0
    if offset + len(rows) > len(frames):
        raise DatasetError(
            f"{gt_file}: {len(rows)} ground-truth rows but only {len(frames) - offset} frames "
            f"from {frames[offset].name}; frames are missing or the file belongs to another sequence"
        )
    boxes = np.full((len(frames), 4), np.nan)
    boxes[offset : offset + len(rows)] = gt
    if not np.any(np.all(np.isfinite(boxes), axis=1)):
        raise DatasetError(f"{gt_file}: no frame has a ground-truth box; nothing to evaluate")
    return SotSequence(root, root.name, frames, boxes, layout, gt_file, offset)


def xywh_to_xyxy(box: np.ndarray | tuple | list) -> np.ndarray:
    """``(x, y, w, h)`` -> ``(x1, y1, x2, y2)`` float64, both 0-based (works on ``(N, 4)`` too)."""
    b = np.asarray(box, dtype=np.float64)
    return np.concatenate([b[..., :2], b[..., :2] + b[..., 2:4]], axis=-1)


def xyxy_to_xywh(box: np.ndarray | tuple | list) -> np.ndarray:
    """``(x1, y1, x2, y2)`` -> ``(x, y, w, h)`` float64 (works on ``(N, 4)`` too)."""
    b = np.asarray(box, dtype=np.float64)
    return np.concatenate([b[..., :2], b[..., 2:4] - b[..., :2]], axis=-1)
