"""``livetrack events DB ...`` and ``livetrack counts DB --by ...``: read an event store.

``events`` lists the stored events that match the filters (camera, kind, phase,
zone, line, class, track, a time range), oldest first, as an aligned table, JSON
lines (every column plus the ``data`` dict) or CSV with a header.  ``counts``
prints the events per UTC bucket of 15 minutes, an hour or a day, per kind,
phase, zone, line, direction and class, counted by the database.  ``DB`` is a
SQLite file (or a job's output folder holding ``events.sqlite``) or a
PostgreSQL URL; reading never creates a store.  This module implements no paper.
"""

from __future__ import annotations

import argparse
import csv
import json
import sys
from collections.abc import Sequence
from typing import Any, TextIO

from livetrack.store import format_time, open_store, parse_time

#: ``events --csv`` columns, in order
EVENT_COLUMNS = ("id", "time", "time_utc", "camera", "kind", "phase", "track_id", "class_id",
                 "frame", "video_ts", "zone", "line", "direction", "score", "x1", "y1", "x2",
                 "y2", "snapshot", "data")
#: ``counts --csv`` columns, in order
COUNT_COLUMNS = ("start", "start_utc", "width", "kind", "phase", "zone", "line", "direction",
                 "class_id", "count")


def _filters(args: argparse.Namespace) -> dict[str, Any]:
    return {
        "camera": args.camera, "kind": args.kind, "phase": args.phase, "zone": args.zone,
        "line": args.line, "class_id": args.class_id,
        "since": None if args.since is None else parse_time(args.since, "--since"),
        "until": None if args.until is None else parse_time(args.until, "--until"),
    }


def format_table(header: Sequence[str], rows: Sequence[Sequence[Any]]) -> str:
    """Columns aligned with two spaces; numbers right-aligned, ``None`` and ``""`` as ``-``."""
    cells = [[("-" if v is None or v == "" else str(v)) for v in row] for row in rows]
    widths = [max([len(h), *(len(r[i]) for r in cells)]) for i, h in enumerate(header)]
    numeric = [all(isinstance(row[i], int | float) or row[i] is None for row in rows)
               for i in range(len(header))]

    def line(values: Sequence[str]) -> str:
        parts = [v.rjust(w) if num else v.ljust(w)
                 for v, w, num in zip(values, widths, numeric, strict=True)]
        return "  ".join(parts).rstrip()

    return "\n".join([line(header), *(line(r) for r in cells)])


def _score(value: float | None) -> float | None:
    return None if value is None else round(value, 3)


def print_events(rows: Sequence[Any], fmt: str, out: TextIO) -> None:
    """Write stored events as ``"table"``, ``"json"`` (lines) or ``"csv"``."""
    if fmt == "json":
        for e in rows:
            out.write(json.dumps({**e.as_dict(), "time_utc": format_time(e.time)}) + "\n")
        return
    if fmt == "csv":
        writer = csv.writer(out, lineterminator="\n")
        writer.writerow(EVENT_COLUMNS)
        for e in rows:
            d = {**e.as_dict(), "time_utc": format_time(e.time),
                 "data": json.dumps(e.data, separators=(",", ":"))}
            writer.writerow(["" if d[c] is None else d[c] for c in EVENT_COLUMNS])
        return
    if not rows:
        out.write("no events match\n")
        return
    header = ("time (UTC)", "camera", "kind", "phase", "track", "class", "zone", "line",
              "direction", "score", "frame")
    table = [(format_time(e.time), e.camera, e.kind, e.phase, e.track_id, e.class_id, e.zone,
              e.line, e.direction, _score(e.score), e.frame) for e in rows]
    out.write(format_table(header, table) + "\n")


def print_counts(rows: Sequence[Any], fmt: str, out: TextIO) -> None:
    """Write count buckets as ``"table"``, ``"json"`` (lines) or ``"csv"``."""
    if fmt == "json":
        for b in rows:
            out.write(json.dumps({**b.as_dict(), "start_utc": format_time(b.start)}) + "\n")
        return
    if fmt == "csv":
        writer = csv.writer(out, lineterminator="\n")
        writer.writerow(COUNT_COLUMNS)
        for b in rows:
            d = {**b.as_dict(), "start_utc": format_time(b.start)}
            writer.writerow(["" if d[c] is None else d[c] for c in COUNT_COLUMNS])
        return
    if not rows:
        out.write("no events match\n")
        return
    header = ("bucket (UTC)", "kind", "phase", "zone", "line", "direction", "class", "count")
    table = [(format_time(b.start)[:16] + "Z", b.kind, b.phase, b.zone, b.line, b.direction,
              b.class_id, b.count) for b in rows]
    out.write(format_table(header, table) + "\n")


def _format(args: argparse.Namespace) -> str:
    return "json" if getattr(args, "json", False) else "csv" if args.csv else "table"


def events_command(args: argparse.Namespace) -> int:
    """``livetrack events``: print the matching events."""
    filters = _filters(args)
    with open_store(args.db, create=False) as store:
        rows = store.events(**filters, track_id=args.track_id, limit=args.limit)
    print_events(rows, _format(args), sys.stdout)
    return 0


def counts_command(args: argparse.Namespace) -> int:
    """``livetrack counts``: print the events per bucket."""
    filters = _filters(args)
    with open_store(args.db, create=False) as store:
        rows = store.counts(args.by, **filters)
    print_counts(rows, _format(args), sys.stdout)
    return 0


__all__ = ["COUNT_COLUMNS", "EVENT_COLUMNS", "counts_command", "events_command", "format_table",
           "print_counts", "print_events"]
