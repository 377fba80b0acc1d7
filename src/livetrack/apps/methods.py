"""``livetrack methods [NAME] [--kind KIND] [--json]``: every registry's entries and parameters.

Without a name every family of :data:`livetrack.catalog.FAMILIES` is listed under
a heading (background models, multi-object trackers, single-object trackers,
face detectors, liveness models), each entry with its summary and parameter
defaults, the family's default marked; ``--kind`` keeps one family.  With a
name (``livetrack methods kalman``) the entry is looked up in every family (or
the ``--kind`` one) and printed with its parameter docs.  ``--json`` prints one
object per entry: ``kind, name, summary, default, parameters``.  Parameters come
from :meth:`livetrack.registry.Registry.describe`.
"""

from __future__ import annotations

import argparse
import difflib
import json
import textwrap
from typing import Any

from livetrack.catalog import FAMILIES, Family, find
from livetrack.errors import ConfigError

_WIDTH = 100


def _record(family: Family, name: str) -> dict[str, Any]:
    reg = family.registry
    return {
        "kind": family.kind,
        "name": name,
        "summary": reg.summary(name),
        "default": name == family.default,
        "parameters": [
            {"name": p.name, "default": p.default, "type": p.annotation, "doc": p.doc}
            for p in reg.describe(name)
        ],
    }


def _unknown(name: str, kind: str | None) -> ConfigError:
    searched = [FAMILIES[kind]] if kind else list(FAMILIES.values())
    names = [n for f in searched for n in f.registry.names()]
    close = difflib.get_close_matches(name, names, n=3)
    hint = f" (did you mean {', '.join(close)}?)" if close else ""
    if kind:
        elsewhere = find(name)
        where = f"; it is a {elsewhere[0].singular} (--kind {elsewhere[0].kind})" if elsewhere else ""
        return ConfigError(f"methods {name!r}: no {FAMILIES[kind].singular} has that name{hint}"
                           f"{where}; `livetrack methods --kind {kind}` lists them")
    families = [f.singular for f in searched]
    listed = ", ".join(families[:-1]) + f" or {families[-1]}"
    return ConfigError(f"methods {name!r}: no {listed} has that name{hint}; "
                       "`livetrack methods` lists them all")


def method_records(name: str | None = None, kind: str | None = None) -> list[dict[str, Any]]:
    """One record per registry entry, in family then registration order.

    Parameters
    ----------
    name : str, optional
        Keep the entries called ``name`` (in every family that has one).
    kind : str, optional
        Keep one family: a key of :data:`livetrack.catalog.FAMILIES`.

    Returns
    -------
    list of dict
        ``kind, name, summary, default`` (bool) and ``parameters`` (a list of
        ``name, default, type, doc``).

    Raises
    ------
    ConfigError
        For an unknown kind, or a name no searched family has (the message
        says which families were searched and suggests close names).
    """
    if kind is not None and kind not in FAMILIES:
        raise ConfigError(f"--kind {kind!r}: choose one of: {', '.join(FAMILIES)}")
    kinds = (kind,) if kind else None
    if name is None:
        families = [FAMILIES[kind]] if kind else list(FAMILIES.values())
        return [_record(f, n) for f in families for n in f.registry.names()]
    matches = find(name, kinds)
    if not matches:
        raise _unknown(name, kind)
    return [_record(f, name) for f in matches]


def _wrap_items(items: list[str], indent: str) -> list[str]:
    """``items`` joined by ``", "`` in lines of at most :data:`_WIDTH`, never inside an item."""
    lines: list[str] = []
    line = ""
    for item in items:
        if line and len(indent) + len(line) + len(item) + 3 > _WIDTH:
            lines.append(indent + line + ",")
            line = item
        else:
            line = f"{line}, {item}" if line else item
    return [*lines, indent + line] if line else lines


def format_records(records: list[dict[str, Any]], docs: bool = False) -> str:
    """Records under one heading per family; ``docs`` gives each parameter a line with its doc."""
    lines: list[str] = []
    current = None
    for r in records:
        if r["kind"] != current:
            current = r["kind"]
            f = FAMILIES[current]
            if lines:
                lines.append("")
            lines.append(f"{f.title}  (--kind {f.kind}; used by {f.options})")
            if f.note:
                lines.append(f"  {f.note}")
        star = "  (default)" if r["default"] else ""
        lines.append(f"  {r['name']}{star}: {r['summary']}")
        params = [f"{p['name']}={p['default']!r}" for p in r["parameters"]]
        if not docs:
            lines.extend(_wrap_items(params, " " * 6))
            continue
        for p, text in zip(r["parameters"], params, strict=True):
            lines.extend(textwrap.wrap(f"{text}  {p['doc']}", _WIDTH, initial_indent=" " * 6,
                                       subsequent_indent=" " * 10, break_long_words=False,
                                       break_on_hyphens=False))
    return "\n".join(lines)


def command(args: argparse.Namespace) -> int:
    """Run ``livetrack methods``: the listing, one entry with docs, or JSON lines."""
    records = method_records(args.name, args.kind)
    if args.json:
        for r in records:
            print(json.dumps(r, default=str))
    else:
        print(format_records(records, docs=args.name is not None))
    return 0
