"""``livetrack eval cdnet``: CDnet 2014 pixel-level evaluation of a background model.

``livetrack eval cdnet SEQ_DIR [SEQ_DIR ...] --method NAME [--param k=v] [--json]``

A thin layer over :func:`livetrack.eval.cdnet.evaluate_sequence` (the CDnet
protocol of Goyette et al., CVPRW 2012 and Wang et al., CVPRW 2014: TP/FP/FN/TN
inside each sequence's region of interest and temporal range).  Every folder
is checked before any work starts; each sequence gets a fresh model.  OpenCV is
limited to one thread so fps figures compare across models.  Output is a table,
or with ``--json`` one JSON object per sequence with the keys ``sequence,
method, tp, fp, fn, tn, precision, recall, f_measure, fps``.
"""

from __future__ import annotations

import argparse
import json
import sys

from livetrack.textvalues import parse_params


def command(args: argparse.Namespace) -> int:
    """Run ``livetrack eval cdnet``: one row (or JSON object) per sequence as it finishes."""
    import cv2

    from livetrack.apps.progress import frame_bar
    from livetrack.eval.cdnet import evaluate_sequence
    from livetrack.io.cdnet import read_cdnet_sequence
    from livetrack.motion.registry import build_model

    cv2.setNumThreads(1)
    params = parse_params(args.param)
    for seq_dir in args.seq_dirs:  # every folder is checked before any work starts
        read_cdnet_sequence(seq_dir)
    if not args.json:
        print(f"{'sequence':<16}{'method':<18}{'TP':>10}{'FP':>10}{'FN':>10}{'TN':>11}"
              f"{'prec':>7}{'rec':>7}{'F':>7}{'fps':>8}")
    for seq_dir in args.seq_dirs:
        model = build_model(args.method, shadows=args.shadows, illumination=args.illumination,
                            scene_cut=args.scene_cut, **params)
        with frame_bar(None, f"eval {args.method}", not args.quiet) as bar:
            def tick(done: int, total: int, bar=bar) -> None:
                bar.total = total
                bar.update(1)

            r = evaluate_sequence(seq_dir, model, args.method, max_frames=args.max_frames,
                                  on_frame=tick)
        if args.json:
            print(json.dumps(r.as_dict()))
        else:
            print(f"{r.sequence:<16}{r.method:<18}{r.tp:>10}{r.fp:>10}{r.fn:>10}{r.tn:>11}"
                  f"{r.precision:>7.3f}{r.recall:>7.3f}{r.f_measure:>7.3f}{r.fps:>8.1f}")
        sys.stdout.flush()
    return 0
