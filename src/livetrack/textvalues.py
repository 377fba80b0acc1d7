"""Parsing of command-line text: ``key=value`` values, ``--param`` lists, ``WxH`` sizes."""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

from livetrack.errors import ConfigError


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


def parse_params(items: Sequence[str] | None) -> dict[str, Any]:
    """Parse repeated ``NAME=VALUE`` options into keyword parameters.

    Parameters
    ----------
    items : sequence of str or None
        The ``--param`` values; each value is parsed by :func:`parse_value`.

    Returns
    -------
    dict
        Name -> parsed value (a later repeat of a name wins).

    Raises
    ------
    ConfigError
        When an item has no ``=`` or an empty name.

    Examples
    --------
    >>> parse_params(["alpha=0.01", "k=3"])
    {'alpha': 0.01, 'k': 3}
    """
    out: dict[str, Any] = {}
    for item in items or ():
        key, sep, value = item.partition("=")
        if not sep or not key.strip():
            raise ConfigError(f"--param {item!r}: expected NAME=VALUE, e.g. --param threshold=30")
        out[key.strip()] = parse_value(value)
    return out


def parse_size(text: str) -> tuple[int, int]:
    """Parse a ``WIDTHxHEIGHT`` frame size.

    Parameters
    ----------
    text : str
        For example ``"320x240"`` (case-insensitive ``x``).

    Returns
    -------
    (int, int)
        ``(width, height)`` in pixels.

    Raises
    ------
    ConfigError
        When the text is not two integers joined by ``x`` or a side is below 16.

    Examples
    --------
    >>> parse_size("320x240")
    (320, 240)
    """
    try:
        w, h = (int(v) for v in text.lower().split("x"))
    except ValueError:
        raise ConfigError(f"--size {text!r}: expected WIDTHxHEIGHT, e.g. 320x240") from None
    if w < 16 or h < 16:
        raise ConfigError(f"--size {text!r}: width and height must be at least 16")
    return w, h
