"""Regenerate the README's CDnet table: every registered model plus BGSLibrary peers.

Usage::

    python benchmarks/cdnet_table.py                 # print the table
    python benchmarks/cdnet_table.py --write-readme  # also replace it in README.md

Runs each model with library defaults over the whole sequence (default: CDnet
2014 baseline/highway from the shared data), one core, and quotes each model's
fps as a ratio to OpenCV MOG2 measured in the same run.  SuBSENSE and PAWCS
come from BGSLibrary built by ``benchmarks/peers/setup_pybgs.sh``; they are
skipped (with a note) when it is not built.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

import cv2

sys.path.insert(0, str(Path(__file__).resolve().parent))

from peers.pybgs_peer import pybgs_python, run_pybgs_cdnet  # noqa: E402
from readme_tables import cpu_name, write_readme_section  # noqa: E402

from livetrack.eval.cdnet import CdnetResult, evaluate_sequence  # noqa: E402
from livetrack.motion.registry import DEFAULT_MODEL, MODELS, build_model  # noqa: E402
from livetrack.paths import shared_data_dir  # noqa: E402

PEERS = ("SuBSENSE", "PAWCS")


def render(results: list[CdnetResult], seq: Path, notes: list[str]) -> str:
    ref = next(r.fps for r in results if r.method == "mog2")
    lines = [
        f"Measured on `{seq.parent.name}/{seq.name}` (CDnet 2014, frames in temporalROI), library defaults, "
        f"one core of {cpu_name()}, OpenCV {cv2.__version__}. Regenerate: `python benchmarks/cdnet_table.py --write-readme`.",
        "",
        "| method | F-measure | precision | recall | fps | fps / MOG2 |",
        "|---|---:|---:|---:|---:|---:|",
    ]
    for r in sorted(results, key=lambda r: -r.f_measure):
        name = f"**{r.method}** (default)" if r.method == DEFAULT_MODEL else r.method
        lines.append(
            f"| {name} | {r.f_measure:.3f} | {r.precision:.3f} | {r.recall:.3f} | {r.fps:.1f} | {r.fps / ref:.2f} |"
        )
    lines += [""] + [f"{n}" for n in notes]
    return "\n".join(lines).rstrip() + "\n"


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--seq", type=Path, default=shared_data_dir() / "cdnet2014" / "baseline" / "highway")
    ap.add_argument("--methods", help="comma-separated subset of livetrack models (default: all)")
    ap.add_argument("--no-peers", action="store_true", help="skip BGSLibrary peers")
    ap.add_argument("--write-readme", action="store_true")
    args = ap.parse_args()
    cv2.setNumThreads(1)
    names = args.methods.split(",") if args.methods else MODELS.names()
    if "mog2" not in names:
        names.insert(0, "mog2")
    results, notes = [], []
    for name in names:
        print(f"... {name}", file=sys.stderr, flush=True)
        r = evaluate_sequence(args.seq, build_model(name), name)
        print(f"    F {r.f_measure:.3f} at {r.fps:.1f} fps", file=sys.stderr, flush=True)
        results.append(r)
    if not args.no_peers:
        if pybgs_python() is None:
            notes.append("BGSLibrary peers not measured: run `benchmarks/peers/setup_pybgs.sh` first.")
        else:
            for algo in PEERS:
                print(f"... bgslibrary {algo}", file=sys.stderr, flush=True)
                r = run_pybgs_cdnet(args.seq, algo)
                print(f"    F {r.f_measure:.3f} at {r.fps:.1f} fps", file=sys.stderr, flush=True)
                results.append(r)
            notes.append("`bgslibrary-*` rows: BGSLibrary 3.3 (pybgs) in its own virtualenv, pinned to one core.")
    table = render(results, args.seq, notes)
    print(table)
    if args.write_readme:
        write_readme_section("cdnet-table", table)
    return 0


if __name__ == "__main__":
    sys.exit(main())
