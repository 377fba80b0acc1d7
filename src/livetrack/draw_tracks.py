"""Annotation of multi-object tracks: boxes, ids, lifecycle state and motion trails.

``draw_tracks(image, tracks, trails) -> image`` follows the annotator convention
of :mod:`livetrack.draw` (a new image is returned, the input is not touched).
A track's colour is fixed by its id; its lifecycle state (seed thesis, section
3.2; :class:`livetrack.types.TrackState`) sets the line style: a solid box while
``TRACKING``, a thin box while ``LOCKING`` (tentative) and a dashed box while
``RECOVERY`` (coasting on its prediction).  :class:`Trails` keeps the last few
box centres of each track for the trail polylines.
"""

from __future__ import annotations

from collections import deque
from collections.abc import Iterable, Mapping, Sequence

import cv2
import numpy as np

from livetrack.draw import color_for
from livetrack.types import Track, TrackState

#: centres kept per track by default (a bit over one second at 25 fps)
DEFAULT_TRAIL_LENGTH = 30

Point = tuple[float, float]


class Trails:
    """The last ``length`` box centres of every track, for drawing trails.

    A track that is not seen for ``length`` consecutive updates is forgotten, so
    the memory stays bounded on an endless live stream.

    Parameters
    ----------
    length : int
        Centres kept per track (at least 2 to draw a line).

    Examples
    --------
    >>> from livetrack.types import Track, TrackState
    >>> trails = Trails(length=3)
    >>> for x in range(5):
    ...     box = np.array([x, 0, x + 2, 2], np.float32)
    ...     _ = trails.update([Track(7, TrackState.TRACKING, box, np.zeros(2, np.float32))])
    >>> [p[0] for p in trails[7]]
    [3.0, 4.0, 5.0]
    """

    def __init__(self, length: int = DEFAULT_TRAIL_LENGTH) -> None:
        if int(length) < 1:
            raise ValueError(f"Trails: length={length} must be at least 1")
        self.length = int(length)
        self._points: dict[int, deque[Point]] = {}
        self._last_seen: dict[int, int] = {}
        self._step = 0

    def update(self, tracks: Iterable[Track]) -> Trails:
        """Append the centre of each track's box and forget tracks gone ``length`` updates."""
        self._step += 1
        for t in tracks:
            if t.state is TrackState.DELETED:
                continue
            x1, y1, x2, y2 = (float(v) for v in t.xyxy)
            pts = self._points.get(t.id)
            if pts is None:
                pts = self._points[t.id] = deque(maxlen=self.length)
            pts.append((0.5 * (x1 + x2), 0.5 * (y1 + y2)))
            self._last_seen[t.id] = self._step
        stale = [i for i, s in self._last_seen.items() if self._step - s >= self.length]
        for i in stale:
            del self._points[i], self._last_seen[i]
        return self

    def __getitem__(self, track_id: int) -> list[Point]:
        return list(self._points.get(track_id, ()))

    def __contains__(self, track_id: object) -> bool:
        return track_id in self._points

    def __len__(self) -> int:
        return len(self._points)

    def as_dict(self) -> dict[int, list[Point]]:
        """Every kept trail, ``track id -> [(x, y), ...]`` oldest first."""
        return {i: list(p) for i, p in self._points.items()}


def _dashed_rectangle(
    image: np.ndarray, p1: tuple[int, int], p2: tuple[int, int], colour: tuple[int, int, int],
    thickness: int, dash: int = 6,
) -> None:
    """Draw a dashed rectangle in place (dash and gap ``dash`` pixels long)."""
    (x1, y1), (x2, y2) = p1, p2
    edges = (((x1, y1), (x2, y1)), ((x2, y1), (x2, y2)), ((x2, y2), (x1, y2)), ((x1, y2), (x1, y1)))
    for (ax, ay), (bx, by) in edges:
        length = max(abs(bx - ax), abs(by - ay))
        for s in range(0, length + 1, 2 * dash):
            e = min(s + dash, length)
            f0, f1 = s / max(length, 1), e / max(length, 1)
            q0 = (int(round(ax + (bx - ax) * f0)), int(round(ay + (by - ay) * f0)))
            q1 = (int(round(ax + (bx - ax) * f1)), int(round(ay + (by - ay) * f1)))
            cv2.line(image, q0, q1, colour, thickness, cv2.LINE_AA)


def draw_tracks(
    image: np.ndarray,
    tracks: Sequence[Track],
    trails: Trails | Mapping[int, Sequence[Point]] | None = None,
    *,
    thickness: int = 2,
    labels: bool = True,
) -> np.ndarray:
    """Draw track boxes, ids and trails; returns a new BGR image.

    Parameters
    ----------
    image : np.ndarray
        ``H x W x 3`` uint8 BGR or ``H x W`` gray frame (not modified).
    tracks : sequence of Track
        The tracks of this frame.  ``DELETED`` tracks are not drawn.
    trails : Trails or mapping, optional
        Past centres per track id (oldest first), drawn as a polyline in the
        track's colour for the tracks in ``tracks``.
    thickness : int
        Line width of ``TRACKING`` boxes; ``LOCKING`` boxes use 1 pixel and
        ``RECOVERY`` boxes are dashed.
    labels : bool
        Write ``#id`` above each box (with ``?`` while ``LOCKING`` and ``~``
        while ``RECOVERY``).

    Returns
    -------
    np.ndarray
        The annotated copy.
    """
    out = image.copy() if image.ndim == 3 else cv2.cvtColor(image, cv2.COLOR_GRAY2BGR)
    for t in tracks:
        if t.state is TrackState.DELETED:
            continue
        colour = color_for(t.id)
        pts = trails[t.id] if trails is not None and t.id in trails else ()
        if len(pts) >= 2:
            poly = np.round(np.asarray(pts, np.float64)).astype(np.int32).reshape(-1, 1, 2)
            cv2.polylines(out, [poly], False, colour, 1, cv2.LINE_AA)
        x1, y1, x2, y2 = (int(v) for v in np.round(np.asarray(t.xyxy, np.float64)))
        if t.state is TrackState.RECOVERY:
            _dashed_rectangle(out, (x1, y1), (x2, y2), colour, max(1, thickness - 1))
            mark = "~"
        elif t.state is TrackState.LOCKING:
            cv2.rectangle(out, (x1, y1), (x2, y2), colour, 1)
            mark = "?"
        else:
            cv2.rectangle(out, (x1, y1), (x2, y2), colour, thickness)
            mark = ""
        if labels:
            text = f"#{t.id}{mark}"
            org = (x1, max(10, y1 - 3))
            cv2.putText(out, text, org, cv2.FONT_HERSHEY_SIMPLEX, 0.4, (0, 0, 0), 3, cv2.LINE_AA)
            cv2.putText(out, text, org, cv2.FONT_HERSHEY_SIMPLEX, 0.4, colour, 1, cv2.LINE_AA)
    return out
