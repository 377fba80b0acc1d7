"""End-to-end speed of ``livetrack run`` beside decode-only speed, 640x360 to 1920x1080.

Usage::

    python benchmarks/pipeline_table.py [--repeats 5] [--write-readme]

Wraps ``livetrack bench pipeline`` (decode-only measured in the same run,
interleaved with every pipeline variant, one core) and writes the README's
pipeline table.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

import cv2

from livetrack.apps.bench_pipeline import DETECT_HEIGHT, format_table, run_pipeline_bench

sys.path.insert(0, str(Path(__file__).resolve().parent))
from readme_tables import cpu_name, write_readme_section  # noqa: E402


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--frames", type=int, default=200)
    ap.add_argument("--repeats", type=int, default=5)
    ap.add_argument("--write-readme", action="store_true")
    args = ap.parse_args()
    rows = run_pipeline_bench(frames=args.frames, repeats=args.repeats)
    text = "\n".join([
        f"Clips of {args.frames} frames made from {rows[0]['data']} (bicubic upscaling, mp4v), "
        f"`livetrack run` with the default detector (kestrel) and tracker (kalman), median of "
        f"{args.repeats} interleaved runs, one core of {cpu_name()}, OpenCV {cv2.__version__}. "
        f"`--detect-size` rows detect at {DETECT_HEIGHT} rows. fps counts the whole frame loop "
        "(decode, detect, track, sinks). Regenerate: `python benchmarks/pipeline_table.py "
        "--write-readme`.",
        "",
        format_table(rows),
    ])
    print(text)
    if args.write_readme:
        write_readme_section("pipeline-table", text)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
