"""Tests of livetrack.textvalues: ``key=value`` values, ``--param`` lists and ``WxH`` sizes."""

import pytest

from livetrack.errors import ConfigError
from livetrack.textvalues import parse_params, parse_size, parse_value


def test_parse_value_and_params():
    assert parse_value("3") == 3 and parse_value("0.25") == 0.25
    assert parse_value("True") is True and parse_value("none") is None and parse_value("abc") == "abc"
    assert parse_params(["a=1", "b=x"]) == {"a": 1, "b": "x"}
    assert parse_params([" k = 3", "k=4"]) == {"k": 4} and parse_params(None) == {}
    with pytest.raises(ConfigError, match="expected NAME=VALUE"):
        parse_params(["oops"])
    with pytest.raises(ConfigError, match="expected NAME=VALUE"):
        parse_params(["=3"])


def test_parse_size():
    assert parse_size("320x240") == (320, 240) and parse_size("640X480") == (640, 480)
    with pytest.raises(ConfigError, match="expected WIDTHxHEIGHT"):
        parse_size("big")
    with pytest.raises(ConfigError, match="at least 16"):
        parse_size("8x8")
