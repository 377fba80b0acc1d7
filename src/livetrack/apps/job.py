"""Running a pipeline as a job: one progress bar, one ``summary.json``, clean partial outputs.

Every command that runs over frames (``run``, ``detect``, ``track``, ``liveness
run``, the demo) builds a :class:`~livetrack.pipeline.Pipeline` and hands it to
:func:`run_job`, which runs it with a progress bar (frames per second, tracks),
and writes ``summary.json`` atomically when the job ends: normally, on an error,
or on Ctrl-C.  The summary holds the job's own fields, the pipeline's totals
and per-stage timings (:meth:`~livetrack.pipeline.Pipeline.summary`), the
outputs that exist, and why the job stopped early if it did.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping
from pathlib import Path
from typing import Any

from livetrack.apps.progress import frame_bar
from livetrack.errors import OutputError
from livetrack.io.files import atomic_write_json
from livetrack.pipeline import Pipeline
from livetrack.types import FrameResult


def frame_total(source: Any, max_frames: int | None) -> int | None:
    """Frames a progress bar should expect: the source's count, capped by ``max_frames``."""
    count = getattr(source, "frame_count", None)
    if max_frames is None:
        return count
    return min(max_frames, count) if count else max_frames


def run_job(
    pipe: Pipeline,
    *,
    summary_path: str | Path | None,
    meta: Mapping[str, Any],
    outputs: Mapping[str, str | Path] = (),
    desc: str = "run",
    total: int | None = None,
    max_frames: int | None = None,
    progress: bool = True,
    on_frame: Callable[[FrameResult], None] | None = None,
    extra: Callable[[], Mapping[str, Any]] | None = None,
    source: Any = None,
) -> dict[str, Any]:
    """Run ``pipe`` to the end and write its summary.

    Parameters
    ----------
    pipe : Pipeline
        The job's pipeline (its source is read to the end or ``max_frames``).
    summary_path : str or Path or None
        Where to write ``summary.json`` (atomically); ``None``: nowhere.
    meta : mapping
        The job's own fields (source, methods, parameters), first in the summary.
    outputs : mapping of name to path
        The job's output files; those that exist at the end are listed.
    desc : str
        Label of the progress bar.
    total : int, optional
        Frames expected (for the bar's ETA).
    max_frames : int, optional
        Stop after this many frames.
    progress : bool
        Show the bar on stderr.
    on_frame : callable, optional
        Called with every :class:`FrameResult`.
    extra : callable, optional
        Called at the end for more summary fields (e.g. a verdict).
    source : FrameSource, optional
        The source whose ``error`` (a video that failed mid-way) is reported;
        default ``pipe.source``.

    Returns
    -------
    dict
        The summary (as written).  On an error or Ctrl-C the summary is written
        with ``error`` / ``interrupted`` set and the exception propagates.
    """
    error: str | None = None
    interrupted = False
    try:
        with frame_bar(total, desc, progress) as bar:
            def tick(result: FrameResult) -> None:
                bar.update(1)
                fps = pipe.stats.fps
                if fps > 0:
                    bar.set_postfix(fps=f"{fps:.0f}", tracks=len(result.tracks), refresh=False)
                if on_frame is not None:
                    on_frame(result)

            pipe.run(max_frames, tick)
        error = getattr(pipe.source if source is None else source, "error", None)
    except KeyboardInterrupt:
        interrupted = True
        raise
    except Exception as exc:
        error = str(exc)
        raise
    finally:
        summary: dict[str, Any] = dict(meta)
        summary.update(pipe.summary())
        if extra is not None:
            summary.update(extra())
        summary["outputs"] = {k: str(p) for k, p in dict(outputs).items() if Path(p).exists()}
        summary["error"] = error
        summary["interrupted"] = interrupted
        if summary_path is not None:
            _write_summary(summary_path, summary, failed=error is not None or interrupted)
    return summary


def _write_summary(path: str | Path, summary: Mapping[str, Any], *, failed: bool) -> None:
    """Write the summary; when the job already failed (a full disk, Ctrl-C), a summary
    that cannot be written is left out so the first error is the one reported."""
    try:
        atomic_write_json(path, summary)
    except OutputError:
        if not failed:
            raise
