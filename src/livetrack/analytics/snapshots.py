"""Snapshots: each event gets a JPEG of its object, the best view of the track so far.

The last analytics step of a pipeline.  For every reported track it keeps the
crop of its best frame — the largest box seen while TRACKING, weighted by the
track's score, so a partly hidden or coasting view never replaces a good one —
and when a step before it emits an event for that track (a zone entered, a line
crossed, a car speeding), it writes that crop as a JPEG under the output folder
(atomically: a temporary name, then a rename) and puts its path, relative to
the folder, in the event's ``data["snapshot"]``.  Events without a track (an
abandoned-object alarm names its region) get a crop of the region in the
current frame.  Memory is one crop per live track; crops of ended tracks are
dropped.  This module implements no paper.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np

from livetrack.io.files import atomic_write_image, ensure_dir
from livetrack.types import TRACK_ENDED, Event, FrameResult, TrackState

__all__ = ["Snapshots"]

#: event kinds that get no snapshot (the track's own lifecycle)
_LIFECYCLE = {"track_started", "track_lost", "track_recovered", TRACK_ENDED}


@dataclass
class _Best:
    quality: float
    crop: np.ndarray


class Snapshots:
    """Pipeline analytics step that attaches a snapshot JPEG to every event of a track.

    Parameters
    ----------
    folder : str or Path
        The output folder; snapshots go to ``folder/subdir/``.
    subdir : str
        Sub-folder for the JPEGs (``"snapshots"``); a camera name is appended when
        the event has one.
    margin : float
        Context around the box, as a fraction of its size on each side.
    quality : int
        JPEG quality (0-100).
    kinds : set of str, optional
        Only these event kinds get a snapshot (default: every kind except the
        track lifecycle).
    """

    def __init__(self, folder: str | Path, subdir: str = "snapshots", margin: float = 0.15,
                 quality: int = 90, kinds: set[str] | None = None) -> None:
        self.folder = ensure_dir(folder)
        self.subdir = subdir
        self.margin = float(margin)
        self.params = [1, int(quality)]  # cv2.IMWRITE_JPEG_QUALITY
        self.kinds = kinds
        self._best: dict[int, _Best] = {}
        self.written = 0

    def _crop(self, image: np.ndarray, box: np.ndarray) -> np.ndarray | None:
        h, w = image.shape[:2]
        x1, y1, x2, y2 = (float(v) for v in box)
        mx, my = self.margin * (x2 - x1), self.margin * (y2 - y1)
        a = max(0, int(np.floor(x1 - mx)))
        b = max(0, int(np.floor(y1 - my)))
        c = min(w, int(np.ceil(x2 + mx)))
        d = min(h, int(np.ceil(y2 + my)))
        if c - a < 2 or d - b < 2:
            return None
        return image[b:d, a:c].copy()

    def update(self, result: FrameResult) -> list[Event]:
        """Keep the best crop of each track; write the snapshots this frame's events need."""
        image = result.frame.image
        tracks = result.tracks
        good = tracks.in_state(TrackState.TRACKING)
        if good.any():
            wh = tracks.xyxy[:, 2:] - tracks.xyxy[:, :2]
            quality = wh[:, 0] * wh[:, 1] * np.maximum(tracks.score, 0.05)
            for i in np.flatnonzero(good).tolist():
                tid = int(tracks.id[i])
                best = self._best.get(tid)
                if best is None or quality[i] > best.quality:
                    crop = self._crop(image, tracks.xyxy[i])
                    if crop is not None:
                        self._best[tid] = _Best(float(quality[i]), crop)
        for e in result.events:
            if e.kind in _LIFECYCLE or (self.kinds is not None and e.kind not in self.kinds):
                continue
            if "snapshot" in e.data:
                continue
            crop = None
            best = self._best.get(e.track_id)
            if best is not None and e.kind not in ("abandoned", "removed"):
                crop = best.crop
            elif "box" in e.data:
                crop = self._crop(image, np.asarray(e.data["box"], np.float64))
            if crop is None:
                continue
            folder = Path(self.subdir) / e.camera if e.camera else Path(self.subdir)
            name = f"{e.kind}_{e.phase}_{e.frame + 1:06d}_t{e.track_id}.jpg"
            atomic_write_image(self.folder / folder / name, crop, "snapshot", self.params)
            e.data["snapshot"] = str(folder / name)
            self.written += 1
        for e in result.events:
            if e.kind == TRACK_ENDED:
                self._best.pop(e.track_id, None)
        return []
