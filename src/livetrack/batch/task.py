"""One task of an archive run: ``livetrack run`` on a file or a segment, outputs returned.

One job: run :func:`livetrack.apps.run.run_track` on one :class:`~livetrack.batch.plan.Task`
in a temporary folder of the worker and return the files it wrote as
:class:`TaskOutput` (tracks and events text, the summary, the annotated video's
bytes), so that only the driver writes the output folder: workers on other
machines need no shared output disk, and a worker killed mid-task leaves
nothing half-written.  A bad input (missing, corrupt) is returned as an error,
never raised, so that the other files go on.  This module implements no paper.
"""

from __future__ import annotations

import json
import tempfile
import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from livetrack.batch.plan import BatchSettings, Task

#: frames between two progress reports of a task
REPORT_EVERY = 25


#: the progress queue of a local worker process (set when the process starts)
_QUEUE: Any = None


def set_progress_queue(queue: Any) -> None:
    """Worker initializer: where :func:`run_task` reports progress when given no queue."""
    global _QUEUE
    _QUEUE = queue


class Reporter:
    """Sends ``(task key, frames done since the last report)`` to a queue, now and then.

    The queue is a :class:`multiprocessing.Queue` (local workers) or a
    :class:`ray.util.queue.Queue` (a cluster); both have ``put_nowait``.
    A queue that has gone away (the driver stopped) is ignored.
    """

    def __init__(self, queue: Any, key: str) -> None:
        self.queue = queue
        self.key = key
        self._pending = 0

    def frame(self, _result: Any = None) -> None:
        """Count one processed frame."""
        self._pending += 1
        if self._pending >= REPORT_EVERY:
            self.flush()

    def flush(self) -> None:
        """Report the frames counted so far."""
        if self._pending and self.queue is not None:
            try:
                self.queue.put_nowait((self.key, self._pending))
            except Exception:  # noqa: BLE001 - progress is best effort; the result counts
                self.queue = None
        self._pending = 0


@dataclass
class TaskOutput:
    """What one task produced (or why it failed)."""

    key: str
    name: str
    segment: int
    tracks: str = ""
    events: str = ""
    summary: dict[str, Any] = field(default_factory=dict)
    video: bytes | None = None
    error: str | None = None
    seconds: float = 0.0
    host: str = ""
    attempts: int = 1

    @property
    def frames(self) -> int:
        """Frames the task processed (warm-up included)."""
        return int(self.summary.get("frames", 0) or 0)


def _host() -> str:
    """Where the task runs: the Ray node (its IP and the start of its id) or the host name."""
    import socket
    import sys

    ray = sys.modules.get("ray")
    if ray is not None and ray.is_initialized():
        ctx = ray.get_runtime_context()
        return f"{ray.util.get_node_ip_address()}/{ctx.get_node_id()[:6]}"
    return socket.gethostname()


def run_task(task: Task, settings: BatchSettings, queue: Any = None) -> TaskOutput:
    """Run ``task``; never raises for a bad input (the error is in the output).

    Parameters
    ----------
    task : Task
        The file or segment.
    settings : BatchSettings
        The run's methods, parameters and deployment.
    queue : queue, optional
        Where :class:`Reporter` sends progress; default the worker's
        (:func:`set_progress_queue`), if any.

    Returns
    -------
    TaskOutput
    """
    from livetrack.apps.run import run_track
    from livetrack.errors import LivetrackError

    if settings.threads > 0:
        import cv2

        cv2.setNumThreads(settings.threads)
    reporter = Reporter(queue if queue is not None else _QUEUE, task.key)
    seg = task.segment
    out = TaskOutput(task.key, task.input.name, seg.index, host=_host())
    t0 = time.perf_counter()
    with tempfile.TemporaryDirectory(prefix="livetrack-task-") as tmp:
        try:
            run_track(task.input.source, settings.detector, settings.tracker, tmp,
                      params=dict(settings.params), progress=False,
                      video=settings.video and seg.whole, detect_size=settings.detect_size,
                      config=settings.deployment, camera=settings.camera, store=False,
                      on_frame=reporter.frame,
                      frame_range=None if seg.whole else (seg.warm_start, seg.stop),
                      finish=task.last)
        except LivetrackError as exc:
            out.error = str(exc)
        finally:
            reporter.flush()
        folder = Path(tmp)
        summary_path = folder / "summary.json"
        if summary_path.exists():
            out.summary = json.loads(summary_path.read_text())
            out.error = out.error or out.summary.get("error")
        for attr, name in (("tracks", "tracks.txt"), ("events", "events.jsonl")):
            p = folder / name
            if p.exists():
                setattr(out, attr, p.read_text())
        video = folder / "annotated.mp4"
        if video.exists():
            out.video = video.read_bytes()
    out.seconds = time.perf_counter() - t0
    return out
