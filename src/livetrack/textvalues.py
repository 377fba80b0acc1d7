"""Parsing of ``key=value`` text from the command line and source specs."""

from __future__ import annotations

from typing import Any


def parse_value(text: str) -> Any:
    """Parse one ``key=value`` value: int, float, bool, ``None`` or else the string.

    Examples
    --------
    >>> [parse_value(v) for v in ["3", "0.5", "true", "None", "gradual", "'4'"]]
    [3, 0.5, True, None, 'gradual', '4']
    """
    text = text.strip()
    if len(text) >= 2 and text[0] == text[-1] and text[0] in "'\"":
        return text[1:-1]
    low = text.lower()
    if low in ("true", "yes", "on"):
        return True
    if low in ("false", "no", "off"):
        return False
    if low in ("none", "null"):
        return None
    for kind in (int, float):
        try:
            return kind(text)
        except ValueError:
            pass
    return text
