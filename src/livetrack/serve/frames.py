"""JPEG frames for viewers: downscaled, encoded once per size and shared by every client.

One job: turn a camera's newest :class:`~livetrack.serve.camera.LiveFrame`
into the bytes a viewer receives — the plain frame or the motion mask for the
WebSocket (the page draws the overlays itself), or the frame with overlays
drawn by the server (MJPEG and ``latest.jpg``, for VLC, curl and ``<img>``).
Encodings are cached per (camera, frame, kind, height), so four clients that
watch one camera at one size cost one encoding.  Called from worker threads
(OpenCV releases the GIL while it encodes).  This module implements no paper.
"""

from __future__ import annotations

import struct
import threading
from collections import OrderedDict
from typing import Any

import cv2
import numpy as np

from livetrack.serve.camera import LiveCamera, LiveFrame

#: binary message kinds (``docs/dashboard.md``)
FRAME, MASK = 0, 1
#: JPEG quality of live frames
QUALITY = 80


def resize_to_height(image: np.ndarray, height: int | None) -> np.ndarray:
    """``image`` scaled to ``height`` rows keeping its aspect (never enlarged).

    Bilinear below a factor of 2 (720 -> 480 rows: 0.75 ms, where area
    averaging costs 4 ms and looks the same on a screen), area-averaged
    (:func:`livetrack.detect.scaled.downscale`) from 2 on, against aliasing.
    """
    h, w = image.shape[:2]
    if not height or height >= h:
        return image
    size = (max(1, round(w * height / h)), int(height))
    if h / height < 2.0:
        return cv2.resize(image, size, interpolation=cv2.INTER_LINEAR)
    from livetrack.detect.scaled import downscale

    return downscale(image, size)


def encode_jpeg(image: np.ndarray, quality: int = QUALITY) -> bytes:
    """JPEG bytes of a BGR or grey image."""
    ok, buf = cv2.imencode(".jpg", image, [cv2.IMWRITE_JPEG_QUALITY, int(quality)])
    if not ok:  # pragma: no cover - OpenCV encodes any uint8 image
        raise RuntimeError("JPEG encoding failed")
    return buf.tobytes()


def binary_message(camera_id: str, seq: int, kind: int, jpeg: bytes) -> bytes:
    """The WebSocket binary message: seq, kind, camera id, JPEG (``docs/dashboard.md``).

    >>> m = binary_message("cam", 7, FRAME, b"JPEG")
    >>> struct.unpack(">IBB", m[:6]), m[6:9], m[9:]
    ((7, 0, 3), b'cam', b'JPEG')
    """
    cid = camera_id.encode("utf-8")[:255]
    return struct.pack(">IBB", seq & 0xFFFFFFFF, kind, len(cid)) + cid + jpeg


class FrameEncoder:
    """Cache of encoded frames, shared by the clients of one server."""

    def __init__(self, capacity: int = 64) -> None:
        self.capacity = capacity
        self._cache: OrderedDict[tuple[Any, ...], bytes] = OrderedDict()
        self._locks: dict[tuple[Any, ...], threading.Lock] = {}
        self._lock = threading.Lock()
        self.encoded = 0

    def _get(self, key: tuple[Any, ...], make: Any) -> bytes:
        with self._lock:
            hit = self._cache.get(key)
            if hit is not None:
                return hit
            lock = self._locks.setdefault(key, threading.Lock())
        with lock:  # one encoding per key, whoever asks first
            with self._lock:
                hit = self._cache.get(key)
            if hit is None:
                hit = make()
                with self._lock:
                    self._cache[key] = hit
                    self.encoded += 1
                    while len(self._cache) > self.capacity:
                        old, _ = self._cache.popitem(last=False)
                        self._locks.pop(old, None)
        return hit

    def cached(self, camera_id: str, lf: LiveFrame, kind: int, height: int | None
               ) -> bytes | None:
        """The encoding if it was made already (no thread hand-off needed), else None."""
        with self._lock:
            return self._cache.get((camera_id, lf.seq, kind, height))

    def frame(self, camera_id: str, lf: LiveFrame, height: int | None) -> bytes:
        """The plain frame as JPEG at ``height``."""
        return self._get((camera_id, lf.seq, FRAME, height),
                         lambda: encode_jpeg(resize_to_height(lf.image, height)))

    def mask(self, camera_id: str, lf: LiveFrame, height: int | None) -> bytes | None:
        """The motion mask (grey) as JPEG at the frame's displayed size, or None."""
        if lf.mask is None:
            return None

        def make() -> bytes:
            target = resize_to_height(lf.image, height).shape[:2]
            m = cv2.resize(lf.mask, (target[1], target[0]), interpolation=cv2.INTER_NEAREST)
            return encode_jpeg(m, 70)

        return self._get((camera_id, lf.seq, MASK, height), make)


def render_overlay_jpeg(camera: LiveCamera, lf: LiveFrame, *, boxes: bool = True,
                        zones: bool = True, motion: bool = False, height: int | None = None,
                        annotators: Any = None) -> bytes:
    """The frame with overlays drawn by the server (MJPEG, ``latest.jpg``).

    ``annotators``: a :class:`~livetrack.draw.TrackAnnotator` kept by one MJPEG
    stream, so its trails persist between frames.
    """
    from livetrack.draw import (
        DetectionAnnotator,
        LabelAnnotator,
        MaskAnnotator,
        TrackAnnotator,
        render,
    )

    layers: list[Any] = []
    if motion:
        layers.append(MaskAnnotator())
    if zones:
        layers.extend(camera.overlay_layers())
    if boxes:
        layers.append(DetectionAnnotator())
        layers.append(annotators if annotators is not None else TrackAnnotator(trail_length=0))
        layers.append(LabelAnnotator("labels"))
    scene = render(lf.result, layers)
    return encode_jpeg(resize_to_height(scene, height))
