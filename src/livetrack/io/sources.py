"""Frame sources: one ``open_source(spec)`` for cameras, files, folders, streams and synthetic scenes.

Every source is a :class:`FrameSource`: an iterable, closeable context manager
of :class:`livetrack.types.Frame` objects holding ``H x W x 3`` uint8 BGR images.

Spec kinds understood by :func:`open_source`:

==============================  ==================================================
``0``, ``"0"``                  camera index (``cv2.VideoCapture(int)``), live
``"clip.avi"``                  video file (any container FFmpeg reads)
``"rtsp://..."``, ``"http://"``  network stream (``rtsp``, ``rtsps``, ``rtmp``,
                                ``http``, ``https``): live, or finite when FFmpeg
                                announces a length (a file served over HTTP)
``"frames/"``                   folder of images (``.jpg .jpeg .png .bmp .tif
                                .tiff``), natural sort order; a CDnet sequence
                                folder holding ``input/`` also works
``"frames/*.png"``              glob pattern (natural sort order)
``"still.png"``                 one image (a one-frame sequence)
``"synth"``, ``"synth:k=v,.."``  :class:`livetrack.synth.SyntheticScene`; keys
                                are ``SceneConfig`` fields
==============================  ==================================================

Failure policy
--------------
Anything that cannot be opened (missing, empty, corrupt or non-video file, empty
folder, glob matching nothing, unknown spec, camera or URL that does not answer)
raises :class:`livetrack.errors.SourceError` from :func:`open_source`, with one
line naming the input and the fix.  An image inside a folder that cannot be
decoded raises :class:`SourceError` when it is reached.  A video that decodes
some frames and then fails yields the good frames, then ends cleanly with
``source.error`` set to the message (pass ``strict=True`` to raise instead).
What a network source does when it ends or drops is its ``reconnect`` policy
(``--reconnect`` of the commands; the default ``"auto"``): a finite file served
over the network (FFmpeg announces its frame count) ends at its end like a
local file; a live stream that drops or stalls, and a finite file cut short,
are reopened with exponential backoff (:class:`Backoff`), and when that gives
up ``read()`` raises :class:`SourceError` naming the URL.  ``"always"`` also
reopens a finite file after its end (and loops files, folders and scenes, as
``loop=True``); ``"never"`` ends at the first end or drop, with ``error`` saying
so.  The rule for finite and live, and the policies, are in
:mod:`livetrack.io.stream`, which holds the live readers.

The base class and shared helpers are in :mod:`livetrack.io.frame_source`;
this module implements no paper.
"""

from __future__ import annotations

import dataclasses
import glob
import os
import re
from collections.abc import Callable, Sequence
from pathlib import Path
from typing import Any

import cv2
import numpy as np

from livetrack.errors import ConfigError, SourceError
from livetrack.io.frame_source import (
    DEFAULT_FPS,
    Backoff,
    FrameSource,
    reconnect_mode,
    sane_fps,
    to_bgr,
)
from livetrack.io.images import read_image
from livetrack.textvalues import parse_value
from livetrack.types import Frame

#: file suffixes read as images in folders (case-insensitive)
IMAGE_EXTENSIONS = (".jpg", ".jpeg", ".png", ".bmp", ".tif", ".tiff")
#: URL schemes opened as live network streams
NETWORK_SCHEMES = ("rtsp", "rtsps", "rtmp", "http", "https")

_SPEC_HELP = (
    "pass a camera index, a video file, an image folder, a glob such as 'frames/*.png', "
    "an rtsp:// or http(s):// URL, or 'synth'"
)


class VideoFileSource(FrameSource):
    """Frames of a video file decoded with OpenCV's FFmpeg backend.

    Parameters
    ----------
    path : str or Path
        The video file.
    loop : bool
        Start again at the first frame after the last (indices keep growing).
    fps : float, optional
        Frame rate to report instead of the container's.
    strict : bool
        Raise :class:`SourceError` when decoding stops before the container's
        frame count, instead of ending with ``error`` set.

    Notes
    -----
    Containers often over-count by a frame or two (``lrslibrary_shop.avi``
    claims 158 and decodes 157), so a stop within ``max(2, 1%)`` of the
    claimed count is a normal end; a larger shortfall is a truncated or
    corrupt file: the good frames are yielded, then ``error`` says so.
    """

    def __init__(
        self,
        path: str | os.PathLike[str],
        *,
        loop: bool = False,
        fps: float | None = None,
        strict: bool = False,
        name: str | None = None,
    ) -> None:
        self.path = Path(path)
        self.name = str(path) if name is None else name
        self.loop = loop
        self.strict = strict
        self.error = None
        self._cap: cv2.VideoCapture | None = None
        self._index = 0
        self._pass_count = 0
        self._claimed: int | None = None
        if not self.path.exists():
            raise SourceError(f"{self.path}: no such file; check the path")
        if not self.path.is_file():
            raise SourceError(f"{self.path}: not a regular file; pass a video file")
        if self.path.stat().st_size == 0:
            raise SourceError(
                f"{self.path}: file is empty (0 bytes); the recording or copy did not finish, "
                "use a complete file"
            )
        self._pending = self._open()
        self.size = (int(self._pending.shape[1]), int(self._pending.shape[0]))
        self.frame_count = self._claimed
        self.fps = fps if fps is not None else (sane_fps(self._cap.get(cv2.CAP_PROP_FPS)) or DEFAULT_FPS)

    def _open(self) -> np.ndarray:
        """(Re)open the capture and decode its first frame."""
        cap = cv2.VideoCapture(str(self.path), cv2.CAP_FFMPEG)
        if not cap.isOpened():
            cap.release()
            cap = cv2.VideoCapture(str(self.path))
        if not cap.isOpened():
            cap.release()
            raise SourceError(
                f"{self.path}: cannot be opened as video (unknown or corrupt container); "
                "check it is a video file or re-encode it with ffmpeg"
            )
        ok, image = cap.read()
        if not ok or image is None:
            cap.release()
            raise SourceError(
                f"{self.path}: cannot be decoded as video (0 frames read); check the file is a "
                "complete video or re-encode it with ffmpeg"
            )
        claimed = int(cap.get(cv2.CAP_PROP_FRAME_COUNT))
        self._claimed = claimed if claimed > 0 else None
        self._cap = cap
        return image

    def _end_of_pass(self) -> None:
        """Record how the pass ended: exact count, and ``error`` when it stopped early."""
        n, claimed = self._pass_count, self._claimed
        if claimed is not None and n < claimed - max(2, claimed // 100):
            msg = (
                f"{self.path}: decoding stopped after {n} of {claimed} frames; the file is "
                "truncated or corrupt, re-encode it with ffmpeg to keep the readable part"
            )
            self.error = msg
            if self.strict:
                self.close()
                raise SourceError(msg)
        self.frame_count = n

    def read(self) -> Frame | None:
        """Next frame, or ``None`` at the end (see the class notes on early ends)."""
        if self._cap is None:
            return None
        if self._pending is not None:
            image, self._pending = self._pending, None
        else:
            ok, image = self._cap.read()
            if not ok or image is None:
                self._end_of_pass()
                if not self.loop:
                    self.close()
                    return None
                self._cap.release()
                self._cap = None
                image = self._open()
                self._pass_count = 0
        self._pass_count += 1
        frame = Frame(to_bgr(image), self._index, self._index / self.fps)
        self._index += 1
        return frame

    def skip(self, n: int) -> int:
        """Pass over the next ``n`` frames without converting them; return how many.

        Frame indices and timestamps of later frames stay those of the whole file.
        """
        done = 0
        if self._pending is not None and n > 0:
            self._pending = None
            done = 1
        while done < n and self._cap is not None and self._cap.grab():
            done += 1
        self._pass_count += done
        self._index += done
        return done

    def close(self) -> None:
        """Release the capture."""
        if self._cap is not None:
            self._cap.release()
            self._cap = None
        self._pending = None


_DIGITS = re.compile(r"(\d+)")


def natural_key(path: str | os.PathLike[str]) -> tuple[Any, ...]:
    """Sort key that orders ``frame2.png`` before ``frame10.png``.

    Examples
    --------
    >>> sorted(["f10.png", "f2.png", "f1.png"], key=natural_key)
    ['f1.png', 'f2.png', 'f10.png']
    """
    text = os.fspath(path)
    parts = _DIGITS.split(text)
    return (tuple(int(p) if i % 2 else p for i, p in enumerate(parts)), text)


def _is_image(path: Path) -> bool:
    return path.suffix.lower() in IMAGE_EXTENSIONS and not path.name.startswith(".")


def _read_image(path: Path) -> np.ndarray:
    """Decode one image file as BGR, or raise :class:`SourceError` naming it (a JPEG whose
    decoder reports corrupt data too, with the decoder's message in that one line)."""
    return to_bgr(read_image(path, cv2.IMREAD_UNCHANGED, error=SourceError,
                             fix="replace or delete it, or pass a glob that leaves it out"))


class ImageSequenceSource(FrameSource):
    """Frames from a list of image files, read lazily in the given order.

    Parameters
    ----------
    paths : sequence of Path
        Image files, in frame order (not empty).
    name : str
        The spec (for messages and :attr:`name`).
    fps : float, optional
        Frame rate of the timestamps (default 25).
    loop : bool
        Start again at the first image after the last.

    Raises
    ------
    SourceError
        When the list is empty, a file is empty, or the first image cannot be
        decoded; later, from :meth:`read`, when an image cannot be decoded or
        its size differs from the first.
    """

    def __init__(
        self,
        paths: Sequence[Path],
        *,
        name: str,
        fps: float | None = None,
        loop: bool = False,
    ) -> None:
        self.name = name
        self.paths = [Path(p) for p in paths]
        if not self.paths:
            raise SourceError(f"{name}: no images; {_SPEC_HELP}")
        for p in self.paths:
            if p.stat().st_size == 0:
                raise SourceError(f"{p}: image file is empty (0 bytes); replace or delete it")
        self.fps = fps if fps is not None else DEFAULT_FPS
        self.loop = loop
        self.error = None
        self.frame_count = len(self.paths)
        self._pending: np.ndarray | None = _read_image(self.paths[0])
        self.size = (int(self._pending.shape[1]), int(self._pending.shape[0]))
        self._index = 0
        self._closed = False

    def read(self) -> Frame | None:
        """Next image as a frame, or ``None`` after the last one (unless looping)."""
        if self._closed:
            return None
        position = self._index % len(self.paths)
        if self._index >= len(self.paths) and not self.loop:
            return None
        if self._pending is not None:
            image, self._pending = self._pending, None
        else:
            path = self.paths[position]
            image = _read_image(path)
            if (image.shape[1], image.shape[0]) != self.size:
                raise SourceError(
                    f"{path}: image is {image.shape[1]}x{image.shape[0]} but the sequence is "
                    f"{self.size[0]}x{self.size[1]}; resize it or remove it from the folder"
                )
        frame = Frame(image, self._index, self._index / self.fps)
        self._index += 1
        return frame

    def skip(self, n: int) -> int:
        """Pass over the next ``n`` images without reading them; return how many."""
        done = max(0, min(n, len(self.paths) - self._index)) if not self.loop else max(0, n)
        if done:
            self._pending = None
            self._index += done
        return done

    def close(self) -> None:
        """Stop reading (there is nothing to release)."""
        self._closed = True
        self._pending = None


class SyntheticSource(FrameSource):
    """Frames of a :class:`livetrack.synth.SyntheticScene`, with its ground truth.

    Parameters
    ----------
    scene : livetrack.synth.SyntheticScene
        The scene to render.
    name : str
        The spec.
    loop : bool
        Render the scene again from frame 0 after its last frame.
    fps : float, optional
        Frame rate of the timestamps (default: the scene's, 25).

    Attributes
    ----------
    scene : SyntheticScene
        The scene.
    truth : FrameTruth or None
        Ground truth of the frame last returned by :meth:`read`.
    """

    def __init__(self, scene: Any, *, name: str, loop: bool = False, fps: float | None = None) -> None:
        self.scene = scene
        self.name = name
        self.loop = loop
        self.fps = fps if fps is not None else float(getattr(scene, "fps", DEFAULT_FPS))
        self.frame_count = len(scene)
        cfg = getattr(scene, "config", None) or getattr(scene, "cfg", None)
        width, height = getattr(cfg, "width", None), getattr(cfg, "height", None)
        self.size = (int(width), int(height)) if width and height else None
        self.error = None
        self.truth: Any = None
        self._index = 0
        self._closed = False

    def read(self) -> Frame | None:
        """Render the next frame (``truth`` then holds its ground truth)."""
        n = self.frame_count or 0
        if self._closed or n == 0 or (self._index >= n and not self.loop):
            return None
        image, self.truth = self.scene.render(self._index % n)
        image = to_bgr(image)
        if self.size is None:
            self.size = (int(image.shape[1]), int(image.shape[0]))
        frame = Frame(image, self._index, self._index / self.fps)
        self._index += 1
        return frame

    def skip(self, n: int) -> int:
        """Pass over the next ``n`` frames without rendering them; return how many."""
        total = self.frame_count or 0
        done = max(0, n if self.loop else min(n, total - self._index))
        self._index += done
        return done

    def close(self) -> None:
        """Stop rendering."""
        self._closed = True


def parse_synth_spec(spec: str) -> dict[str, Any]:
    """Keyword arguments of ``SceneConfig`` from ``"synth"`` / ``"synth:key=value,key=value"``.

    Values are parsed by :func:`parse_value`, then matched to the field's
    default: a string field keeps the raw text (``illumination=none`` stays
    ``"none"``) and a float field turns an int into a float.

    Raises
    ------
    SourceError
        On a malformed item or a key that is not a ``SceneConfig`` field.
    """
    from livetrack.synth import SceneConfig

    body = spec.strip()[len("synth"):]
    if not body.strip():
        return {}
    if not body.startswith(":"):
        raise SourceError(f"{spec}: expected 'synth' or 'synth:key=value,...'; {_SPEC_HELP}")
    fields = {f.name: f for f in dataclasses.fields(SceneConfig)}
    out: dict[str, Any] = {}
    for item in body[1:].split(","):
        if not item.strip():
            continue
        key, sep, raw = item.partition("=")
        key = key.strip()
        if not sep or not key:
            raise SourceError(f"{spec}: item {item.strip()!r} is not key=value; write synth:seed=3,n_objects=6")
        if key not in fields:
            raise SourceError(
                f"{spec}: unknown scene key {key!r}; valid keys: {', '.join(fields)}"
            )
        value = parse_value(raw)
        default = fields[key].default
        if isinstance(default, str) and not isinstance(value, str):
            value = raw.strip()
        elif isinstance(default, float) and isinstance(value, int) and not isinstance(value, bool):
            value = float(value)
        out[key] = value
    return out


def _open_synth(spec: str, *, loop: bool, fps: float | None) -> SyntheticSource:
    from livetrack.synth import SceneConfig, SyntheticScene

    kwargs = parse_synth_spec(spec)
    try:
        scene = SyntheticScene(SceneConfig(**kwargs))
    except (TypeError, ValueError, ConfigError) as exc:
        raise SourceError(f"{spec}: invalid scene settings ({exc})") from None
    return SyntheticSource(scene, name=spec, loop=loop, fps=fps)


def _images_in(folder: Path) -> list[Path]:
    return sorted((p for p in folder.iterdir() if p.is_file() and _is_image(p)), key=natural_key)


def _folder_images(folder: Path) -> list[Path]:
    """Image files of a frame folder, natural order.

    A folder with an ``input/`` subfolder of images is a CDnet sequence: its
    frames are ``input/*`` (the ``ROI.bmp`` beside it is not a frame).
    """
    if (folder / "input").is_dir():
        files = _images_in(folder / "input")
        if files:
            return files
    return _images_in(folder)


def open_source(
    spec: str | int | os.PathLike[str],
    *,
    loop: bool = False,
    fps: float | None = None,
    strict: bool = False,
    queue_size: int = 2,
    reconnect: str | bool | None = None,
    backoff: Backoff | None = None,
    open_timeout: float = 10.0,
    read_timeout: float = 10.0,
    on_notice: Callable[[str], None] | None = None,
) -> FrameSource:
    """Open any frame source from one spec.

    Parameters
    ----------
    spec : str, int or PathLike
        A camera index (``0`` or ``"0"``), a video file, an image folder (or a
        CDnet sequence folder holding ``input/``), a single image, a glob
        pattern (``"frames/*.png"``), an ``rtsp://``/``rtsps://``/``rtmp://``/
        ``http://``/``https://`` URL, or ``"synth"`` / ``"synth:key=value,..."``
        (keys are :class:`livetrack.synth.SceneConfig` fields).
    loop : bool
        Files, folders and synthetic scenes start again after the last frame; so
        does a finite network file (``reconnect`` then defaults to ``"always"``).
    fps : float, optional
        Frame rate to report (and base timestamps on) instead of the source's
        own; image folders have none and default to 25.  Ignored by live sources.
    strict : bool
        Video files: raise when decoding stops early instead of ending with
        ``error`` set.
    queue_size : int
        Live sources: frames kept waiting for the reader; when full, the oldest
        is dropped (counted in ``dropped``).
    reconnect : str or bool, optional
        What a source does when it ends or drops: ``"auto"``, ``"always"`` or
        ``"never"`` (see :mod:`livetrack.io.stream`; ``True`` / ``False`` are the
        older spellings of ``"always"`` / ``"never"``).  Default: ``"auto"`` for
        network URLs (``"always"`` with ``loop=True``), ``"never"`` for cameras.
        ``"always"`` loops files, folders and synthetic scenes too.
    backoff : Backoff, optional
        Reconnection schedule (default ``Backoff()``: 0.5 s doubling to 8 s,
        give up 30 s after the drop).
    open_timeout, read_timeout : float
        Network URLs: seconds FFmpeg may wait to connect and for data.
    on_notice : callable, optional
        Live sources: told one line per drop and per reconnection (default: a
        warning of the ``livetrack.io`` logger).

    Returns
    -------
    FrameSource
        An open source; use it with ``with``.

    Raises
    ------
    SourceError
        When the spec is unknown or the input cannot be opened (the message
        names the input and the fix).
    ConfigError
        When ``reconnect`` is not a known policy.

    Examples
    --------
    >>> with open_source("synth:n_frames=3,seed=1") as src:  # doctest: +SKIP
    ...     [f.index for f in src]
    [0, 1, 2]
    """
    if isinstance(spec, bool):
        raise SourceError(f"{spec!r}: a bool is not a source; {_SPEC_HELP}")
    mode = None if reconnect is None else reconnect_mode(reconnect)
    loop = loop or mode == "always"
    live = {"queue_size": queue_size, "backoff": backoff, "on_notice": on_notice}
    if isinstance(spec, int):
        return _open_camera_source(spec, reconnect=mode, **live)
    if isinstance(spec, os.PathLike):
        return _open_path(os.fspath(spec), loop=loop, fps=fps, strict=strict)
    if not isinstance(spec, str):
        raise SourceError(f"{spec!r}: unsupported spec type {type(spec).__name__}; {_SPEC_HELP}")
    text = spec.strip()
    if not text:
        raise SourceError(f"{spec!r}: empty source spec; {_SPEC_HELP}")
    if text.isdigit():
        return _open_camera_source(int(text), reconnect=mode, **live)
    if text == "synth" or text.startswith("synth:"):
        return _open_synth(text, loop=loop, fps=fps)
    scheme, sep, _ = text.partition("://")
    if sep:
        if scheme.lower() in NETWORK_SCHEMES:
            from livetrack.io.stream import open_network_stream

            return open_network_stream(
                text,
                reconnect=mode or ("always" if loop else "auto"),
                open_timeout=open_timeout,
                read_timeout=read_timeout,
                **live,
            )
        if scheme.lower() != "file":
            raise SourceError(
                f"{text}: unsupported URL scheme {scheme!r}; use rtsp://, http:// or https://"
            )
        text = text[len("file://"):]
    return _open_path(text, loop=loop, fps=fps, strict=strict)


def _open_camera_source(
    index: int,
    *,
    queue_size: int,
    reconnect: str | None,
    backoff: Backoff | None,
    on_notice: Callable[[str], None] | None,
) -> FrameSource:
    from livetrack.io.stream import open_camera

    return open_camera(index, queue_size=queue_size, reconnect=reconnect or "never",
                       backoff=backoff, on_notice=on_notice)


def _open_path(text: str, *, loop: bool, fps: float | None, strict: bool) -> FrameSource:
    path = Path(text).expanduser()
    if path.is_dir():
        files = _folder_images(path)
        if not files:
            raise SourceError(
                f"{path}: folder holds no images (*.jpg, *.png, *.bmp, *.tif) and no input/ "
                f"subfolder with them; pass a folder of frames, a glob such as '{path}/*.png', "
                "or a video file"
            )
        return ImageSequenceSource(files, name=text, fps=fps, loop=loop)
    if path.is_file():
        if _is_image(path):
            return ImageSequenceSource([path], name=text, fps=fps, loop=loop)
        return VideoFileSource(path, loop=loop, fps=fps, strict=strict, name=text)
    if glob.has_magic(text):
        matches = sorted(
            (Path(p) for p in glob.glob(os.path.expanduser(text), recursive=True) if os.path.isfile(p)),
            key=natural_key,
        )
        if not matches:
            raise SourceError(
                f"{text}: glob pattern matches no files; check the folder and the extension "
                "(e.g. 'frames/*.png')"
            )
        return ImageSequenceSource(matches, name=text, fps=fps, loop=loop)
    if path.suffix:
        raise SourceError(f"{text}: no such file; check the path")
    raise SourceError(f"{text}: no such file or folder and not a known source spec; {_SPEC_HELP}")
