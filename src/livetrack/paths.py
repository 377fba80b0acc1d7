"""Where livetrack finds the shared benchmark data.

The data folder is never part of the package.  It defaults to ``../shared/data``
relative to the current directory's project root and can be moved with the
``LIVETRACK_DATA`` environment variable.
"""

from __future__ import annotations

import os
from pathlib import Path

DATA_ENV = "LIVETRACK_DATA"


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
