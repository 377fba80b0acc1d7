"""The MOTChallenge evaluation protocol (MOT15 2D boxes) computed by TrackEval.

Metrics: HOTA, DetA, AssA, LocA (Luiten et al., "HOTA: A Higher Order Metric for
Evaluating Multi-Object Tracking", IJCV 2021), CLEAR MOT's MOTA, MOTP, IDSW,
MT, ML, Frag (Bernardin & Stiefelhagen, EURASIP JIVP 2008; Li et al., CVPR
2009) and IDF1 (Ristani et al., ECCVW 2016), all computed by TrackEval
(``pip install trackeval``, the reference implementation of the MOTChallenge
benchmark), never re-implemented here.

Protocol, as TrackEval's ``MotChallenge2DBox`` with ``BENCHMARK="MOT15"``:

- ground-truth rows whose flag (seventh column) is 0 are dropped; there are no
  distractor classes and no other preprocessing (MOT15 2D semantics);
- tracker boxes are evaluated as written (no clipping, no score threshold);
- a match needs IoU >= 0.5 for CLEAR and Identity; HOTA averages 19 IoU
  thresholds 0.05..0.95;
- sequences are combined with TrackEval's own ``combine_sequences`` (sums of
  counts, HOTA's TP-weighted association), which is the benchmark's
  "COMBINED" row, not a mean of per-sequence scores.

How TrackEval is driven: the validated input files (see
:mod:`livetrack.io.mot`) are re-written into TrackEval's folder layout in a
temporary directory (``gt/<SEQ>/gt/gt.txt``, ``gt/<SEQ>/seqinfo.ini``,
``trackers/<name>/data/<SEQ>.txt``); TrackEval's dataset class loads and
preprocesses them and its metric classes evaluate each sequence.  Its
``Evaluator`` is not used because it prints tables and writes result files;
whatever TrackEval still prints is captured, and its exceptions become
:class:`~livetrack.errors.DatasetError`.

Ratios (hota, deta, assa, loca, mota, motp, idf1, idp, idr) are percentages
(TrackEval's value times 100; HOTA, DetA, AssA, LocA averaged over the IoU
thresholds as TrackEval's summary does); counts (idsw, mt, pt, ml, frag, fp,
fn, ...) are integers.

TrackEval 1.3.0 runs on numpy 2 as is: it no longer uses the aliases numpy 2
removed (``np.float``, ``np.int``, ``np.bool``), so no compatibility shim is
applied.  (motmetrics 1.4.0, used only by the tests as a cross-check, does
need one for ``np.asfarray``.)
"""

from __future__ import annotations

import contextlib
import dataclasses
import io
import tempfile
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from livetrack.errors import ConfigError, DatasetError
from livetrack.io.mot import (
    MotSequence,
    find_mot_sequences,
    mot_rows_array,
    read_mot_rows,
    read_seqinfo,
)

COMBINED = "COMBINED"
#: Keys of every result dict, in table order.
METRIC_KEYS = (
    "hota",
    "deta",
    "assa",
    "loca",
    "mota",
    "motp",
    "idf1",
    "idp",
    "idr",
    "idsw",
    "mt",
    "pt",
    "ml",
    "frag",
    "fp",
    "fn",
    "gt_dets",
    "gt_ids",
    "tracker_dets",
    "tracker_ids",
    "frames",
)

TracksSource = str | Path | Callable[[MotSequence], Any]


@dataclass(frozen=True)
class _SeqInput:
    name: str
    gt: np.ndarray  # (N, 7) frame, id, x, y, w, h, flag
    gt_path: Path
    tracks: np.ndarray  # (M, 7)
    tracks_path: str
    size: tuple[int, int]
    length: int


def _trackeval():
    """Import TrackEval (the evaluation backend) or raise a one-line error."""
    try:
        # Without pycocotools (TrackEval installed with --no-deps) its package
        # import prints a note about the BURST dataset: keep it off stdout.
        with contextlib.redirect_stdout(io.StringIO()):
            import trackeval
    except ImportError as exc:  # pragma: no cover - depends on the environment
        raise ConfigError(
            f"the MOT evaluation needs TrackEval ({exc}); install it with 'pip install trackeval'"
        ) from None
    return trackeval


def _ratio(v: Any) -> float:
    return float(np.mean(v)) * 100.0


def _flatten(name: str, res: Mapping[str, Mapping[str, Any]]) -> dict[str, Any]:
    h, c, i = res["HOTA"], res["CLEAR"], res["Identity"]
    return {
        "sequence": name,
        "hota": _ratio(h["HOTA"]),
        "deta": _ratio(h["DetA"]),
        "assa": _ratio(h["AssA"]),
        "loca": _ratio(h["LocA"]),
        "mota": _ratio(c["MOTA"]),
        "motp": _ratio(c["MOTP"]),
        "idf1": _ratio(i["IDF1"]),
        "idp": _ratio(i["IDP"]),
        "idr": _ratio(i["IDR"]),
        "idsw": int(c["IDSW"]),
        "mt": int(c["MT"]),
        "pt": int(c["PT"]),
        "ml": int(c["ML"]),
        "frag": int(c["Frag"]),
        "fp": int(c["CLR_FP"]),
        "fn": int(c["CLR_FN"]),
        "gt_dets": int(c["CLR_TP"] + c["CLR_FN"]),
        "gt_ids": int(res["Count"]["GT_IDs"]),
        "tracker_dets": int(res["Count"]["Dets"]),
        "tracker_ids": int(res["Count"]["IDs"]),
        "frames": int(c["CLR_Frames"]),
    }


def _write_rows(path: Path, rows: np.ndarray) -> None:
    """Rows as ``frame,id,x,y,w,h,conf,-1,-1,-1`` at full precision (TrackEval's input)."""
    path.parent.mkdir(parents=True, exist_ok=True)
    lines = [
        f"{int(r[0])},{int(r[1])},{r[2]!r},{r[3]!r},{r[4]!r},{r[5]!r},{r[6]!r},-1,-1,-1\n"
        for r in rows.tolist()
    ]
    path.write_text("".join(lines))


def _check_unique_ids(s: _SeqInput) -> None:
    for rows, path, what in ((s.gt, s.gt_path, "ground-truth"), (s.tracks, s.tracks_path, "track")):
        if not len(rows):
            continue
        key = rows[:, 0].astype(np.int64) * (1 << 32) + rows[:, 1].astype(np.int64)
        uniq, counts = np.unique(key, return_counts=True)
        if (counts > 1).any():
            k = int(uniq[np.argmax(counts > 1)])
            raise DatasetError(
                f"{path}: {what} id {k & 0xFFFFFFFF} appears twice in frame {k >> 32}; "
                "each id may have one box per frame"
            )


def _run(seqs: Sequence[_SeqInput], tracker_name: str) -> dict[str, dict[str, Any]]:
    """Evaluate prepared sequences with TrackEval; per-sequence results then COMBINED."""
    te = _trackeval()
    for s in seqs:
        _check_unique_ids(s)
        last = int(s.tracks[:, 0].max()) if len(s.tracks) else 0
        if last > s.length:
            raise DatasetError(
                f"{s.tracks_path}: tracks reach frame {last} but sequence {s.name} has "
                f"{s.length} frames; "
                "pass the right length or drop the extra frames"
            )
        last_gt = int(s.gt[:, 0].max()) if len(s.gt) else 0
        if last_gt > s.length:
            raise DatasetError(
                f"{s.gt_path}: ground truth reaches frame {last_gt} but sequence {s.name} has "
                f"{s.length} frames; fix seqLength in seqinfo.ini or pass length"
            )
    lengths = {s.name: s.length for s in seqs}
    seqs = [_compact(s) for s in seqs]
    with tempfile.TemporaryDirectory(prefix="livetrack-mot-") as tmp:
        gt_root, tr_root = Path(tmp) / "gt", Path(tmp) / "trackers"
        for s in seqs:
            _write_rows(gt_root / s.name / "gt" / "gt.txt", s.gt)
            (gt_root / s.name / "seqinfo.ini").write_text(
                f"[Sequence]\nname={s.name}\nimWidth={s.size[0]}\nimHeight={s.size[1]}\n"
                f"seqLength={s.length}\n"
            )
            _write_rows(tr_root / tracker_name / "data" / f"{s.name}.txt", s.tracks)
        config = {
            "GT_FOLDER": str(gt_root),
            "TRACKERS_FOLDER": str(tr_root),
            "OUTPUT_FOLDER": str(Path(tmp) / "out"),
            "TRACKERS_TO_EVAL": [tracker_name],
            "BENCHMARK": "MOT15",
            "SPLIT_TO_EVAL": "train",
            "SKIP_SPLIT_FOL": True,
            "SEQ_INFO": {s.name: None for s in seqs},  # lengths from the seqinfo.ini written above
            "DO_PREPROC": True,
            "PRINT_CONFIG": False,
        }
        captured = io.StringIO()
        try:
            with contextlib.redirect_stdout(captured):
                dataset = te.datasets.MotChallenge2DBox(config)
                metrics = [
                    te.metrics.HOTA(),
                    te.metrics.CLEAR({"THRESHOLD": 0.5, "PRINT_CONFIG": False}),
                    te.metrics.Identity({"THRESHOLD": 0.5, "PRINT_CONFIG": False}),
                    te.metrics.Count(),
                ]
                per_seq: dict[str, dict[str, Any]] = {}
                for s in seqs:
                    raw = dataset.get_raw_seq_data(tracker_name, s.name)
                    data = dataset.get_preprocessed_seq_data(raw, "pedestrian")
                    per_seq[s.name] = {m.get_name(): m.eval_sequence(data) for m in metrics}
                combined = {
                    m.get_name(): m.combine_sequences(
                        {k: v[m.get_name()] for k, v in per_seq.items()}
                    )
                    for m in metrics
                }
        except te.utils.TrackEvalException as exc:
            names = ", ".join(s.name for s in seqs)
            raise DatasetError(f"TrackEval rejected sequence(s) {names}: {exc}") from None
    out = {name: _flatten(name, res) for name, res in per_seq.items()}
    out[COMBINED] = _flatten(COMBINED, combined)
    if any(s.length != lengths[s.name] for s in seqs):  # report the true frame counts
        for name, res in out.items():
            if "frames" in res:
                res["frames"] = lengths[name] if name in lengths else sum(lengths.values())
    return out


def _compact(s: _SeqInput) -> _SeqInput:
    """``s`` without the frames that hold neither ground truth nor tracks, when they are
    most of it (a frame number of 1e8 in a file of ten rows).

    TrackEval visits every frame up to the sequence length; frames with no box on
    either side add nothing to any metric (HOTA, CLEAR and Identity sum over
    frames, and an id's switches and fragments are counted between the frames in
    which it appears), so renumbering the occupied frames 1, 2, ... in order
    gives the same scores at a cost in proportion to the rows.
    """
    used = np.union1d(s.gt[:, 0], s.tracks[:, 0]) if len(s.gt) or len(s.tracks) else np.ones(1)
    if s.length <= 4 * len(used) + 1000:
        return s
    rank = {float(f): i + 1 for i, f in enumerate(used.tolist())}

    def renumber(rows: np.ndarray) -> np.ndarray:
        out = rows.copy()
        if len(out):
            out[:, 0] = [rank[float(f)] for f in out[:, 0]]
        return out

    return dataclasses.replace(s, gt=renumber(s.gt), tracks=renumber(s.tracks),
                               length=max(1, len(used)))


def _seq_name(gt_path: Path) -> str:
    # <SEQ>/gt/gt.txt -> SEQ; anything else -> the file stem.
    if gt_path.parent.name == "gt" and gt_path.parent.parent.name:
        return gt_path.parent.parent.name
    return gt_path.stem


def _safe_name(name: str, what: str) -> str:
    if not name or "/" in name or "\\" in name or name in (".", ".."):
        raise ConfigError(f"{what} {name!r}: must be a plain name without path separators")
    return name


def _check_size(size: tuple[int, int] | None, where: str) -> tuple[int, int]:
    if size is None:
        return (0, 0)
    try:
        w, h = (int(v) for v in size)
    except (TypeError, ValueError):
        raise ConfigError(f"{where}: size must be (width, height), got {size!r}") from None
    if w < 1 or h < 1:
        raise ConfigError(f"{where}: size must be positive, got {w}x{h}")
    return w, h


def evaluate_mot(
    gt_path: str | Path,
    tracks_path: str | Path,
    size: tuple[int, int] | None = None,
    *,
    name: str | None = None,
    length: int | None = None,
) -> dict[str, Any]:
    """Score one tracker output file against MOTChallenge ground truth (MOT15 protocol).

    Parameters
    ----------
    gt_path : str or Path
        ``gt.txt`` (``frame,id,x,y,w,h,flag,...``; flag 0 rows are not evaluated).
    tracks_path : str or Path
        Tracker output ``frame,id,x,y,w,h,score,...`` (see
        :func:`livetrack.io.mot.write_mot_tracks`).
    size : (int, int), optional
        Image ``(width, height)``.  Written into TrackEval's ``seqinfo.ini``;
        the 2D box metrics do not depend on it.  When omitted and ``gt_path``
        is ``<SEQ>/gt/gt.txt`` beside a ``seqinfo.ini``, that file gives the
        size and the length.
    name : str, optional
        Sequence name in the result (default: ``<SEQ>`` of ``<SEQ>/gt/gt.txt``,
        else the file stem).
    length : int, optional
        Number of frames of the sequence.  Default: ``seqLength`` of a
        ``seqinfo.ini`` beside the ground truth, else the last frame that
        appears in either file.  Tracker boxes on frames without ground truth
        count as false positives, as in the benchmark.

    Returns
    -------
    dict
        ``sequence`` plus :data:`METRIC_KEYS`: ``hota, deta, assa, loca, mota,
        motp, idf1, idp, idr`` in percent, ``idsw, mt, pt, ml, frag, fp, fn,
        gt_dets, gt_ids, tracker_dets, tracker_ids, frames`` as integers.

    Raises
    ------
    DatasetError
        Missing or malformed files, an id twice in one frame, or frames past
        ``length``.
    ConfigError
        Invalid ``size``, ``name`` or ``length``.

    Examples
    --------
    >>> import tempfile, pathlib
    >>> d = pathlib.Path(tempfile.mkdtemp())
    >>> _ = (d / "gt.txt").write_text("1,1,0,0,10,10,1,-1,-1,-1\\n2,1,1,0,10,10,1,-1,-1,-1\\n")
    >>> _ = (d / "tr.txt").write_text("1,7,0,0,10,10,1,-1,-1,-1\\n2,7,1,0,10,10,1,-1,-1,-1\\n")
    >>> r = evaluate_mot(d / "gt.txt", d / "tr.txt", (64, 64))
    >>> round(r["hota"], 1), round(r["mota"], 1), r["idsw"]
    (100.0, 100.0, 0)
    """
    gt_p, tr_p = Path(gt_path), Path(tracks_path)
    seq = name or _seq_name(gt_p)
    seq = _safe_name(seq, "sequence name")
    gt = read_mot_rows(gt_p, kind="ground truth")
    tracks = read_mot_rows(tr_p, kind="tracks")
    ini = gt_p.parent.parent / "seqinfo.ini" if gt_p.parent.name == "gt" else None
    info = read_seqinfo(ini) if (ini is not None and ini.is_file()) else None
    if size is None and info is not None:
        size = (info["width"], info["height"])
    wh = _check_size(size, f"evaluating {tr_p}")
    if length is None:
        if info is not None:
            length = info["length"]
        else:
            frames = [int(a[:, 0].max()) for a in (gt, tracks) if len(a)]
            length = max(frames, default=1)
    if int(length) < 1:
        raise ConfigError(f"evaluating {tr_p}: length must be >= 1, got {length}")
    s = _SeqInput(seq, gt, gt_p, tracks, str(tr_p), wh, int(length))
    return _run([s], "livetrack")[seq]


def _tracks_for(seq: MotSequence, tracks: TracksSource) -> tuple[np.ndarray, str]:
    if callable(tracks):
        out = tracks(seq)
        if isinstance(out, str | Path):
            return read_mot_rows(out, kind="tracks"), str(out)
        arr = mot_rows_array(out, f"tracks returned for {seq.name}")
        return arr, f"<tracks returned for {seq.name}>"
    path = Path(tracks) / f"{seq.name}.txt"
    if not path.is_file():
        raise DatasetError(
            f"{path}: no tracker output for sequence {seq.name}; write <SEQ>.txt per sequence"
        )
    return read_mot_rows(path, kind="tracks"), str(path)


def evaluate_mot_sequences(
    seqs: Sequence[MotSequence],
    tracks: TracksSource,
    *,
    size: tuple[int, int] | None = None,
) -> dict[str, dict[str, Any]]:
    """Score tracker output on given sequences (each with ground truth) and their COMBINED result.

    ``tracks`` and ``size`` are as in :func:`evaluate_mot_folder`; the length of a
    sequence without one is the last frame of its ground truth, tracks or
    detections.
    """
    if not seqs:
        raise DatasetError("no sequence to evaluate; pass sequences with ground truth")
    inputs = []
    for seq in seqs:
        if not seq.has_gt:
            raise DatasetError(f"{seq.gt_path}: missing; sequence {seq.name} has no ground truth")
        gt = read_mot_rows(seq.gt_path, kind="ground truth")
        rows, where = _tracks_for(seq, tracks)
        wh = seq.size or _check_size(size, f"sequence {seq.name}")
        length = seq.length
        if length is None:
            length = max((int(a[:, 0].max()) for a in (gt, rows) if len(a)), default=1)
            if seq.det_path.is_file():
                det = read_mot_rows(seq.det_path, kind="detections")
                if len(det):
                    length = max(length, int(det[:, 0].max()))
        inputs.append(
            _SeqInput(_safe_name(seq.name, "sequence"), gt, seq.gt_path, rows, where, wh, length)
        )
    if len({s.name for s in inputs}) != len(inputs):
        raise DatasetError("two sequences share a name; give each sequence folder its own name")
    return _run(inputs, "livetrack")


def evaluate_mot_folder(
    root: str | Path,
    tracks: TracksSource,
    *,
    size: tuple[int, int] | None = None,
    sequences: Sequence[str] | None = None,
) -> dict[str, dict[str, Any]]:
    """Score every sequence of a MOTChallenge folder and their COMBINED result.

    Parameters
    ----------
    root : str or Path
        A split folder with ``<SEQ>/gt/gt.txt`` (``<SEQ>/det/det.txt`` and
        ``<SEQ>/seqinfo.ini`` optional), or one sequence folder.  Sequences
        without ``gt/gt.txt`` are left out (naming one in ``sequences`` is an
        error).
    tracks : folder, or callable
        A folder holding ``<SEQ>.txt`` per sequence, or a function
        ``f(seq: MotSequence)`` returning rows ``(frame, id, x, y, w, h,
        score)`` or a path to a tracks file.  The function form lets a tracker
        run on ``seq.read_detections()`` and be scored without files.
    size : (int, int), optional
        Image size for sequences without ``seqinfo.ini`` (and not in
        :data:`livetrack.io.mot.MOT15_SEQINFO`); not used by the box metrics.
    sequences : list of str, optional
        Evaluate only these sequence names.

    Returns
    -------
    dict[str, dict]
        Sequence name -> result as in :func:`evaluate_mot`, in name order, then
        ``"COMBINED"``: TrackEval's combination over all sequences.

    Raises
    ------
    DatasetError
        No evaluable sequence, a missing tracks file, malformed files.
    """
    found = find_mot_sequences(root)
    if sequences is not None:
        names = {s.name for s in found}
        missing = sorted(set(sequences) - names)
        if missing:
            raise DatasetError(f"{root}: no sequence folder {', '.join(missing)}")
        found = [s for s in found if s.name in sequences]
        lacking = [s.name for s in found if not s.has_gt]
        if lacking:
            raise DatasetError(f"{root}: sequence(s) {', '.join(lacking)} have no gt/gt.txt")
    found = [s for s in found if s.has_gt]
    if not found:
        raise DatasetError(f"{root}: no <SEQ>/gt/gt.txt to evaluate against")
    return evaluate_mot_sequences(found, tracks, size=size)


def mot15_sequences(data_root: str | Path | None = None) -> list[MotSequence]:
    """The MOT15 training sequences of the shared data that have ground truth.

    KITTI-17's ground truth is in the shared data; TUD-Campus's ships with
    the ``motmetrics`` package (``motmetrics/data/TUD-Campus/gt.txt``) and is
    used when that package is installed.  Detections are the shared
    ``<SEQ>/det/det.txt``; sizes and lengths come from
    :data:`livetrack.io.mot.MOT15_SEQINFO`.

    Parameters
    ----------
    data_root : str or Path, optional
        The MOT15 folder (default: ``<shared data>/mot/mot15``).

    Returns
    -------
    list of MotSequence
        In name order; empty when the folder is absent.
    """
    from livetrack.io.mot import open_mot_sequence
    from livetrack.paths import shared_data_dir

    base = Path(data_root) if data_root is not None else shared_data_dir() / "mot" / "mot15"
    if not base.is_dir():
        return []
    out = []
    for seq in find_mot_sequences(base):
        if not seq.has_gt and seq.name == "TUD-Campus":
            try:
                import motmetrics  # noqa: F401 - only for the path of its data files
            except ImportError:
                continue
            gt = Path(motmetrics.__file__).parent / "data" / "TUD-Campus" / "gt.txt"
            if gt.is_file():
                seq = open_mot_sequence(seq.root)
                seq = MotSequence(seq.name, seq.root, seq.size, seq.length, gt)
        if seq.has_gt:
            out.append(seq)
    return out


def evaluate_mot15(
    tracks: TracksSource,
    *,
    data_root: str | Path | None = None,
    sequences: Sequence[str] | None = None,
) -> dict[str, dict[str, Any]]:
    """Score tracker output on the MOT15 sequences with ground truth (KITTI-17, TUD-Campus).

    Parameters
    ----------
    tracks : folder, or callable
        As in :func:`evaluate_mot_folder`; a callable receives each
        :class:`~livetrack.io.mot.MotSequence` (``seq.read_detections()`` gives
        the public detections, ``seq.frames()`` the frame numbers).
    data_root : str or Path, optional
        The MOT15 folder (default: ``<shared data>/mot/mot15``).
    sequences : list of str, optional
        Only these (e.g. ``["KITTI-17"]``).

    Returns
    -------
    dict[str, dict]
        Per sequence, then ``"COMBINED"``, as :func:`evaluate_mot_folder`.

    Raises
    ------
    DatasetError
        The data is absent, or a named sequence has no ground truth here.
    """
    seqs = mot15_sequences(data_root)
    if sequences is not None:
        missing = sorted(set(sequences) - {s.name for s in seqs})
        if missing:
            raise DatasetError(
                f"MOT15 sequence(s) {', '.join(missing)} have no ground truth here "
                "(KITTI-17 is in the shared data; TUD-Campus needs motmetrics installed)"
            )
        seqs = [s for s in seqs if s.name in sequences]
    if not seqs:
        raise DatasetError(
            "no MOT15 ground truth found; set LIVETRACK_DATA to the shared data folder (mot/mot15)"
        )
    return evaluate_mot_sequences(seqs, tracks)
