"""Archive throughput: ``livetrack batch`` with 1 and 2 workers, locally and on a Ray cluster.

Usage::

    python benchmarks/bench_batch.py [--repeats 3] [--copies 2] [--write-readme]

The batch is every real clip of ``../shared/data/videos`` (``--copies`` times each,
as distinct files), run with the default pipeline.  All four variants run in the same
process, interleaved (the order rotates each round), inside one loopback-only network
namespace holding a two-node Ray cluster (one CPU per node: the 2 cores of this
machine), started by ``tests/batch/ray_netns.py``; a first round warms every variant
(worker processes, imports) and is not counted.  Reported per variant: the median wall
time of a batch, frames per second, the scaling efficiency of 2 workers against 1
(``T1 / (2 T2)``) and the per-task overhead ``(T * workers - pipeline seconds) / tasks``
(what a task costs beyond its frame loop: process start, imports, opening the file,
shipping the outputs back, writing them and storing the events).

It also measures what the capacity model in ``docs/cluster.md`` needs: bytes of events
per camera-hour on the example street deployment (the event log and the SQLite store).
"""

from __future__ import annotations

import argparse
import json
import os
import shlex
import shutil
import statistics
import sys
import tempfile
import time
from pathlib import Path

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE))
sys.path.insert(0, str(HERE.parent / "tests" / "batch"))

VARIANTS = (("local", 1), ("local", 2), ("ray", 1), ("ray", 2))


def _clips(copies: int, folder: Path) -> list[str]:
    from livetrack.paths import shared_data_dir

    videos = sorted((shared_data_dir() / "videos").glob("*.avi"))
    if not videos:
        raise SystemExit(f"no videos in {shared_data_dir() / 'videos'}")
    out = []
    for k in range(copies):
        for v in videos:
            dst = folder / f"{v.stem}_{k}{v.suffix}"
            shutil.copyfile(v, dst)
            out.append(str(dst))
    return out


def inner(args: argparse.Namespace) -> None:
    """Inside the namespace: run every variant, write the timings as JSON."""
    from livetrack.batch import run_batch
    from livetrack.batch.executors import LocalExecutor, RayExecutor

    work = Path(args.inner)
    clips = json.loads((work / "clips.json").read_text())
    t0 = time.perf_counter()
    ray_ex = {n: RayExecutor(os.environ["RAY_ADDRESS"], n) for n in (1, 2)}
    connect_s = time.perf_counter() - t0
    rows: dict[str, list[dict]] = {f"{k}-{n}": [] for k, n in VARIANTS}
    for r in range(args.repeats + 1):
        order = VARIANTS[r % 4:] + VARIANTS[:r % 4]
        for kind, n in order:
            ex = LocalExecutor(n) if kind == "local" else ray_ex[n]
            out = work / f"out-{kind}-{n}-{r}"
            t = time.perf_counter()
            s = run_batch(clips, out, executor=ex, progress=False, segment_frames=None)
            wall = time.perf_counter() - t
            assert not s.failed, s.table()
            pipeline_s = sum(f.seconds for f in s.files)
            if r > 0:  # round 0 warms up
                rows[f"{kind}-{n}"].append({"wall": wall, "frames": s.frames,
                                            "pipeline_s": pipeline_s, "tasks": len(s.files)})
            shutil.rmtree(out)
    (work / "result.json").write_text(json.dumps({"rows": rows, "connect_s": connect_s}))


def event_bytes(work: Path) -> dict:
    """Bytes of events per camera-hour on the example street deployment."""
    from livetrack.apps.run import run_track
    from livetrack.apps.serve import example_config_path

    frames = 3000  # 2 minutes at 25 fps
    out = work / "street"
    s = run_track(None, out_dir=out, config=example_config_path(), max_frames=frames,
                  progress=False, video=False, db=str(out / "events.sqlite"))
    seconds = frames / 25.0
    n = sum(s.events.values())
    log = (out / "events.jsonl").stat().st_size
    db = (out / "events.sqlite").stat().st_size
    scale = 3600.0 / seconds
    return {"events_per_hour": round(n * scale), "jsonl_bytes_per_hour": round(log * scale),
            "sqlite_bytes_per_hour": round(db * scale), "frames": frames}


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeats", type=int, default=3)
    ap.add_argument("--copies", type=int, default=2)
    ap.add_argument("--write-readme", action="store_true")
    ap.add_argument("--inner", help=argparse.SUPPRESS)
    args = ap.parse_args()
    if args.inner:
        inner(args)
        return 0
    from ray_netns import run_in_ray_cluster
    from readme_tables import cpu_name, write_readme_section

    with tempfile.TemporaryDirectory(prefix="bench-batch-") as tmp:
        work = Path(tmp)
        clips = _clips(args.copies, work)
        (work / "clips.json").write_text(json.dumps(clips))
        cmd = (f"python {shlex.quote(str(Path(__file__).resolve()))} --inner {shlex.quote(tmp)}"
               f" --repeats {args.repeats}\n")
        done = run_in_ray_cluster(cmd, timeout=3000, cwd=str(HERE.parent))
        if done.returncode != 0:
            sys.stderr.write(done.stderr[-4000:])
            return 1
        result = json.loads((work / "result.json").read_text())
        eb = event_bytes(work)
    frames = result["rows"]["local-1"][0]["frames"]
    tasks = result["rows"]["local-1"][0]["tasks"]
    med = {k: {m: statistics.median(r[m] for r in rows) for m in ("wall", "pipeline_s")}
           for k, rows in result["rows"].items()}
    lines = [
        f"{tasks} files ({frames} frames: the {tasks // args.copies} real clips of "
        f"`videos/`, {args.copies} copies each, 320x240 to 640x360), default pipeline, "
        f"median of {args.repeats} interleaved rounds after a warm-up round, {cpu_name()} "
        "(2 cores); Ray: a head and a second node on this machine, one CPU each, inside a "
        "loopback-only namespace. Regenerate: `python benchmarks/bench_batch.py --write-readme`.",
        "",
        "| executor | workers | batch s | fps | scaling (T1 / 2 T2) | overhead per task s |",
        "|---|---:|---:|---:|---:|---:|",
    ]
    for kind, n in VARIANTS:
        m = med[f"{kind}-{n}"]
        eff = (f"{med[f'{kind}-1']['wall'] / (2 * m['wall']):.2f}" if n == 2 else "")
        over = (m["wall"] * n - m["pipeline_s"]) / tasks
        lines.append(f"| {kind} | {n} | {m['wall']:.1f} | {frames / m['wall']:.0f} | {eff} | "
                     f"{over:.2f} |")
    lines += ["", f"Connecting the driver to the cluster: {result['connect_s']:.1f} s (once). "
              f"Events of the example street deployment ({eb['frames']} frames at 25 fps): "
              f"{eb['events_per_hour']:,} events, {eb['jsonl_bytes_per_hour'] / 1e6:.2f} MB of "
              f"event log and {eb['sqlite_bytes_per_hour'] / 1e6:.2f} MB of SQLite store per "
              "camera-hour."]
    table = "\n".join(lines)
    print(table)
    if args.write_readme:
        write_readme_section("batch-table", table)
    return 0


if __name__ == "__main__":
    sys.exit(main())
