"""MOT tracker speed beside motpy and norfair, one core, median of runs.

Usage::

    bash benchmarks/peers/setup_norfair.sh     # once: norfair in its own numpy<2 virtualenv
    python benchmarks/bench_mot.py [--repeats 5] [--json] [--write-readme]

Wraps ``livetrack bench mot`` (:func:`livetrack.apps.bench_mot.run_mot_bench`):
``tracker.update`` calls per second on the 20-object synthetic workload and on
the MOT15 detections of all six sequences, motpy measured in the same run and
norfair in its own virtualenv on the same arrays.  Prints a Markdown table;
``--write-readme`` puts it between ``<!-- mot-speed-table:begin -->`` and
``<!-- mot-speed-table:end -->`` in README.md when those markers exist.
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

from livetrack.apps.bench_mot import run_mot_bench

sys.path.insert(0, str(Path(__file__).resolve().parent))
from readme_tables import cpu_name, write_readme_section  # noqa: E402


def markdown(rows: list[dict]) -> str:
    def cell(v, fmt):
        return "-" if v is None else format(v, fmt)

    r0 = rows[0]
    peers = ", ".join(
        f"{p} {r0[f'{p}_version']}" for p in ("motpy", "norfair") if r0[f"{p}_version"]
    )
    lines = [
        f"`tracker.update` calls per second, median of {r0['repeats']} runs, "
        f"one core of {cpu_name()}; "
        f"livetrack tracker `{r0['tracker']}`; peers {peers or 'not measured'}. "
        "Regenerate: `python benchmarks/bench_mot.py --write-readme`.",
        "",
        "| workload | frames | det/frame | livetrack | motpy | x motpy | norfair | x norfair |",
        "|---|---:|---:|---:|---:|---:|---:|---:|",
    ]
    for r in rows:
        lines.append(
            f"| {r['workload']} | {r['frames']} | {r['detections_per_frame']:.1f} | "
            f"{r['livetrack_ups']:.0f} | "
            f"{cell(r['motpy_ups'], '.0f')} | {cell(r['ratio_to_motpy'], '.1f')} | "
            f"{cell(r['norfair_ups'], '.0f')} | {cell(r['ratio_to_norfair'], '.1f')} |"
        )
    if r0["note"]:
        lines += ["", f"Note: {r0['note']}."]
    return "\n".join(lines) + "\n"


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeats", type=int, default=5)
    ap.add_argument("--tracker", default="kalman")
    ap.add_argument(
        "--json", action="store_true", help="one JSON object per row instead of the table"
    )
    ap.add_argument("--write-readme", action="store_true")
    args = ap.parse_args()
    rows = run_mot_bench(repeats=args.repeats, tracker=args.tracker)
    if args.json:
        for r in rows:
            print(json.dumps(r))
        return 0
    table = markdown(rows)
    print(table)
    if args.write_readme:
        write_readme_section("mot-speed-table", table)
    return 0


if __name__ == "__main__":
    sys.exit(main())
