"""Tests of livetrack.params: kinds, finite numbers and declared ranges of parameters."""

from __future__ import annotations

from dataclasses import dataclass
from typing import ClassVar, Literal

import pytest

from livetrack.errors import ConfigError
from livetrack.motion.registry import MODELS
from livetrack.params import check_fields, check_value, normalise, value_problem
from livetrack.track.single.registry import SINGLE_TRACKERS


@pytest.mark.parametrize("hint, value, problem", [
    (int, 3, None), (int, 3.0, None), (int, 3.5, "not a whole number"), (int, True, "kind"),
    (int, 2**40, "beyond ±2147483647"), (float, float("inf"), "not a finite number"),
    (float, 1e12, "beyond ±1e+09"), (float, 2, None), (bool, 1, None), (bool, "yes", "kind"),
    (str, 3, "kind"), (Literal["fill", "mean"], "fill", None), (Literal["fill", "mean"], 1, "kind"),
    (tuple[float, float], [1, 2.5], None), (tuple[float, float], [1, "x"], "kind"),
    (tuple[float, float], [1, float("nan")], "not a finite number"),
    (float | None, None, None), (int | None, float("nan"), "not a finite number"),
])
def test_value_problem(hint, value, problem):
    assert value_problem(hint, value) == problem


def test_messages_name_the_parameter_the_value_and_what_is_allowed():
    with pytest.raises(ConfigError, match=r"^blobs: min_area='abc' is a str; pass an integer$"):
        check_value("blobs", "min_area", "abc", int)
    with pytest.raises(ConfigError, match=r"k=500 is outside its range; pass a number in "
                                          r"\[0\.01, 100\]"):
        check_value("median", "k", 500, float, bounds=(0.01, 100))
    assert normalise(int, 7.0) == 7 and type(normalise(float, 7.0)) is float


@dataclass(frozen=True)
class Widget:
    size: int = 3
    mode: Literal["a", "b"] = "a"
    param_ranges: ClassVar[dict] = {"size": (1, 9)}


def test_check_fields_reads_names_kinds_and_declared_ranges():
    check_fields(Widget, {"size": 9, "mode": "b"}, "widget")
    with pytest.raises(ConfigError, match=r"widget has no parameter colour; valid: size, mode"):
        check_fields(Widget, {"colour": 1}, "widget")
    with pytest.raises(ConfigError, match=r"widget: size=10 is outside its range"):
        check_fields(Widget, {"size": 10}, "widget")
    with pytest.raises(ConfigError, match=r"widget: mode='c' is a str; pass .*one of 'a', 'b'"):
        check_fields(Widget, {"mode": "c"}, "widget")


@pytest.mark.parametrize("registry, name, params, match", [
    (MODELS, "framediff", {"median_size": 2**31 - 1}, r"median_size=2147483647 is outside"),
    (MODELS, "kde", {"n_samples": 10**6}, r"n_samples=1000000 is outside .* \[1, 500\]"),
    (MODELS, "gaussian", {"min_sigma": 1e-300}, r"min_sigma=1e-300 is outside"),
    (MODELS, "mog2", {"n_mixtures": 300}, r"n_mixtures=300 is outside .* \[1, 255\]"),
    (SINGLE_TRACKERS, "particle", {"n_particles": 10**6}, r"n_particles=1000000 is outside"),
    (SINGLE_TRACKERS, "dcf", {"kernel_sigma": 0}, r"kernel_sigma=0 is outside"),
    (SINGLE_TRACKERS, "klt", {"max_level": 2**31 - 1}, r"max_level=2147483647 is outside"),
])
def test_declared_ranges_refuse_values_that_exhaust_memory_or_divide_by_zero(
        registry, name, params, match):
    with pytest.raises(ConfigError, match=match):
        registry.build(name, **params)


def test_a_whole_float_reaches_an_int_parameter_as_an_int():
    model = MODELS.build("framediff", median_size=3.0)
    assert type(model.median_size) is int
