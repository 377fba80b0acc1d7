"""A progress bar on stderr that shows frames per second (tqdm)."""

from __future__ import annotations

from tqdm import tqdm


def frame_bar(total: int | None, desc: str, enabled: bool = True) -> tqdm:
    """A tqdm bar counting frames; ``enabled=False`` gives a silent bar."""
    return tqdm(total=total, desc=desc, unit="frame", disable=not enabled, dynamic_ncols=True, leave=False)
