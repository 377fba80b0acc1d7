"""``livetrack batch``: the main job on an archive of videos, in parallel, resumable.

Parses the options, calls :func:`livetrack.batch.run_batch` and prints the end
table.  Exit code 0 when every file is done (or was already complete), 1 when
some file failed (each named with its one-line reason; the others' outputs are
complete), 2 on a bad option (before any work).
"""

from __future__ import annotations

import argparse


def command(args: argparse.Namespace) -> int:
    """``livetrack batch``: run the archive, print the table; 0, or 1 when a file failed."""
    from livetrack.batch import run_batch
    from livetrack.detect.scaled import parse_detect_size
    from livetrack.textvalues import parse_params

    summary = run_batch(
        args.inputs,
        args.out,
        config=args.config,
        camera=args.camera,
        detector=args.detector,
        tracker=args.tracker,
        params=parse_params(args.param),
        detect_size=parse_detect_size(args.detect_size),
        db=args.db,
        store=not args.no_db,
        ray=args.ray,
        workers=args.workers,
        segment_frames=args.segment_frames or None,
        warmup=args.warmup,
        video=args.video,
        force=args.force,
        progress=not args.quiet,
    )
    print(summary.table())
    if summary.db:
        print(f"db: {summary.db} ({summary.events_stored} events)")
    print(f"summary: {summary.out}/batch.json")
    return 1 if summary.failed else 0
