"""Regenerate the README's single-object tracking table.

Usage::

    python benchmarks/sot_table.py                 # print the table
    python benchmarks/sot_table.py --write-readme  # also replace it in README.md

Runs every registered single-object tracker with library defaults through the
one-pass OTB protocol (:mod:`livetrack.eval.sot`; Wu, Lim & Yang, CVPR 2013 /
TPAMI 2015) on OTB Crossing, Football1, Human3_first199 and VOT2015 ball1
(Kristan et al., ICCVW 2015) from the shared data, one core, with OpenCV's CSRT
measured in the same run as the speed reference (``livetrack bench sot``).
Below it: the published OTB-100 success AUC of the classical originals
(jwlim's ``tracker_benchmark`` results, in the shared data), for scale: those
are over 100 sequences, ours over four.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path
from typing import Any

import cv2

from livetrack.apps.bench_sot import format_table, run_sot_bench
from livetrack.eval.sot import load_otb_peer_scores
from livetrack.track.single.registry import DEFAULT_SINGLE_TRACKER

sys.path.insert(0, str(Path(__file__).resolve().parent))
from readme_tables import cpu_name, write_readme_section  # noqa: E402

ROOT = Path(__file__).resolve().parents[1]
#: published OTB codes of the classical originals, with what they are
PUBLISHED = {
    "TM": "template matching (NCC)",
    "MS": "mean shift (Comaniciu et al. 2000)",
    "KMS": "kernel mean shift (Comaniciu et al. 2003)",
    "SMS": "scale-adaptive mean shift (Collins 2003)",
    "CSK": "circulant structure kernel (Henriques et al. 2012), KCF's precursor",
    "MIL": "multiple-instance learning (Babenko et al. 2009)",
    "TLD": "tracking-learning-detection (Kalal et al. 2012)",
    "STRUCK": "structured output SVM (Hare et al. 2011)",
}


def render(rows: list[dict[str, Any]], published: dict[str, Any]) -> str:
    ok = [r for r in rows if r["status"] == "ok"]
    seqs = list(ok[0]["auc"]) if ok else []
    lines = [
        f"One-pass evaluation (init on the first annotated frame, no re-initialisation), "
        f"success AUC (mean over IoU thresholds 0, 0.05, ..., 1), library defaults, one core of "
        f"{cpu_name()}, OpenCV {cv2.__version__}. fps is `update()` alone over all four "
        f"sequences. Regenerate: `python benchmarks/sot_table.py --write-readme`.",
        "",
        "| tracker | " + " | ".join(seqs) + " | mean AUC | P@20 | fps | fps / CSRT |",
        "|---|" + "---:|" * (len(seqs) + 4),
    ]
    for r in sorted(ok, key=lambda r: -r["mean_auc"]):
        name = f"**{r['tracker']}** (default)" if r["tracker"] == DEFAULT_SINGLE_TRACKER else r["tracker"]
        cells = [f"{r['auc'][s]:.3f}" for s in seqs]
        ratio = r.get("fps_ratio_csrt")
        lines.append(
            f"| {name} | " + " | ".join(cells)
            + f" | {r['mean_auc']:.3f} | {r['mean_precision20']:.3f} | {r['fps']:.1f} | "
            + (f"{ratio:.2f}" if ratio is not None else "-") + " |"
        )
    missing = [r["tracker"] for r in rows if r["status"] != "ok"]
    if missing:
        lines += ["", "Registered but not built yet: " + ", ".join(f"`{m}`" for m in missing) + "."]
    if published:
        lines += [
            "",
            "Published OTB-100 success AUC of the classical originals (Wu, Lim & Yang, TPAMI "
            "2015; results of jwlim's `tracker_benchmark`, 100 sequences, not comparable "
            "sequence by sequence):",
            "",
            "| OTB code | tracker | AUC (OTB-100) | P@20 (OTB-100) |",
            "|---|---|---:|---:|",
        ]
        for code, s in published.items():
            lines.append(f"| {code} | {PUBLISHED.get(code, '')} | {s.auc:.3f} | {s.precision20:.3f} |")
    return "\n".join(lines)


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--write-readme", action="store_true", help="replace the table in README.md")
    ap.add_argument("--readme", type=Path, default=ROOT / "README.md")
    ap.add_argument("--trackers", help="comma-separated subset (csrt is always measured)")
    args = ap.parse_args(argv)
    trackers = [t.strip() for t in args.trackers.split(",")] if args.trackers else None

    def note(r: Any) -> None:
        print(f"  {r.tracker} {r.sequence}: AUC {r.auc:.3f}, {r.fps:.1f} fps", file=sys.stderr)

    rows = run_sot_bench(trackers, on_result=note)
    print(format_table(rows), file=sys.stderr)
    try:
        published = load_otb_peer_scores(trackers=list(PUBLISHED))
    except Exception as exc:  # the table still renders without the published scores
        print(f"published OTB scores skipped: {exc}", file=sys.stderr)
        published = {}
    table = render(rows, published)
    print(table)
    if args.write_readme:
        write_readme_section("sot-table", table, args.readme)
        print(f"wrote {args.readme}", file=sys.stderr)
    return 0


if __name__ == "__main__":
    sys.exit(main())
