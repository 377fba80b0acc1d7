"""A full disk, as a user meets it: every writer stops with one line naming the path, and
what it wrote before stays valid.

Each case mounts a small tmpfs (as root; skipped otherwise) as the output folder and runs a
command as a user does (a subprocess).  The sizes are chosen so the disk fills part-way through
the job: the video writer keeps ``VIDEO_RESERVE_BYTES`` free and finishes the file while it
still can; the line writers cut a failed write back to the last whole line; the event store
rolls the failed transaction back; a model or batch folder is written whole or not at all.
"""

from __future__ import annotations

import json
import os
import shutil
import sqlite3
import subprocess
import sys
from collections.abc import Iterator
from pathlib import Path

import cv2
import pytest

from livetrack.paths import shared_data_dir

LONG = "synth:n_frames=20000,n_objects=5,seed=3"


@pytest.fixture
def small_disk(tmp_path: Path) -> Iterator:
    """A factory: ``small_disk("300k")`` mounts a tmpfs of that size and returns its path."""
    if os.geteuid() != 0 or shutil.which("mount") is None:
        pytest.skip("mounting a small tmpfs needs root")
    mounted: list[Path] = []

    def make(size: str) -> Path:
        point = tmp_path / f"disk{len(mounted)}"
        point.mkdir()
        done = subprocess.run(["mount", "-t", "tmpfs", "-o", f"size={size}", "tmpfs", str(point)],
                              capture_output=True, text=True)
        if done.returncode != 0:
            pytest.skip(f"cannot mount a tmpfs here: {done.stderr.strip()}")
        mounted.append(point)
        return point

    yield make
    for point in mounted:
        subprocess.run(["umount", "-l", str(point)], check=False)


def _livetrack(*args: str, cwd: Path) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, "-m", "livetrack", *args], cwd=cwd,
                          capture_output=True, text=True, timeout=300)


def _one_line_naming(done: subprocess.CompletedProcess, path: Path) -> str:
    """The job failed with exit 2 and one stderr line that names a file under ``path``."""
    assert done.returncode == 2, done.stderr[-2000:]
    lines = done.stderr.strip().splitlines()
    assert len(lines) == 1, lines
    assert lines[0].startswith("livetrack: error: ") and str(path) in lines[0], lines
    assert "free some disk space" in lines[0] or "disk is nearly full" in lines[0], lines
    return lines[0]


def _whole_lines(path: Path) -> list[str]:
    data = path.read_bytes()
    assert not data or data.endswith(b"\n"), f"{path} ends in a partial line"
    return data.decode("utf-8").splitlines()



def test_run_finishes_the_video_before_the_disk_is_full(small_disk, frames_in,
                                                        tmp_path: Path) -> None:
    disk = small_disk("2400k")  # 2 MB kept free by the video writer: it stops after ~200 frames
    out = disk / "out"
    done = _livetrack("run", LONG, "--out", str(out), "--no-db", "--quiet", cwd=tmp_path)
    line = _one_line_naming(done, out / "annotated.mp4")
    frames = int(line.split("finished after ")[1].split()[0])
    assert frames > 0 and frames_in(out / "annotated.mp4") == frames
    rows = _whole_lines(out / "tracks.txt")
    assert rows and all(len(r.split(",")) == 10 for r in rows)
    for row in _whole_lines(out / "events.jsonl"):
        json.loads(row)
    summary = json.loads((out / "summary.json").read_text())
    assert summary["error"] == line.removeprefix("livetrack: error: ")
    assert not list(out.glob(".*partial*")), "a temporary file was left behind"


def test_run_without_video_keeps_whole_lines_and_committed_events(small_disk,
                                                                  tmp_path: Path) -> None:
    disk = small_disk("160k")
    out = disk / "out"
    done = _livetrack("run", LONG, "--out", str(out), "--no-video", "--quiet", cwd=tmp_path)
    _one_line_naming(done, out)
    rows = _whole_lines(out / "tracks.txt")
    assert all(len(r.split(",")) == 10 for r in rows)
    logged = [json.loads(r) for r in _whole_lines(out / "events.jsonl")]
    # the store is read from a copy: a WAL database on a full disk cannot make its -shm file
    copy = tmp_path / "copy"
    copy.mkdir()
    for f in out.glob("events.sqlite*"):
        shutil.copy(f, copy / f.name)
    with sqlite3.connect(copy / "events.sqlite") as db:
        assert db.execute("pragma integrity_check").fetchone() == ("ok",)
        stored = db.execute("select count(*) from events").fetchone()[0]
    assert 0 < stored <= len(logged)


def test_detect_masks_stop_at_a_whole_image(small_disk, tmp_path: Path) -> None:
    disk = small_disk("120k")
    out = disk / "out"
    done = _livetrack("detect", LONG, "--out", str(out), "--no-video", "--quiet", cwd=tmp_path)
    _one_line_naming(done, out / "masks")
    masks = sorted((out / "masks").glob("*.png"))
    assert masks, "no mask was written before the disk filled"
    for m in masks:
        assert cv2.imread(str(m), cv2.IMREAD_GRAYSCALE) is not None, f"{m} does not open"
    assert not list((out / "masks").glob(".*")), "a temporary mask was left behind"


def test_track_detections_writes_the_whole_file_or_none(small_disk, tmp_path: Path) -> None:
    det = shared_data_dir() / "mot" / "mot15" / "ETH-Bahnhof" / "det" / "det.txt"
    if not det.is_file():
        pytest.skip(f"{det} is absent")
    disk = small_disk("20k")
    out = disk / "tracks.txt"
    done = _livetrack("track-detections", str(det), "--out", str(out), cwd=tmp_path)
    _one_line_naming(done, out)
    assert not out.exists() and not any(disk.iterdir()), list(disk.iterdir())


def test_liveness_model_is_written_whole_or_not_at_all(small_disk, tmp_path: Path) -> None:
    data = tmp_path / "crops"
    rng = __import__("numpy").random.default_rng(0)
    for label in ("real", "fake"):
        (data / label).mkdir(parents=True)
        for i in range(12):
            img = rng.integers(0, 255, (64, 64, 3), dtype="uint8")
            cv2.imwrite(str(data / label / f"{i}.png"), img)
    disk = small_disk("8k")
    out = disk / "model"
    done = _livetrack("liveness", "train", str(data), "--model", "texture", "--out", str(out),
                      "--quiet", cwd=tmp_path)
    _one_line_naming(done, out)
    assert not any(disk.iterdir()), list(disk.iterdir())


def test_batch_leaves_no_half_written_folder(small_disk, tmp_path: Path) -> None:
    clip = shared_data_dir() / "videos" / "bgslibrary_video.avi"
    if not clip.is_file():
        pytest.skip(f"{clip} is absent")
    disk = small_disk("150k")
    out = disk / "batch"
    done = _livetrack("batch", str(clip), "--out", str(out), "--workers", "1", "--quiet",
                      cwd=tmp_path)
    _one_line_naming(done, out)
    leftovers = [p.name for p in out.iterdir() if p.name.startswith(".")]
    assert not leftovers, leftovers
