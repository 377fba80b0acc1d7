"""Name -> factory registries with lazy imports and introspected parameters.

Every algorithm family (background models, trackers, ...) has one
:class:`Registry`.  An entry names a factory by ``"module:attribute"`` so that
listing the registry imports nothing heavy; :meth:`Registry.describe` reads the
factory's signature and numpy-style docstring to document its parameters for
``livetrack methods``, config files and the dashboard, and :meth:`Registry.build`
checks the names and kinds of the parameters against the same description
before it calls the factory.

A factory whose parameters live in a dataclass names it in a ``config_class``
attribute (:class:`livetrack.track.multi.MultiTracker`); a preset function
that forwards ``**params`` to such a factory is marked with
:func:`configured_by`.  Their parameters are the dataclass fields, documented
by the ``Parameters`` section of the dataclass docstring.
"""

from __future__ import annotations

import dataclasses
import importlib
import inspect
import re
import sys
from collections.abc import Callable, Mapping
from dataclasses import dataclass
from typing import Any, TypeVar

from livetrack.errors import ConfigError
from livetrack.params import check_value, declared_ranges, normalise

_F = TypeVar("_F", bound=Callable[..., Any])


def configured_by(config_class: type, fixed: tuple[str, ...] = ()) -> Callable[[_F], _F]:
    """Mark a preset whose ``**params`` are fields of the dataclass ``config_class``.

    The decorated function gets the attributes ``config_class`` and ``fixed_fields``: the
    registry then describes the preset's own parameters followed by the other fields of
    ``config_class`` except ``fixed``, and accepts exactly those names.

    Parameters
    ----------
    config_class : type
        The dataclass whose fields the preset forwards.
    fixed : tuple of str
        Fields the preset sets itself (``motion_model`` of a motion-model preset): they are
        not parameters of the preset.

    Examples
    --------
    >>> @dataclass(frozen=True)
    ... class Config:
    ...     size: int = 3
    ...     mode: str = "a"
    >>> @configured_by(Config, fixed=("mode",))
    ... def preset(**params):
    ...     return Config(mode="b", **params)
    >>> preset.config_class is Config, preset.fixed_fields
    (True, ('mode',))
    """
    if not (isinstance(config_class, type) and dataclasses.is_dataclass(config_class)):
        raise TypeError(f"configured_by needs a dataclass, got {config_class!r}")
    names = {f.name for f in dataclasses.fields(config_class)}
    if not set(fixed) <= names:
        raise TypeError(f"configured_by: {sorted(set(fixed) - names)} are not fields of {config_class}")

    def mark(factory: _F) -> _F:
        factory.config_class = config_class  # type: ignore[attr-defined]
        factory.fixed_fields = tuple(fixed)  # type: ignore[attr-defined]
        return factory

    return mark


def config_class_of(factory: Callable[..., Any]) -> type | None:
    """The dataclass in ``factory.config_class``, or None when it has none."""
    cls = getattr(factory, "config_class", None)
    return cls if isinstance(cls, type) and dataclasses.is_dataclass(cls) else None


def _config_fields(factory: Callable[..., Any]) -> list[dataclasses.Field]:
    """The fields of the factory's ``config_class`` that it takes as parameters."""
    config = config_class_of(factory)
    if config is None:
        return []
    fixed = set(getattr(factory, "fixed_fields", ()))
    return [f for f in dataclasses.fields(config) if f.init and f.name not in fixed]


@dataclass(frozen=True)
class Parameter:
    """One documented factory parameter."""

    name: str
    default: Any
    annotation: str
    doc: str


@dataclass(frozen=True)
class Entry:
    """A registered factory: ``target`` is ``"package.module:attribute"``."""

    name: str
    target: str
    summary: str = ""

    def load(self) -> Callable[..., Any]:
        module_name, _, attr = self.target.partition(":")
        module = importlib.import_module(module_name)
        return getattr(module, attr)


def _parameter_docs(doc: str) -> dict[str, str]:
    """Parse the ``Parameters`` section of a numpy-style docstring."""
    out: dict[str, str] = {}
    lines = inspect.cleandoc(doc or "").splitlines()
    try:
        start = next(i for i, line in enumerate(lines) if line.strip() == "Parameters")
    except StopIteration:
        return out
    current = None
    for line in lines[start + 2 :]:
        if line.strip() and set(line.strip()) == {"-"}:
            break  # next section's underline
        if not line.strip():
            continue
        m = re.match(r"^(\w+)\s*:", line)
        if m and not line.startswith(" "):
            current = m.group(1)
            out[current] = ""
        elif current is not None and line.startswith(" "):
            out[current] = (out[current] + " " + line.strip()).strip()
        elif not line.startswith(" "):
            # A section title such as "Returns" (its underline follows).
            if current is not None and out.get(current) == "":
                pass
            current = None
    return out


def _annotation_text(annotation: Any) -> str:
    """An annotation as text (``""`` when absent)."""
    if annotation is inspect.Parameter.empty or annotation is dataclasses.MISSING:
        return ""
    return annotation if isinstance(annotation, str) else getattr(annotation, "__name__", str(annotation))


def _resolve(annotation: Any, owner: Any) -> Any:
    """The annotation evaluated in the module of ``owner``; None when it cannot be."""
    if annotation is inspect.Parameter.empty:
        return None
    if not isinstance(annotation, str):
        return annotation
    module = sys.modules.get(getattr(owner, "__module__", ""), None)
    try:
        return eval(annotation, vars(module) if module else {})  # the factory's own source
    except Exception:
        return None


class Registry:
    """A family of named factories.

    Parameters
    ----------
    family : str
        Human name of the family, used in error messages ("background model").
    """

    def __init__(self, family: str) -> None:
        self.family = family
        self._entries: dict[str, Entry] = {}

    def add(self, name: str, target: str, summary: str = "") -> None:
        """Register ``target`` (``"module:attribute"``) under ``name``."""
        if name in self._entries:
            raise ValueError(f"{self.family} {name!r} is already registered")
        self._entries[name] = Entry(name, target, summary)

    def names(self) -> list[str]:
        """Registered names in registration order."""
        return list(self._entries)

    def __contains__(self, name: object) -> bool:
        return name in self._entries

    def entry(self, name: str) -> Entry:
        """The entry for ``name`` or a :class:`ConfigError` that lists the choices."""
        try:
            return self._entries[name]
        except KeyError:
            choices = ", ".join(self._entries)
            raise ConfigError(
                f"unknown {self.family} {name!r}; choose one of: {choices}"
            ) from None

    def factory(self, name: str) -> Callable[..., Any]:
        """Import and return the factory registered as ``name``."""
        return self.entry(name).load()

    def build(self, name: str, **params: Any) -> Any:
        """Build ``name`` with keyword parameters after checking them.

        Raises
        ------
        ConfigError
            For an unknown name, a parameter the factory does not have (see
            :meth:`describe`; a factory taking ``**kwargs`` without a ``config_class``
            checks its own), a missing required parameter, or a value of the wrong kind
            for its annotation (a string for a number, None for a required number, a
            non-finite or out-of-range number, ...: :func:`livetrack.params.value_problem`)
            or outside the range the factory declares in ``param_ranges``.
            Whatever the factory itself raises, a ``ConfigError`` for a bad value or a bug,
            propagates unchanged.
        """
        factory = self.factory(name)
        return factory(**self._checked(name, params, factory))

    def check(self, name: str, params: Mapping[str, Any],
              factory: Callable[..., Any] | None = None) -> None:
        """Check the names, kinds and ranges of ``params`` for ``name`` without building it.

        Raises
        ------
        ConfigError
            As :meth:`build` does before it calls the factory.
        """
        self._checked(name, params, factory or self.factory(name))

    def _checked(self, name: str, params: Mapping[str, Any],
                 factory: Callable[..., Any]) -> dict[str, Any]:
        """``params`` checked (see :meth:`check`) and normalised for the factory (a whole
        float for an ``int`` parameter becomes an int: :func:`livetrack.params.normalise`)."""
        sig = inspect.signature(factory)
        named = [p for p in sig.parameters.values()
                 if p.kind not in (p.VAR_POSITIONAL, p.VAR_KEYWORD) and p.name != "self"]
        accepts_kwargs = any(p.kind is p.VAR_KEYWORD for p in sig.parameters.values())
        config = config_class_of(factory)
        hints = {p.name: (p.annotation, factory) for p in named}
        for f in _config_fields(factory):
            hints.setdefault(f.name, (f.type, config))
        if config is not None or not accepts_kwargs:
            unknown = sorted(set(params) - set(hints))
            if unknown:
                valid = ", ".join(hints) or "none"
                raise ConfigError(
                    f"{self.family} {name!r} has no parameter {', '.join(unknown)}; valid: {valid}"
                )
        try:
            sig.bind(**params)
        except TypeError as exc:
            raise ConfigError(
                f"{self.family} {name!r}: {exc}; give every required parameter by name"
            ) from None
        ranges = declared_ranges(config, factory)
        out = dict(params)
        for key, value in params.items():
            if key not in hints:
                continue  # delegated through **kwargs
            annotation, owner = hints[key]
            hint = _resolve(annotation, owner)
            check_value(f"{self.family} {name!r}", key, value, hint,
                        _annotation_text(annotation), ranges.get(key))
            out[key] = normalise(hint, value)
        return out

    def describe(self, name: str) -> list[Parameter]:
        """The factory's parameters with defaults, types and docstring text.

        For a factory with a ``config_class`` dataclass (see :func:`configured_by`): its own
        named parameters first (except ``config``, the dataclass instance itself), then the
        other fields of the dataclass (except the preset's ``fixed_fields``), documented by
        the dataclass docstring.
        """
        factory = self.factory(name)
        config = config_class_of(factory)
        docs = _parameter_docs(inspect.getdoc(factory) or "")
        out = []
        for p in inspect.signature(factory).parameters.values():
            if p.kind in (p.VAR_POSITIONAL, p.VAR_KEYWORD) or p.name == "self":
                continue
            if config is not None and p.name == "config":
                continue
            default = None if p.default is inspect.Parameter.empty else p.default
            out.append(Parameter(p.name, default, _annotation_text(p.annotation), docs.get(p.name, "")))
        if config is not None:
            own = {p.name for p in out}
            field_docs = _parameter_docs(inspect.getdoc(config) or "")
            for f in _config_fields(factory):
                if f.name in own:
                    continue
                if f.default is not dataclasses.MISSING:
                    default = f.default
                elif f.default_factory is not dataclasses.MISSING:
                    default = f.default_factory()
                else:
                    default = None
                out.append(Parameter(f.name, default, _annotation_text(f.type), field_docs.get(f.name, "")))
        return out

    def summary(self, name: str) -> str:
        """One-line description: the registered summary or the docstring's first line."""
        entry = self.entry(name)
        if entry.summary:
            return entry.summary
        doc = inspect.getdoc(entry.load()) or ""
        return doc.splitlines()[0] if doc else ""
