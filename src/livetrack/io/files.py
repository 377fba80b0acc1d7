"""Writing outputs so that whatever a reader finds under the final name is valid.

One policy for every writer in livetrack:

- **Whole files** (a video, ``summary.json``, an image, a plot, a model file) are
  written under a hidden temporary name beside the final one and moved into
  place with :func:`os.replace` once complete (:func:`atomic_path` and the
  ``atomic_write_*`` helpers), so a crash or a full disk never leaves a
  truncated file under the final name, and a failed write leaves no litter.
- **Line-oriented streams** (MOTChallenge tracks, boxes CSV, JSON-lines events)
  are written under their final name by :class:`LineWriter`, whole lines at a
  time, flushed after every frame: a kill loses at most the frame being
  written, and the file is valid up to its last whole line.
- Any ``OSError`` while writing (no space, permission denied, read-only file
  system) becomes one :class:`~livetrack.errors.OutputError` line naming the
  path and what to do.

And one policy for every reader of a text input (deployment and colour files,
model manifests, ground truth, detections): :func:`read_text` (and
:func:`read_json` on top of it) raises the caller's
:class:`~livetrack.errors.LivetrackError` type with one line naming the file
when it is missing, a folder, unreadable, not UTF-8 or binary.

This module implements no paper.
"""

from __future__ import annotations

import json
import os
import tempfile
from collections.abc import Iterable, Iterator
from contextlib import contextmanager
from pathlib import Path
from types import TracebackType
from typing import IO, Any

from livetrack.errors import DatasetError, LivetrackError, OutputError


class Closeable:
    """Mixin: ``with obj:`` closes ``obj`` at the end of the block (the class defines ``close``)."""

    def close(self) -> None:  # pragma: no cover - every subclass defines it
        raise NotImplementedError

    def __enter__(self):  # noqa: ANN204 - returns the subclass
        return self

    def __exit__(self, exc_type: type[BaseException] | None, exc: BaseException | None,
                 tb: TracebackType | None) -> None:
        self.close()


def output_error(path: str | Path, what: str, exc: OSError) -> OutputError:
    """One-line :class:`OutputError` for an ``OSError`` raised while writing ``path``."""
    reason = exc.strerror or str(exc)
    fix = "free some disk space" if getattr(exc, "errno", None) == 28 else "choose a writable place"
    return OutputError(f"{path}: cannot write the {what} ({reason}); {fix}")


def ensure_dir(path: str | Path, what: str = "output folder") -> Path:
    """Create folder ``path`` (and parents) and check it is writable; return it.

    Raises
    ------
    OutputError
        When it cannot be created or written, or is an existing file.
    """
    p = Path(path)
    if p.exists() and not p.is_dir():
        raise OutputError(f"{p}: is a file, not a folder; choose another {what}")
    try:
        p.mkdir(parents=True, exist_ok=True)
        probe = p / ".livetrack-write-test"
        probe.write_bytes(b"")
        probe.unlink()
    except OSError as exc:
        raise output_error(p, what, exc) from None
    return p


@contextmanager
def atomic_path(path: str | Path, what: str = "file", suffix: str | None = None) -> Iterator[Path]:
    """A temporary path beside ``path`` that becomes ``path`` when the block succeeds.

    The block writes the temporary file (by any means: OpenCV, matplotlib,
    ``write_text``); on success it is moved over ``path`` with :func:`os.replace`,
    on an exception it is removed and the exception propagates (an ``OSError``
    as :class:`OutputError`).  ``suffix`` (default ``path``'s) matters to
    writers that choose the format from the name.

    Examples
    --------
    >>> import tempfile, pathlib
    >>> out = pathlib.Path(tempfile.mkdtemp()) / "note.txt"
    >>> with atomic_path(out) as tmp:
    ...     _ = tmp.write_text("done")
    >>> out.read_text(), sorted(p.name for p in out.parent.iterdir())
    ('done', ['note.txt'])
    """
    p = Path(path)
    try:
        p.parent.mkdir(parents=True, exist_ok=True)
        fd, name = tempfile.mkstemp(prefix=f".{p.stem}.", suffix=f".partial{suffix or p.suffix}",
                                    dir=p.parent)
        os.close(fd)
    except OSError as exc:
        raise output_error(p, what, exc) from None
    tmp = Path(name)
    try:
        yield tmp
        os.chmod(tmp, 0o644)  # mkstemp makes it private; outputs are ordinary files
        os.replace(tmp, p)
    except OSError as exc:
        tmp.unlink(missing_ok=True)
        raise output_error(p, what, exc) from None
    except BaseException:
        tmp.unlink(missing_ok=True)
        raise


def atomic_write_bytes(path: str | Path, data: bytes, what: str = "file") -> Path:
    """Write ``data`` to ``path`` atomically (see :func:`atomic_path`); return the path."""
    with atomic_path(path, what) as tmp, open(tmp, "wb") as f:
        f.write(data)
        f.flush()
        os.fsync(f.fileno())
    return Path(path)


def atomic_write_text(path: str | Path, text: str, what: str = "file") -> Path:
    """Write UTF-8 ``text`` to ``path`` atomically; return the path."""
    return atomic_write_bytes(path, text.encode("utf-8"), what)


def atomic_write_json(path: str | Path, payload: Any, what: str = "summary") -> Path:
    """Write ``payload`` as indented JSON to ``path`` atomically; return the path."""
    return atomic_write_text(path, json.dumps(payload, indent=2, default=str) + "\n", what)


def atomic_write_image(path: str | Path, image: Any, what: str = "image",
                       params: Iterable[int] = ()) -> Path:
    """Encode ``image`` with OpenCV (format from the suffix) and write it atomically."""
    import cv2

    p = Path(path)
    ok, buf = cv2.imencode(p.suffix or ".png", image, list(params))
    if not ok:
        raise OutputError(f"{p}: OpenCV cannot encode the {what} as {p.suffix or '.png'}")
    return atomic_write_bytes(p, buf.tobytes(), what)


class LineWriter(Closeable):
    """A text file written under its final name, whole lines at a time, flushed per call.

    Each :meth:`write_lines` call is one unbuffered write of whole UTF-8 lines;
    if it fails part-way (a full disk), the file is cut back to its length
    before the call, so it always ends on a whole line.

    Parameters
    ----------
    path : str or Path
        The file; parent folders are created and an existing file is replaced.
    what : str
        What the file is, for error messages ("tracks file", "event log").
    header : str, optional
        A first line (without newline), e.g. a CSV header.
    shown_as : str or Path, optional
        The name errors give the file, when ``path`` is a temporary one that
        will be moved into place (default ``path``).

    Raises
    ------
    OutputError
        When the file cannot be created or written.

    Examples
    --------
    >>> import tempfile, pathlib
    >>> out = pathlib.Path(tempfile.mkdtemp()) / "rows.csv"
    >>> with LineWriter(out, "rows file", header="a,b") as w:
    ...     w.write_lines(["1,2", "3,4"])
    >>> out.read_text().splitlines(), w.lines
    (['a,b', '1,2', '3,4'], 3)
    """

    def __init__(self, path: str | Path, what: str = "file", header: str | None = None, *,
                 shown_as: str | Path | None = None) -> None:
        self.path = Path(path)
        self.what = what
        #: the name errors give the file (the final name when ``path`` is a temporary one)
        self.shown_as = Path(shown_as) if shown_as is not None else self.path
        self.lines = 0
        self.size = 0
        try:
            self.path.parent.mkdir(parents=True, exist_ok=True)
            if self.path.is_dir():
                raise IsADirectoryError(21, "it is a folder", str(self.path))
            self._fd: int | None = os.open(self.path, os.O_WRONLY | os.O_CREAT | os.O_TRUNC, 0o644)
        except OSError as exc:
            raise output_error(self.shown_as, what, exc) from None
        if header is not None:
            self.write_lines([header])

    @property
    def closed(self) -> bool:
        """True after :meth:`close`."""
        return self._fd is None

    def write_lines(self, lines: Iterable[str]) -> None:
        """Append ``lines`` (without newlines) in one write; nothing half-written stays."""
        if self._fd is None:
            raise OutputError(f"{self.shown_as}: the {self.what} is closed; open a new writer")
        block = [line + "\n" for line in lines]
        if not block:
            return
        data = memoryview("".join(block).encode("utf-8"))
        try:
            done = 0
            while done < len(data):
                done += os.write(self._fd, data[done:])
        except OSError as exc:
            try:
                os.ftruncate(self._fd, self.size)  # back to the last whole line
            except OSError:
                pass
            self._close_fd()
            raise output_error(self.shown_as, self.what, exc) from None
        self.size += len(data)
        self.lines += len(block)

    def _close_fd(self) -> None:
        fd, self._fd = self._fd, None
        if fd is not None:
            os.close(fd)

    def close(self) -> None:
        """Close the file (idempotent); every line written is already on disk's page cache."""
        try:
            self._close_fd()
        except OSError as exc:
            raise output_error(self.shown_as, self.what, exc) from None


# --------------------------------------------------------------------------- reading text inputs


def read_text(path: str | Path, what: str = "file",
              error: type[LivetrackError] = DatasetError, hint: str = "check the path") -> str:
    """The UTF-8 text of the input file ``path`` (a leading byte-order mark dropped).

    Parameters
    ----------
    path : str or Path
        The file.
    what : str
        What the file is, for the message ("deployment file", "ground-truth file").
    error : type
        The :class:`~livetrack.errors.LivetrackError` subclass to raise.
    hint : str
        The fix named when the file is missing or cannot be read.

    Raises
    ------
    LivetrackError
        ``error``, one line naming the file, when it is missing, a folder,
        unreadable, not UTF-8 or binary (holds NUL bytes).

    Examples
    --------
    >>> import tempfile, pathlib
    >>> f = pathlib.Path(tempfile.mkdtemp()) / "a.txt"
    >>> _ = f.write_bytes(b"\\xff\\xfe1 2")
    >>> read_text(f, "range file")
    Traceback (most recent call last):
    ...
    livetrack.errors.DatasetError: ...a.txt: is not UTF-8 text (byte 0), so not a range file; pass the right file or save it as UTF-8
    """
    p = Path(path)
    try:
        data = p.read_bytes()
    except OSError as exc:
        raise _read_error(p, exc, what, error, hint) from None
    try:
        text = data.decode("utf-8")
    except UnicodeDecodeError as exc:
        raise error(f"{p}: is not UTF-8 text (byte {exc.start}), so not a {what}; pass the "
                    "right file or save it as UTF-8") from None
    if "\0" in text:
        raise error(f"{p}: holds NUL bytes, so it is a binary file, not a {what}; pass the "
                    "text file")
    return text.removeprefix("\ufeff")


def _read_error(p: Path, exc: OSError, what: str, error: type[LivetrackError],
                hint: str) -> LivetrackError:
    """The one-line error for an input that cannot be opened or read."""
    if isinstance(exc, FileNotFoundError):
        return error(f"{p}: missing: cannot read the {what} (no such file); {hint}")
    if isinstance(exc, IsADirectoryError):
        return error(f"{p}: is a folder, not a {what}; pass the file itself")
    return error(f"{p}: cannot read the {what} ({exc.strerror or exc}); {hint}")


def open_text(path: str | Path, what: str = "file",
              error: type[LivetrackError] = DatasetError, hint: str = "check the path") -> IO[str]:
    """Open the input file ``path`` as UTF-8 text for reading a part at a time.

    The errors of opening are :func:`read_text`'s; a ``UnicodeDecodeError`` of a
    later read is the caller's to turn into its own line (it knows where it was).
    """
    p = Path(path)
    try:
        if p.is_dir():
            raise IsADirectoryError(21, "is a folder", str(p))
        return open(p, encoding="utf-8")
    except OSError as exc:
        raise _read_error(p, exc, what, error, hint) from None


def read_json(path: str | Path, what: str = "JSON file",
              error: type[LivetrackError] = DatasetError, hint: str = "check the path") -> Any:
    """The parsed JSON document of ``path`` (read by :func:`read_text`).

    Raises
    ------
    LivetrackError
        ``error`` as :func:`read_text` does, or when the text is not JSON (naming
        the line and column).  The caller checks the types of the values.
    """
    text = read_text(path, what, error, hint)
    try:
        return json.loads(text)
    except json.JSONDecodeError as exc:
        raise error(f"{path}:{exc.lineno}: the {what} is not valid JSON ({exc.msg} at column "
                    f"{exc.colno}); fix that line") from None
    except RecursionError:
        raise error(f"{path}: the {what} nests too deeply to be read; fix the file") from None


__all__ = [
    "Closeable",
    "LineWriter",
    "atomic_path",
    "atomic_write_bytes",
    "atomic_write_image",
    "atomic_write_json",
    "atomic_write_text",
    "open_text",
    "ensure_dir",
    "output_error",
    "read_json",
    "read_text",
]
