"""The frame-source base: what every source is, plus the helpers all of them share.

One job: define :class:`FrameSource` (an iterable, closeable context manager of
:class:`livetrack.types.Frame` objects holding ``H x W x 3`` uint8 BGR images),
the colour conversion every reader applies (:func:`to_bgr`), the frame-rate
sanity check (:func:`sane_fps`), the reconnection schedule of network
streams (:class:`Backoff`) and the reconnection policies (:data:`RECONNECT_MODES`,
:func:`reconnect_mode`).  File and folder readers live in
:mod:`livetrack.io.sources`, live readers in :mod:`livetrack.io.stream`; both
import this module and neither imports the other at module level.

This module implements no paper; the reconnection schedule is the classic
capped exponential backoff (e.g. Jacobson, "Congestion Avoidance and Control",
SIGCOMM 1988; RFC 6298 section 5).
"""

from __future__ import annotations

import math
from abc import ABC, abstractmethod
from collections.abc import Iterator
from dataclasses import dataclass
from types import TracebackType

import cv2
import numpy as np

from livetrack.errors import ConfigError
from livetrack.types import Frame

#: frame rate reported when a source does not know its own
DEFAULT_FPS = 25.0

#: what a live reader does when its capture ends or drops (``--reconnect``): ``auto`` ends
#: a finite file at its end and reconnects a live stream; ``always`` reopens on any end (a
#: finite file loops); ``never`` ends at the first end or drop
RECONNECT_MODES = ("auto", "always", "never")


def to_bgr(image: np.ndarray) -> np.ndarray:
    """Return ``image`` as ``H x W x 3`` uint8 BGR.

    Gray (``H x W`` or ``H x W x 1``) is replicated, BGRA drops alpha, 16-bit and
    float images are scaled to 8 bits.

    Parameters
    ----------
    image : np.ndarray
        An image as OpenCV returns it.

    Returns
    -------
    np.ndarray
        A contiguous ``H x W x 3`` uint8 array (``image`` itself when it already is one).
    """
    if image.dtype != np.uint8:
        if image.dtype == np.uint16:
            image = (image >> 8).astype(np.uint8)
        elif np.issubdtype(image.dtype, np.floating):
            scale = 255.0 if float(np.nanmax(image, initial=0.0)) <= 1.0 else 1.0
            image = np.clip(np.nan_to_num(image) * scale, 0, 255).astype(np.uint8)
        else:
            image = np.clip(image, 0, 255).astype(np.uint8)
    if image.ndim == 2 or (image.ndim == 3 and image.shape[2] == 1):
        return cv2.cvtColor(image.reshape(image.shape[:2]), cv2.COLOR_GRAY2BGR)
    if image.ndim == 3 and image.shape[2] == 4:
        return cv2.cvtColor(image, cv2.COLOR_BGRA2BGR)
    if image.ndim == 3 and image.shape[2] == 3:
        return np.ascontiguousarray(image)
    raise ValueError(f"to_bgr: unsupported image shape {image.shape}")


def sane_fps(value: float) -> float | None:
    """``value`` when it is a plausible frame rate, else ``None``."""
    return float(value) if math.isfinite(value) and 0.0 < value <= 1000.0 else None


def reconnect_mode(value: bool | str | None, default: str = "auto") -> str:
    """The reconnection policy ``value`` stands for, one of :data:`RECONNECT_MODES`.

    Parameters
    ----------
    value : bool, str or None
        A mode name; ``True`` and ``False``, the older spellings, mean ``"always"``
        and ``"never"``; ``None`` means ``default``.
    default : str
        The mode of ``None``.

    Raises
    ------
    ConfigError
        When ``value`` is none of these.

    Examples
    --------
    >>> reconnect_mode(None), reconnect_mode(True), reconnect_mode(" Never ")
    ('auto', 'always', 'never')
    """
    if value is None:
        value = default
    if isinstance(value, bool):
        return "always" if value else "never"
    mode = value.strip().lower() if isinstance(value, str) else value
    if mode not in RECONNECT_MODES:
        raise ConfigError(f"reconnect {value!r}: unknown policy; use one of {', '.join(RECONNECT_MODES)}")
    return mode


@dataclass(frozen=True)
class Backoff:
    """Capped exponential backoff for reconnecting a dropped network stream.

    After a drop the reader waits ``initial`` seconds, tries to reopen, and
    multiplies the wait by ``factor`` (up to ``max_delay``) after each failed try.
    It gives up when ``timeout`` seconds have passed since the drop or after
    ``max_attempts`` tries, whichever comes first.

    Parameters
    ----------
    initial : float
        First wait in seconds.
    max_delay : float
        Longest wait between two tries, seconds.
    factor : float
        Growth of the wait after each failed try.
    timeout : float or None
        Give up this many seconds after the drop (``None``: no time limit).
    max_attempts : int or None
        Give up after this many failed tries (``None``: no count limit).

    Examples
    --------
    >>> Backoff().delays()[:6]
    [0.5, 1.0, 2.0, 4.0, 8.0, 8.0]
    """

    initial: float = 0.5
    max_delay: float = 8.0
    factor: float = 2.0
    timeout: float | None = 30.0
    max_attempts: int | None = None

    def __post_init__(self) -> None:
        if self.initial < 0 or self.max_delay < self.initial or self.factor < 1.0:
            raise ValueError(
                f"Backoff: need 0 <= initial <= max_delay and factor >= 1, got {self}"
            )
        if self.timeout is None and self.max_attempts is None:
            raise ValueError("Backoff: set timeout or max_attempts, otherwise it never gives up")

    def describe(self) -> str:
        """The schedule in words, e.g. ``"waits 0.5 s doubling to 8 s, gives up after 30 s"``."""
        grow = "doubling" if self.factor == 2 else f"times {self.factor:g}"
        text = f"waits {self.initial:g} s {grow} to {self.max_delay:g} s, gives up after "
        limits = [f"{self.timeout:g} s"] if self.timeout is not None else []
        if self.max_attempts is not None:
            limits.append(f"{self.max_attempts} tries")
        return text + " or ".join(limits)

    def delays(self) -> list[float]:
        """The planned waits before each try, cut where the limits stop it (without open time)."""
        out: list[float] = []
        delay, total = self.initial, 0.0
        while self.max_attempts is None or len(out) < self.max_attempts:
            if self.timeout is not None and total >= self.timeout:
                break
            step = delay if self.timeout is None else min(delay, self.timeout - total)
            out.append(step)
            total += step
            delay = min(delay * self.factor, self.max_delay)
        return out


class FrameSource(ABC):
    """A stream of :class:`~livetrack.types.Frame` objects.

    Use it as an iterator (``for frame in source``), call :meth:`read` until it
    returns ``None``, and close it (or use ``with``).

    Attributes
    ----------
    name : str
        The spec it was opened from.
    fps : float
        Frame rate (``25`` when the source does not say).
    size : tuple of int or None
        ``(width, height)`` of the frames.
    frame_count : int or None
        Number of frames; ``None`` for live sources.  For video files this is
        the container's figure until the end is reached, then the exact count.
    is_live : bool
        ``True`` for cameras and live network streams (frames may be dropped);
        ``False`` for a finite file read over the network (see :mod:`livetrack.io.stream`).
    error : str or None
        Why the source ended early, when it did (see the module notes).
    """

    name: str
    fps: float = DEFAULT_FPS
    size: tuple[int, int] | None = None
    frame_count: int | None = None
    is_live: bool = False
    error: str | None = None

    @abstractmethod
    def read(self) -> Frame | None:
        """Return the next frame, or ``None`` at the end (or after :meth:`close`)."""

    @abstractmethod
    def close(self) -> None:
        """Release the underlying device or file; safe to call twice."""

    def __iter__(self) -> Iterator[Frame]:
        while True:
            frame = self.read()
            if frame is None:
                return
            yield frame

    def __enter__(self) -> FrameSource:
        return self

    def __exit__(
        self,
        exc_type: type[BaseException] | None,
        exc: BaseException | None,
        tb: TracebackType | None,
    ) -> None:
        self.close()

    def __repr__(self) -> str:
        return (
            f"{type(self).__name__}(name={self.name!r}, fps={self.fps:g}, size={self.size}, "
            f"frame_count={self.frame_count}, is_live={self.is_live})"
        )


__all__ = ["DEFAULT_FPS", "RECONNECT_MODES", "Backoff", "FrameSource", "reconnect_mode", "sane_fps",
           "to_bgr"]
