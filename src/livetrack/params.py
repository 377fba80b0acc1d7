"""Kind and range checks of parameter values: one place for ``--param``, TOML and the API.

Every parameter a user gives (``--param NAME=VALUE``, a deployment file's
``params`` / ``blobs`` tables, the dashboard's settings) reaches a factory
through :meth:`livetrack.registry.Registry.check` or :func:`check_fields`, and
both judge each value here against the annotation of the parameter it is for:

- ``int``: a whole number (``4`` or ``4.0``), not a bool, within ``±MAX_INT``;
- ``float``: any finite real number within ``±MAX_FLOAT`` (an ``int`` too);
- ``bool``: ``true`` / ``false`` (or 0 / 1);
- ``str``: a string; a ``Literal[...]``: one of its values;
- ``tuple[float, float]``: a list of exactly that many values of those kinds,
  ``tuple[int, ...]`` / ``Sequence[float]``: a list of any length;
- unions (``float | None``) accept what any arm accepts.

The bounds keep a value out of the range where numpy and OpenCV overflow
(float32 casts, ``int`` arguments of C functions).  A factory (class or
function) or configuration dataclass may declare tighter ranges in a
``param_ranges`` attribute, ``{"median_size": (0, 99), "min_sigma": (1e-3, None)}``
(``None``: no bound on that side), for the parameters whose sizes reach memory
or kernels (sample counts, kernel sizes, sigma floors); they are checked here
too, before the factory runs, and the factory's own checks then say which
values in range make sense together (an odd kernel size, ``min <= max``).  A
value of the wrong kind or outside its range is one
:class:`~livetrack.errors.ConfigError` line that names the parameter, the value
and what is allowed.  Nothing heavy is imported here.  This module implements
no paper.
"""

from __future__ import annotations

import dataclasses
import math
import numbers
import os
import types
import typing
from collections.abc import Callable, Mapping, Sequence
from typing import Any

from livetrack.errors import ConfigError

#: largest magnitude of an ``int`` parameter (OpenCV's C ``int``)
MAX_INT = 2**31 - 1
#: largest magnitude of a ``float`` parameter: squares and float32 casts stay finite
MAX_FLOAT = 1e9

#: common ``param_ranges`` entries: a kernel or window side in pixels, a count of per-pixel
#: samples or frames kept (memory grows with it), a floor or start of a standard deviation
KERNEL_SIZE = (0, 99)
SAMPLE_COUNT = (1, 500)
SIGMA = (1e-3, 1e4)

Bounds = tuple[float | None, float | None]

__all__ = ["KERNEL_SIZE", "MAX_FLOAT", "MAX_INT", "SAMPLE_COUNT", "SIGMA", "check_fields",
           "check_value", "declared_ranges", "describe_kind", "field_hints", "normalise",
           "value_problem"]


def _is_bool(value: Any) -> bool:
    return type(value).__name__ in ("bool", "bool_")


def _arms(hint: Any) -> tuple[Any, ...] | None:
    origin = typing.get_origin(hint)
    if origin is typing.Union or origin is types.UnionType:
        return typing.get_args(hint)
    return None


def describe_kind(hint: Any) -> str:
    """What ``hint`` allows, in words ("an integer", "a number or none").

    Examples
    --------
    >>> describe_kind(int), describe_kind(float | None), describe_kind(tuple[int, int])
    ('an integer', 'a number or none', 'a list of 2 integers')
    """
    if hint is None or hint is Any:
        return "any value"
    if hint is type(None):
        return "none"
    arms = _arms(hint)
    if arms is not None:
        return " or ".join(dict.fromkeys(describe_kind(a) for a in arms))
    origin = typing.get_origin(hint)
    if origin is typing.Literal:
        return "one of " + ", ".join(repr(v) for v in typing.get_args(hint))
    base = origin or hint
    if base is bool:
        return "true or false"
    if base is int:
        return "an integer"
    if base is float:
        return "a number"
    if base is str or (isinstance(base, type) and issubclass(base, os.PathLike)):
        return "a string"
    if base in (tuple, list, Sequence):
        args = typing.get_args(hint)
        if base is tuple and args and args[-1] is not Ellipsis:
            kinds = {describe_kind(a) for a in args}
            if len(kinds) == 1:
                return f"a list of {len(args)} {_plural(kinds.pop())}"
            return f"a list of {len(args)} values"
        return f"a list of {_plural(describe_kind(args[0]))}" if args else "a list"
    if base in (dict, Mapping):
        return "a table"
    if base is Callable:
        return "a function"
    return getattr(base, "__name__", str(base))


def _plural(kind: str) -> str:
    for article in ("an ", "a "):
        if kind.startswith(article):
            return kind[len(article):] + "s"
    return kind


def _number_problem(value: Any, whole: bool) -> str | None:
    if _is_bool(value) or not isinstance(value, numbers.Real):
        return "kind"
    if isinstance(value, numbers.Integral):
        return None if abs(int(value)) <= MAX_INT else f"beyond ±{MAX_INT}"
    v = float(value)
    if not math.isfinite(v):
        return "not a finite number"
    if whole and not v.is_integer():
        return "not a whole number"
    limit = MAX_INT if whole else MAX_FLOAT
    return None if abs(v) <= limit else f"beyond ±{limit:g}"


def value_problem(hint: Any, value: Any) -> str | None:
    """Why ``value`` does not fit ``hint``: ``None`` when it does, ``"kind"`` for a
    value of another kind, else the rule it breaks ("not a finite number").

    Hints this module does not know (a class, ``Any``) accept anything: the factory
    checks those itself.

    Examples
    --------
    >>> value_problem(int, 3), value_problem(int, "3"), value_problem(float, float("nan"))
    (None, 'kind', 'not a finite number')
    >>> value_problem(tuple[float, float], [1, 2.5]), value_problem(tuple[float, float], [1])
    (None, 'kind')
    """
    if hint is None or hint is Any:
        return None
    if hint is type(None):
        return None if value is None else "kind"
    arms = _arms(hint)
    if arms is not None:
        problems = [value_problem(arm, value) for arm in arms]
        if None in problems:
            return None
        return next((p for p in problems if p != "kind"), "kind")
    origin = typing.get_origin(hint)
    if origin is typing.Literal:
        return None if any(value == v and type(value) is type(v)
                           for v in typing.get_args(hint)) else "kind"
    base = origin or hint
    if base is bool:
        ok = _is_bool(value) or (isinstance(value, numbers.Integral) and value in (0, 1))
        return None if ok else "kind"
    if base is int or base is float:
        return _number_problem(value, whole=base is int)
    if base is str or (isinstance(base, type) and issubclass(base, os.PathLike)):
        return None if isinstance(value, str | os.PathLike) else "kind"
    if base in (tuple, list, Sequence):
        if type(value).__name__ == "ndarray":
            return None
        if not isinstance(value, tuple | list):
            return "kind"
        args = typing.get_args(hint)
        if not args:
            return None
        if base is tuple and args[-1] is not Ellipsis:
            if len(value) != len(args):
                return "kind"
            problems = [value_problem(a, v) for a, v in zip(args, value, strict=True)]
        else:
            problems = [value_problem(args[0], v) for v in value]
        return next((p for p in problems if p is not None), None)
    if base in (dict, Mapping):
        return None if isinstance(value, Mapping) else "kind"
    if base is Callable:
        return None if callable(value) else "kind"
    return None


def declared_ranges(*owners: Any) -> dict[str, Bounds]:
    """The ``param_ranges`` of ``owners`` merged (a later owner wins for a name)."""
    out: dict[str, Bounds] = {}
    for owner in owners:
        out.update(getattr(owner, "param_ranges", None) or {})
    return out


def _bounds_text(bounds: Bounds) -> str:
    lo, hi = bounds
    if lo is not None and hi is not None:
        return f"in [{lo:g}, {hi:g}]"
    return f">= {lo:g}" if lo is not None else f"<= {hi:g}"


def _outside(value: Any, bounds: Bounds) -> bool:
    lo, hi = bounds
    if isinstance(value, tuple | list):
        return any(_outside(v, bounds) for v in value)
    if _is_bool(value) or not isinstance(value, numbers.Real):
        return False  # the kind check speaks for these (None where allowed, text, ...)
    return (lo is not None and value < lo) or (hi is not None and value > hi)


def normalise(hint: Any, value: Any) -> Any:
    """``value`` as the factory wants it: a whole float for an ``int`` parameter becomes
    that ``int`` (``median_size = 5.0`` in a TOML file, ``--param seed=1e3``); anything
    else is returned unchanged.

    Examples
    --------
    >>> normalise(int, 5.0), normalise(float, 5.0), normalise(int | None, 2.0)
    (5, 5.0, 2)
    """
    if not isinstance(value, float) or _is_bool(value) or not value.is_integer():
        return value
    arms = _arms(hint) or (hint,)
    kinds = {typing.get_origin(a) or a for a in arms}
    return int(value) if int in kinds and float not in kinds else value


def check_value(what: str, key: str, value: Any, hint: Any, spelt: str = "",
                bounds: Bounds | None = None) -> None:
    """Raise one :class:`ConfigError` line when ``value`` does not fit ``hint`` (or ``bounds``).

    Parameters
    ----------
    what : str
        Who takes the parameter ("background model 'kestrel'", "blob stage").
    key : str
        The parameter's name.
    value : Any
        The value given.
    hint : Any
        The parameter's annotation, resolved (``int``, ``float | None``, ...).
    spelt : str
        The annotation as written in the source, named in the message
        (default: :func:`describe_kind` of ``hint``).
    bounds : (low, high), optional
        The declared range (``param_ranges``) of a number, or of each number of a list.

    Examples
    --------
    >>> check_value("blob stage", "min_area", "abc", int)
    Traceback (most recent call last):
    ...
    livetrack.errors.ConfigError: blob stage: min_area='abc' is a str; pass an integer
    """
    problem = value_problem(hint, value)
    if problem is None and (bounds is None or not _outside(value, bounds)):
        return
    allowed = describe_kind(hint)
    wanted = f"{spelt} ({allowed})" if spelt and spelt != allowed else allowed
    if problem is None:
        raise ConfigError(f"{what}: {key}={value!r} is outside its range; pass {allowed} "
                          f"{_bounds_text(bounds)}")
    if problem == "kind":
        raise ConfigError(f"{what}: {key}={value!r} is a {type(value).__name__}; pass {wanted}")
    raise ConfigError(f"{what}: {key}={value!r} is {problem}; pass {wanted}")


def field_hints(cls: type) -> dict[str, Any]:
    """The resolved annotations of the ``__init__`` fields of dataclass ``cls``."""
    try:
        hints = typing.get_type_hints(cls)
    except Exception:  # an annotation that does not resolve: judged as unknown (anything)
        hints = {}
    return {f.name: hints.get(f.name) for f in dataclasses.fields(cls) if f.init}


def check_fields(cls: type, params: Mapping[str, Any], what: str) -> None:
    """Check that ``params`` are fields of dataclass ``cls`` with values of their kinds.

    Raises
    ------
    ConfigError
        For a name that is not a field (listing the valid ones) or a value of the
        wrong kind (:func:`check_value`).

    Examples
    --------
    >>> @dataclasses.dataclass
    ... class Blob:
    ...     min_area: int = 50
    >>> check_fields(Blob, {"min_area": 10}, "blob stage")
    >>> check_fields(Blob, {"area": 10}, "blob stage")
    Traceback (most recent call last):
    ...
    livetrack.errors.ConfigError: blob stage has no parameter area; valid: min_area
    """
    hints = field_hints(cls)
    unknown = sorted(set(params) - set(hints))
    if unknown:
        raise ConfigError(f"{what} has no parameter {', '.join(unknown)}; "
                          f"valid: {', '.join(hints) or 'none'}")
    ranges = declared_ranges(cls)
    spelt = {f.name: f.type if isinstance(f.type, str) else "" for f in dataclasses.fields(cls)}
    for key, value in params.items():
        check_value(what, key, value, hints[key], spelt[key], ranges.get(key))
