"""The README's "use it from Python" example runs as written (a doctest of README.md)."""

from __future__ import annotations

import doctest
from pathlib import Path

README = Path(__file__).resolve().parents[1] / "README.md"


def test_readme_python_example_runs(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)  # the example writes into ./out
    result = doctest.testfile(str(README), module_relative=False, optionflags=doctest.ELLIPSIS)
    assert result.attempted >= 3, "the README lost its Python example"
    assert result.failed == 0
    assert (tmp_path / "out" / "tracks.txt").stat().st_size > 0
