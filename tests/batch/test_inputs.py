"""Finding an archive's inputs: files, folders of videos, image sequences, globs, names."""

from __future__ import annotations

import shutil
from pathlib import Path

import cv2
import numpy as np
import pytest

from livetrack.batch.inputs import find_inputs
from livetrack.errors import ConfigError


def _video(path: Path, frames: int = 3) -> Path:
    path.parent.mkdir(parents=True, exist_ok=True)
    w = cv2.VideoWriter(str(path), cv2.VideoWriter_fourcc(*"MJPG"), 25, (32, 24))
    for i in range(frames):
        w.write(np.full((24, 32, 3), 10 * i, np.uint8))
    w.release()
    return path


def _frames(folder: Path, n: int = 2) -> Path:
    folder.mkdir(parents=True, exist_ok=True)
    for i in range(n):
        cv2.imwrite(str(folder / f"{i:04d}.png"), np.zeros((8, 8, 3), np.uint8))
    return folder


def test_folder_is_searched_for_videos_and_sequences(tmp_path: Path) -> None:
    _video(tmp_path / "a" / "cam1.avi")
    _video(tmp_path / "a" / "sub" / "cam1.avi")
    _video(tmp_path / "a" / "cam10.avi")
    _video(tmp_path / "a" / "cam2.avi")
    _frames(tmp_path / "a" / "seq" / "input")  # a CDnet-style sequence folder
    (tmp_path / "a" / "notes.txt").write_text("not a video")
    found = find_inputs([str(tmp_path / "a")])
    assert [i.name for i in found] == ["cam1", "cam2", "cam10", "seq", "sub__cam1"]
    assert found[3].source == str((tmp_path / "a" / "seq").resolve())


def test_names_are_unique_and_inputs_counted_once(tmp_path: Path) -> None:
    one = _video(tmp_path / "x" / "clip.avi")
    two = _video(tmp_path / "y" / "clip.avi")
    found = find_inputs([str(one), str(two), str(one), str(tmp_path / "x" / "*.avi")])
    assert [i.name for i in found] == ["clip", "clip-2"]


def test_image_folder_is_one_input(tmp_path: Path) -> None:
    folder = _frames(tmp_path / "frames", 3)
    (found,) = find_inputs([str(folder)])
    assert found.name == "frames"


def test_synthetic_specs_are_inputs() -> None:
    assert [i.name for i in find_inputs(["synth", "synth:seed=3,n_frames=9"])] == [
        "synth-default", "synth-seed3-n_frames9"]


@pytest.mark.parametrize("spec, words", [
    ("missing.avi", "no such file"),
    ("nowhere/*.mp4", "glob matches no"),
])
def test_nothing_found_is_one_line(tmp_path: Path, spec: str, words: str) -> None:
    with pytest.raises(ConfigError, match=words) as info:
        find_inputs([str(tmp_path / spec)])
    assert "\n" not in str(info.value)


def test_empty_folder_names_the_fix(tmp_path: Path) -> None:
    (tmp_path / "empty").mkdir()
    with pytest.raises(ConfigError, match="holds no videos"):
        find_inputs([str(tmp_path / "empty")])
    with pytest.raises(ConfigError, match="no INPUTS"):
        find_inputs([])
    shutil.rmtree(tmp_path / "empty")
