"""A progress bar on stderr that shows frames per second (tqdm), and warnings printed beside it."""

from __future__ import annotations

import sys

from tqdm import tqdm


def frame_bar(total: int | None, desc: str, enabled: bool = True) -> tqdm:
    """A tqdm bar counting frames; ``enabled=False`` gives a silent bar."""
    return tqdm(total=total, desc=desc, unit="frame", disable=not enabled, dynamic_ncols=True, leave=False)


def warn(message: str) -> None:
    """Print ``livetrack: warning: <message>`` as one line on stderr, above any progress bar.

    Safe to call from another thread (a live source's reader tells its drops and
    reconnections this way, see :mod:`livetrack.io.stream`).
    """
    tqdm.write(f"livetrack: warning: {message}", file=sys.stderr)
    sys.stderr.flush()
