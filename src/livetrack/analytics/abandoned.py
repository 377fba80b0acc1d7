"""Abandoned and removed objects: static foreground found by a dual background.

Two backgrounds learn the scene at different speeds (Porikli, Ivanov & Haga,
"Robust abandoned object detection using dual foregrounds", EURASIP Journal on
Advances in Signal Processing, 2008): a *long-term* model that takes minutes to
accept a change and a *short-term* model that accepts it within a second or
two.  A pixel that the long-term model calls foreground and the short-term
model calls background is *static foreground*: something that was not there
long ago and has not moved lately.  A per-pixel evidence counter grows while a
pixel is static foreground and decays otherwise; connected regions whose
evidence lasted ``seconds`` become alarms.

An alarm is an **abandoned** object when the current frame has stronger edges
along the region's boundary than the long-term background (an object is now
there), and a **removed** object when the background's edges are the stronger
(something that was there is gone): the edge-energy test of Tian, Feris &
Hampapur, "Robust and efficient foreground analysis for real-time video
surveillance", CVPR 2005.  A region that is a person standing still (a track
of one of ``person_classes`` whose box matches the region) is not an alarm —
the stationary-object analytics reports those; any other static object is (a
bag, a parcel, and by this definition a parked car too).  The owner of an
abandoned object is the track that overlapped the region most in the seconds
before the region became static.

The step keeps its own two models (running Gaussians, :mod:`livetrack.motion.running_gaussian`)
at a working width, independent of the pipeline's detector: the default Kestrel
detector absorbs a stopped object within 100-200 frames (its conservative
update), which is what a tracker wants and what this analysis must not rely on.
Events: ``abandoned`` / ``removed`` with phase ``start`` (data: ``box``,
``area``, ``static_s``, ``owner``, ``edge_ratio``) and ``end`` when the region
is gone for ``clear_s`` seconds.
"""

from __future__ import annotations

from collections import deque
from dataclasses import dataclass

import cv2
import numpy as np

from livetrack.errors import ConfigError
from livetrack.motion.running_gaussian import RunningGaussian
from livetrack.types import Event, FrameResult, TrackState

__all__ = ["AbandonedConfig", "AbandonedObjects"]


@dataclass(frozen=True)
class AbandonedConfig:
    """Parameters of :class:`AbandonedObjects`.

    Parameters
    ----------
    seconds : float
        A region must be static foreground this long to raise an alarm.
    min_area : float
        Smallest region, in frame pixels.
    max_area_fraction : float
        Largest region, as a fraction of the frame (a lighting change is not an object).
    long_rate : float
        Learning rate of the long-term background (frames; ``1 / long_rate`` is its
        memory).
    short_rate : float
        Learning rate of the short-term background; it also learns over foreground.
    width : int
        Working width of both models (frames are downscaled to it).
    decay : float
        Evidence lost per frame that is not static foreground (gained: 1).
    clear_s : float
        An alarm ends once its region has been gone this long.
    owner_s : float
        How far back the owner is looked for before the region became static.
    match_iou : float
        IoU above which a region is a stopped tracked object, not an alarm.
    person_classes : tuple of int
        Classes of tracks that are never abandoned objects themselves (people).
    color : bool
        Model colour; by default grey levels, three times cheaper (a left object
        rarely matches the ground in brightness as well as in hue).
    """

    seconds: float = 10.0
    min_area: float = 40.0
    max_area_fraction: float = 0.25
    long_rate: float = 0.0005
    short_rate: float = 0.03
    width: int = 320
    decay: float = 4.0
    clear_s: float = 2.0
    owner_s: float = 3.0
    match_iou: float = 0.4
    person_classes: tuple[int, ...] = ()
    color: bool = False

    def __post_init__(self) -> None:
        checks = [
            (self.seconds > 0, f"seconds={self.seconds} must be > 0"),
            (self.min_area >= 1, f"min_area={self.min_area} must be >= 1 pixel"),
            (0 < self.max_area_fraction <= 1,
             f"max_area_fraction={self.max_area_fraction} must be in (0, 1]"),
            (0 < self.long_rate < self.short_rate <= 1,
             f"need 0 < long_rate < short_rate <= 1, got {self.long_rate}, {self.short_rate}"),
            (self.width >= 32, f"width={self.width} must be >= 32"),
            (self.decay >= 0, f"decay={self.decay} must be >= 0"),
            (self.clear_s >= 0, f"clear_s={self.clear_s} must be >= 0"),
            (self.owner_s >= 0, f"owner_s={self.owner_s} must be >= 0"),
            (0 < self.match_iou <= 1, f"match_iou={self.match_iou} must be in (0, 1]"),
        ]
        for ok, message in checks:
            if not ok:
                raise ConfigError(f"abandoned objects: {message}")


@dataclass
class _Alarm:
    id: int
    kind: str
    box: np.ndarray  # frame pixels
    start_frame: int
    last_seen: float
    owner: int


def _iou(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """IoU of box ``a`` (4,) with boxes ``b`` (N, 4)."""
    if not len(b):
        return np.zeros(0)
    iw = np.clip(np.minimum(a[2], b[:, 2]) - np.maximum(a[0], b[:, 0]), 0, None)
    ih = np.clip(np.minimum(a[3], b[:, 3]) - np.maximum(a[1], b[:, 1]), 0, None)
    inter = iw * ih
    union = (a[2] - a[0]) * (a[3] - a[1]) + (b[:, 2] - b[:, 0]) * (b[:, 3] - b[:, 1]) - inter
    return inter / np.maximum(union, 1e-9)


def _edge_energy(gray: np.ndarray, ring: np.ndarray) -> float:
    """Mean gradient magnitude of ``gray`` over the pixels of ``ring``."""
    gx = cv2.Sobel(gray, cv2.CV_32F, 1, 0, ksize=3)
    gy = cv2.Sobel(gray, cv2.CV_32F, 0, 1, ksize=3)
    mag = cv2.magnitude(gx, gy)
    return float(mag[ring].mean()) if ring.any() else 0.0


class AbandonedObjects:
    """Pipeline analytics step: abandoned and removed objects (see the module docstring).

    Parameters
    ----------
    config : AbandonedConfig, optional
        The parameters (defaults when omitted).

    Attributes
    ----------
    evidence : np.ndarray or None
        Per-pixel static-foreground evidence at the working size (frames).
    """

    def __init__(self, config: AbandonedConfig | None = None) -> None:
        self.config = config or AbandonedConfig()
        c = self.config
        # no median filter on the masks: the evidence integrates over seconds, and the
        # regions are cleaned by a closing (~0.8 ms per model at 320x240 in grey levels)
        self.long = RunningGaussian(alpha=c.long_rate, foreground_rate=0.05, warmup=25,
                                    median_size=0)
        self.short = RunningGaussian(alpha=c.short_rate, foreground_rate=1.0, warmup=25,
                                     median_size=0)
        self.evidence: np.ndarray | None = None
        self._alarms: list[_Alarm] = []
        self._next_id = 1
        self._scale = 1.0
        self._size: tuple[int, int] | None = None
        self._history: deque[tuple[float, np.ndarray, np.ndarray]] = deque()
        self._stopped: dict[int, tuple[np.ndarray, float]] = {}  # track id -> box, last time
        self._last_t: float | None = None
        self._dt = 1 / 25.0

    def _small(self, image: np.ndarray) -> np.ndarray:
        h, w = image.shape[:2]
        if self._size is None:
            self._scale = min(1.0, self.config.width / w)
            self._size = (max(1, round(w * self._scale)), max(1, round(h * self._scale)))
        if not self.config.color and image.ndim == 3:
            image = cv2.cvtColor(image, cv2.COLOR_BGR2GRAY)
        if self._scale == 1.0:
            return image
        return cv2.resize(image, self._size, interpolation=cv2.INTER_AREA)

    def _remember_tracks(self, t: float, result: FrameResult) -> None:
        tracks = result.tracks[~result.tracks.in_state(TrackState.LOCKING, TrackState.DELETED)]
        self._history.append((t, tracks.xyxy.copy(), tracks.id.copy()))
        while self._history and t - self._history[0][0] > self.config.owner_s + self.config.seconds:
            self._history.popleft()
        # people standing still: their latest box (kept a while after their track ends)
        people = tracks[np.isin(tracks.class_id, self.config.person_classes)]
        for tid, box, vel in zip(people.id.tolist(), people.xyxy, people.velocity, strict=True):
            size = max(1.0, float(np.sqrt(max((box[2] - box[0]) * (box[3] - box[1]), 1.0))))
            if float(np.hypot(*vel)) < 0.05 * size:
                self._stopped[tid] = (box.copy(), t)
            else:
                self._stopped.pop(tid, None)
        horizon = self.config.seconds + self.config.clear_s
        for tid in [k for k, (_, seen) in self._stopped.items() if t - seen > horizon]:
            del self._stopped[tid]

    def _owner(self, box: np.ndarray, since: float) -> int:
        """The track overlapping ``box`` most in the window before ``since``."""
        best, owner = 0.0, -1
        for t, boxes, ids in self._history:
            if t > since or since - t > self.config.owner_s + self.config.seconds:
                continue
            iw = np.clip(np.minimum(box[2], boxes[:, 2]) - np.maximum(box[0], boxes[:, 0]), 0, None)
            ih = np.clip(np.minimum(box[3], boxes[:, 3]) - np.maximum(box[1], boxes[:, 1]), 0, None)
            cover = iw * ih / max((box[2] - box[0]) * (box[3] - box[1]), 1e-9)
            if len(cover) and cover.max() > best:
                best, owner = float(cover.max()), int(ids[int(np.argmax(cover))])
        return owner

    def update(self, result: FrameResult) -> list[Event]:
        """Update both backgrounds and the evidence; events for new and cleared alarms."""
        c = self.config
        frame = result.frame
        t = float(frame.timestamp)
        if self._last_t is not None and t > self._last_t:
            self._dt = 0.9 * self._dt + 0.1 * (t - self._last_t)
        self._last_t = t
        self._remember_tracks(t, result)
        small = self._small(frame.image)
        fl = self.long.apply(small) == 255
        fs = self.short.apply(small) == 255
        static = fl & ~fs
        if self.evidence is None:
            self.evidence = np.zeros(static.shape, np.float32)
        ev = self.evidence
        ev += static
        ev -= (~static) * np.float32(c.decay)
        np.clip(ev, 0, None, out=ev)
        need = c.seconds / max(self._dt, 1e-6)
        np.minimum(ev, need * 1.5, out=ev)
        events: list[Event] = []
        regions = self._regions(ev >= need, frame.image.shape)
        matched: set[int] = set()
        for box, mask in regions:
            hit = next((a for a in self._alarms if _iou(a.box, box[None])[0] > 0.3), None)
            if hit is not None:
                hit.last_seen = t
                matched.add(hit.id)
                continue
            if self._is_stopped_track(box):
                continue
            kind, ratio = self._classify(small, mask)
            since = t - c.seconds
            owner = self._owner(box, since) if kind == "abandoned" else -1
            alarm = _Alarm(self._next_id, kind, box, frame.index, t, owner)
            self._next_id += 1
            self._alarms.append(alarm)
            matched.add(alarm.id)
            events.append(Event(kind, frame.index, t, owner, {
                "alarm": alarm.id, "box": [round(float(v), 1) for v in box],
                "area": round(float((box[2] - box[0]) * (box[3] - box[1])), 1),
                "static_s": round(float(c.seconds), 2), "owner": owner,
                "edge_ratio": round(ratio, 3)}, phase="start"))
        for alarm in list(self._alarms):
            if alarm.id not in matched and t - alarm.last_seen >= c.clear_s:
                self._alarms.remove(alarm)
                events.append(self._end(alarm, frame.index, t, "gone"))
        result.extras["abandoned"] = [
            {"alarm": a.id, "kind": a.kind, "box": a.box.tolist(), "owner": a.owner}
            for a in self._alarms
        ]
        return events

    def _end(self, alarm: _Alarm, index: int, t: float, reason: str) -> Event:
        return Event(alarm.kind, index, t, alarm.owner, {
            "alarm": alarm.id, "box": [round(float(v), 1) for v in alarm.box],
            "owner": alarm.owner, "reason": reason}, phase="end")

    def finish(self, frame) -> list[Event]:
        """End every open alarm at the end of the stream."""
        if frame is None:
            return []
        out = [self._end(a, frame.index, float(frame.timestamp), "end_of_stream")
               for a in self._alarms]
        self._alarms.clear()
        return out

    def _regions(self, static: np.ndarray, shape: tuple[int, ...]):
        """Connected static regions in frame pixels, within the size limits."""
        c = self.config
        mask = static.astype(np.uint8)
        mask = cv2.morphologyEx(mask, cv2.MORPH_OPEN, np.ones((2, 2), np.uint8))
        mask = cv2.morphologyEx(mask, cv2.MORPH_CLOSE, np.ones((3, 3), np.uint8))
        n, labels, stats, _ = cv2.connectedComponentsWithStats(mask, connectivity=8)
        h, w = shape[:2]
        inv = 1.0 / self._scale
        out = []
        for k in range(1, n):
            x, y, bw, bh, area = stats[k]
            frame_area = area * inv * inv
            if frame_area < c.min_area or frame_area > c.max_area_fraction * w * h:
                continue
            box = np.array([x * inv, y * inv, (x + bw) * inv, (y + bh) * inv], np.float64)
            out.append((box, labels == k))
        return out

    def _is_stopped_track(self, box: np.ndarray) -> bool:
        """The region is a tracked person standing still, not an alarm."""
        if not self._stopped:
            return False
        boxes = np.stack([b for b, _ in self._stopped.values()])
        return bool((_iou(box, boxes) >= self.config.match_iou).any())

    def _classify(self, small: np.ndarray, mask: np.ndarray) -> tuple[str, float]:
        """``("abandoned" | "removed", edge ratio)`` from edges on the region's boundary."""
        gray = cv2.cvtColor(small, cv2.COLOR_BGR2GRAY) if small.ndim == 3 else small
        bg = self.long.background()
        bg_gray = cv2.cvtColor(bg, cv2.COLOR_BGR2GRAY) if bg.ndim == 3 else bg
        m = mask.astype(np.uint8)
        ring = (cv2.dilate(m, np.ones((3, 3), np.uint8)) - cv2.erode(m, np.ones((3, 3), np.uint8))) > 0
        now, before = _edge_energy(gray, ring), _edge_energy(bg_gray, ring)
        ratio = now / max(before, 1e-6)
        return ("abandoned" if ratio >= 1.0 else "removed"), ratio
