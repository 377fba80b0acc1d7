"""Regenerate the README's MOT15 accuracy table (online and offline) for the trackers.

Usage::

    python benchmarks/mot_table.py [--trackers kalman,sort] [--write-readme]

Each tracker runs ``livetrack track-detections`` on the Faster R-CNN detections
published with SORT for TUD-Campus and KITTI-17, online and with ``--offline``,
and is scored by ``livetrack eval mot`` (TrackEval, MOT15 protocol: ground-truth
rows with flag 0 dropped).  The ``sort`` preset is a SORT-like configuration
kept as an in-run reference.
"""

from __future__ import annotations

import argparse
import sys
import tempfile
from pathlib import Path

from livetrack.apps.run import track_detections
from livetrack.eval.mot import evaluate_mot15

sys.path.insert(0, str(Path(__file__).resolve().parent))
from readme_tables import write_readme_section  # noqa: E402


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--trackers", default="kalman,kalman_ca,kalman_rw,sort")
    ap.add_argument("--write-readme", action="store_true")
    args = ap.parse_args()
    rows = []
    with tempfile.TemporaryDirectory() as tmp:
        for name in args.trackers.split(","):
            for offline in (False, True):
                def run(seq, name=name, offline=offline):
                    out = Path(tmp) / f"{name}-{offline}-{seq.name}.txt"
                    track_detections(seq.det_path, out, name, size=seq.size, offline=offline)
                    return out

                scores = evaluate_mot15(run)
                rows.append((name, "offline" if offline else "online", scores))
    seqs = [s for s in rows[0][2] if s != "COMBINED"]
    head = "| tracker | pass | " + " | ".join(f"{s} HOTA / MOTA / IDF1 / IDSW" for s in seqs) + " |"
    lines = [
        "MOT15 public Faster R-CNN detections (as published with SORT); TrackEval MOT15 protocol. "
        "Regenerate: `python benchmarks/mot_table.py --write-readme`.",
        "",
        head,
        "|---|---|" + "---:|" * len(seqs),
    ]
    for name, kind, scores in rows:
        cells = " | ".join(
            f"{scores[s]['hota']:.1f} / {scores[s]['mota']:.1f} / {scores[s]['idf1']:.1f} / {scores[s]['idsw']:d}"
            for s in seqs
        )
        label = f"**{name}** (default)" if name == "kalman" else name
        lines.append(f"| {label} | {kind} | {cells} |")
    lines += ["", "Published SORT on these detections: TUD-Campus MOTA 62.7, KITTI-17 MOTA 60.2."]
    table = "\n".join(lines) + "\n"
    print(table)
    if args.write_readme:
        write_readme_section("mot-table", table)
    return 0


if __name__ == "__main__":
    sys.exit(main())
