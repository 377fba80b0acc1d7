"""``livetrack eval sot``: one-pass OTB evaluation of a single-object tracker on sequence folders.

``livetrack eval sot SEQ_DIR [SEQ_DIR ...] --tracker NAME [--param k=v] [--json]``

A thin layer over :func:`livetrack.eval.sot.evaluate_sot` (Wu, Lim & Yang, CVPR
2013 / TPAMI 2015 protocol: init on the first annotated frame, no
re-initialisation).  Every folder is read and checked before any tracking
starts; each sequence gets a fresh tracker built from the registry.  OpenCV is
limited to one thread so fps figures compare across trackers.

Output is a table with a ``mean`` row (unweighted mean of the scores over the
sequences, fps over all updates), or with ``--json`` one JSON object per
sequence with the keys ``sequence, tracker, auc, precision20, mean_iou, fps``
(no mean row).
"""

from __future__ import annotations

import argparse
import json
import sys
from collections.abc import Sequence
from typing import Any

from livetrack.eval.sot import SotResult


def format_table(results: Sequence[SotResult], mean: SotResult | None = None) -> str:
    """A plain-text table of results, with the ``mean`` row last when given."""
    rows = [*results, *([mean] if mean is not None else [])]
    w_seq = max(len("sequence"), *(len(r.sequence) for r in rows)) + 2
    w_trk = max(len("tracker"), *(len(r.tracker) for r in rows)) + 2
    lines = [f"{'sequence':<{w_seq}}{'tracker':<{w_trk}}{'frames':>7}{'AUC':>7}{'P@20':>7}"
             f"{'mIoU':>7}{'fps':>9}"]
    for r in rows:
        lines.append(
            f"{r.sequence:<{w_seq}}{r.tracker:<{w_trk}}{r.frames:>7d}{r.auc:>7.3f}"
            f"{r.precision20:>7.3f}{r.mean_iou:>7.3f}{r.fps:>9.1f}"
        )
    return "\n".join(lines)


def run(args: argparse.Namespace, emit: Any = None) -> list[SotResult]:
    """Evaluate ``args.tracker`` on every folder of ``args.seq_dirs``; ``emit(result)`` per sequence."""
    import cv2

    from livetrack.apps.progress import frame_bar
    from livetrack.errors import ConfigError
    from livetrack.eval.sot import evaluate_sot
    from livetrack.io.sot import read_sot_sequence
    from livetrack.textvalues import parse_params
    from livetrack.track.single.registry import SINGLE_TRACKERS

    params = parse_params(getattr(args, "param", None))
    max_frames = getattr(args, "max_frames", None)
    if max_frames is not None and max_frames < 2:
        raise ConfigError(f"--max-frames {max_frames}: need at least 2 (init + one update)")
    sequences = [read_sot_sequence(d) for d in args.seq_dirs]  # check every folder first
    SINGLE_TRACKERS.build(args.tracker, **params)  # unknown names / parameters fail before work
    threads = cv2.getNumThreads()
    cv2.setNumThreads(1)
    results = []
    try:
        for seq in sequences:
            tracker = SINGLE_TRACKERS.build(args.tracker, **params)
            with frame_bar(None, f"{args.tracker} {seq.name}", not getattr(args, "quiet", False)) as bar:

                def tick(done: int, total: int, bar=bar) -> None:
                    bar.total = total
                    bar.update(1)

                r = evaluate_sot(seq, tracker, name=args.tracker, max_frames=max_frames, on_frame=tick)
            results.append(r)
            if emit is not None:
                emit(r)
    finally:
        cv2.setNumThreads(threads)
    return results


def command(args: argparse.Namespace) -> int:
    """Run ``livetrack eval sot``: JSON rows as each sequence finishes, or the table at the end."""
    from livetrack.eval.sot import mean_row

    if args.json:

        def emit(r: SotResult) -> None:
            print(json.dumps(r.as_dict()))
            sys.stdout.flush()

        run(args, emit)
        return 0
    results = run(args)
    print(format_table(results, mean_row(results)))
    return 0
