"""What a large detection file costs: ``livetrack track-detections`` on ~60 MB of valid rows.

Usage::

    python benchmarks/bench_large_detections.py [--frames 50000] [--objects 25] [--repeats 3]

Writes a MOTChallenge detection file of ``--objects`` boxes moving in straight lines for
``--frames`` frames (50,000 x 25 = 1.25 M rows, ~60 MB), then measures, each in its own
process (median of ``--repeats``, interleaved):

- **read whole**: ``read_mot_detections`` (the whole file into a dict of frames), the way
  ``track-detections`` read its input before it streamed;
- **stream**: ``iter_mot_detections`` (a block of ``BLOCK_BYTES`` at a time);
- **track-detections**: the command end to end (streams its input, writes a frame at a time).

For each: wall seconds and peak resident memory (``ru_maxrss`` of the child).
"""

from __future__ import annotations

import argparse
import statistics
import subprocess
import sys
import tempfile
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))
from readme_tables import cpu_name  # noqa: E402

READ_WHOLE = ("from livetrack.io.mot import read_mot_detections as r; import sys; "
              "d = r(sys.argv[1]); print(sum(len(v) for v in d.values()))")
STREAM = ("from livetrack.io.mot import iter_mot_detections as r; import sys; "
          "print(sum(len(v) for _, v in r(sys.argv[1])))")


def write_file(path: Path, frames: int, objects: int, seed: int = 0) -> int:
    rng = np.random.default_rng(seed)
    x0, y0 = rng.uniform(0, 1800, objects), rng.uniform(0, 900, objects)
    v = rng.uniform(-2, 2, objects)
    with open(path, "w") as f:
        for start in range(1, frames + 1, 2000):
            t = np.arange(start, min(start + 2000, frames + 1))
            fr, k = np.repeat(t, objects), np.tile(np.arange(objects), len(t))
            x = (x0[k] + v[k] * fr) % 1800 + rng.normal(0, 1, len(k))
            y = y0[k] + rng.normal(0, 1, len(k))
            s = rng.uniform(0.3, 1.0, len(k))
            f.write("".join(f"{a},-1,{b:.2f},{c:.2f},40.0,90.0,{e:.3f},-1,-1,-1\n"
                            for a, b, c, e in zip(fr.tolist(), x.tolist(), y.tolist(),
                                                  s.tolist(), strict=True)))
    return frames * objects


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--frames", type=int, default=50000)
    ap.add_argument("--objects", type=int, default=25)
    ap.add_argument("--repeats", type=int, default=3)
    args = ap.parse_args()
    work = Path(tempfile.mkdtemp(prefix="livetrack-bigdet-"))
    det = work / "det.txt"
    rows = write_file(det, args.frames, args.objects)
    print(f"{det}: {rows:,} rows, {det.stat().st_size / 1e6:.1f} MB; {cpu_name()}", flush=True)
    jobs = {
        "stream (iter_mot_detections)": [sys.executable, "-c", STREAM, str(det)],
        "track-detections (streams)": [sys.executable, "-m", "livetrack", "track-detections",
                                       str(det), "--out", str(work / "tracks.txt")],
        "read whole (read_mot_detections)": [sys.executable, "-c", READ_WHOLE, str(det)],
    }
    results: dict[str, list[tuple[float, float]]] = {k: [] for k in jobs}
    for _ in range(args.repeats):
        for name, cmd in jobs.items():
            results[name].append(_isolated(cmd))
    print("| job | wall s | peak RSS MB |\n|---|---:|---:|")
    for name, runs in results.items():
        print(f"| {name} | {statistics.median(w for w, _ in runs):.1f} | "
              f"{statistics.median(m for _, m in runs):.0f} |")
    return 0


def _isolated(cmd: list[str]) -> tuple[float, float]:
    """Measure ``cmd`` from a fresh helper process, so its peak RSS is not an earlier job's."""
    probe = ("import resource, subprocess, sys, time; t = time.perf_counter(); "
             "d = subprocess.run(sys.argv[1:], capture_output=True); "
             "w = time.perf_counter() - t; "
             "print(d.returncode, w, resource.getrusage(resource.RUSAGE_CHILDREN).ru_maxrss); "
             "sys.stderr.write(d.stderr.decode()[-2000:])")
    done = subprocess.run([sys.executable, "-c", probe, *cmd], capture_output=True, text=True)
    rc, wall, kb = done.stdout.split()
    if int(rc) != 0:
        raise SystemExit(f"{' '.join(cmd[:4])}... failed: {done.stderr}")
    return float(wall), int(kb) / 1024


if __name__ == "__main__":
    raise SystemExit(main())
