"""Decoding image files with one clear error: the decoder's own stderr complaints captured.

libjpeg (inside OpenCV) prints ``Corrupt JPEG data: ...`` or ``Premature end of
JPEG file`` straight to file descriptor 2, past Python and past OpenCV's log
level, and then either fails or returns a half-grey image.  A job that promises
one ``livetrack: error: ...`` line would print two.  :func:`read_image` decodes
with descriptor 2 sent to a scratch file for the moment of the call (under a
lock, so threads decoding at once do not mix their messages), and turns a
failed decode, or a JPEG whose decoder complained, into one
:class:`~livetrack.errors.LivetrackError` line that names the file and quotes
the decoder.  Other decoder remarks on an image that decoded (libpng's
``iCCP: known incorrect sRGB profile``) are dropped.  This module implements no
paper.
"""

from __future__ import annotations

import os
import sys
import tempfile
import threading
from pathlib import Path
from typing import Any

import cv2
import numpy as np

from livetrack.errors import LivetrackError, SourceError

#: decoder messages that mean the pixels are not the file's (the image is corrupt)
CORRUPT_MARKS = ("Corrupt JPEG data", "Premature end of JPEG file", "Invalid JPEG file",
                 "Bogus", "Unsupported marker", "JPEG datastream contains no image")

_lock = threading.Lock()
_scratch: dict[int, Any] = {}  # one scratch file per process (a forked worker makes its own)


def _after_fork() -> None:
    global _lock
    _lock = threading.Lock()  # a thread of the parent may have held it at the fork
    _scratch.clear()


os.register_at_fork(after_in_child=_after_fork)


def _captured_decode(path: Path, flags: int) -> tuple[np.ndarray | None, str]:
    """``cv2.imread(path, flags)`` and what the decoder wrote to descriptor 2 meanwhile."""
    with _lock:
        try:
            sys.stderr.flush()
        except (AttributeError, OSError, ValueError):
            pass
        try:
            pid = os.getpid()
            if pid not in _scratch:
                _scratch.clear()
                _scratch[pid] = tempfile.TemporaryFile()
            scratch = _scratch[pid]
            scratch.seek(0)
            scratch.truncate()
            saved = os.dup(2)
        except OSError:  # no descriptor 2 to borrow: decode as is
            return _imread(path, flags), ""
        try:
            os.dup2(scratch.fileno(), 2)
            image = _imread(path, flags)
        finally:
            os.dup2(saved, 2)
            os.close(saved)
        scratch.seek(0)
        said = scratch.read(4096).decode("utf-8", "replace")
    return image, " ".join(said.split())


def _imread(path: Path, flags: int) -> np.ndarray | None:
    try:
        image = cv2.imread(str(path), flags)
    except cv2.error:
        return None
    return None if image is None or image.size == 0 else image


def read_image(path: str | Path, flags: int = cv2.IMREAD_COLOR, *,
               error: type[LivetrackError] = SourceError,
               fix: str = "replace or delete it") -> np.ndarray:
    """Decode the image file ``path`` with OpenCV, silently, or raise one ``error`` line.

    Parameters
    ----------
    path : str or Path
        The file.
    flags : int
        ``cv2.imread`` flags (default colour BGR).
    error : type
        The :class:`~livetrack.errors.LivetrackError` subclass to raise.
    fix : str
        What to do, named in the message.

    Returns
    -------
    np.ndarray
        The decoded image.

    Raises
    ------
    LivetrackError
        ``error`` when the file cannot be decoded, or its JPEG decoder reported
        corrupt data (the decoder's words quoted).
    """
    p = Path(path)
    image, said = _captured_decode(p, flags)
    corrupt = any(mark in said for mark in CORRUPT_MARKS)
    if image is None or corrupt:
        why = f"corrupt: {said[:120]}" if corrupt else "corrupt or not an image"
        raise error(f"{p}: cannot be read as an image ({why}); {fix}")
    return image


__all__ = ["CORRUPT_MARKS", "read_image"]
