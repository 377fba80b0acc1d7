"""``livetrack batch`` from the command line: the table, exit codes, one-line errors, and
PostgreSQL as the shared store."""

from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

import pytest

from livetrack.batch import run_batch
from livetrack.store import open_store

CLIP = "synth:n_frames=60,n_objects=3,seed=31"


def _cli(*args: str, cwd: Path) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, "-m", "livetrack", "batch", *args], cwd=cwd,
                          capture_output=True, text=True, timeout=300)


def test_table_and_exit_code_1_when_a_file_fails(tmp_path: Path) -> None:
    bad = tmp_path / "bad.avi"
    bad.write_bytes(os.urandom(4096))
    done = _cli(CLIP, str(bad), "--out", str(tmp_path / "out"), "--workers", "2", cwd=tmp_path)
    assert done.returncode == 1, done.stderr
    out = done.stdout
    assert "synth-n_frames60-n_objects3-seed31  done" in out.replace("   ", "  ")
    assert "1 failed" in out and f"failed: bad: {bad}" in out
    assert "frame/s" in done.stderr  # the archive's progress bar
    again = _cli(CLIP, "--out", str(tmp_path / "out"), "--quiet", cwd=tmp_path)
    assert again.returncode == 0 and "1 already complete" in again.stdout
    assert again.stderr == ""


@pytest.mark.parametrize("args, words", [
    (["missing.mp4"], "missing.mp4: no such file"),
    ([CLIP, "--workers", "0"], "--workers: 0 is not an integer >= 1"),
    ([CLIP, "--detector", "nope"], "nope"),
    ([CLIP, "--segment-frames", "-5"], "--segment-frames: -5 is not an integer >= 0"),
    ([CLIP, "--camera", "x"], "--camera needs --config"),
])
def test_bad_options_are_one_line_exit_2(tmp_path: Path, args: list[str], words: str) -> None:
    done = _cli(*args, "--out", str(tmp_path / "out"), cwd=tmp_path)
    assert done.returncode == 2
    lines = done.stderr.strip().splitlines()
    assert len(lines) == 1 and words in lines[0], done.stderr


def test_events_go_to_a_shared_postgresql_store(postgres_url: str, tmp_path: Path) -> None:
    clips = [CLIP, "synth:n_frames=60,n_objects=3,seed=32"]
    s = run_batch(clips, tmp_path / "out", db=postgres_url, workers=2, progress=False)
    assert s.db and "postgresql" in s.db
    store = open_store(postgres_url, create=False)
    try:
        for f in s.files:
            logged = (tmp_path / "out" / f.name / "events.jsonl").read_text().splitlines()
            assert len(store.events(camera=f.name, limit=None)) == len(logged) > 0
    finally:
        store.close()
    table = json.loads((tmp_path / "out" / "batch.json").read_text())
    assert table["events_stored"] == sum(f.events for f in s.files)


def test_sigterm_stops_the_workers_and_keeps_the_finished_files(tmp_path: Path) -> None:
    import signal
    import time

    short = [CLIP, "synth:n_frames=60,n_objects=3,seed=32"]
    out = tmp_path / "out"
    proc = subprocess.Popen([sys.executable, "-m", "livetrack", "batch", *short,
                             "synth:n_frames=100000,seed=33", "--out", str(out), "--workers", "2",
                             "--quiet"], cwd=tmp_path, stdout=subprocess.PIPE,
                            stderr=subprocess.PIPE, text=True)
    while not all((out / n / "summary.json").exists() for n in ("synth-n_frames60-n_objects3-seed31",
                                                               "synth-n_frames60-n_objects3-seed32")):
        assert proc.poll() is None, proc.communicate()
        time.sleep(0.1)
    proc.send_signal(signal.SIGTERM)
    _, err = proc.communicate(timeout=30)  # the long file's worker is ended, not awaited
    assert proc.returncode == 143
    assert err.strip().splitlines() == [
        "livetrack: stopped by SIGTERM; what was written so far is complete"]
    assert not (out / "synth-n_frames100000-seed33").exists()
    again = run_batch(short, out, workers=1, progress=False)
    assert [f.status for f in again.files] == ["skipped", "skipped"]
