"""Threaded live reader for cameras and network streams: low latency, drop-oldest, reconnect.

A background thread reads the capture as fast as it delivers and keeps at most
``queue_size`` frames.  When the consumer is slower, the *oldest* waiting frame
is dropped (and counted in :attr:`LiveSource.dropped`), so what ``read()``
returns is never more than ``queue_size`` frames behind the camera.  Frames keep
their capture position as ``index`` (gaps show drops) and their capture time,
in seconds since the source opened, as ``timestamp``.

Finite or live
--------------
A network source is *finite* when FFmpeg reports a frame count when it opens
(``CAP_PROP_FRAME_COUNT > 0``): it then knows the media's length, which happens
for a complete file (an ``.avi`` or ``.mp4`` served over HTTP(S), with its
header and length) and for a recording served over RTSP or HLS with a range.
A live stream (MJPEG ``multipart/x-mixed-replace``, a live RTSP, RTMP or HLS
feed) has no length, and FFmpeg reports none.  Cameras are always live.  A
finite source is read like a file: no frame is dropped (the reader waits for
the consumer), ``frame_count`` is the announced count, ``is_live`` is false and
the timestamps are ``index / fps``.  Its end is *complete* when the reader got
the announced count, give or take ``max(2, 1%)`` (containers over-count by a
frame or two, as :class:`~livetrack.io.sources.VideoFileSource` notes); a read
that fails earlier (server killed, connection cut) is a drop.

Reconnection
------------
``reconnect`` (``--reconnect`` of the commands) is one of
:data:`~livetrack.io.frame_source.RECONNECT_MODES`:

==========  ==================================================================
``auto``    a finite source ends at its complete end; a drop, and any end of a
            live stream, reconnects
``always``  as ``auto``, and a finite source starts again after its complete
            end (a looped file; frame indices keep growing)
``never``   the first end or drop ends the source cleanly, ``error`` saying
            ``"<url>: stream ended after N frames"`` (nothing when a finite
            source ended complete)
==========  ==================================================================

A reconnection reopens the capture on a capped exponential backoff schedule
(:class:`livetrack.io.frame_source.Backoff`; Jacobson, SIGCOMM 1988; RFC 6298
section 5).  A finite source that dropped part-way resumes where it stopped:
the reopened file is read from its start and the frames already delivered are
skipped undecoded (``grab``).  Each drop and each reconnection is told in one
line to ``on_notice`` (the commands print it as ``livetrack: warning: ...``;
without one it goes to the ``livetrack.io`` logger).  When the backoff gives
up, :meth:`LiveSource.read` first returns the frames still queued, then raises
:class:`livetrack.errors.SourceError` naming the URL.

The first connection must succeed: :func:`open_network_stream` and
:func:`open_camera` raise :class:`SourceError` at once when the input does not
open or delivers no first frame.

Verified locally against an MJPEG ``multipart/x-mixed-replace`` HTTP stream and
finite files served by ``http.server`` on 127.0.0.1 (``tests/io/test_sources.py``,
``tests/io/test_network_end.py``) and against a looping RTSP stream of
GStreamer's RTSP server on 127.0.0.1, stopped and restarted
(``tests/io/test_rtsp.py``; a server that goes away is noticed at once, over UDP
as over TCP, because its RTSP connection closes).  Set
``OPENCV_FFMPEG_CAPTURE_OPTIONS="rtsp_transport;tcp"`` in the environment to force
RTSP over TCP (through firewalls that drop RTP over UDP, or to lose no packet).
"""

from __future__ import annotations

import logging
import math
import threading
import time
from collections import deque
from collections.abc import Callable
from typing import Protocol

import cv2
import numpy as np

from livetrack.errors import SourceError
from livetrack.io.frame_source import (
    DEFAULT_FPS,
    Backoff,
    FrameSource,
    reconnect_mode,
    sane_fps,
    to_bgr,
)
from livetrack.types import Frame

_log = logging.getLogger("livetrack.io")

#: frame counts above this are not believed (FFmpeg's "unknown" comes out as huge or negative)
_MAX_CLAIMED = 1 << 31


class Capture(Protocol):
    """What :class:`LiveSource` needs from a capture (``cv2.VideoCapture`` has it)."""

    def isOpened(self) -> bool: ...  # noqa: N802 - OpenCV's name

    def read(self) -> tuple[bool, np.ndarray | None]: ...

    def grab(self) -> bool: ...

    def get(self, prop: int) -> float: ...

    def release(self) -> None: ...


def claimed_frames(cap: Capture) -> int | None:
    """The frame count ``cap`` announces, or ``None`` when it has none (a live stream)."""
    value = cap.get(cv2.CAP_PROP_FRAME_COUNT)
    if not math.isfinite(value) or not 0 < value < _MAX_CLAIMED:
        return None
    return int(value)


def complete_end(read: int, claimed: int | None) -> bool:
    """Whether ``read`` frames are the whole of a source announcing ``claimed``."""
    return claimed is not None and read >= claimed - max(2, claimed // 100)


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
        Frames kept for the consumer; when full the oldest is dropped (a
        finite source waits instead).
    reconnect : str or bool
        ``"auto"``, ``"always"`` or ``"never"`` (see the module notes);
        ``True`` / ``False`` mean ``"always"`` / ``"never"``.  Default ``"never"``.
    backoff : Backoff, optional
        Reconnection schedule (default ``Backoff()``).
    finite : bool, optional
        Whether the source has an end; default: when the capture announces a
        frame count (``False`` for cameras).
    on_notice : callable, optional
        Called from the reader thread with one line per drop and per
        reconnection (default: a warning of the ``livetrack.io`` logger).

    Attributes
    ----------
    dropped : int
        Frames captured but discarded because the consumer was slower.
    captured : int
        Frames captured so far (delivered, queued or dropped).
    reconnects : int
        Successful reconnections after a drop (a loop under ``"always"`` is none).
    finite : bool
        The source has an end (see the module notes).
    error : str or None
        Why the stream ended, once it has.

    Raises
    ------
    SourceError
        When the first open fails or delivers no frame.
    ConfigError
        When ``reconnect`` is not a known policy.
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
        reconnect: str | bool = "never",
        backoff: Backoff | None = None,
        finite: bool | None = None,
        on_notice: Callable[[str], None] | None = None,
    ) -> None:
        if queue_size < 1:
            raise ValueError(f"LiveSource: queue_size must be >= 1, got {queue_size}")
        self.name = name
        self.label = label
        self.error = None
        self.dropped = 0
        self.captured = 0
        self.reconnects = 0
        self.queue_size = queue_size
        self.reconnect = reconnect_mode(reconnect)
        self.backoff = backoff if backoff is not None else Backoff()
        self.on_notice = on_notice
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
        self._claimed = claimed_frames(cap) if finite is not False else None
        self.finite = self._claimed is not None if finite is None else bool(finite)
        self.is_live = not self.finite
        self.frame_count = self._claimed if self.finite else None
        self._pass = 0  # frames read since the file's start (finite sources)
        self._resume, self._loop = 0, False  # what the next reopen skips; whether it loops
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
        index = self.captured
        stamp = index / self.fps if self.finite else time.monotonic() - self._t0
        frame = Frame(to_bgr(image), index, stamp)
        with self._cond:
            if self.finite:  # a file: wait for the consumer rather than drop
                while (len(self._queue) >= self.queue_size and not self._closed
                       and not self._stop.is_set()):
                    self._cond.wait(0.1)
            elif len(self._queue) >= self.queue_size:
                self._queue.popleft()
                self.dropped += 1
            self._queue.append(frame)
            self.captured += 1
            self._pass += 1
            self._cond.notify_all()

    def _notice(self, message: str) -> None:
        try:
            if self.on_notice is not None:
                self.on_notice(message)
            else:
                _log.warning("%s", message)
        except Exception:  # noqa: BLE001 - telling must never stop the reader
            pass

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
                if not self._after_end():
                    return
        except Exception as exc:  # noqa: BLE001 - reported to the consumer, never lost
            self._finish(f"{self.label}: reader failed ({exc!r}); reopen the source", fatal=True)
        finally:
            if cap is not None:
                cap.release()
            with self._cond:
                self._finished = True
                self._cond.notify_all()

    def _after_end(self) -> bool:
        """The capture ended or dropped: ``True`` to reopen it, ``False`` when the source ended."""
        read, claimed = self._pass, self._claimed
        if self.finite and complete_end(read, claimed):
            if self.reconnect == "always":
                self._resume, self._loop = 0, True
                return True
            self.frame_count = self.captured
            self._finish(None, fatal=False)
            return False
        part = f" ({read} of the {claimed} announced)" if self.finite and claimed else ""
        if self.reconnect == "never":
            self._finish(f"{self.label}: stream ended after {self.captured} frames{part}",
                         fatal=False)
            return False
        self._resume, self._loop = (read if self.finite else 0), False
        self._notice(f"{self.label}: stream dropped after {self.captured} frames{part}; "
                     f"reconnecting ({self.backoff.describe()})")
        return True

    def _connect(self, skip: int) -> Capture | None:
        """Open a capture, pass over its first ``skip`` frames, push the next; ``None`` on failure."""
        cap = self._opener()
        if cap.isOpened():
            done = 0
            while done < skip and not self._stop.is_set() and cap.grab():
                done += 1
            ok, image = cap.read() if done == skip else (False, None)
            if ok and image is not None and not self._stop.is_set():
                if self.finite:
                    self._claimed = claimed_frames(cap) or self._claimed
                self._pass = skip
                self._push(image)
                return cap
        cap.release()
        return None

    def _reopen(self) -> Capture | None:
        """Reopen on the backoff schedule; the opened capture, or ``None`` when giving up."""
        b = self.backoff
        skip, looping = self._resume, self._loop
        start = time.monotonic()
        delay, attempts, free = b.initial, 0, looping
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
            if free:  # a looped file starts again at once; the backoff only if that fails
                wait = 0.0
            else:
                wait = delay if b.timeout is None else min(delay, b.timeout - elapsed)
            if self._stop.wait(max(wait, 0.0)):
                return None
            attempts += 1
            cap = self._connect(skip)
            if cap is not None:
                if not looping:
                    self.reconnects += 1
                    resumed = f"; resuming at frame {skip + 1} of the file" if skip else ""
                    self._notice(f"{self.label}: reconnected after {attempts} attempt"
                                 f"{'s' if attempts > 1 else ''} in "
                                 f"{time.monotonic() - start:.1f} s{resumed}")
                return cap
            if free:
                free = False
            else:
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
                frame = self._queue.popleft()
                self._cond.notify_all()  # a finite source's reader may wait for room
                return frame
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
    reconnect: str | bool = "auto",
    backoff: Backoff | None = None,
    open_timeout: float = 10.0,
    read_timeout: float = 10.0,
    on_notice: Callable[[str], None] | None = None,
) -> LiveSource:
    """Open an ``rtsp://``, ``http(s)://`` or ``rtmp://`` stream through FFmpeg.

    Parameters
    ----------
    url : str
        The stream address.
    queue_size : int
        See :class:`LiveSource`.
    reconnect : str or bool
        ``"auto"`` (default: a finite file ends, a live stream reconnects with
        ``backoff``), ``"always"`` or ``"never"``; see the module notes.
        ``True`` / ``False`` mean ``"always"`` / ``"never"``.
    backoff : Backoff, optional
        Reconnection schedule.
    open_timeout, read_timeout : float
        Seconds FFmpeg waits to connect, and for data once connected; a stalled
        stream counts as dropped after ``read_timeout``.
    on_notice : callable, optional
        Told one line per drop and per reconnection (see :class:`LiveSource`).

    Raises
    ------
    SourceError
        When the first connection fails or yields no frame.
    ConfigError
        When ``reconnect`` is not a known policy.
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
        on_notice=on_notice,
    )


def open_camera(
    index: int,
    *,
    queue_size: int = 2,
    reconnect: str | bool = "never",
    backoff: Backoff | None = None,
    on_notice: Callable[[str], None] | None = None,
) -> LiveSource:
    """Open camera ``index`` (``cv2.VideoCapture(index)``) behind a live reader.

    Parameters
    ----------
    index : int
        The camera index (``0`` is the first camera).
    queue_size : int
        See :class:`LiveSource`.
    reconnect : str or bool
        ``"never"`` (default: the source ends when the camera stops
        delivering), or ``"auto"`` / ``"always"``: reopen it with ``backoff``
        (a camera is live; both mean the same).  ``True`` / ``False`` mean
        ``"always"`` / ``"never"``.
    backoff : Backoff, optional
        Reconnection schedule.
    on_notice : callable, optional
        Told one line per drop and per reconnection (see :class:`LiveSource`).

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
        finite=False,
        on_notice=on_notice,
    )
