"""MOTChallenge text files: detections, ground truth and tracker output (Milan et al., 2016).

The MOTChallenge 2D format (Leal-Taixé et al., "MOTChallenge 2015", arXiv:1504.01942;
Milan et al., "MOT16", arXiv:1603.00831) is one comma-separated line per box::

    frame, id, bb_left, bb_top, bb_width, bb_height, conf, x, y, z

with 1-based frame numbers (whitespace-separated files are read too).  Detection
files use ``id = -1`` and ``conf`` = the detector score; ground-truth files use
``conf`` as the "considered" flag (0 = not evaluated); tracker files carry the
track id and a confidence.  Inside livetrack
boxes are ``xyxy`` float pixels, so readers convert ``x, y, w, h`` to
``x1, y1, x2, y2`` and writers convert back.

Readers validate every line and raise :class:`~livetrack.errors.DatasetError`
with the file, the 1-based line number and the fix; an empty file is an empty
result.  :func:`write_mot_tracks` writes atomically (temporary file, then
``os.replace``); :class:`MotTrackWriter` streams a live run one frame at a time,
whole lines only (:mod:`livetrack.io.files`).

A sequence folder in the MOTChallenge layout holds ``gt/gt.txt``, ``det/det.txt``
and usually ``seqinfo.ini`` (``imWidth``, ``imHeight``, ``seqLength``);
:func:`find_mot_sequences` lists them.
"""

from __future__ import annotations

import configparser
import os
from collections.abc import Callable, Iterable, Iterator, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from livetrack.errors import DatasetError
from livetrack.io.files import Closeable, LineWriter, atomic_path, open_text
from livetrack.types import Detections, Track, Tracks

#: Image size and length of the MOT15 training sequences whose detections are in the shared
#: data (from their ``seqinfo.ini`` files), used when a sequence folder has no ``seqinfo.ini``.
MOT15_SEQINFO: dict[str, tuple[int, int, int]] = {
    "TUD-Campus": (640, 480, 71),
    "KITTI-17": (1224, 370, 145),
    "ADL-Rundle-8": (1920, 1080, 654),
    "ETH-Pedcross2": (640, 480, 837),
    "KITTI-13": (1242, 375, 340),
    "ETH-Bahnhof": (640, 480, 1000),
}

Row = tuple[int, int, float, float, float, float, float]
"""One tracker output row: ``frame, id, x, y, w, h, score`` (MOTChallenge convention)."""

_FIX = {
    "detections": "each line must be 'frame,-1,x,y,w,h,score,...' with frame >= 1 and w, h >= 0",
    "ground truth": "each line must be 'frame,id,x,y,w,h,flag,...' with frame >= 1 and w, h >= 0",
    "tracks": "each line must be 'frame,id,x,y,w,h,score,...' with frame >= 1, id >= 0, w, h >= 0",
}


@dataclass(frozen=True, slots=True)
class MotBoxes:
    """Boxes of one frame read from a ground-truth or tracker file.

    Attributes
    ----------
    ids : np.ndarray
        ``(N,)`` int64 object / track ids.
    xyxy : np.ndarray
        ``(N, 4)`` float32 boxes ``x1, y1, x2, y2``.
    score : np.ndarray
        ``(N,)`` float32 seventh column: the tracker's confidence, or the ground
        truth's "considered" flag (0 = not evaluated).
    """

    ids: np.ndarray
    xyxy: np.ndarray
    score: np.ndarray

    def __len__(self) -> int:
        return len(self.ids)

    @property
    def xywh(self) -> np.ndarray:
        """Boxes as ``x, y, w, h``."""
        out = self.xyxy.copy()
        out[:, 2:] -= out[:, :2]
        return out


@dataclass(frozen=True, slots=True)
class MotSequence:
    """One sequence folder in the MOTChallenge layout.

    Attributes
    ----------
    name : str
        Sequence name (the folder name, or ``seqinfo.ini``'s ``name``).
    root : Path
        The folder.
    size : tuple[int, int] or None
        ``(width, height)`` from ``seqinfo.ini`` or :data:`MOT15_SEQINFO`, else None.
    length : int or None
        Number of frames (``seqLength``), else None.
    gt_file : Path or None
        Ground truth kept outside the folder (e.g. the TUD-Campus file that
        ships with motmetrics); None means ``<root>/gt/gt.txt``.
    """

    name: str
    root: Path
    size: tuple[int, int] | None
    length: int | None
    gt_file: Path | None = None

    @property
    def gt_path(self) -> Path:
        """``gt_file``, else ``<root>/gt/gt.txt`` (may not exist)."""
        return self.gt_file if self.gt_file is not None else self.root / "gt" / "gt.txt"

    @property
    def det_path(self) -> Path:
        """``<root>/det/det.txt`` (may not exist)."""
        return self.root / "det" / "det.txt"

    @property
    def has_gt(self) -> bool:
        return self.gt_path.is_file()

    def read_detections(self, *, min_score: float | None = None) -> dict[int, Detections]:
        """The public detections of the sequence, see :func:`read_mot_detections`."""
        return read_mot_detections(self.det_path, min_score=min_score)

    def frames(self) -> range:
        """1-based frame numbers ``1..length`` (length from seqinfo, else the last detection)."""
        n = self.length
        if n is None:
            dets = (
                read_mot_rows(self.det_path, kind="detections") if self.det_path.is_file() else None
            )
            n = int(dets[:, 0].max()) if dets is not None and len(dets) else 0
        return range(1, n + 1)


# --------------------------------------------------------------------------- parsing


#: Lines of text read and parsed at once: memory stays bounded by a block, not the file.
BLOCK_BYTES = 4 << 20
#: Largest coordinate or size (pixels) a row may hold; beyond it the file is not a MOT file.
MAX_COORDINATE = 1e7
#: Largest frame number, id or score: int64 and float32 hold them exactly enough.
MAX_NUMBER = 1e9


def _parse_lines_slowly(p: Path, kind: str, lines: list[str], first: int) -> np.ndarray:
    """Per-line parse of a block the fast parser refused: the error names the line."""
    fix = _FIX[kind]
    vals: list[list[float]] = []
    for lineno, line in enumerate(lines, first):
        s = line.strip()
        if not s:
            continue
        fields = s.split(",") if "," in s else s.split()
        if len(fields) < 7:
            raise DatasetError(f"{p}:{lineno}: {len(fields)} fields, expected at least 7; {fix}")
        try:
            vals.append([float(f) for f in fields[:7]])
        except ValueError:
            raise DatasetError(f"{p}:{lineno}: non-numeric field in {s[:60]!r}; {fix}") from None
    return np.array(vals, np.float64).reshape(-1, 7)


def _parse_block(p: Path, kind: str, lines: list[str], first: int) -> np.ndarray:
    """Validated ``(N, 7)`` rows of one block of lines; ``first`` is its first line number."""
    sample = next((line for line in lines if line.strip()), "")
    rows = None
    if sample:
        try:  # numpy's C parser: about 25 MB/s here, against ~4 MB/s line by line
            rows = np.loadtxt(lines, dtype=np.float64, delimiter="," if "," in sample else None,
                              usecols=range(7), ndmin=2, comments=None)
        except ValueError:
            rows = None
    if rows is None:
        rows = _parse_lines_slowly(p, kind, lines, first)
    if not len(rows):
        return rows
    with np.errstate(invalid="ignore"):
        checks = (
            (~np.isfinite(rows).all(axis=1), "a non-finite value"),
            ((rows[:, 0] < 1) | (rows[:, 0] != np.round(rows[:, 0])),
             "a frame that is not an integer >= 1"),
            ((rows[:, 4] < 0) | (rows[:, 5] < 0), "a negative box width or height"),
            ((np.abs(rows[:, 2:6]) > MAX_COORDINATE).any(axis=1),
             f"a coordinate beyond +-{MAX_COORDINATE:g} pixels"),
            ((np.abs(rows[:, [0, 1, 6]]) > MAX_NUMBER).any(axis=1),
             f"a frame, id or score beyond +-{MAX_NUMBER:g}"),
            ((rows[:, 1] != np.round(rows[:, 1])) | ((rows[:, 1] < 0) & (kind != "detections")),
             "an id that is not an integer >= 0"),
        )
    for bad, what in checks:
        if bad.any():
            i = int(np.flatnonzero(bad)[0])
            filled = [n for n, line in enumerate(lines) if line.strip()]
            line = lines[filled[i]].strip()
            raise DatasetError(f"{p}:{first + filled[i]}: {what} in {line[:60]!r}; {_FIX[kind]}")
    return rows


def _iter_blocks(path: str | Path, kind: str) -> Iterator[np.ndarray]:
    """Validated rows of a MOTChallenge file, a block of about :data:`BLOCK_BYTES` at a time."""
    p = Path(path)
    with open_text(p, f"MOTChallenge {kind} file", hint="pass a MOTChallenge text file") as f:
        first = 1
        while True:
            try:
                lines = f.readlines(BLOCK_BYTES)
            except UnicodeDecodeError as exc:
                raise DatasetError(
                    f"{p}: is not UTF-8 text (byte {exc.start} of a block from line {first}); "
                    f"{_FIX[kind]}"
                ) from None
            except OSError as exc:
                raise DatasetError(f"{p}: cannot read the {kind} file ({exc.strerror or exc})"
                                   ) from None
            if not lines:
                return
            yield _parse_block(p, kind, lines, first)
            first += len(lines)


def _parse(path: str | Path, kind: str) -> np.ndarray:
    """Validated ``(N, 7)`` float64 rows ``frame, id, x, y, w, h, conf`` of one file."""
    blocks = list(_iter_blocks(path, kind))
    return np.concatenate(blocks) if blocks else np.zeros((0, 7), np.float64)


def read_mot_rows(path: str | Path, *, kind: str = "tracks") -> np.ndarray:
    """All rows of a MOTChallenge file as a ``(N, 7)`` float64 array.

    Parameters
    ----------
    path : str or Path
        The text file.
    kind : {"tracks", "ground truth", "detections"}
        What the file holds; sets the validation (tracks and ground truth need
        integer ids >= 0) and the wording of errors.

    Returns
    -------
    np.ndarray
        Columns ``frame, id, x, y, w, h, conf`` (``x, y, w, h`` as in the file),
        in file order.

    Raises
    ------
    DatasetError
        Missing file, or a malformed line (too few fields, non-numeric,
        negative width/height, frame < 1).
    """
    if kind not in _FIX:
        raise ValueError(f"kind must be one of {sorted(_FIX)}, got {kind!r}")
    return _parse(path, kind)


def _group_by_frame(rows: np.ndarray) -> Iterator[tuple[int, np.ndarray]]:
    if not len(rows):
        return
    order = np.argsort(rows[:, 0], kind="stable")
    rows = rows[order]
    frames = rows[:, 0].astype(np.int64)
    cuts = np.flatnonzero(np.diff(frames)) + 1
    for chunk in np.split(rows, cuts):
        yield int(chunk[0, 0]), chunk


def _xyxy(chunk: np.ndarray) -> np.ndarray:
    xyxy = chunk[:, 2:6].astype(np.float32)
    xyxy[:, 2:] += xyxy[:, :2]
    return xyxy


def read_mot_detections(
    path: str | Path, *, min_score: float | None = None
) -> dict[int, Detections]:
    """Read a MOTChallenge detection file (``frame,-1,x,y,w,h,score,...``).

    Parameters
    ----------
    path : str or Path
        ``det/det.txt`` of a sequence.
    min_score : float, optional
        Keep detections with ``score >= min_score`` only.

    Returns
    -------
    dict[int, Detections]
        1-based frame number -> detections (``xyxy`` float32, ``score`` from
        the seventh column, ``class_id`` 0), in ascending frame order.  Frames
        without detections are absent: use ``dets.get(k, Detections.empty())``.

    Raises
    ------
    DatasetError
        Missing file or malformed line (the message names the line).

    Examples
    --------
    >>> import tempfile, pathlib
    >>> f = pathlib.Path(tempfile.mkdtemp()) / "det.txt"
    >>> _ = f.write_text("1,-1,10,20,30,40,0.9,-1,-1,-1\\n")
    >>> read_mot_detections(f)[1].xyxy.tolist()
    [[10.0, 20.0, 40.0, 60.0]]
    """
    rows = _parse(path, "detections")
    if min_score is not None:
        rows = rows[rows[:, 6] >= min_score]
    return {frame: _detections(chunk) for frame, chunk in _group_by_frame(rows)}


def _detections(chunk: np.ndarray) -> Detections:
    """The detections of one frame's rows (score from the seventh column, class 0)."""
    return Detections(_xyxy(chunk), chunk[:, 6].astype(np.float32),
                      np.zeros(len(chunk), np.int32))


class UnsortedFramesError(DatasetError):
    """A detection file whose frames are not in ascending order cannot be streamed."""


def iter_mot_detections(
    path: str | Path, *, min_score: float | None = None
) -> Iterator[tuple[int, Detections]]:
    """Stream a frame-ordered MOTChallenge detection file, one frame at a time.

    Memory stays bounded by one block of :data:`BLOCK_BYTES` of text whatever
    the file's size.  MOTChallenge files are written in frame order; a file
    that is not raises :class:`UnsortedFramesError` when the first frame out of
    order is met (read it whole with :func:`read_mot_detections` instead).

    Yields
    ------
    (int, Detections)
        Ascending 1-based frames that hold detections, as in
        :func:`read_mot_detections`.

    Examples
    --------
    >>> import tempfile, pathlib
    >>> f = pathlib.Path(tempfile.mkdtemp()) / "det.txt"
    >>> _ = f.write_text("1,-1,10,20,30,40,0.9\\n3,-1,0,0,5,5,0.5\\n3,-1,1,1,5,5,0.7\\n")
    >>> [(k, len(d)) for k, d in iter_mot_detections(f)]
    [(1, 1), (3, 2)]
    """
    pending: np.ndarray | None = None
    emitted = 0  # the last frame yielded

    for rows in _iter_blocks(path, "detections"):
        if min_score is not None:
            rows = rows[rows[:, 6] >= min_score]
        if not len(rows):
            continue
        if pending is not None:
            rows = np.concatenate([pending, rows])
        frames = rows[:, 0]
        if (np.diff(frames) < 0).any() or frames[0] <= emitted:
            raise UnsortedFramesError(f"{path}: frames are not in ascending order; "
                                      "read it whole with read_mot_detections")
        cuts = np.flatnonzero(np.diff(frames)) + 1
        chunks = np.split(rows, cuts)
        pending = chunks.pop()  # the last frame may go on in the next block
        for chunk in chunks:
            yield int(chunk[0, 0]), _detections(chunk)
        if chunks:
            emitted = int(chunks[-1][0, 0])
    if pending is not None:
        yield int(pending[0, 0]), _detections(pending)


def _read_boxes(
    path: str | Path, kind: str, keep: Callable[[np.ndarray], np.ndarray] | None = None
) -> dict[int, MotBoxes]:
    rows = _parse(path, kind)
    if keep is not None:
        rows = rows[keep(rows)]
    return {
        frame: MotBoxes(chunk[:, 1].astype(np.int64), _xyxy(chunk), chunk[:, 6].astype(np.float32))
        for frame, chunk in _group_by_frame(rows)
    }


def read_mot_ground_truth(path: str | Path, *, evaluated_only: bool = True) -> dict[int, MotBoxes]:
    """Read a MOTChallenge ground-truth file (``frame,id,x,y,w,h,flag,...``).

    Parameters
    ----------
    path : str or Path
        ``gt/gt.txt`` of a sequence.
    evaluated_only : bool
        Drop rows whose flag (seventh column) is 0, the boxes the benchmark does
        not evaluate (as TrackEval does for MOT15).

    Returns
    -------
    dict[int, MotBoxes]
        1-based frame number -> ground-truth boxes (``score`` holds the flag).

    Raises
    ------
    DatasetError
        Missing file or malformed line.
    """
    return _read_boxes(path, "ground truth", (lambda r: r[:, 6] != 0) if evaluated_only else None)


def read_mot_tracks(path: str | Path) -> dict[int, MotBoxes]:
    """Read a tracker output file (``frame,id,x,y,w,h,score,...``).

    Returns
    -------
    dict[int, MotBoxes]
        1-based frame number -> tracked boxes with their ids and scores.

    Raises
    ------
    DatasetError
        Missing file or malformed line (ids must be integers >= 0).
    """
    return _read_boxes(path, "tracks")


# --------------------------------------------------------------------------- writing


def track_rows_array(frame: int, tracks: Tracks) -> np.ndarray:
    """``(N, 7)`` float64 rows ``frame, id, x, y, w, h, score`` of one 1-based frame's tracks.

    Examples
    --------
    >>> t = Tracks(np.array([[10, 20, 40, 60]]), id=[3], score=[0.5])
    >>> track_rows_array(1, t).tolist()
    [[1.0, 3.0, 10.0, 20.0, 30.0, 40.0, 0.5]]
    """
    xywh = tracks.xywh.astype(np.float64)
    return np.column_stack([np.full(len(tracks), float(frame)), tracks.id.astype(np.float64),
                            xywh, tracks.score.astype(np.float64)])


def track_rows(frame: int, tracks: Tracks | Iterable[Track]) -> list[Row]:
    """Rows ``frame, id, x, y, w, h, score`` of the tracks reported for one 1-based frame.

    Examples
    --------
    >>> from livetrack.types import TrackState
    >>> t = Track(3, TrackState.TRACKING, np.array([10, 20, 40, 60], np.float32), np.zeros(2), 0.5)
    >>> track_rows(1, [t])
    [(1, 3, 10.0, 20.0, 30.0, 40.0, 0.5)]
    """
    if isinstance(tracks, Tracks):
        return [(int(r[0]), int(r[1]), *r[2:]) for r in track_rows_array(frame, tracks).tolist()]
    out: list[Row] = []
    for t in tracks:
        x1, y1, x2, y2 = (float(v) for v in np.asarray(t.xyxy, np.float64).reshape(4))
        out.append((int(frame), int(t.id), x1, y1, x2 - x1, y2 - y1, float(t.score)))
    return out


def mot_rows_array(rows: Iterable[Sequence[float]] | np.ndarray, where: str = "rows") -> np.ndarray:
    """Validate tracker rows and return them as a ``(N, 7)`` float64 array.

    Parameters
    ----------
    rows : iterable of (frame, id, x, y, w, h, score) or ndarray (N, >=7)
        Extra columns are dropped.
    where : str
        Named in the error message.

    Raises
    ------
    DatasetError
        Wrong shape, non-finite values, frame < 1 or not an integer, id < 0 or
        not an integer, negative w or h.
    """
    arr = np.asarray(rows if isinstance(rows, np.ndarray) else list(rows), dtype=np.float64)
    if arr.size == 0:
        return np.zeros((0, 7), np.float64)
    if arr.ndim != 2 or arr.shape[1] < 7:
        raise DatasetError(
            f"{where}: rows must be (frame, id, x, y, w, h, score), "
            f"got an array of shape {arr.shape}"
        )
    arr = arr[:, :7]
    bad = ~np.isfinite(arr).all(axis=1)
    bad |= (arr[:, 0] < 1) | (arr[:, 0] != np.round(arr[:, 0]))
    bad |= (arr[:, 1] < 0) | (arr[:, 1] != np.round(arr[:, 1]))
    bad |= (arr[:, 4] < 0) | (arr[:, 5] < 0)
    if bad.any():
        i = int(np.flatnonzero(bad)[0])
        raise DatasetError(
            f"{where}: row {i} = {arr[i].tolist()} is invalid; frames are integers >= 1, "
            "ids integers >= 0, w and h >= 0, all finite"
        )
    return arr


def format_mot_lines(arr: np.ndarray) -> list[str]:
    """``frame,id,x,y,w,h,score,-1,-1,-1`` lines (no newline) of ``(N, >=7)`` rows.

    Examples
    --------
    >>> format_mot_lines(np.array([[1, 2, 0.5, 1, 10, 20, 0.25]]))
    ['1,2,0.500,1.000,10.000,20.000,0.25,-1,-1,-1']
    """
    return [
        f"{int(r[0])},{int(r[1])},{r[2]:.3f},{r[3]:.3f},{r[4]:.3f},{r[5]:.3f},{r[6]:.6g},-1,-1,-1"
        for r in arr.tolist()
    ]


def write_mot_tracks(path: str | Path, rows: Iterable[Sequence[float]] | np.ndarray) -> Path:
    """Write tracker output as ``frame,id,x,y,w,h,score,-1,-1,-1`` lines, atomically.

    The text goes to a temporary file beside ``path`` that is moved into place
    with ``os.replace``, so a reader never sees a partial file.  Rows are
    written sorted by frame, then id.

    Parameters
    ----------
    path : str or Path
        Output file; parent folders are created.
    rows : iterable of (frame, id, x, y, w, h, score) or ndarray (N, >=7)
        1-based frames, MOTChallenge ``x, y, w, h`` boxes (see :func:`track_rows`).

    Returns
    -------
    Path
        ``path``.

    Raises
    ------
    DatasetError
        An invalid row, or the file cannot be written.
    """
    p = Path(path)
    arr = mot_rows_array(rows, f"writing {p}")
    if len(arr):
        arr = arr[np.lexsort((arr[:, 1], arr[:, 0]))]
    text = "".join(line + "\n" for line in format_mot_lines(arr))
    with atomic_path(p, "tracks file") as tmp, open(tmp, "w") as f:
        f.write(text)
        f.flush()
        os.fsync(f.fileno())
    return p


class MotTrackWriter(Closeable):
    """Stream tracker output to a MOTChallenge file, one frame at a time.

    Each :meth:`write` appends that frame's rows and flushes, so a live run's
    file is valid (whole frames only) at every moment and can be watched or
    evaluated while the run goes on.  Use it as a context manager.

    Parameters
    ----------
    path : str or Path
        Output file; parent folders are created and an existing file is replaced.

    Examples
    --------
    >>> import tempfile, pathlib
    >>> out = pathlib.Path(tempfile.mkdtemp()) / "tracks.txt"
    >>> with MotTrackWriter(out) as w:
    ...     w.write_rows([(1, 1, 0, 0, 10, 10, 1.0)])
    >>> out.read_text()
    '1,1,0.000,0.000,10.000,10.000,1,-1,-1,-1\\n'
    """

    def __init__(self, path: str | Path) -> None:
        self.path = Path(path)
        self.rows_written = 0
        self.last_frame = 0
        self._writer = LineWriter(self.path, "tracks file")

    def write(self, frame: int, tracks: Tracks | Iterable[Track]) -> None:
        """Append the tracks reported for 1-based ``frame``."""
        if isinstance(tracks, Tracks):
            self.write_rows(track_rows_array(frame, tracks))
        else:
            self.write_rows(track_rows(frame, tracks))

    def write_rows(self, rows: Iterable[Sequence[float]] | np.ndarray) -> None:
        """Append rows ``frame, id, x, y, w, h, score`` (whole lines, one write)."""
        if self._writer.closed:
            raise DatasetError(
                f"{self.path}: the track writer is closed; open a new MotTrackWriter"
            )
        arr = mot_rows_array(rows, f"writing {self.path}")
        if not len(arr):
            return
        self._writer.write_lines(format_mot_lines(arr))
        self.rows_written += len(arr)
        self.last_frame = max(self.last_frame, int(arr[:, 0].max()))

    def close(self) -> None:
        """Close the file (idempotent)."""
        self._writer.close()



# --------------------------------------------------------------------------- sequence folders


def read_seqinfo(path: str | Path) -> dict[str, Any]:
    """Parse a MOTChallenge ``seqinfo.ini``.

    Returns
    -------
    dict
        ``name`` (str), ``width``, ``height``, ``length`` (int) and ``fps``
        (float or None).

    Raises
    ------
    DatasetError
        Missing ``[Sequence]`` section or ``imWidth``/``imHeight``/``seqLength``.
    """
    p = Path(path)
    ini = configparser.ConfigParser()
    try:
        ini.read_string(p.read_text())
        sec = ini["Sequence"]
        info = {
            "name": sec.get("name", p.parent.name),
            "width": int(sec["imWidth"]),
            "height": int(sec["imHeight"]),
            "length": int(sec["seqLength"]),
            "fps": float(sec["frameRate"]) if "frameRate" in sec else None,
        }
    except FileNotFoundError:
        raise DatasetError(f"{p}: no such seqinfo.ini") from None
    except (KeyError, ValueError, configparser.Error) as exc:
        raise DatasetError(
            f"{p}: malformed seqinfo.ini ({exc}); "
            "it needs [Sequence] with imWidth, imHeight, seqLength"
        ) from None
    if info["width"] < 1 or info["height"] < 1 or info["length"] < 1:
        raise DatasetError(f"{p}: imWidth, imHeight and seqLength must be positive")
    return info


def open_mot_sequence(seq_dir: str | Path) -> MotSequence:
    """Describe one MOTChallenge sequence folder (``gt/``, ``det/``, ``seqinfo.ini``).

    Size and length come from ``seqinfo.ini`` when present, else from
    :data:`MOT15_SEQINFO` for the MOT15 sequence names, else stay None.

    Raises
    ------
    DatasetError
        The folder does not exist, has neither ``gt/gt.txt`` nor
        ``det/det.txt``, or has a malformed ``seqinfo.ini``.
    """
    root = Path(seq_dir)
    if not root.is_dir():
        raise DatasetError(f"{root}: no such MOTChallenge sequence folder")
    if not (root / "gt" / "gt.txt").is_file() and not (root / "det" / "det.txt").is_file():
        raise DatasetError(
            f"{root}: neither gt/gt.txt nor det/det.txt; is this a MOTChallenge sequence?"
        )
    ini = root / "seqinfo.ini"
    if ini.is_file():
        info = read_seqinfo(ini)
        return MotSequence(root.name, root, (info["width"], info["height"]), info["length"])
    known = MOT15_SEQINFO.get(root.name)
    if known is not None:
        return MotSequence(root.name, root, (known[0], known[1]), known[2])
    return MotSequence(root.name, root, None, None)


def find_mot_sequences(root: str | Path) -> list[MotSequence]:
    """The sequence folders under a MOTChallenge split folder, sorted by name.

    A sequence is a sub-folder holding ``gt/gt.txt`` or ``det/det.txt``; ``root``
    itself counts when it is a sequence folder.

    Raises
    ------
    DatasetError
        ``root`` is missing or holds no sequence.
    """
    base = Path(root)
    if not base.is_dir():
        raise DatasetError(
            f"{base}: no such folder; pass a MOTChallenge folder with <SEQ>/gt/gt.txt"
        )
    if (base / "gt" / "gt.txt").is_file() or (base / "det" / "det.txt").is_file():
        return [open_mot_sequence(base)]
    seqs = [
        open_mot_sequence(d)
        for d in sorted(base.iterdir())
        if d.is_dir() and ((d / "gt" / "gt.txt").is_file() or (d / "det" / "det.txt").is_file())
    ]
    if not seqs:
        raise DatasetError(
            f"{base}: no <SEQ>/gt/gt.txt or <SEQ>/det/det.txt inside; "
            "is this a MOTChallenge folder?"
        )
    return seqs
