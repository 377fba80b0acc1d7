"""RTSP end to end: ``livetrack run`` on a real RTSP server on 127.0.0.1, stopped and restarted.

The server is Debian's GStreamer RTSP server (``rtsp_server.py`` beside this file, run by
Debian's ``/usr/bin/python3``), serving a small looping clip of JPEG frames made here with
OpenCV.  The tests skip, saying what is missing, when those packages are absent
(``.ci/run`` installs them).  RTSP goes over TCP (``OPENCV_FFMPEG_CAPTURE_OPTIONS``), so
that no RTP packet is lost on a busy machine.  Nothing is timed: every wait polls the outputs
or stderr and has a generous timeout that only guards against a hang.
"""

from __future__ import annotations

import json
import os
import signal
import socket
import subprocess
import sys
import threading
import time
from pathlib import Path

import cv2
import numpy as np
import pytest

from livetrack.io.sources import open_source

SYSTEM_PYTHON = "/usr/bin/python3"
SERVER = Path(__file__).with_name("rtsp_server.py")
PACKAGES = "python3-gi gir1.2-gst-rtsp-server-1.0 gstreamer1.0-plugins-good"
W, H, N_FRAMES, FPS = 64, 48, 25, 50
#: a guard against hangs, not a performance bound
PATIENCE = 30.0


def _missing() -> str | None:
    if not os.access(SYSTEM_PYTHON, os.X_OK):
        return f"{SYSTEM_PYTHON} is absent"
    check = subprocess.run([SYSTEM_PYTHON, str(SERVER), "--check"], capture_output=True,
                           text=True, timeout=60)
    if check.returncode != 0:
        return (check.stdout + check.stderr).strip() or f"exit code {check.returncode}"
    return None


@pytest.fixture(scope="module")
def rtsp_available() -> None:
    reason = _missing()
    if reason is not None:
        pytest.skip(f"GStreamer RTSP server unavailable: {reason}; apt-get install {PACKAGES}")


def _free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


class RtspServer:
    """``rtsp_server.py`` as a child process on a fixed port; start, stop, start again."""

    def __init__(self, frames: str, port: int) -> None:
        self.frames, self.port = frames, port
        self.proc: subprocess.Popen | None = None

    @property
    def url(self) -> str:
        return f"rtsp://127.0.0.1:{self.port}/clip"

    def start(self) -> RtspServer:
        self.proc = subprocess.Popen(
            [SYSTEM_PYTHON, str(SERVER), str(self.port), self.frames, str(FPS)],
            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
        line = self.proc.stdout.readline()  # "ready", or EOF when it failed
        if line.strip() != "ready":
            self.proc.wait(timeout=PATIENCE)
            raise AssertionError(f"RTSP server did not start: {self.proc.stderr.read()}")
        return self

    def stop(self) -> None:
        if self.proc is not None and self.proc.poll() is None:
            self.proc.send_signal(signal.SIGTERM)
            try:
                self.proc.wait(timeout=PATIENCE)
            except subprocess.TimeoutExpired:
                self.proc.kill()
                self.proc.wait()
        self.proc = None


def _write_frames(folder: Path) -> str:
    """A looping clip: a bright box crossing a dark background, as numbered JPEGs."""
    folder.mkdir()
    for i in range(N_FRAMES):
        img = np.full((H, W, 3), 40, np.uint8)
        cv2.rectangle(img, (2 + 2 * i, 12), (14 + 2 * i, 32), (230, 230, 230), -1)
        assert cv2.imwrite(str(folder / f"f{i:03d}.jpg"), img)
    return str(folder / "f%03d.jpg")


@pytest.fixture
def rtsp(rtsp_available, tmp_path: Path):
    server = RtspServer(_write_frames(tmp_path / "frames"), _free_port())
    yield server.start()
    server.stop()


@pytest.fixture
def tcp(monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setenv("OPENCV_FFMPEG_CAPTURE_OPTIONS", "rtsp_transport;tcp")


class Stderr:
    """The lines a child writes on stderr, collected by a thread (tqdm's ``\\r`` splits too)."""

    def __init__(self, proc: subprocess.Popen) -> None:
        self.lines: list[str] = []
        self._lock = threading.Lock()
        self._thread = threading.Thread(target=self._read, args=(proc.stderr,), daemon=True)
        self._thread.start()

    def _read(self, stream) -> None:
        for line in stream:
            with self._lock:
                self.lines.extend(x for x in line.replace("\r", "\n").splitlines() if x.strip())

    def matching(self, text: str) -> list[str]:
        with self._lock:
            return [x for x in self.lines if text in x]

    def text(self) -> str:
        self._thread.join(PATIENCE)
        with self._lock:
            return "\n".join(self.lines)


def _frames(path: Path) -> set[int]:
    """The frame numbers of the whole lines of a tracks file (flushed every frame)."""
    if not path.exists():
        return set()
    return {int(row.split(",")[0]) for row in path.read_text().splitlines(keepends=True)
            if row.endswith("\n")}


def _last(path: Path) -> int:
    return max(_frames(path), default=0)


def _wait_for(check, proc: subprocess.Popen, what: str) -> None:
    """Poll until ``check()``; waits on the run's progress, not on the clock: a run that gets
    no frames ends by itself (its reconnection gives up after 30 s) and fails here."""
    while not check():
        assert proc.poll() is None, f"the run ended before {what} (exit code {proc.returncode})"
        time.sleep(0.05)


def test_rtsp_stream_is_live(rtsp: RtspServer, tcp: None) -> None:
    with open_source(rtsp.url, open_timeout=10, read_timeout=10) as src:
        assert src.is_live and not src.finite and src.frame_count is None
        assert src.size == (W, H) and src.reconnect == "auto"
        frames = [src.read(timeout=PATIENCE) for _ in range(5)]
        assert all(f.image.shape == (H, W, 3) for f in frames)


def test_run_reconnects_when_the_rtsp_server_restarts(rtsp: RtspServer, tcp: None,
                                                      tmp_path: Path) -> None:
    out = tmp_path / "out"
    proc = subprocess.Popen(
        [sys.executable, "-m", "livetrack", "run", rtsp.url, "--out", str(out), "--no-db",
         "--no-video"], stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    err = Stderr(proc)
    try:
        tracks = out / "tracks.txt"
        _wait_for(lambda: len(_frames(tracks)) >= 10, proc, "10 frames with tracks")
        rtsp.stop()
        _wait_for(lambda: err.matching("stream dropped after"), proc, "drop message")
        rtsp.start()  # the same port
        _wait_for(lambda: err.matching("reconnected after"), proc, "reconnection message")
        after = _last(tracks)
        _wait_for(lambda: len({f for f in _frames(tracks) if f > after}) >= 10, proc,
                  "10 frames with tracks after the reconnection")
        # SIGTERM, as a service manager stops it: SIGINT is ignored by a job started in the
        # background (and by its children), as CI may start the tests
        proc.send_signal(signal.SIGTERM)
        proc.wait(timeout=PATIENCE)
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.wait()
    log = err.text()
    assert proc.returncode == 128 + signal.SIGTERM, log
    dropped, back = err.matching("stream dropped after"), err.matching("reconnected after")
    assert len(dropped) == 1 and len(back) == 1, log
    assert dropped[0].startswith(f"livetrack: warning: {rtsp.url}: stream dropped after "), log
    assert back[0].startswith(f"livetrack: warning: {rtsp.url}: reconnected after "), log
    text = tracks.read_text()
    assert text.endswith("\n") and all(len(r.split(",")) == 10 for r in text.splitlines())
    summary = json.loads((out / "summary.json").read_text())
    assert summary["interrupted"] is True and summary["source"] == rtsp.url
    assert summary["frames"] >= len(_frames(tracks)) >= 20
