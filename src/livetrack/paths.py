"""Where livetrack finds the shared benchmark data.

The data folder is never part of the package.  It defaults to ``../shared/data``
relative to the current directory's project root and can be moved with the
``LIVETRACK_DATA`` environment variable.
"""

from __future__ import annotations

import os
from pathlib import Path

DATA_ENV = "LIVETRACK_DATA"


def require_model_file(path: Path, what: str, how_to_provide: str) -> None:
    """Raise a one-line :class:`~livetrack.errors.ModelError` unless ``path`` is a readable file.

    Parameters
    ----------
    path : Path
        The model file.
    what : str
        What it is, for the message (``"YuNet face model"``).
    how_to_provide : str
        The fix, appended to the message.
    """
    from livetrack.errors import ModelError

    if not path.is_file():
        problem = "is a folder, not a file" if path.is_dir() else "not found"
        raise ModelError(f"{what} {path} {problem}; {how_to_provide}")
    try:
        with path.open("rb") as handle:
            handle.read(1)
    except OSError as exc:
        raise ModelError(f"{what} {path} is unreadable ({exc.strerror}); {how_to_provide}") from exc


def shared_data_dir() -> Path:
    """Return the shared data folder (it may not exist)."""
    env = os.environ.get(DATA_ENV)
    if env:
        return Path(env).expanduser()
    here = Path(__file__).resolve()
    # src/livetrack/paths.py -> project root is three levels up.
    for root in (Path.cwd(), here.parents[2]):
        candidate = root.parent / "shared" / "data"
        if candidate.is_dir():
            return candidate
    return Path.cwd().parent / "shared" / "data"
