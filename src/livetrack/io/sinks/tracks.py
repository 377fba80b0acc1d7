"""MOTChallenge ``tracks.txt`` as a pipeline sink (``frame,id,x,y,w,h,score,-1,-1,-1``)."""

from __future__ import annotations

from collections.abc import Iterable
from pathlib import Path

from livetrack.io.mot import MotTrackWriter
from livetrack.types import FrameResult, TrackState


class MotTracksSink:
    """Pipeline sink: the reported tracks of every frame in MOTChallenge format.

    Frames are written 1-based (``frame.index + 1``) through the streaming
    :class:`livetrack.io.mot.MotTrackWriter`, whole lines, flushed every frame,
    so the file is valid up to the last frame written (Milan et al., "MOT16: A
    Benchmark for Multi-Object Tracking", arXiv:1603.00831).

    Parameters
    ----------
    path : str or Path
        The output text file.
    states : iterable of TrackState
        Which reported tracks to write; default every track the tracker reports
        except tentative ones: matched (``TRACKING``) and the coasting
        (``RECOVERY``) boxes the tracker chooses to report.  Pass
        ``(TrackState.TRACKING,)`` to keep matched boxes only.
    """

    def __init__(
        self,
        path: str | Path,
        states: Iterable[TrackState] = (TrackState.TRACKING, TrackState.RECOVERY),
    ) -> None:
        self.path = Path(path)
        self.states = tuple(states)
        self.writer = MotTrackWriter(self.path)
        self.rows = 0

    def write(self, result: FrameResult) -> None:
        """Append this frame's tracks."""
        keep = result.tracks.with_state(*self.states)
        self.writer.write(result.frame.index + 1, keep)
        self.rows += len(keep)

    def close(self) -> None:
        """Close the writer."""
        self.writer.close()
