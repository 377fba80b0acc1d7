"""The driver of an archive run: plan, execute, stitch, write each file's outputs, store events.

One job: :func:`run_batch`.  It finds the inputs, skips those whose outputs
are complete, cuts long files into segments, runs every task on an executor
(:mod:`livetrack.batch.executors`), and for each file whose tasks are all back
writes ``DIR/<name>/`` (``tracks.txt``, ``events.jsonl``, ``summary.json``,
``annotated.mp4`` with ``video=True``) into a hidden folder that is renamed
into place (a reader sees the old outputs or the new ones, never a mix) and
adds its events to the store in one transaction.  The store keeps one row per
natural key (:mod:`livetrack.store.schema`), so a file redone after a crash
stores nothing twice.  One progress bar counts files and frames for the whole
archive; ``DIR/batch.json`` holds the table printed at the end.  This module
implements no paper.
"""

from __future__ import annotations

import dataclasses
import json
import math
import os
import shutil
import time
from collections import defaultdict
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from livetrack.batch.inputs import ArchiveInput, find_inputs
from livetrack.batch.plan import (
    DEFAULT_SEGMENT_FRAMES,
    DEFAULT_WARMUP,
    BatchSettings,
    Task,
    batch_marker,
    frame_count,
    is_complete,
    plan_tasks,
)
from livetrack.batch.stitch import SegmentPart, parse_events, parse_rows, stitch
from livetrack.batch.task import TaskOutput
from livetrack.errors import ConfigError
from livetrack.io.files import atomic_write_json, ensure_dir, output_error


@dataclass
class FileResult:
    """One input's line of the end table."""

    name: str
    source: str
    status: str  # "done", "skipped" (complete before), "failed"
    frames: int = 0
    tracks: int = 0
    events: int = 0
    segments: int = 1
    seconds: float = 0.0
    fps: float = 0.0
    hosts: list[str] = field(default_factory=list)
    error: str | None = None


@dataclass
class BatchSummary:
    """What :func:`run_batch` did (also ``DIR/batch.json``)."""

    out: str
    executor: str
    workers: int
    files: list[FileResult]
    frames: int
    seconds: float
    fps: float
    db: str | None
    events_stored: int

    @property
    def failed(self) -> list[FileResult]:
        """The files that failed."""
        return [f for f in self.files if f.status == "failed"]

    def table(self) -> str:
        """The end table as text."""
        head = ("file", "status", "frames", "tracks", "events", "fps", "where")
        rows = [(f.name, f.status, str(f.frames), str(f.tracks), str(f.events),
                 f"{f.fps:.0f}" if f.fps else "-", ",".join(sorted(set(f.hosts))) or "-")
                for f in self.files]
        widths = [max(len(h), *(len(r[i]) for r in rows)) if rows else len(h)
                  for i, h in enumerate(head)]
        lines = ["  ".join(h.ljust(w) for h, w in zip(head, widths, strict=True))]
        lines += ["  ".join(c.ljust(w) for c, w in zip(r, widths, strict=True)) for r in rows]
        done = sum(f.status == "done" for f in self.files)
        skipped = sum(f.status == "skipped" for f in self.files)
        lines.append(f"{len(self.files)} files: {done} done, {skipped} already complete, "
                     f"{len(self.failed)} failed; {self.frames} frames in {self.seconds:.1f} s "
                     f"({self.fps:.0f} fps, {self.executor}, {self.workers} workers)")
        for f in self.failed:
            lines.append(f"failed: {f.name}: {f.error}")
        return "\n".join(lines)


def _write_folder(final: Path, files: dict[str, bytes | str], summary: dict[str, Any]) -> None:
    """Write ``files`` and ``summary.json`` (last) into a hidden folder, then swap it in."""
    parent = final.parent
    tmp = parent / f".{final.name}.partial"
    old = parent / f".{final.name}.old"
    for stale in (tmp, old):
        if stale.exists():
            shutil.rmtree(stale)
    summary = dict(summary)
    summary["outputs"] = {("tracks" if n == "tracks.txt" else "events" if n == "events.jsonl"
                           else "video"): str(final / n) for n in files}
    summary["out"] = str(final)
    try:
        tmp.mkdir()
        summary_text = json.dumps(summary, indent=2, default=str) + "\n"
        for name, data in [*files.items(), ("summary.json", summary_text)]:
            mode = "wb" if isinstance(data, bytes) else "w"
            with open(tmp / name, mode) as f:
                f.write(data)
                f.flush()
                os.fsync(f.fileno())
    except OSError as exc:  # a full disk: no half-written folder stays
        shutil.rmtree(tmp, ignore_errors=True)
        raise output_error(final, "output folder", exc) from None
    if final.exists():
        final.rename(old)
    tmp.rename(final)
    if old.exists():
        shutil.rmtree(old)


def _pipe_seconds(o: TaskOutput) -> float:
    """Seconds the task's pipeline ran (frames / fps), else the task's wall time."""
    fps = float(o.summary.get("fps", 0.0) or 0.0)
    return o.frames / fps if fps > 0 else o.seconds


def _event_counts(events: list[dict]) -> dict[str, int]:
    counts: dict[str, int] = {}
    for e in events:
        counts[e["kind"]] = counts.get(e["kind"], 0) + 1
    return counts


def _merge(item: ArchiveInput, outputs: list[TaskOutput], settings: BatchSettings,
           tasks: list[Task]) -> tuple[dict[str, bytes | str], dict[str, Any], list[dict]]:
    """The files, summary and event dicts of one input from its task outputs."""
    outputs = sorted(outputs, key=lambda o: o.segment)
    marker = batch_marker(item, settings)
    if len(outputs) == 1:
        o = outputs[0]
        files: dict[str, bytes | str] = {"tracks.txt": o.tracks, "events.jsonl": o.events}
        if o.video is not None:
            files["annotated.mp4"] = o.video
        summary = {**o.summary, "batch": marker, "host": o.host,
                   "seconds": round(_pipe_seconds(o), 3)}
        return files, summary, parse_events(o.events)
    from livetrack.io.mot import format_mot_lines
    segments = {t.segment.index: t.segment for t in tasks}
    parts = [SegmentPart(segments[o.segment], parse_rows(o.tracks), parse_events(o.events))
             for o in outputs]
    rows, events, joins = stitch(parts)
    import numpy as np

    if len(rows):
        rows = rows[np.lexsort((rows[:, 1], rows[:, 0]))]
    tracks_text = "".join(line + "\n" for line in format_mot_lines(rows))
    events_text = "".join(json.dumps(e, allow_nan=False) + "\n" for e in events)
    counted = []
    for o, p in zip(outputs, parts, strict=True):
        seg = p.segment
        counted.append(o.frames - (seg.start - seg.warm_start))
    seconds = sum(_pipe_seconds(o) for o in outputs)
    last = outputs[-1].summary
    summary = {**last, "frames": sum(counted), "tracks": len(np.unique(rows[:, 1])) if len(rows)
               else 0, "events": _event_counts(events), "seconds": round(seconds, 3),
               "fps": round(sum(o.frames for o in outputs) / seconds, 1) if seconds else 0.0,
               "frame_range": None, "batch": marker, "host": ",".join(o.host for o in outputs),
               "segments": [{"start": p.segment.start, "stop": p.segment.stop,
                             "warm_start": p.segment.warm_start, "frames": o.frames,
                             "host": o.host, "timings": o.summary.get("timings")}
                            for o, p in zip(outputs, parts, strict=True)],
               "joins": joins}
    return {"tracks.txt": tracks_text, "events.jsonl": events_text}, summary, events


def _store_events(store: Any, item: ArchiveInput, events: list[dict]) -> int:
    """Add one file's events to ``store`` under camera ``item.name``; return new rows."""
    from livetrack.io.events import event_from_dict

    base = 0.0
    path = Path(item.source)
    if path.exists():
        base = path.stat().st_mtime
    evs = [dataclasses.replace(event_from_dict(e), camera=item.name) for e in events]
    times = [base + e.timestamp if math.isfinite(e.timestamp) else base for e in evs]
    store.add(evs, times)
    return store.flush()


def run_batch(
    inputs: list[str] | list[ArchiveInput],
    out: str | Path,
    *,
    config: str | Path | Any = None,
    camera: str | None = None,
    detector: str | None = None,
    tracker: str | None = None,
    params: dict[str, Any] | None = None,
    detect_size: Any = None,
    db: str | None = None,
    store: bool = True,
    ray: str | None = None,
    workers: int | None = None,
    segment_frames: int | None = DEFAULT_SEGMENT_FRAMES,
    warmup: int = DEFAULT_WARMUP,
    video: bool = False,
    force: bool = False,
    progress: bool = True,
    executor: Any = None,
    on_progress: Callable[[str, int], None] | None = None,
) -> BatchSummary:
    """Run ``livetrack run`` on every input of an archive, in parallel.

    Parameters
    ----------
    inputs : list of str or ArchiveInput
        Video files, folders, globs or ``synth:`` specs (:func:`find_inputs`).
    out : str or Path
        Output folder: ``out/<name>/`` per input, ``out/batch.json``, and
        ``out/events.sqlite`` unless ``db`` names another store.
    config, camera, detector, tracker, params, detect_size
        As :func:`livetrack.apps.run.run_track`: the same pipeline for every file.
    db : str, optional
        Event store (SQLite path or ``postgresql://`` URL).
    store : bool
        Store the events (besides each file's ``events.jsonl``).
    ray : str, optional
        Address of a running Ray cluster; default: local worker processes.
    workers : int, optional
        Worker processes (local) or tasks at once (Ray).
    segment_frames : int or None
        Cut files longer than 1.5 times this many frames into segments.
    warmup : int
        Frames a segment runs before its counted part.
    video : bool
        Also write each unsegmented file's ``annotated.mp4``.
    force : bool
        Redo files whose outputs are complete.
    progress : bool
        One progress bar for the archive on stderr.
    executor : LocalExecutor or RayExecutor, optional
        Use this one instead of making one from ``ray`` / ``workers``.
    on_progress : callable, optional
        Called with ``(task key, frames)`` as the workers report progress.

    Returns
    -------
    BatchSummary

    Raises
    ------
    LivetrackError
        On bad inputs, settings, store or output folder (before any work).
        A file that fails is reported in the summary, not raised.
    """
    from livetrack.apps.progress import frame_bar
    from livetrack.batch.executors import make_executor

    t_start = time.perf_counter()
    items = [i if isinstance(i, ArchiveInput) else None for i in inputs]
    found = ([i for i in items if i is not None] if all(items)
             else find_inputs([str(i) for i in inputs]))
    deployment = None
    if config is not None:
        from livetrack.config import Deployment, load_config

        deployment = config if isinstance(config, Deployment) else load_config(config)
        if camera is not None:
            deployment.camera(camera)
    elif camera is not None:
        raise ConfigError("--camera needs --config; name a camera of a deployment file")
    settings = BatchSettings(deployment=deployment, camera=camera, detector=detector,
                             tracker=tracker, params=dict(params or {}), detect_size=detect_size,
                             video=video, warmup=warmup, segment_frames=segment_frames)
    _check_settings(settings)
    folder = ensure_dir(out)
    results: dict[str, FileResult] = {}
    todo: list[ArchiveInput] = []
    for item in found:
        if not force and is_complete(folder / item.name, item, settings):
            summary = json.loads((folder / item.name / "summary.json").read_text())
            results[item.name] = FileResult(item.name, item.source, "skipped",
                                            frames=int(summary.get("frames", 0)),
                                            tracks=int(summary.get("tracks", 0)),
                                            events=sum((summary.get("events") or {}).values()))
        else:
            todo.append(item)
    counts = {i.name: frame_count(i) for i in todo} if segment_frames else {}
    tasks = plan_tasks(todo, settings, counts)
    by_input: dict[str, list[Task]] = defaultdict(list)
    for t in tasks:
        by_input[t.input.name].append(t)
    store_obj = None
    db_label = None
    if store and todo:
        from livetrack.store import open_store

        store_obj = open_store(db if db is not None else folder / "events.sqlite")
        db_label = store_obj.label
    ex = executor or make_executor(ray, workers)
    total = sum(c for c in counts.values() if c) or None
    if total is not None:
        total += sum(t.segment.start - t.segment.warm_start for t in tasks)
    frames_done = 0
    stored = 0
    got: dict[str, list[TaskOutput]] = defaultdict(list)
    try:
        with frame_bar(total, f"batch ({ex.describe()})", progress) as bar:
            files_done = 0

            def report(key: str, n: int) -> None:
                nonlocal frames_done
                frames_done += n
                bar.update(n)
                if on_progress is not None:
                    on_progress(key, n)

            def postfix() -> None:
                bar.set_postfix(files=f"{files_done}/{len(todo)}", refresh=True)

            postfix()
            for output in ex.run(tasks, settings, report):
                name = output.name
                got[name].append(output)
                if len(got[name]) < len(by_input[name]):
                    continue
                item = by_input[name][0].input
                results[name] = _finish(item, got.pop(name), settings, by_input[name], folder,
                                        store_obj)
                stored += results[name].events if store_obj is not None and \
                    results[name].status == "done" else 0
                files_done += 1
                postfix()
    finally:
        if store_obj is not None:
            store_obj.close()
        if executor is None:
            ex.close()
    seconds = time.perf_counter() - t_start
    ordered = [results[i.name] for i in found if i.name in results]
    frames = sum(f.frames for f in ordered if f.status == "done")
    summary = BatchSummary(str(folder), ex.name, ex.workers, ordered, frames, round(seconds, 3),
                           round(frames / seconds, 1) if seconds > 0 else 0.0, db_label, stored)
    atomic_write_json(folder / "batch.json", dataclasses.asdict(summary), "batch summary")
    return summary


def _check_settings(settings: BatchSettings) -> None:
    """Fail before any work on an unknown method or parameter (one line, the input named)."""
    from livetrack.apps.run import _trackers, split_params
    from livetrack.motion.registry import DEFAULT_MODEL, MODELS

    cam = None
    if settings.deployment is not None:
        d = settings.deployment
        cam = d.camera(settings.camera) if settings.camera else d.cameras[0]
    trackers, default_tracker = _trackers()
    detector = settings.detector or (cam.detector.method if cam else DEFAULT_MODEL)
    tracker = settings.tracker or (cam.tracker.name if cam else default_tracker)
    MODELS.entry(detector)
    trackers.entry(tracker)
    split_params(settings.params, detector, tracker)
    if cam is not None:  # the zones, lines and other analytics tables build
        import tempfile

        from livetrack.apps.site import build_stages

        with tempfile.TemporaryDirectory(prefix="livetrack-check-") as tmp:
            build_stages(cam, Path(tmp))


def _finish(item: ArchiveInput, outputs: list[TaskOutput], settings: BatchSettings,
            tasks: list[Task], folder: Path, store: Any) -> FileResult:
    """Write one input's outputs and store its events; its line of the table."""
    errors = [o.error for o in outputs if o.error]
    hosts = [o.host for o in outputs if o.host]
    if errors:
        return FileResult(item.name, item.source, "failed", segments=len(outputs),
                          hosts=hosts, error=errors[0].splitlines()[0])
    files, summary, events = _merge(item, outputs, settings, tasks)
    if store is not None:
        _store_events(store, item, events)
    _write_folder(folder / item.name, files, summary)
    seconds = float(summary.get("seconds", 0.0) or 0.0)
    frames = int(summary.get("frames", 0))
    return FileResult(item.name, item.source, "done", frames=frames,
                      tracks=int(summary.get("tracks", 0)), events=len(events),
                      segments=len(outputs), seconds=round(seconds, 3),
                      fps=round(frames / seconds, 1) if seconds > 0 else 0.0, hosts=hosts)
