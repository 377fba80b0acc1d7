"""Deciding the work of an archive run: segments of long files, tasks, what is already done.

One job: given the inputs and the settings, say which tasks to run.  A file
longer than ``segment_frames`` is cut into segments; each segment after the
first starts ``warmup`` frames early, so that its background model and tracker
have learned the scene before the counted part begins, and the overlap lets
:mod:`livetrack.batch.stitch` join its tracks to the previous segment's.  A
file whose output folder holds a ``summary.json`` written for the same input
(path, size, modification time) and the same settings, without an error, is
complete and skipped.  This module implements no paper.
"""

from __future__ import annotations

import hashlib
import json
import os
from dataclasses import asdict, dataclass, field
from pathlib import Path
from typing import Any

from livetrack.batch.inputs import ArchiveInput
from livetrack.errors import ConfigError

#: frames a segment after the first runs before its counted part (10 s at 25 fps)
DEFAULT_WARMUP = 250
#: files longer than this many frames are cut (6 min at 25 fps); None: never
DEFAULT_SEGMENT_FRAMES: int | None = 9000


@dataclass(frozen=True)
class Segment:
    """Part of a file: counted frames ``start <= index < stop``, run from ``warm_start``.

    ``stop=None`` runs to the end of the file (the last segment, whatever the
    container claims).
    """

    index: int
    start: int
    stop: int | None
    warm_start: int

    @property
    def whole(self) -> bool:
        """The segment is the whole file."""
        return self.index == 0 and self.start == 0 and self.stop is None


WHOLE = Segment(0, 0, None, 0)


def plan_segments(frames: int | None, segment_frames: int | None,
                  warmup: int = DEFAULT_WARMUP) -> list[Segment]:
    """Cut ``frames`` frames into segments of about ``segment_frames``.

    Parameters
    ----------
    frames : int or None
        Frames in the file (``None``: unknown, one segment).
    segment_frames : int or None
        Counted frames per segment; ``None`` or a file no longer than 1.5
        segments gives one segment.
    warmup : int
        Frames each later segment runs before its counted part.

    Returns
    -------
    list of Segment

    Examples
    --------
    >>> [(s.warm_start, s.start, s.stop) for s in plan_segments(1200, 400, 100)]
    [(0, 0, 400), (300, 400, 800), (700, 800, None)]
    >>> plan_segments(500, 400, 100) == [WHOLE]
    True
    """
    if segment_frames is not None and segment_frames < 1:
        raise ConfigError(f"--segment-frames {segment_frames}: must be >= 1")
    if warmup < 0:
        raise ConfigError(f"--warmup {warmup}: must be >= 0")
    if frames is None or segment_frames is None or frames <= 1.5 * segment_frames:
        return [WHOLE]
    n = max(1, round(frames / segment_frames))
    cuts = [round(i * frames / n) for i in range(n)]
    out = []
    for i, start in enumerate(cuts):
        stop = cuts[i + 1] if i + 1 < n else None
        out.append(Segment(i, start, stop, max(0, start - warmup)))
    return out


@dataclass(frozen=True)
class BatchSettings:
    """How every file is processed (the same for all of them; picklable for the workers).

    The fields are those of :func:`livetrack.apps.run.run_track`; ``deployment``
    is the loaded deployment file (or None).
    """

    deployment: Any = None
    camera: str | None = None
    detector: str | None = None
    tracker: str | None = None
    params: dict[str, Any] = field(default_factory=dict)
    detect_size: Any = None
    video: bool = False
    warmup: int = DEFAULT_WARMUP
    segment_frames: int | None = DEFAULT_SEGMENT_FRAMES
    threads: int = 1

    def fingerprint(self) -> str:
        """A hash of what changes the outputs (a rerun with other settings redoes every file)."""
        text = json.dumps({"deployment": _deployment_text(self.deployment), "camera": self.camera,
                           "detector": self.detector, "tracker": self.tracker,
                           "params": self.params, "detect_size": self.detect_size,
                           "video": self.video, "warmup": self.warmup,
                           "segment_frames": self.segment_frames},
                          sort_keys=True, default=str)
        return hashlib.sha256(text.encode()).hexdigest()[:16]


def _deployment_text(deployment: Any) -> Any:
    if deployment is None:
        return None
    try:
        return asdict(deployment)
    except TypeError:
        return repr(deployment)


@dataclass(frozen=True)
class Task:
    """One unit of work: a segment of an input."""

    input: ArchiveInput
    segment: Segment
    segments: int

    @property
    def key(self) -> str:
        """Unique id of the task in its run."""
        return f"{self.input.name}#{self.segment.index}"

    @property
    def last(self) -> bool:
        """The file's last segment (its tracks end with the file)."""
        return self.segment.index == self.segments - 1


def input_stamp(item: ArchiveInput) -> dict[str, Any]:
    """What identifies the input's content cheaply: its path, size and modification time."""
    stamp: dict[str, Any] = {"source": item.source}
    path = Path(item.source)
    if not item.source.startswith("synth") and path.exists():
        st = path.stat()
        if path.is_dir():
            files = [p for p in path.rglob("*") if p.is_file()]
            stamp.update(size=sum(p.stat().st_size for p in files), files=len(files),
                         mtime=max((p.stat().st_mtime for p in files), default=st.st_mtime))
        else:
            stamp.update(size=st.st_size, mtime=st.st_mtime)
    return stamp


def batch_marker(item: ArchiveInput, settings: BatchSettings) -> dict[str, Any]:
    """The ``batch`` field of a file's ``summary.json``: input stamp and settings hash."""
    return {"input": input_stamp(item), "settings": settings.fingerprint()}


def is_complete(folder: Path, item: ArchiveInput, settings: BatchSettings) -> bool:
    """``folder`` holds finished outputs of ``item`` under ``settings`` (no error)."""
    try:
        summary = json.loads((folder / "summary.json").read_text())
    except (OSError, ValueError):
        return False
    if not isinstance(summary, dict) or summary.get("error") or summary.get("interrupted"):
        return False
    if summary.get("batch") != json.loads(json.dumps(batch_marker(item, settings))):
        return False
    return all(Path(p).exists() for p in (summary.get("outputs") or {}).values())


def frame_count(item: ArchiveInput) -> int | None:
    """Frames the input claims (None when it cannot be opened: its task reports why)."""
    from livetrack.errors import LivetrackError
    from livetrack.io.sources import open_source

    try:
        with open_source(item.source) as src:
            return src.frame_count
    except LivetrackError:
        return None


def plan_tasks(inputs: list[ArchiveInput], settings: BatchSettings,
               counts: dict[str, int | None]) -> list[Task]:
    """Every task of ``inputs`` (``counts``: frames per input name, for the segments)."""
    tasks = []
    for item in inputs:
        segments = plan_segments(counts.get(item.name), settings.segment_frames, settings.warmup)
        tasks.extend(Task(item, s, len(segments)) for s in segments)
    return tasks


def cpu_count() -> int:
    """Cores this process may use."""
    try:
        return len(os.sched_getaffinity(0))
    except AttributeError:  # pragma: no cover - not Linux
        return os.cpu_count() or 1
