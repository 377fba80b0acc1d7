"""Stopping a running job from outside, as a service manager or a closed terminal does.

SIGTERM stops ``livetrack run`` and ``livetrack detect`` like Ctrl-C (SIGHUP takes the same
path: ``tests/test_cli.py``): exit code
128 + the signal, one stderr line, the annotated video finalised (it opens and holds the
frames processed, give or take the one in flight), ``summary.json`` written with ``"interrupted": true``.  SIGKILL cannot
be handled: it leaves the tracks file and the event log valid up to their last whole line
and the store with every event committed (at most the last second's are lost).
"""

from __future__ import annotations

import json
import signal
import sqlite3
import subprocess
import sys
import time
from pathlib import Path

LONG = "synth:n_frames=100000,n_objects=5,seed=3"


def _start(*args: str, cwd: Path) -> subprocess.Popen:
    return subprocess.Popen([sys.executable, "-m", "livetrack", *args], cwd=cwd,
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)


def _wait_for(check, proc: subprocess.Popen, what: str) -> None:
    """Poll until ``check()`` (the job is then mid-run); fail if the job ended first
    (a finite source, so a job that never gets there ends and fails)."""
    while not check():
        assert proc.poll() is None, f"the job ended before {what}: {proc.communicate()}"
        time.sleep(0.1)


def _lines(path: Path) -> int:
    return len(path.read_text().splitlines()) if path.exists() else 0



def test_run_stops_cleanly_on_sigterm(tmp_path: Path, frames_in) -> None:
    sig = signal.SIGTERM
    out = tmp_path / "out"
    proc = _start("run", LONG, "--out", str(out), cwd=tmp_path)
    _wait_for(lambda: _lines(out / "tracks.txt") >= 20, proc, "20 rows of tracks")
    proc.send_signal(sig)
    _, err = proc.communicate(timeout=60)
    assert proc.returncode == 128 + sig, err[-3000:]
    last = err.strip().replace("\r", "\n").splitlines()[-1]
    assert last == f"livetrack: stopped by {sig.name}; what was written so far is complete"
    summary = json.loads((out / "summary.json").read_text())
    assert summary["interrupted"] is True and summary["frames"] > 0
    # the frame in flight when the signal came may have reached some outputs, not all
    assert abs(frames_in(out / "annotated.mp4") - summary["frames"]) <= 1
    rows = (out / "tracks.txt").read_text().splitlines()
    assert rows and all(len(r.split(",")) == 10 for r in rows)


def test_detect_stops_cleanly_on_sigterm(tmp_path: Path, frames_in) -> None:
    out = tmp_path / "out"
    proc = _start("detect", LONG, "--out", str(out), cwd=tmp_path)
    _wait_for(lambda: len(list((out / "masks").glob("*.png"))) >= 20, proc, "20 masks")
    proc.send_signal(signal.SIGTERM)
    proc.communicate(timeout=60)
    assert proc.returncode == 143
    summary = json.loads((out / "summary.json").read_text())
    assert summary["interrupted"] is True
    assert abs(frames_in(out / "annotated.mp4") - summary["frames"]) <= 1


def test_sigkill_leaves_whole_lines_and_committed_events(tmp_path: Path) -> None:
    out = tmp_path / "out"
    proc = _start("run", LONG, "--out", str(out), "--no-video", cwd=tmp_path)
    _wait_for(lambda: _lines(out / "events.jsonl") >= 3, proc, "3 events")
    time.sleep(1.5)  # past one commit interval of the store (1 s)
    proc.kill()
    proc.communicate(timeout=60)
    rows = (out / "tracks.txt").read_text()
    assert rows.endswith("\n") and all(len(r.split(",")) == 10 for r in rows.splitlines())
    logged = [json.loads(x) for x in (out / "events.jsonl").read_text().splitlines()]
    with sqlite3.connect(out / "events.sqlite") as db:
        stored = db.execute("select count(*), max(frame) from events").fetchone()
    assert stored[0] >= 3  # the committed events survive the kill
    # the store lags the log by at most one commit interval (1 s, 25 frames here)
    assert stored[1] >= max(e["frame"] for e in logged) - 200
