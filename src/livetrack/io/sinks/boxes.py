"""One target's boxes as CSV: ``frame,x,y,w,h,score,ok,state``, a line per frame.

``frame`` is 1-based; ``x,y,w,h`` are pixels (0-based top-left corner and
size, as ``cv2.selectROI`` and ``livetrack track --init`` give them); ``ok``
is 1 while the target is tracked (state ``tracking``); ``state`` is the
:class:`~livetrack.types.TrackState` value.  A frame with no box (locking with
no candidate) is written as zeros with its state.  Lines are flushed every frame.
"""

from __future__ import annotations

from pathlib import Path

from livetrack.io.files import LineWriter
from livetrack.types import FrameResult, TrackState

#: the CSV header
BOXES_HEADER = ("frame", "x", "y", "w", "h", "score", "ok", "state")


class BoxesCsvSink:
    """Pipeline sink: the first reported track of every frame as a ``boxes.csv`` row.

    Parameters
    ----------
    path : str or Path
        The CSV file (replaced if it exists).
    idle_state : TrackState
        State written on frames without a track.

    Attributes
    ----------
    rows, ok_rows : int
        Rows written, and those with ``ok`` 1.
    """

    def __init__(self, path: str | Path, idle_state: TrackState = TrackState.LOCKING) -> None:
        self.writer = LineWriter(path, "boxes file", header=",".join(BOXES_HEADER))
        self.path = self.writer.path
        self.idle_state = idle_state
        self.rows = 0
        self.ok_rows = 0

    def write(self, result: FrameResult) -> None:
        """One row for this frame."""
        n = result.frame.index + 1
        if len(result.tracks):
            t = result.tracks[0]
            x1, y1, x2, y2 = (float(v) for v in t.xyxy)
            ok = t.state is TrackState.TRACKING
            line = (f"{n},{x1:.2f},{y1:.2f},{x2 - x1:.2f},{y2 - y1:.2f},{t.score:.4f},"
                    f"{int(ok)},{t.state.value}")
        else:
            ok = False
            line = f"{n},0.00,0.00,0.00,0.00,0.0000,0,{self.idle_state.value}"
        self.writer.write_lines([line])
        self.rows += 1
        self.ok_rows += int(ok)

    def close(self) -> None:
        """Close the file."""
        self.writer.close()
