"""Threaded live reader for cameras and network streams: low latency, drop-oldest, reconnect.

A background thread reads the capture as fast as it delivers and keeps at most
``queue_size`` frames.  When the consumer is slower, the *oldest* waiting frame
is dropped (and counted in :attr:`LiveSource.dropped`), so what ``read()``
returns is never more than ``queue_size`` frames behind the camera.  Frames keep
their capture position as ``index`` (gaps show drops) and their capture time,
in seconds since the source opened, as ``timestamp``.

When the capture fails (stream dropped, server restarted, read timeout) and
reconnection is on, the thread reopens it on a capped exponential backoff
schedule (:class:`livetrack.io.sources.Backoff`; Jacobson, SIGCOMM 1988;
RFC 6298 section 5).  When that gives up, :meth:`LiveSource.read` first returns
the frames still queued, then raises :class:`livetrack.errors.SourceError`
naming the URL.  Without reconnection a failed read ends the source cleanly
with :attr:`LiveSource.error` set.

The first connection must succeed: :func:`open_network_stream` and
:func:`open_camera` raise :class:`SourceError` at once when the input does not
open or delivers no first frame.

Verified locally against an MJPEG ``multipart/x-mixed-replace`` HTTP stream
served on 127.0.0.1 (see ``tests/io/test_sources.py``).  RTSP goes through the
same FFmpeg path; set ``OPENCV_FFMPEG_CAPTURE_OPTIONS="rtsp_transport;tcp"``
in the environment to force TCP transport.
"""

from __future__ import annotations

import threading
import time
from collections import deque
from collections.abc import Callable
from typing import Protocol

import cv2
import numpy as np

from livetrack.errors import SourceError
from livetrack.io.frame_source import DEFAULT_FPS, Backoff, FrameSource, sane_fps, to_bgr
from livetrack.types import Frame


class Capture(Protocol):
    """What :class:`LiveSource` needs from a capture (``cv2.VideoCapture`` has it)."""

    def isOpened(self) -> bool: ...  # noqa: N802 - OpenCV's name

    def read(self) -> tuple[bool, np.ndarray | None]: ...

    def get(self, prop: int) -> float: ...

    def release(self) -> None: ...


class LiveSource(FrameSource):
    """Frames of a live capture, read by a background thread into a drop-oldest queue.

    Parameters
    ----------
    name : str
        The spec (the URL or the camera index).
    opener : callable
        Returns a new, opened-or-not capture; called at start and on each reconnection try.
    label : str
        How messages name the input (``"camera 0"``, the URL).
    hint : str
        The fix suggested when the input cannot be opened.
    queue_size : int
        Frames kept for the consumer; when full the oldest is dropped.
    reconnect : bool
        Reopen the capture with ``backoff`` when a read fails.
    backoff : Backoff, optional
        Reconnection schedule (default ``Backoff()``).

    Attributes
    ----------
    dropped : int
        Frames captured but discarded because the consumer was slower.
    captured : int
        Frames captured so far (delivered, queued or dropped).
    reconnects : int
        Successful reconnections.
    error : str or None
        Why the stream ended, once it has.

    Raises
    ------
    SourceError
        When the first open fails or delivers no frame.
    """

    is_live = True

    def __init__(
        self,
        name: str,
        opener: Callable[[], Capture],
        *,
        label: str,
        hint: str,
        queue_size: int = 2,
        reconnect: bool = False,
        backoff: Backoff | None = None,
    ) -> None:
        if queue_size < 1:
            raise ValueError(f"LiveSource: queue_size must be >= 1, got {queue_size}")
        self.name = name
        self.label = label
        self.frame_count = None
        self.error = None
        self.dropped = 0
        self.captured = 0
        self.reconnects = 0
        self.queue_size = queue_size
        self.reconnect = reconnect
        self.backoff = backoff if backoff is not None else Backoff()
        self._opener = opener
        self._queue: deque[Frame] = deque()
        self._cond = threading.Condition()
        self._stop = threading.Event()
        self._finished = False
        self._raise: SourceError | None = None
        self._closed = False
        cap = opener()
        if not cap.isOpened():
            cap.release()
            raise SourceError(f"{label}: cannot be opened; {hint}")
        ok, image = cap.read()
        if not ok or image is None:
            cap.release()
            raise SourceError(f"{label}: opened but delivered no frame; {hint}")
        self.fps = sane_fps(cap.get(cv2.CAP_PROP_FPS)) or DEFAULT_FPS
        self.size = (int(image.shape[1]), int(image.shape[0]))
        self._t0 = time.monotonic()
        self._push(image)
        self._thread = threading.Thread(
            target=self._run, args=(cap,), name=f"livetrack-live-{label}", daemon=True
        )
        self._thread.start()

    # -- reader thread -------------------------------------------------------------------------

    def _push(self, image: np.ndarray) -> None:
        frame = Frame(to_bgr(image), self.captured, time.monotonic() - self._t0)
        with self._cond:
            if len(self._queue) >= self.queue_size:
                self._queue.popleft()
                self.dropped += 1
            self._queue.append(frame)
            self.captured += 1
            self._cond.notify_all()

    def _finish(self, message: str | None, fatal: bool) -> None:
        with self._cond:
            self.error = message
            if fatal and message is not None:
                self._raise = SourceError(message)
            self._finished = True
            self._cond.notify_all()

    def _run(self, cap: Capture | None) -> None:
        try:
            while not self._stop.is_set():
                if cap is None:
                    cap = self._reopen()
                    if cap is None:
                        return
                ok, image = cap.read()
                if self._stop.is_set():
                    break
                if ok and image is not None:
                    self._push(image)
                    continue
                cap.release()
                cap = None
                if not self.reconnect:
                    self._finish(
                        f"{self.label}: stream ended after {self.captured} frames", fatal=False
                    )
                    return
        except Exception as exc:  # noqa: BLE001 - reported to the consumer, never lost
            self._finish(f"{self.label}: reader failed ({exc!r}); reopen the source", fatal=True)
        finally:
            if cap is not None:
                cap.release()
            with self._cond:
                self._finished = True
                self._cond.notify_all()

    def _reopen(self) -> Capture | None:
        """Try to reopen on the backoff schedule; the opened capture, or ``None`` when giving up."""
        b = self.backoff
        start = time.monotonic()
        delay, attempts = b.initial, 0
        while not self._stop.is_set():
            elapsed = time.monotonic() - start
            if (b.max_attempts is not None and attempts >= b.max_attempts) or (
                b.timeout is not None and elapsed >= b.timeout
            ):
                self._finish(
                    f"{self.label}: stream dropped and {attempts} reconnection attempts over "
                    f"{elapsed:.1f} s failed; check the server or camera is up and reachable, "
                    "or allow more time with Backoff(timeout=...)",
                    fatal=True,
                )
                return None
            wait = delay if b.timeout is None else min(delay, b.timeout - elapsed)
            if self._stop.wait(max(wait, 0.0)):
                return None
            attempts += 1
            cap = self._opener()
            if cap.isOpened():
                ok, image = cap.read()
                if ok and image is not None:
                    self.reconnects += 1
                    self._push(image)
                    return cap
            cap.release()
            delay = min(delay * b.factor, b.max_delay)
        return None

    # -- consumer side -------------------------------------------------------------------------

    def read(self, timeout: float | None = None) -> Frame | None:
        """The oldest queued frame, waiting for one if needed.

        Parameters
        ----------
        timeout : float, optional
            Longest wait in seconds (default: until a frame comes or the
            reader ends, which its own timeouts bound).

        Returns
        -------
        Frame or None
            ``None`` when the stream ended without error or the source is closed.

        Raises
        ------
        SourceError
            When reconnection gave up (after the queued frames are delivered),
            or when ``timeout`` passed without a frame.
        """
        deadline = None if timeout is None else time.monotonic() + timeout
        with self._cond:
            while not self._queue and not self._finished and not self._closed:
                remaining = None if deadline is None else deadline - time.monotonic()
                if remaining is not None and remaining <= 0:
                    raise SourceError(
                        f"{self.label}: no frame within {timeout:g} s; check the stream is live"
                    )
                self._cond.wait(remaining)
            if self._closed:
                return None
            if self._queue:
                return self._queue.popleft()
            if self._raise is not None:
                raise self._raise
            return None

    @property
    def queued(self) -> int:
        """Frames waiting for :meth:`read`."""
        with self._cond:
            return len(self._queue)

    def close(self, join_timeout: float = 5.0) -> None:
        """Stop the reader thread and release the capture (waits up to ``join_timeout`` s)."""
        with self._cond:
            self._closed = True
            self._queue.clear()
            self._cond.notify_all()
        self._stop.set()
        thread = getattr(self, "_thread", None)
        if thread is not None and thread is not threading.current_thread():
            thread.join(join_timeout)


def open_network_stream(
    url: str,
    *,
    queue_size: int = 2,
    reconnect: bool = True,
    backoff: Backoff | None = None,
    open_timeout: float = 10.0,
    read_timeout: float = 10.0,
) -> LiveSource:
    """Open an ``rtsp://``, ``http(s)://`` or ``rtmp://`` stream through FFmpeg.

    Parameters
    ----------
    url : str
        The stream address.
    queue_size : int
        See :class:`LiveSource`.
    reconnect : bool
        Reopen the stream with ``backoff`` when it drops (default on).
    backoff : Backoff, optional
        Reconnection schedule.
    open_timeout, read_timeout : float
        Seconds FFmpeg waits to connect, and for data once connected; a stalled
        stream counts as dropped after ``read_timeout``.

    Raises
    ------
    SourceError
        When the first connection fails or yields no frame.
    """
    params = [
        cv2.CAP_PROP_OPEN_TIMEOUT_MSEC,
        int(open_timeout * 1000),
        cv2.CAP_PROP_READ_TIMEOUT_MSEC,
        int(read_timeout * 1000),
    ]

    def opener() -> Capture:
        return cv2.VideoCapture(url, cv2.CAP_FFMPEG, params)

    return LiveSource(
        url,
        opener,
        label=url,
        hint="check the URL, that the server is up and that this machine can reach it",
        queue_size=queue_size,
        reconnect=reconnect,
        backoff=backoff,
    )


def open_camera(
    index: int,
    *,
    queue_size: int = 2,
    reconnect: bool = False,
    backoff: Backoff | None = None,
) -> LiveSource:
    """Open camera ``index`` (``cv2.VideoCapture(index)``) behind a live reader.

    Parameters
    ----------
    index : int
        The camera index (``0`` is the first camera).
    queue_size : int
        See :class:`LiveSource`.
    reconnect : bool
        Reopen the camera with ``backoff`` when it stops delivering (default off).
    backoff : Backoff, optional
        Reconnection schedule.

    Raises
    ------
    SourceError
        When the camera does not open or delivers no frame.
    """

    def opener() -> Capture:
        return cv2.VideoCapture(index)

    return LiveSource(
        str(index),
        opener,
        label=f"camera {index}",
        hint="check it is connected and not used by another program, or pass another index",
        queue_size=queue_size,
        reconnect=reconnect,
        backoff=backoff,
    )
