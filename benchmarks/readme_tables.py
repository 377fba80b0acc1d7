"""Shared by the benchmark scripts: the machine's name and writing a table into README.md.

Each table lives between ``<!-- NAME:begin -->`` and ``<!-- NAME:end -->``.
"""

from __future__ import annotations

import platform
from pathlib import Path

README = Path(__file__).resolve().parents[1] / "README.md"


def cpu_name() -> str:
    """The CPU model from /proc/cpuinfo (or what platform knows)."""
    try:
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            if line.startswith("model name"):
                return line.split(":", 1)[1].strip()
    except OSError:
        pass
    return platform.processor() or platform.machine()


def write_readme_section(name: str, table: str, readme: Path = README) -> None:
    """Replace the text between the ``name`` markers of ``readme`` with ``table``.

    Raises
    ------
    SystemExit
        When the markers are missing (says which to add).
    """
    begin, end = f"<!-- {name}:begin -->", f"<!-- {name}:end -->"
    text = readme.read_text()
    if begin not in text or end not in text:
        raise SystemExit(f"{readme}: markers {begin} / {end} not found; add them where the table goes")
    head, rest = text.split(begin, 1)
    _, tail = rest.split(end, 1)
    readme.write_text(f"{head}{begin}\n{table.rstrip()}\n{end}{tail}")
