"""``livetrack report DB --out DIR``: an event store as pictures and one HTML page.

Reads the store (a SQLite file, a job's output folder, or a PostgreSQL URL) and
writes, atomically, into ``DIR``:

- ``zones.png`` / ``lines.png``: zone entries and line crossings (by direction)
  per time bucket, one curve per zone or line and direction;
- ``heatmap_<camera>.png``: where objects were, over a frame of the camera — the
  occupancy heatmap a run saved (``<camera>/heatmap.npz`` beside the store), or
  else the ground points of the stored events;
- ``dwell.png``: the distribution of dwell times in zones (from ``zone_exit``);
- ``speed.png``: the distribution of speeds that events carry (``speed_kmh``);
- ``index.html``: the totals per camera and kind, and every picture.

The plots are drawn with matplotlib's Agg canvas (no display).  This module
implements no paper.
"""

from __future__ import annotations

import argparse
import html
import io
from collections import defaultdict
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from livetrack.errors import ConfigError, OutputError
from livetrack.io.files import atomic_write_bytes, atomic_write_text, ensure_dir


@dataclass
class ReportSummary:
    """What ``livetrack report`` wrote."""

    folder: str
    index: str
    images: list[str] = field(default_factory=list)
    events: int = 0
    cameras: list[str] = field(default_factory=list)


def _figure(width: float = 7.0, height: float = 3.2):
    from matplotlib.figure import Figure

    fig = Figure(figsize=(width, height), dpi=100)
    return fig, fig.add_subplot(1, 1, 1)


def _save(fig: Any, path: Path) -> Path:
    buf = io.BytesIO()
    fig.tight_layout()
    fig.savefig(buf, format="png")
    return atomic_write_bytes(path, buf.getvalue(), "report image")


def _time_axis(ax: Any, starts: np.ndarray) -> None:
    import datetime as dt

    ticks = np.unique(starts)
    if len(ticks) > 8:
        ticks = ticks[:: int(np.ceil(len(ticks) / 8))]
    ax.set_xticks(ticks)
    ax.set_xticklabels([dt.datetime.fromtimestamp(t, dt.UTC).strftime("%m-%d %H:%M")
                        for t in ticks], rotation=30, ha="right", fontsize=7)
    ax.set_xlabel("bucket start (UTC)")


def _counts_plot(buckets: list[Any], key: str, title: str, path: Path) -> Path | None:
    series: dict[str, dict[float, int]] = defaultdict(lambda: defaultdict(int))
    for b in buckets:
        name = getattr(b, key) or "?"
        if key == "line" and b.direction:
            name = f"{name} {b.direction}"
        series[name][b.start] += b.count
    if not series:
        return None
    fig, ax = _figure()
    starts = np.array(sorted({s for v in series.values() for s in v}), np.float64)
    width = (starts[1] - starts[0]) if len(starts) > 1 else 3600.0
    n = len(series)
    for i, (name, per) in enumerate(sorted(series.items())):
        ys = [per.get(s, 0) for s in starts]
        ax.bar(starts + (i - (n - 1) / 2) * width / (n + 1), ys, width / (n + 1), label=name)
    _time_axis(ax, starts)
    ax.set_ylabel("count")
    ax.set_title(title)
    ax.legend(fontsize=7)
    return _save(fig, path)


def _histogram(values: list[float], xlabel: str, title: str, path: Path) -> Path | None:
    if not values:
        return None
    fig, ax = _figure(5.0, 3.0)
    ax.hist(values, bins=min(30, max(5, len(values) // 2)), color="#3b75af")
    ax.set_xlabel(xlabel)
    ax.set_ylabel("events")
    ax.set_title(title)
    return _save(fig, path)


def _heatmap(camera: str, base: Path | None, events: list[Any], path: Path) -> Path | None:
    import cv2

    frame = grid = None
    if base is not None:
        folder = base / camera
        if (folder / "frame.jpg").is_file():
            frame = cv2.imread(str(folder / "frame.jpg"), cv2.IMREAD_COLOR)
        if (folder / "heatmap.npz").is_file():
            with np.load(folder / "heatmap.npz") as z:
                grid = np.asarray(z["grid"], np.float64)
    points = np.array([[0.5 * (e.x1 + e.x2), e.y2] for e in events
                       if e.camera == camera and e.x1 is not None and e.y2 is not None])
    if frame is None and grid is None and not len(points):
        return None
    fig, ax = _figure(6.0, 4.2)
    if frame is not None:
        h, w = frame.shape[:2]
        ax.imshow(frame[..., ::-1], extent=(0, w, h, 0))
    else:
        h, w = (int(points[:, 1].max()) + 1, int(points[:, 0].max()) + 1) if len(points) else (1, 1)
    if grid is not None and grid.sum() > 0:
        ax.imshow(np.ma.masked_equal(grid, 0), extent=(0, w, h, 0), cmap="plasma", alpha=0.6,
                  interpolation="nearest", vmin=0, vmax=max(1.0, float(grid.max())))
        what = "occupancy (track-cells per time bucket)"
    else:
        ax.scatter(points[:, 0], points[:, 1], s=6, c="#ff5a00")
        what = "ground points of the stored events"
    ax.set_xlim(0, w)
    ax.set_ylim(h, 0)
    ax.set_title(f"{camera}: {what}", fontsize=9)
    ax.set_xticks([])
    ax.set_yticks([])
    return _save(fig, path)


def write_report(db: str | Path, out: str | Path, *, by: str = "hour",
                 camera: str | None = None, since: float | None = None,
                 until: float | None = None) -> ReportSummary:
    """Write the report of the store ``db`` into folder ``out`` (see the module docstring).

    Raises
    ------
    ConfigError, OutputError
        An unreadable store (named), a bad bucket, an unwritable folder.
    """
    from livetrack.store import BUCKETS, format_time, open_store

    if by not in BUCKETS:
        raise ConfigError(f"--by {by!r}: choose one of {', '.join(BUCKETS)}")
    folder = ensure_dir(out, "report folder")
    base = Path(db) if Path(db).is_dir() else Path(db).parent if "://" not in str(db) else None
    with open_store(db, create=False) as store:
        cams = [camera] if camera else store.cameras()
        rows = store.events(camera=camera, since=since, until=until)
        zones = store.counts(by, kind="zone_enter", phase="start", camera=camera, since=since,
                             until=until)
        lines = store.counts(by, kind="line_cross", camera=camera, since=since, until=until)
        label = store.label
    summary = ReportSummary(str(folder), str(folder / "index.html"), events=len(rows),
                            cameras=cams)
    images: list[tuple[Path, str]] = []

    def add(path: Path | None, caption: str) -> None:
        if path is not None:
            images.append((path, caption))

    add(_counts_plot(zones, "zone", f"zone entries per {by}", folder / "zones.png"),
        "Zone entries per time bucket")
    add(_counts_plot(lines, "line", f"line crossings per {by}", folder / "lines.png"),
        "Line crossings per time bucket and direction")
    for cam in cams:
        add(_heatmap(cam, base, rows, folder / f"heatmap_{cam or 'camera'}.png"),
            f"Where objects were: camera {cam or '(unnamed)'}")
    dwell = [float(e.data["dwell_s"]) for e in rows if e.kind == "zone_exit"
             and isinstance(e.data.get("dwell_s"), int | float)]
    add(_histogram(dwell, "seconds in the zone", "dwell times", folder / "dwell.png"),
        "Dwell times in zones")
    speeds = [float(e.data["speed_kmh"]) for e in rows
              if isinstance(e.data.get("speed_kmh"), int | float)]
    add(_histogram(speeds, "km/h", "speeds", folder / "speed.png"), "Speeds carried by events")
    totals: dict[tuple[str, str], int] = defaultdict(int)
    for e in rows:
        if e.phase in ("start", "instant"):
            totals[(e.camera, e.kind)] += 1
    span = (f"{format_time(rows[0].time)} to {format_time(rows[-1].time)}" if rows
            else "no events")
    table = "".join(f"<tr><td>{html.escape(c or '-')}</td><td>{html.escape(k)}</td>"
                    f"<td>{n}</td></tr>" for (c, k), n in sorted(totals.items()))
    figures = "".join(f'<figure><img src="{html.escape(p.name)}" alt="{html.escape(c)}">'
                      f"<figcaption>{html.escape(c)}</figcaption></figure>" for p, c in images)
    page = (
        "<!doctype html><html><head><meta charset='utf-8'><title>livetrack report</title>"
        "<style>body{font-family:sans-serif;margin:2em;max-width:60em}"
        "table{border-collapse:collapse}td,th{border:1px solid #bbb;padding:.2em .6em}"
        "img{max-width:100%}figure{margin:1.5em 0}</style></head><body>"
        f"<h1>livetrack report</h1><p>Store: <code>{html.escape(label)}</code>; "
        f"{len(rows)} events, {html.escape(span)}.</p>"
        "<h2>Occurrences</h2><table><tr><th>camera</th><th>kind</th><th>count</th></tr>"
        f"{table}</table>{figures}</body></html>\n"
    )
    atomic_write_text(folder / "index.html", page, "report page")
    summary.images = [str(p) for p, _ in images]
    return summary


def command(args: argparse.Namespace) -> int:
    """``livetrack report``: write the report and say where it is."""
    from livetrack.store import parse_time

    since = None if args.since is None else parse_time(args.since, "--since")
    until = None if args.until is None else parse_time(args.until, "--until")
    try:
        s = write_report(args.db, args.out, by=args.by, camera=args.camera, since=since,
                         until=until)
    except ImportError as exc:  # pragma: no cover - matplotlib is a dependency
        raise OutputError(f"report: matplotlib is needed to draw the plots ({exc}); "
                          "pip install matplotlib") from None
    print(f"report of {s.events} events ({len(s.images)} pictures): {s.index}")
    return 0
