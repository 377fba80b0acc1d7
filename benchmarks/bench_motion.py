"""Speed of every background model on the same frames, one core, median of runs.

Usage::

    python benchmarks/bench_motion.py [--size 320x240] [--repeats 5] [--write-readme]

Wraps ``livetrack bench motion`` (OpenCV MOG2 measured in the same run, ratio
column) and adds a 640x480 pass so the table shows how each model scales.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

import cv2

from livetrack.apps.bench_motion import run_motion_bench
from livetrack.textvalues import parse_size

sys.path.insert(0, str(Path(__file__).resolve().parent))
from readme_tables import cpu_name, write_readme_section  # noqa: E402


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--sizes", default="320x240,640x480")
    ap.add_argument("--frames", type=int, default=150)
    ap.add_argument("--repeats", type=int, default=5)
    ap.add_argument("--write-readme", action="store_true")
    args = ap.parse_args()
    sizes = [parse_size(s) for s in args.sizes.split(",")]
    tables = [run_motion_bench(size=s, frames=args.frames, repeats=args.repeats) for s in sizes]
    head = "| method | " + " | ".join(f"fps {w}x{h} | x MOG2" for w, h in sizes) + " |"
    lines = [
        f"{tables[0][0]['data'].split(' at ')[0]}, {args.frames} frames, median of {args.repeats} runs, "
        f"one core of {cpu_name()}, OpenCV {cv2.__version__}. "
        "Regenerate: `python benchmarks/bench_motion.py --write-readme`.",
        "",
        head,
        "|---|" + "---:|---:|" * len(sizes),
    ]
    by_method = [{r["method"]: r for r in t} for t in tables]
    for name in sorted(by_method[0], key=lambda n: -by_method[0][n]["fps"]):
        cells = " | ".join(f"{t[name]['fps']:.1f} | {t[name]['ratio_to_mog2']:.2f}" for t in by_method)
        lines.append(f"| {name} | {cells} |")
    table = "\n".join(lines) + "\n"
    print(table)
    if args.write_readme:
        write_readme_section("speed-table", table)
    return 0


if __name__ == "__main__":
    sys.path.insert(0, str(Path(__file__).resolve().parent))
    sys.exit(main())
