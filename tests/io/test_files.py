"""Tests of livetrack.io.files: the write policy every output follows."""

from __future__ import annotations

import os

import pytest

from livetrack.errors import OutputError
from livetrack.io.files import LineWriter, atomic_path, atomic_write_json, ensure_dir


def test_ensure_dir_refuses_a_file_and_an_unwritable_place(tmp_path):
    blocker = tmp_path / "file"
    blocker.write_text("x")
    with pytest.raises(OutputError, match=r"file: is a file, not a folder"):
        ensure_dir(blocker)
    with pytest.raises(OutputError, match="cannot write the output folder"):
        ensure_dir(blocker / "sub")
    assert ensure_dir(tmp_path / "a" / "b").is_dir()


def test_atomic_path_moves_into_place_or_leaves_nothing(tmp_path):
    out = tmp_path / "summary.json"
    atomic_write_json(out, {"a": 1})
    assert out.read_text() == '{\n  "a": 1\n}\n'
    with pytest.raises(RuntimeError), atomic_path(out) as tmp:
        tmp.write_text("half")
        raise RuntimeError("killed")
    assert out.read_text().startswith("{")  # the old file is untouched
    assert sorted(os.listdir(tmp_path)) == ["summary.json"]  # no temporary left behind
    assert oct(out.stat().st_mode & 0o777) == "0o644"


def test_line_writer_whole_lines_and_errors_name_the_path(tmp_path):
    path = tmp_path / "rows.csv"
    with LineWriter(path, "rows file", header="a,b") as w:
        w.write_lines(["1,2"])
        assert path.read_text() == "a,b\n1,2\n"  # visible before close
        w.write_lines([])
    assert w.closed and w.lines == 2
    with pytest.raises(OutputError, match="rows file is closed"):
        w.write_lines(["3,4"])
    (tmp_path / "dir").mkdir()
    with pytest.raises(OutputError, match=r"dir: cannot write the rows file"):
        LineWriter(tmp_path / "dir", "rows file")


def test_line_writer_cuts_back_a_failed_write(tmp_path, monkeypatch):
    path = tmp_path / "t.txt"
    w = LineWriter(path, "tracks file")
    w.write_lines(["first"])
    real_write = os.write

    def half_then_full(fd, data):  # one partial write, then the disk is full
        monkeypatch.setattr(os, "write", lambda *a: (_ for _ in ()).throw(
            OSError(28, "No space left on device")))
        return real_write(fd, bytes(data[:3]))

    monkeypatch.setattr(os, "write", half_then_full)
    with pytest.raises(OutputError, match=r"t\.txt: cannot write the tracks file \(No space left "
                                          r"on device\); free some disk space"):
        w.write_lines(["second line"])
    monkeypatch.undo()
    assert path.read_text() == "first\n"  # the half line was cut
    assert w.closed
