"""Sustained events per second written to the event store, SQLite and PostgreSQL in the same run.

Usage::

    python benchmarks/bench_store.py [--events 50000] [--batch 1000] [--repeats 3] [--write-readme]

Realistic analytics events (line crossings, zone visits, speeding, stationary
objects, track lifecycle; each with its ``data`` dict: box, score, class, speed,
heading, dwell, snapshot path, before / after states) are built first, as
:class:`~livetrack.types.FrameResult` objects of five events each; then the
timed part feeds them to a :class:`~livetrack.store.StoreSink`, which commits
every ``--batch`` events or every second (whichever comes first), and closes it
(the last commit included).  SQLite is a fresh WAL file in a temporary folder;
PostgreSQL a throwaway server on 127.0.0.1 (:mod:`livetrack.store.throwaway`,
durable defaults: fsync and synchronous commit on) reached over TCP, a fresh
database per run.  The back ends alternate run by run; the table gives the median
of ``--repeats`` runs.  The goal is at least 5,000 events/s on each.
"""

from __future__ import annotations

import argparse
import shutil
import sqlite3
import statistics
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

from livetrack.store import StoreSink, open_store
from livetrack.types import Detections, Event, Frame, FrameResult, Tracks

sys.path.insert(0, str(Path(__file__).resolve().parent))
from readme_tables import cpu_name, write_readme_section  # noqa: E402

GOAL = 5000.0
PER_FRAME = 5
FPS = 25.0


def make_results(n_events: int, seed: int = 0) -> list[FrameResult]:
    """``n_events`` analytics events in frames of :data:`PER_FRAME`, every natural key distinct."""
    rng = np.random.default_rng(seed)
    image = np.zeros((1, 1, 3), np.uint8)
    results = []
    n_frames = -(-n_events // PER_FRAME)
    made = 0
    for f in range(n_frames):
        ts = f / FPS
        events = []
        for j in range(min(PER_FRAME, n_events - made)):
            tid = f * PER_FRAME + j
            x, y = rng.uniform(0, 1800), rng.uniform(0, 1000)
            box = [round(x, 2), round(y, 2), round(x + rng.uniform(20, 120), 2),
                   round(y + rng.uniform(20, 120), 2)]
            cls, score = int(rng.integers(0, 4)), round(float(rng.uniform(0.3, 1.0)), 3)
            which = j % PER_FRAME
            if which == 0:
                events.append(Event("line_cross", f, ts, tid, {
                    "line": f"line-{tid % 3}", "direction": "in" if tid % 2 else "out",
                    "class_id": cls, "score": score, "box": box,
                    "speed_kmh": round(float(rng.uniform(5, 90)), 1),
                    "heading_deg": round(float(rng.uniform(0, 360)), 1)}))
            elif which == 1:
                kind = "zone_enter" if tid % 2 else "zone_exit"
                data = {"zone": f"zone-{tid % 4}", "class_id": cls, "score": score, "box": box}
                if kind == "zone_exit":
                    data["dwell_s"] = round(float(rng.uniform(0.5, 120)), 2)
                events.append(Event(kind, f, ts, tid, data))
            elif which == 2:
                phase = ("start", "update", "end")[tid % 3]
                events.append(Event("speeding", f, ts, tid, {
                    "class_id": cls, "score": score, "box": box, "zone": "road",
                    "speed_kmh": round(float(rng.uniform(60, 140)), 1),
                    "heading_deg": round(float(rng.uniform(0, 360)), 1)}, phase))
            elif which == 3:
                events.append(Event("stationary", f, ts, tid, {
                    "zone": "platform", "class_id": cls, "score": score, "box": box,
                    "snapshot": f"snapshots/{tid:08d}.jpg", "dwell_s": 30.0,
                    "before": {"moving": True, "speed_kmh": 4.2},
                    "after": {"moving": False, "speed_kmh": 0.0}}, "start"))
            else:
                kind = ("track_started", "track_lost", "track_recovered", "track_ended")[tid % 4]
                events.append(Event(kind, f, ts, tid, {"box": box, "class_id": cls}))
            made += 1
        results.append(FrameResult(Frame(image, f, ts), Detections.empty(), Tracks.empty(),
                                   events))
    return results


def write_once(target: str, results: list[FrameResult], batch: int) -> tuple[float, int, int]:
    """Seconds to write every event through a StoreSink (commit included), commits, rows stored."""
    store = open_store(target)
    sink = StoreSink(store, commit_interval=1.0, max_pending=batch, camera="bench",
                     time_base=1.8e9, close_store=True)
    t0 = time.perf_counter()
    for r in results:
        sink.write(r)
    sink.close()
    seconds = time.perf_counter() - t0
    with open_store(target, create=False) as check:
        stored = len(check.events())
    return seconds, sink.commits, stored


def run(n_events: int, batch: int, repeats: int) -> tuple[list[dict], dict]:
    """Median events/s per back end (runs alternate between them) and the versions used."""
    import psycopg
    import sqlalchemy

    from livetrack.store.throwaway import ThrowawayPostgres, missing_reason

    results = make_results(n_events)
    n = sum(len(r.events) for r in results)
    tmp = Path(tempfile.mkdtemp(prefix="livetrack-bench-store-"))
    reason = missing_reason()
    server = None if reason else ThrowawayPostgres(fast=False)
    info = {"sqlite": sqlite3.sqlite_version, "sqlalchemy": sqlalchemy.__version__,
            "psycopg": psycopg.__version__, "postgresql": server.version if server else None,
            "missing": reason}
    runs: dict[str, list[tuple[float, int]]] = {"SQLite": [], "PostgreSQL": []}
    try:
        for i in range(repeats):
            seconds, commits, stored = write_once(str(tmp / f"run{i}.sqlite"), results, batch)
            assert stored == n, (stored, n)
            runs["SQLite"].append((seconds, commits))
            if server is not None:
                url = server.create_database(f"bench_{i}")
                seconds, commits, stored = write_once(url, results, batch)
                assert stored == n, (stored, n)
                runs["PostgreSQL"].append((seconds, commits))
                server.drop_database(f"bench_{i}")
    finally:
        if server is not None:
            server.close()
        shutil.rmtree(tmp, ignore_errors=True)
    rows = []
    for name, measured in runs.items():
        if not measured:
            continue
        rates = [n / s for s, _ in measured]
        med = statistics.median(rates)
        commits = measured[0][1]
        rows.append({"backend": name, "events": n, "commits": commits, "rates": rates,
                     "median": med, "commit_ms": 1000.0 * n / med / commits,
                     "goal": med >= GOAL})
    return rows, info


def format_table(rows: list[dict], batch: int, repeats: int) -> str:
    """The Markdown table of :func:`run`'s rows."""
    lines = [f"| back end | events | commits | events/s (median of {repeats}) | runs (events/s) "
             f"| ms per batch of {batch:,} (rows built + committed) | goal 5,000/s |",
             "|---|---:|---:|---:|---|---:|---|"]
    for r in rows:
        runs = ", ".join(f"{x:,.0f}" for x in r["rates"])
        lines.append(f"| {r['backend']} | {r['events']:,} | {r['commits']} | {r['median']:,.0f} "
                     f"| {runs} | {r['commit_ms']:.1f} | {'met' if r['goal'] else 'missed'} |")
    return "\n".join(lines)


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--events", type=int, default=50_000)
    ap.add_argument("--batch", type=int, default=1000, help="commit every N events (or 1 s)")
    ap.add_argument("--repeats", type=int, default=3)
    ap.add_argument("--write-readme", action="store_true")
    args = ap.parse_args()
    rows, info = run(args.events, args.batch, args.repeats)
    pg = (f"PostgreSQL {info['postgresql']} (a throwaway server on 127.0.0.1 over TCP, default "
          "durability: fsync and synchronous_commit on)" if info["postgresql"] else
          f"no PostgreSQL ({info['missing']})")
    text = "\n".join([
        f"{args.events:,} analytics events (line crossings, zone visits, speeding, stationary "
        "objects, track lifecycle, each with its data dict) written through `StoreSink`, "
        f"committing every {args.batch:,} events or every second, median of {args.repeats} "
        f"alternating runs into a fresh database each; SQLite {info['sqlite']} (WAL, "
        f"synchronous=NORMAL, a file in /tmp) and {pg}; SQLAlchemy {info['sqlalchemy']}, "
        f"psycopg {info['psycopg']}, {cpu_name()}. Regenerate: "
        "`python benchmarks/bench_store.py --write-readme`.",
        "",
        format_table(rows, args.batch, args.repeats),
    ])
    print(text)
    if args.write_readme:
        write_readme_section("store-table", text)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
