"""Deciding the work: segments with warm-up, and which outputs are complete."""

from __future__ import annotations

import json
import os
from pathlib import Path

import pytest

from livetrack.batch.inputs import ArchiveInput
from livetrack.batch.plan import WHOLE, BatchSettings, batch_marker, is_complete, plan_segments
from livetrack.errors import ConfigError


@pytest.mark.parametrize("frames, per, warm", [(1000, 400, 100), (9001, 3000, 250), (777, 100, 0)])
def test_segments_cover_every_frame_once(frames: int, per: int, warm: int) -> None:
    segs = plan_segments(frames, per, warm)
    assert len(segs) > 1
    assert segs[0].start == 0 and segs[-1].stop is None
    for a, b in zip(segs, segs[1:], strict=False):
        assert a.stop == b.start  # counted parts tile the file
        assert b.warm_start == max(0, b.start - warm)
    lengths = [(s.stop or frames) - s.start for s in segs]
    assert max(lengths) - min(lengths) <= 1


def test_short_or_unknown_files_are_not_cut() -> None:
    assert plan_segments(None, 100) == [WHOLE]
    assert plan_segments(150, 100) == [WHOLE]
    assert plan_segments(10_000, None) == [WHOLE]
    with pytest.raises(ConfigError):
        plan_segments(100, 0)
    with pytest.raises(ConfigError):
        plan_segments(100, 10, -1)


def test_complete_needs_the_same_input_and_settings(tmp_path: Path) -> None:
    clip = tmp_path / "clip.avi"
    clip.write_bytes(b"x" * 10)
    item = ArchiveInput(str(clip), "clip")
    settings = BatchSettings(detector="kestrel")
    folder = tmp_path / "out" / "clip"
    folder.mkdir(parents=True)
    (folder / "tracks.txt").write_text("")
    summary = {"frames": 3, "error": None, "outputs": {"tracks": str(folder / "tracks.txt")},
               "batch": batch_marker(item, settings)}
    (folder / "summary.json").write_text(json.dumps(summary))
    assert is_complete(folder, item, settings)
    assert not is_complete(folder, item, BatchSettings(detector="mog2"))  # other settings
    os.utime(clip, (1, 1))  # the input changed
    assert not is_complete(folder, item, settings)
    summary["batch"] = batch_marker(item, settings)
    summary["error"] = "decoding stopped"
    (folder / "summary.json").write_text(json.dumps(summary))
    assert not is_complete(folder, item, settings)
    (folder / "summary.json").write_text("{truncated")
    assert not is_complete(folder, item, settings)
