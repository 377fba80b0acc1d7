"""Name -> factory registries with lazy imports and introspected parameters.

Every algorithm family (background models, trackers, ...) has one
:class:`Registry`.  An entry names a factory by ``"module:attribute"`` so that
listing the registry imports nothing heavy; :meth:`Registry.describe` reads the
factory's signature and numpy-style docstring to document its parameters for
``livetrack methods``, config files and the dashboard.
"""

from __future__ import annotations

import importlib
import inspect
import re
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

from livetrack.errors import ConfigError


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
        """Build ``name`` with keyword parameters, checking their names first."""
        factory = self.factory(name)
        sig = inspect.signature(factory)
        accepts_kwargs = any(p.kind is p.VAR_KEYWORD for p in sig.parameters.values())
        if not accepts_kwargs:
            unknown = sorted(set(params) - set(sig.parameters))
            if unknown:
                valid = ", ".join(p for p in sig.parameters if p != "self") or "none"
                raise ConfigError(
                    f"{self.family} {name!r} has no parameter {', '.join(unknown)}; valid: {valid}"
                )
        try:
            return factory(**params)
        except (TypeError, ValueError) as exc:
            raise ConfigError(f"{self.family} {name!r}: {exc}") from exc

    def describe(self, name: str) -> list[Parameter]:
        """The factory's parameters with defaults, types and docstring text."""
        factory = self.factory(name)
        docs = _parameter_docs(inspect.getdoc(factory) or "")
        out = []
        for p in inspect.signature(factory).parameters.values():
            if p.kind in (p.VAR_POSITIONAL, p.VAR_KEYWORD) or p.name == "self":
                continue
            ann = p.annotation
            ann_text = ann if isinstance(ann, str) else getattr(ann, "__name__", str(ann))
            if ann is inspect.Parameter.empty:
                ann_text = ""
            default = None if p.default is inspect.Parameter.empty else p.default
            out.append(Parameter(p.name, default, ann_text, docs.get(p.name, "")))
        return out

    def summary(self, name: str) -> str:
        """One-line description: the registered summary or the docstring's first line."""
        entry = self.entry(name)
        if entry.summary:
            return entry.summary
        doc = inspect.getdoc(entry.load()) or ""
        return doc.splitlines()[0] if doc else ""
