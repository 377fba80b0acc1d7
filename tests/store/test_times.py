"""Tests of livetrack.store.times: ISO 8601 / epoch parsing, UTC formatting, bucket widths."""

from __future__ import annotations

import pytest

from livetrack.errors import ConfigError
from livetrack.store.times import BUCKETS, bucket_width, format_time, parse_time

DAY = 86400.0
# 2026-12-17T00:00Z, worked out by hand: 56 years of 365 days + 14 leap days to 2026-01-01,
# then 350 days (Jan..Nov 334 + 16)
DEC17 = (56 * 365 + 14 + 350) * DAY


@pytest.mark.parametrize("text, expected", [
    ("2026-12-17T08:00", DEC17 + 8 * 3600),            # naive: UTC
    ("2026-12-17 08:00:30", DEC17 + 8 * 3600 + 30),
    ("2026-12-17T08:00Z", DEC17 + 8 * 3600),
    ("2026-12-17T09:00+01:00", DEC17 + 8 * 3600),      # an offset is honoured
    ("2026-12-17", DEC17),
    ("1797494400", 1797494400.0),                      # epoch seconds
    ("  12.5 ", 12.5),
    (42, 42.0),
])
def test_parse_time_accepts_iso_8601_and_epoch_seconds(text, expected):
    assert parse_time(text) == pytest.approx(expected)


@pytest.mark.parametrize("text", ["yesterday", "2026-13-01", "", "nan", "inf"])
def test_parse_time_refuses_other_text_in_one_line(text):
    with pytest.raises(ConfigError) as exc:
        parse_time(text, "--since")
    msg = str(exc.value)
    assert "--since" in msg and "\n" not in msg
    if text not in ("nan", "inf"):
        assert "2026-12-17T08:00" in msg and "epoch seconds" in msg


def test_format_time_is_iso_utc_to_the_millisecond_and_parses_back():
    text = format_time(DEC17 + 8 * 3600 + 1.25)
    assert text == "2026-12-17T08:00:01.250Z"
    assert parse_time(text) == pytest.approx(DEC17 + 8 * 3600 + 1.25)


def test_bucket_widths():
    assert BUCKETS == {"15min": 900, "hour": 3600, "day": 86400}
    assert bucket_width("15min") == 900
    with pytest.raises(ConfigError, match="15min, hour, day"):
        bucket_width("week")
