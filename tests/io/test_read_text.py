"""Tests of livetrack.io.files.read_text / read_json: one reader policy for text inputs."""

from __future__ import annotations

import pytest

from livetrack.errors import ConfigError, DatasetError, ModelError
from livetrack.io.files import read_json, read_text


def test_text_is_read_and_a_byte_order_mark_dropped(tmp_path):
    path = tmp_path / "a.txt"
    path.write_bytes("\ufeff1 2\n".encode())
    assert read_text(path, "range file") == "1 2\n"


@pytest.mark.parametrize("content, match", [
    (None, r"a\.txt: missing: cannot read the range file \(no such file\); check the path"),
    ("folder", r"a\.txt: is a folder, not a range file"),
    (b"\xff\xfe1 2", r"a\.txt: is not UTF-8 text \(byte 0\), so not a range file"),
    (b"1\x002", r"a\.txt: holds NUL bytes, so it is a binary file, not a range file"),
])
def test_every_unreadable_file_is_one_line_of_the_callers_error(tmp_path, content, match):
    path = tmp_path / "a.txt"
    if content == "folder":
        path.mkdir()
    elif content is not None:
        path.write_bytes(content)
    for error in (ConfigError, DatasetError, ModelError):
        with pytest.raises(error, match=match) as info:
            read_text(path, "range file", error)
        assert "\n" not in str(info.value)


def test_json_errors_name_the_line(tmp_path):
    path = tmp_path / "m.json"
    path.write_text('{"kind": "texture",\n "size": }\n')
    with pytest.raises(ModelError, match=r"m\.json:2: the model file is not valid JSON"):
        read_json(path, "model file", ModelError)
    path.write_text("[" * 100_000)
    with pytest.raises(ModelError, match="nests too deeply|not valid JSON"):
        read_json(path, "model file", ModelError)
    path.write_text('{"a": [1, 2]}')
    assert read_json(path) == {"a": [1, 2]}
