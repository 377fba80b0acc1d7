"""Drawing: boxes, masks, track ids, trails, labels and captions onto frames, in one place.

Two layers, following the annotator convention of supervision
(``annotate(scene, ...) -> scene``):

- **Functions** that take the data itself: :func:`draw_detections`
  (:class:`~livetrack.types.Detections`), :func:`draw_tracks`
  (:class:`~livetrack.types.Tracks`, with :class:`Trails`), :func:`overlay_mask`,
  :func:`draw_label`, :func:`draw_caption`.  They return a new image (except
  :func:`draw_caption` and :func:`draw_label`, which draw in place).
- **Annotators**, one per layer, that read a :class:`~livetrack.types.FrameResult`
  and draw onto a scene in place: :class:`MaskAnnotator`,
  :class:`DetectionAnnotator`, :class:`TrackAnnotator`, :class:`LabelAnnotator`,
  :class:`CaptionAnnotator`.  The annotated-video sink and the dashboard stack
  them, so each layer can be switched on and off.

A track's colour is fixed by its id (or by its state, for the single-target
view); its lifecycle state (seed thesis, section 3.2) sets the line style: solid
while ``TRACKING``, thin while ``LOCKING`` (tentative), dashed while
``RECOVERY`` (coasting on its prediction).  This module implements no paper.
"""

from __future__ import annotations

from collections import deque
from collections.abc import Callable, Iterable, Mapping, Sequence
from typing import Protocol, runtime_checkable

import cv2
import numpy as np

from livetrack.types import Detections, FrameResult, Track, Tracks, TrackState

#: distinct BGR colours for class ids / track ids
PALETTE = np.array(
    [
        (56, 56, 255), (151, 157, 255), (31, 112, 255), (29, 178, 255), (49, 210, 207),
        (10, 249, 72), (23, 204, 146), (134, 219, 61), (52, 147, 26), (187, 212, 0),
        (168, 153, 44), (255, 194, 0), (147, 69, 52), (255, 115, 100), (236, 24, 0),
        (255, 56, 132), (133, 0, 82), (255, 56, 203), (200, 149, 255), (199, 55, 255),
    ],
    dtype=np.uint8,
)
#: BGR colours by state for the single-target view
STATE_COLOURS: dict[TrackState, tuple[int, int, int]] = {
    TrackState.TRACKING: (60, 220, 60),
    TrackState.RECOVERY: (0, 165, 255),
    TrackState.LOCKING: (200, 200, 200),
    TrackState.DELETED: (40, 40, 230),
}
#: centres kept per track by default (a bit over one second at 25 fps)
DEFAULT_TRAIL_LENGTH = 30
#: colour of raw detection boxes under the tracks
DETECTION_GREY = (200, 200, 200)

Point = tuple[float, float]


def color_for(key: int) -> tuple[int, int, int]:
    """A stable BGR colour for an integer key."""
    c = PALETTE[int(key) % len(PALETTE)]
    return int(c[0]), int(c[1]), int(c[2])


def as_bgr_copy(image: np.ndarray) -> np.ndarray:
    """A BGR copy of ``image`` to draw on (gray is converted)."""
    return image.copy() if image.ndim == 3 else cv2.cvtColor(image, cv2.COLOR_GRAY2BGR)


# --------------------------------------------------------------------------- functions


def overlay_mask(image: np.ndarray, mask: np.ndarray, alpha: float = 0.45) -> np.ndarray:
    """Tint foreground pixels (255) red and shadow pixels (127) blue; returns a new image."""
    out = as_bgr_copy(image)
    _tint(out, mask, alpha)
    return out


def _tint(out: np.ndarray, mask: np.ndarray, alpha: float) -> None:
    for value, colour in ((255, (0, 0, 255)), (127, (255, 96, 0))):
        sel = mask == value
        if sel.any():
            out[sel] = ((1 - alpha) * out[sel] + alpha * np.array(colour)).astype(np.uint8)


def _detections_in_place(out: np.ndarray, detections: Detections,
                         labels: Sequence[str] | None, thickness: int,
                         colour: tuple[int, int, int] | None) -> None:
    for i, (x1, y1, x2, y2) in enumerate(np.round(detections.xyxy).astype(int)):
        c = colour or color_for(int(detections.class_id[i]))
        cv2.rectangle(out, (x1, y1), (x2, y2), c, thickness)
        if labels is not None:
            cv2.putText(out, labels[i], (x1, max(10, y1 - 3)), cv2.FONT_HERSHEY_SIMPLEX, 0.4, c, 1,
                        cv2.LINE_AA)


def draw_detections(
    image: np.ndarray,
    detections: Detections,
    labels: Sequence[str] | None = None,
    thickness: int = 2,
    colour: tuple[int, int, int] | None = None,
) -> np.ndarray:
    """Draw boxes (coloured by class id, or all in ``colour``) and optional labels; new image."""
    out = as_bgr_copy(image)
    _detections_in_place(out, detections, labels, thickness, colour)
    return out


def draw_caption(image: np.ndarray, text: str) -> np.ndarray:
    """Write ``text`` in the top-left corner on a dark band (in place) and return the image."""
    cv2.rectangle(image, (0, 0), (min(image.shape[1], 8 + 7 * len(text)), 16), (0, 0, 0), -1)
    cv2.putText(image, text, (4, 12), cv2.FONT_HERSHEY_SIMPLEX, 0.4, (255, 255, 255), 1, cv2.LINE_AA)
    return image


def draw_label(image: np.ndarray, box: np.ndarray, text: str,
               colour: tuple[int, int, int]) -> np.ndarray:
    """A box in ``colour`` with ``text`` on a filled band above it (in place); returns the image."""
    x1, y1, x2, y2 = (int(round(float(v))) for v in box)
    cv2.rectangle(image, (x1, y1), (x2, y2), colour, 2)
    (tw, th), _ = cv2.getTextSize(text, cv2.FONT_HERSHEY_SIMPLEX, 0.5, 1)
    ty = max(y1 - 4, th + 4)
    cv2.rectangle(image, (x1, ty - th - 4), (x1 + tw + 4, ty + 2), colour, -1)
    cv2.putText(image, text, (x1 + 2, ty - 2), cv2.FONT_HERSHEY_SIMPLEX, 0.5, (0, 0, 0), 1,
                cv2.LINE_AA)
    return image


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
    >>> trails = Trails(length=3)
    >>> for x in range(5):
    ...     box = np.array([x, 0, x + 2, 2], np.float32)
    ...     _ = trails.update([Track(7, TrackState.TRACKING, box, np.zeros(2, np.float32))])
    >>> [p[0] for p in trails[7]]
    [3.0, 4.0, 5.0]
    """

    def __init__(self, length: int = DEFAULT_TRAIL_LENGTH) -> None:
        from livetrack.errors import ConfigError

        if int(length) < 1:
            raise ConfigError(f"Trails: length={length} must be at least 1")
        self.length = int(length)
        self._points: dict[int, deque[Point]] = {}
        self._last_seen: dict[int, int] = {}
        self._step = 0

    def update(self, tracks: Tracks | Iterable[Track]) -> Trails:
        """Append the centre of each track's box and forget tracks gone ``length`` updates."""
        self._step += 1
        if isinstance(tracks, Tracks):
            keep = ~tracks.in_state(TrackState.DELETED)
            items = zip(tracks.id[keep].tolist(), tracks.centre[keep].tolist(), strict=True)
        else:
            items = ((t.id, (0.5 * float(t.xyxy[0] + t.xyxy[2]), 0.5 * float(t.xyxy[1] + t.xyxy[3])))
                     for t in tracks if t.state is not TrackState.DELETED)
        for tid, (cx, cy) in items:
            pts = self._points.get(tid)
            if pts is None:
                pts = self._points[tid] = deque(maxlen=self.length)
            pts.append((float(cx), float(cy)))
            self._last_seen[tid] = self._step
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


def _tracks_in_place(out: np.ndarray, tracks: Tracks | Sequence[Track],
                     trails: Trails | Mapping[int, Sequence[Point]] | None, thickness: int,
                     labels: bool, colour_by: str) -> None:
    for t in tracks:
        if t.state is TrackState.DELETED:
            continue
        colour = STATE_COLOURS[t.state] if colour_by == "state" else color_for(t.id)
        pts = trails[t.id] if trails is not None and t.id in trails else ()
        if len(pts) >= 2:
            poly = np.round(np.asarray(pts, np.float64)).astype(np.int32).reshape(-1, 1, 2)
            cv2.polylines(out, [poly], False, colour, 1, cv2.LINE_AA)
        b = np.asarray(t.xyxy, np.float64)
        if not (np.all(np.isfinite(b)) and b[2] > b[0] and b[3] > b[1]):
            continue
        x1, y1, x2, y2 = (int(v) for v in np.round(b))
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


def draw_tracks(
    image: np.ndarray,
    tracks: Tracks | Sequence[Track],
    trails: Trails | Mapping[int, Sequence[Point]] | None = None,
    *,
    thickness: int = 2,
    labels: bool = True,
    colour_by: str = "id",
) -> np.ndarray:
    """Draw track boxes, ids and trails; returns a new BGR image.

    Parameters
    ----------
    image : np.ndarray
        ``H x W x 3`` uint8 BGR or ``H x W`` gray frame (not modified).
    tracks : Tracks or sequence of Track
        The tracks of this frame.  ``DELETED`` tracks and empty boxes are not drawn.
    trails : Trails or mapping, optional
        Past centres per track id (oldest first), drawn as a polyline in the
        track's colour for the tracks in ``tracks``.
    thickness : int
        Line width of ``TRACKING`` boxes; ``LOCKING`` boxes use 1 pixel and
        ``RECOVERY`` boxes are dashed.
    labels : bool
        Write ``#id`` above each box (with ``?`` while ``LOCKING`` and ``~``
        while ``RECOVERY``).
    colour_by : str
        ``"id"`` (a colour per track) or ``"state"`` (:data:`STATE_COLOURS`).

    Returns
    -------
    np.ndarray
        The annotated copy.
    """
    out = as_bgr_copy(image)
    _tracks_in_place(out, tracks, trails, thickness, labels, colour_by)
    return out


# --------------------------------------------------------------------------- annotators


@runtime_checkable
class Annotator(Protocol):
    """One drawing layer: ``annotate(scene, result) -> scene``, drawing in place on ``scene``."""

    def annotate(self, scene: np.ndarray, result: FrameResult) -> np.ndarray: ...


class MaskAnnotator:
    """The detector's foreground (red) and shadow (blue) pixels, tinted.

    Parameters
    ----------
    alpha : float
        Opacity of the tint.
    """

    def __init__(self, alpha: float = 0.45) -> None:
        self.alpha = float(alpha)

    def annotate(self, scene: np.ndarray, result: FrameResult) -> np.ndarray:
        mask = result.full_mask()
        if mask is not None:
            _tint(scene, mask, self.alpha)
        return scene


class DetectionAnnotator:
    """Detection boxes: thin grey under tracks, or coloured by class with names.

    Parameters
    ----------
    thickness : int
        Line width.
    colour : tuple or None
        One BGR colour for every box (default grey); ``None`` colours by class.
    class_names : sequence of str, optional
        Names written above each box, indexed by class id.
    """

    def __init__(self, thickness: int = 1, colour: tuple[int, int, int] | None = DETECTION_GREY,
                 class_names: Sequence[str] | None = None) -> None:
        self.thickness = int(thickness)
        self.colour = colour
        self.class_names = list(class_names) if class_names is not None else None

    def annotate(self, scene: np.ndarray, result: FrameResult) -> np.ndarray:
        d = result.detections
        if len(d):
            names = None
            if self.class_names is not None:
                names = [self.class_names[k] if 0 <= k < len(self.class_names) else str(k)
                         for k in d.class_id.tolist()]
            _detections_in_place(scene, d, names, self.thickness, self.colour)
        return scene


class TrackAnnotator:
    """Track boxes (style by state), ids and trails; keeps its own :class:`Trails`.

    Parameters
    ----------
    trail_length : int
        Centres kept per track (0: no trails).
    thickness : int
        Line width of matched tracks.
    labels : bool
        Write ``#id``.
    colour_by : str
        ``"id"`` or ``"state"`` (the single-target view).
    """

    def __init__(self, trail_length: int = DEFAULT_TRAIL_LENGTH, thickness: int = 2,
                 labels: bool = True, colour_by: str = "id") -> None:
        self.trails = Trails(trail_length) if trail_length else None
        self.thickness = int(thickness)
        self.labels = bool(labels)
        self.colour_by = colour_by

    def annotate(self, scene: np.ndarray, result: FrameResult) -> np.ndarray:
        if self.trails is not None:
            self.trails.update(result.tracks)
        _tracks_in_place(scene, result.tracks, self.trails, self.thickness, self.labels,
                         self.colour_by)
        return scene


class LabelAnnotator:
    """Per-track labels that a stage put in ``result.extras[key]``.

    ``result.extras[key]`` maps a track id to ``(text, (b, g, r))``; each such
    track's box is drawn in that colour with the text on a band above it (the
    liveness monitor's ``#3 real 0.91``, say).

    Parameters
    ----------
    key : str
        The extras entry to read.
    """

    def __init__(self, key: str = "labels") -> None:
        self.key = key

    def annotate(self, scene: np.ndarray, result: FrameResult) -> np.ndarray:
        labels = result.extras.get(self.key) or {}
        if labels:
            for t in result.tracks:
                if t.id in labels:
                    text, colour = labels[t.id]
                    draw_label(scene, t.xyxy, text, colour)
        return scene


class CaptionAnnotator:
    """A caption in the top-left corner.

    Parameters
    ----------
    text : str or callable
        A fixed head followed by ``frame N  tracks T  det D``, or a function
        ``f(result) -> str`` giving the whole caption.
    """

    def __init__(self, text: str | Callable[[FrameResult], str] = "") -> None:
        self.text = text

    def annotate(self, scene: np.ndarray, result: FrameResult) -> np.ndarray:
        if callable(self.text):
            caption = self.text(result)
        else:
            n_live = int((~result.tracks.in_state(TrackState.DELETED)).sum())
            head = f"{self.text}  " if self.text else ""
            caption = (f"{head}frame {result.frame.index + 1}  tracks {n_live}  "
                       f"det {len(result.detections)}")
        return draw_caption(scene, caption)


def render(result: FrameResult, annotators: Sequence[Annotator]) -> np.ndarray:
    """A BGR copy of the frame with every annotator applied in order."""
    scene = as_bgr_copy(result.frame.image)
    for a in annotators:
        scene = a.annotate(scene, result)
    return scene


__all__ = [
    "DEFAULT_TRAIL_LENGTH",
    "PALETTE",
    "STATE_COLOURS",
    "Annotator",
    "CaptionAnnotator",
    "DetectionAnnotator",
    "LabelAnnotator",
    "MaskAnnotator",
    "TrackAnnotator",
    "Trails",
    "as_bgr_copy",
    "color_for",
    "draw_caption",
    "draw_detections",
    "draw_label",
    "draw_tracks",
    "overlay_mask",
    "render",
]
