"""Tests of livetrack.config: the deployment file, with one error line per mistake."""

from __future__ import annotations

import pytest

from livetrack.config import load_config, parse_config
from livetrack.errors import ConfigError

GOOD = """
[output]
folder = "site"
db = "events.db"

[[camera]]
id = "door"
source = "synth:n_frames=10"
detect_size = "320x180"

[camera.detector]
method = "mog2"
params = { history = 100 }
blobs = { min_area = 30 }

[camera.tracker]
name = "sort"

[[camera.zone]]
name = "hall"
polygon = [[0, 0], [10, 0], [10, 10]]

[[camera]]
id = "yard"
source = 0
"""


def _write(tmp_path, text, name="site.toml"):
    p = tmp_path / name
    p.write_bytes(text.encode("utf-8") if isinstance(text, str) else text)
    return p


def test_a_good_file(tmp_path):
    d = load_config(_write(tmp_path, GOOD))
    door, yard = d.cameras
    assert (door.id, door.source, door.detect_size) == ("door", "synth:n_frames=10", (320, 180))
    assert door.detector.method == "mog2" and door.detector.params == {"history": 100}
    assert door.tracker.name == "sort" and yard.source == "0"
    assert door.analytics["zone"][0]["name"] == "hall"
    assert d.output.db_target(tmp_path) == str(tmp_path / "events.db")
    assert d.camera("yard") is yard


@pytest.mark.parametrize(("text", "match"), [
    ("[[camera]]\nid = 'x'\n", r"camera\[0\]\.source is missing"),
    ("[[camera]]\nsource = 'a'\nsorce = 'b'\n", r"camera\[0\]\.sorce is not a known key; did you "
                                                r"mean 'source'\?"),
    ("[[camera]]\nsource = 'a'\nfps = 'fast'\n", r"camera\[0\]\.fps must be float"),
    ("[[camera]]\nsource = 'a'\ndetect_size = 'huge'\n", r"camera\[0\]\.detect_size"),
    ("[output]\nfolder = 'x'\n", "no \\[\\[camera\\]\\] section"),
    ("[[camera]]\nid='a'\nsource='x'\n[[camera]]\nid='a'\nsource='y'\n", r"\['a'\] appear more"),
    ("[[camera]]\nsource = 'a'\nid = 'a/b'\n", "without slashes"),
    ("[[camera]]\nsource = 'a'\n[camera.detector]\nmethod = 3\n", r"detector\.method must be str"),
    ("camera = 3\n", r"camera must be a list of tables"),
    ("[[camera]]\nsource = 'a'\nzone = 5\n", r"camera\[0\]\.zone must be a list of tables"),
])
def test_every_mistake_is_one_line_naming_the_file_and_key(tmp_path, text, match):
    path = _write(tmp_path, text)
    with pytest.raises(ConfigError, match=match) as info:
        load_config(path)
    assert str(info.value).startswith(str(path)) and "\n" not in str(info.value)


def test_unreadable_binary_and_broken_files(tmp_path):
    with pytest.raises(ConfigError, match="cannot read the deployment file"):
        load_config(tmp_path / "missing.toml")
    with pytest.raises(ConfigError, match="is not UTF-8 text"):
        load_config(_write(tmp_path, b"\xff\xfe[camera]"))
    with pytest.raises(ConfigError, match=r"not valid TOML \(.*line 2"):
        load_config(_write(tmp_path, "[[camera]]\nsource = \n"))
    with pytest.raises(ConfigError, match="<config>: camera"):
        parse_config({"camera": [3]})
