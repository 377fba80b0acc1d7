"""Archives of videos on many cores or a Ray cluster: ``livetrack batch``.

The work is decided once (:mod:`~livetrack.batch.plan`: inputs, segments,
which outputs are already complete) and run by an executor
(:mod:`~livetrack.batch.executors`: worker processes on this machine, or Ray
tasks on a cluster).  Each task runs ``livetrack run`` on one file or segment
(:mod:`~livetrack.batch.task`).  The driver stitches the segments of a file
(:mod:`~livetrack.batch.stitch`), writes each file's outputs atomically and
stores the events once (:mod:`~livetrack.batch.archive`).
"""

from livetrack.batch.archive import BatchSummary, FileResult, run_batch
from livetrack.batch.inputs import ArchiveInput, find_inputs
from livetrack.batch.plan import Segment, plan_segments

__all__ = ["ArchiveInput", "BatchSummary", "FileResult", "Segment", "find_inputs",
           "plan_segments", "run_batch"]
