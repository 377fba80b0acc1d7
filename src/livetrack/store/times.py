"""Times of the event store: parsing ``--since`` / ``--until``, formatting UTC, bucket widths.

The store keeps every event's time as UTC epoch seconds (a float).  This module
turns what a person types (ISO 8601 such as ``2026-12-17T08:00``, UTC unless an
offset is given, or epoch seconds) into that number, formats it back as ISO 8601
UTC, and names the widths of the count buckets.  It imports only the standard
library, so the CLI's option parsing can use it.  This module implements no paper.
"""

from __future__ import annotations

import math
from datetime import UTC, datetime

from livetrack.errors import ConfigError

#: count bucket names -> their width in seconds (buckets start at multiples of it, UTC)
BUCKETS: dict[str, int] = {"15min": 900, "hour": 3600, "day": 86400}


def parse_time(text: str | float | int, what: str = "time") -> float:
    """UTC epoch seconds of ``text``: ISO 8601 (UTC unless it has an offset) or epoch seconds.

    Parameters
    ----------
    text : str or float or int
        ``"2026-12-17T08:00"``, ``"2026-12-17 08:00:30+01:00"``, ``"2026-12-17"``,
        ``"...Z"``, or a number of seconds since 1970-01-01 UTC (``"1797494400"``).
    what : str
        What the value is, for the error message (``"--since"``).

    Returns
    -------
    float
        Seconds since the epoch, UTC.

    Raises
    ------
    ConfigError
        When ``text`` is neither (the message shows both accepted forms).

    Examples
    --------
    >>> parse_time("1970-01-01T01:00")
    3600.0
    >>> parse_time("1970-01-01T01:00+01:00"), parse_time("90.5")
    (0.0, 90.5)
    """
    if isinstance(text, int | float) and not isinstance(text, bool):
        value = float(text)
    else:
        raw = str(text).strip()
        try:
            value = float(raw)
        except ValueError:
            try:
                moment = datetime.fromisoformat(raw)
            except ValueError:
                raise ConfigError(
                    f"{what} {raw!r}: not a time; write ISO 8601 such as 2026-12-17T08:00 "
                    "(UTC unless an offset like +01:00 is given) or epoch seconds"
                ) from None
            if moment.tzinfo is None:
                moment = moment.replace(tzinfo=UTC)
            value = moment.timestamp()
    if not math.isfinite(value):
        raise ConfigError(f"{what} {text!r}: not a finite time; give ISO 8601 or epoch seconds")
    return value


def format_time(epoch: float) -> str:
    """ISO 8601 UTC of epoch seconds, to the millisecond (``1970-01-01T00:00:01.500Z``).

    Examples
    --------
    >>> format_time(1.5)
    '1970-01-01T00:00:01.500Z'
    """
    moment = datetime.fromtimestamp(float(epoch), UTC)
    return moment.strftime("%Y-%m-%dT%H:%M:%S.") + f"{moment.microsecond // 1000:03d}Z"


def bucket_width(by: str) -> int:
    """Seconds of the bucket named ``by`` (a key of :data:`BUCKETS`).

    Raises
    ------
    ConfigError
        For an unknown name (lists the names).
    """
    try:
        return BUCKETS[by]
    except KeyError:
        raise ConfigError(
            f"counts by {by!r}: unknown bucket; choose one of: {', '.join(BUCKETS)}"
        ) from None


__all__ = ["BUCKETS", "bucket_width", "format_time", "parse_time"]
