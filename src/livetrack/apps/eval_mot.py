"""``livetrack eval mot``: score MOTChallenge tracker output with the MOT15 protocol.

Two forms, both thin layers over :mod:`livetrack.eval.mot` (TrackEval):

- one sequence: ``livetrack eval mot --gt GT_TXT --tracks TRACKS_TXT [--size WxH] [--json]``
- a folder: ``livetrack eval mot --folder ROOT --tracks TRACKS_DIR [--size WxH]``, with
  ``ROOT/<SEQ>/gt/gt.txt`` and ``TRACKS_DIR/<SEQ>.txt``; prints every sequence and the
  COMBINED row (TrackEval's combination over sequences);
- the MOT15 sequences that have ground truth here (KITTI-17 in the shared data,
  TUD-Campus from the motmetrics package): ``livetrack eval mot --mot15 --tracks TRACKS_DIR``.

Output is a plain table, or with ``--json`` one JSON object per row with the
lower-case keys ``sequence, hota, deta, assa, loca, mota, motp, idf1, idp, idr,
idsw, mt, pt, ml, frag, fp, fn, ...`` (ratios in percent).
"""

from __future__ import annotations

import argparse
import json
from collections.abc import Sequence
from typing import Any

from livetrack.errors import ConfigError

_COLUMNS = (
    ("hota", "HOTA", ".1f"),
    ("deta", "DetA", ".1f"),
    ("assa", "AssA", ".1f"),
    ("mota", "MOTA", ".1f"),
    ("motp", "MOTP", ".1f"),
    ("idf1", "IDF1", ".1f"),
    ("idsw", "IDSW", "d"),
    ("mt", "MT", "d"),
    ("ml", "ML", "d"),
    ("fp", "FP", "d"),
    ("fn", "FN", "d"),
)


def format_table(rows: Sequence[dict[str, Any]]) -> str:
    """A plain-text table of :func:`livetrack.eval.mot.evaluate_mot` results."""
    width = max([len("sequence"), *(len(str(r["sequence"])) for r in rows)]) + 2
    head = f"{'sequence':<{width}}" + "".join(f"{label:>7}" for _, label, _ in _COLUMNS)
    lines = [head]
    for r in rows:
        lines.append(
            f"{r['sequence']:<{width}}" + "".join(f"{r[k]:>7{fmt}}" for k, _, fmt in _COLUMNS)
        )
    return "\n".join(lines)


def run(args: argparse.Namespace) -> list[dict[str, Any]]:
    """Evaluate what ``args`` names and return the result rows (COMBINED last for a folder)."""
    from livetrack.eval.mot import evaluate_mot, evaluate_mot15, evaluate_mot_folder
    from livetrack.textvalues import parse_size

    size = parse_size(args.size) if getattr(args, "size", None) else None
    folder, mot15 = getattr(args, "folder", None), getattr(args, "mot15", False)
    if folder or mot15:
        if getattr(args, "name", None) or getattr(args, "length", None):
            raise ConfigError(
                "--name and --length apply to --gt only; with --folder use seqinfo.ini files"
            )
        text = getattr(args, "sequences", None)
        subset = [s.strip() for s in text.split(",") if s.strip()] if text else None
        if mot15:
            if size is not None:
                raise ConfigError("--size does not apply to --mot15: the MOT15 sizes are known")
            return list(evaluate_mot15(args.tracks, sequences=subset).values())
        return list(evaluate_mot_folder(folder, args.tracks, size=size, sequences=subset).values())
    if not getattr(args, "gt", None):
        raise ConfigError("eval mot: pass --gt GT_TXT, --folder ROOT or --mot15")
    if getattr(args, "sequences", None):
        raise ConfigError("--sequences applies to --folder and --mot15 only")
    length = getattr(args, "length", None)
    if length is not None and length < 1:
        raise ConfigError(f"--length {length}: must be at least 1")
    return [
        evaluate_mot(args.gt, args.tracks, size, name=getattr(args, "name", None), length=length)
    ]


def command(args: argparse.Namespace) -> int:
    """Run ``livetrack eval mot``; prints the table or JSON rows, returns the exit code."""
    rows = run(args)
    if args.json:
        for r in rows:
            print(json.dumps(r))
    else:
        print(format_table(rows))
    return 0
