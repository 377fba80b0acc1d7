"""Network sources that end, drop or loop: the ``reconnect`` policies and ``--reconnect``.

A finite clip (64x48, a few frames) is served by a threaded ``http.server`` on 127.0.0.1:
it must end after its last frame (``auto``, the default), loop (``always``), and lose no
frame to the live reader's drop-oldest queue.  The MJPEG stream of ``conftest.py`` ends
the run when its server stops under ``never``.  A fake capture covers what a real server
cannot show on cue: a finite file cut part-way resumes where it stopped, and every drop
and reconnection is told in one line.  Every wait has a timeout that only guards against
a hang.
"""

from __future__ import annotations

import functools
import http.server
import json
import logging
import threading
import time
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path

import cv2
import numpy as np
import pytest

from livetrack.cli import main
from livetrack.errors import ConfigError, SourceError
from livetrack.io.frame_source import Backoff, reconnect_mode
from livetrack.io.sources import open_source
from livetrack.io.stream import LiveSource

W, H, N = 64, 48, 12
PATIENCE = 20.0
FAST = Backoff(initial=0.01, max_delay=0.05, timeout=5)


def _grey(i: int) -> int:
    return 20 + 15 * (i % N)


def _write_clip(path: Path) -> Path:
    writer = cv2.VideoWriter(str(path), cv2.VideoWriter_fourcc(*"MJPG"), 25.0, (W, H))
    assert writer.isOpened(), "this OpenCV build cannot write MJPG AVI"
    for i in range(N):
        img = np.full((H, W, 3), _grey(i), np.uint8)
        cv2.rectangle(img, (4 + 3 * i, 10), (16 + 3 * i, 30), (250, 250, 250), -1)
        writer.write(img)
    writer.release()
    return path


class _Quiet(http.server.SimpleHTTPRequestHandler):
    def log_message(self, *args) -> None:
        pass


@pytest.fixture
def clip_url(tmp_path: Path):
    """``http://127.0.0.1:PORT/clip.avi``: a complete file with Content-Length, no multipart."""
    folder = tmp_path / "www"
    folder.mkdir()
    _write_clip(folder / "clip.avi")
    server = http.server.ThreadingHTTPServer(
        ("127.0.0.1", 0), functools.partial(_Quiet, directory=str(folder)))
    server.daemon_threads = True
    thread = threading.Thread(target=server.serve_forever, kwargs={"poll_interval": 0.05},
                              daemon=True)
    thread.start()
    yield f"http://127.0.0.1:{server.server_address[1]}/clip.avi"
    server.shutdown()
    server.server_close()


def _mean(frame) -> float:
    return float(frame.image[35:, :].mean())  # below the moving box: the frame's own grey


# -- the API --------------------------------------------------------------------------------


def test_finite_http_file_ends_and_drops_nothing(clip_url: str):
    with open_source(clip_url, open_timeout=5, read_timeout=5) as src:
        assert isinstance(src, LiveSource) and src.finite and not src.is_live
        assert (src.frame_count, src.size, src.reconnect) == (N, (W, H), "auto")
        # the reader waits for the consumer instead of dropping: give it time to race ahead
        deadline = time.monotonic() + PATIENCE
        while src.queued < src.queue_size and time.monotonic() < deadline:
            time.sleep(0.01)
        frames = list(src)
        assert [f.index for f in frames] == list(range(N))
        assert all(abs(_mean(f) - _grey(f.index)) < 4 for f in frames)
        assert [f.timestamp for f in frames] == [i / src.fps for i in range(N)]
        assert (src.dropped, src.reconnects, src.error, src.frame_count) == (0, 0, None, N)


def test_always_loops_a_finite_http_file(clip_url: str):
    with open_source(clip_url, reconnect="always", open_timeout=5, read_timeout=5) as src:
        frames = [src.read(timeout=PATIENCE) for _ in range(2 * N + 3)]
        assert [f.index for f in frames] == list(range(2 * N + 3))
        assert all(abs(_mean(f) - _grey(f.index)) < 4 for f in frames)
        assert src.reconnects == 0 and src.dropped == 0  # a loop is not a reconnection
    with open_source(clip_url, loop=True, open_timeout=5, read_timeout=5) as src:
        assert src.reconnect == "always"  # loop=True loops a network file too


def test_reconnect_values():
    assert [reconnect_mode(v) for v in (None, True, False, "AUTO", "always", "never")] == [
        "auto", "always", "never", "auto", "always", "never"]
    with pytest.raises(ConfigError, match=r"reconnect 'sometimes': unknown policy; use one of "
                                          r"auto, always, never"):
        open_source("synth:n_frames=2", reconnect="sometimes")
    # "always" loops files and scenes as loop=True does
    with open_source("synth:n_frames=3,seed=1", reconnect="always") as src:
        assert [src.read().index for _ in range(7)] == list(range(7))
    assert Backoff().describe() == "waits 0.5 s doubling to 8 s, gives up after 30 s"


# -- a fake capture: drops on cue -----------------------------------------------------------


class FileCapture:
    """A capture of ``n`` numbered frames announcing ``count``; fails at ``fail_at``."""

    def __init__(self, n: int, count: int | None = None, fail_at: int | None = None,
                 opened: bool = True):
        self.n, self.count, self.fail_at, self.opened, self.i = n, count, fail_at, opened, 0

    def isOpened(self) -> bool:  # noqa: N802
        return self.opened

    def grab(self) -> bool:
        if self.i >= self.n or self.i == self.fail_at:
            return False
        self.i += 1
        return True

    def read(self):
        if not self.grab():
            return False, None
        return True, np.full((4, 6, 3), self.i - 1, np.uint8)

    def get(self, prop: int) -> float:
        if prop == cv2.CAP_PROP_FRAME_COUNT:
            return float(self.count) if self.count is not None else -9.2e18
        return 25.0 if prop == cv2.CAP_PROP_FPS else 0.0

    def release(self) -> None:
        pass


def _source(caps: list[FileCapture], reconnect: str, notices: list[str],
            backoff: Backoff = FAST) -> LiveSource:
    def opener() -> FileCapture:
        return caps.pop(0) if caps else FileCapture(0, opened=False)

    return LiveSource("f", opener, label="f", hint="-", reconnect=reconnect, backoff=backoff,
                      on_notice=notices.append)


def test_finite_file_cut_part_way_resumes_where_it_stopped():
    notices: list[str] = []
    caps = [FileCapture(10, 10, fail_at=6), FileCapture(0, opened=False), FileCapture(10, 10)]
    with _source(caps, "auto", notices) as src:
        frames = list(src)
        assert [int(f.image[0, 0, 0]) for f in frames] == list(range(10))  # no repeat, no gap
        assert (src.reconnects, src.error, src.frame_count, src.dropped) == (1, None, 10, 0)
    assert notices == [
        "f: stream dropped after 6 frames (6 of the 10 announced); reconnecting (waits 0.01 s "
        "doubling to 0.05 s, gives up after 5 s)",
        notices[1]]
    assert notices[1].startswith("f: reconnected after 2 attempts in ")
    assert notices[1].endswith(" s; resuming at frame 7 of the file")


def test_never_ends_at_the_first_drop_and_auto_reconnects_a_live_stream():
    notices: list[str] = []
    with _source([FileCapture(10, 10, fail_at=4)], "never", notices) as src:
        assert len(list(src)) == 4 and notices == []
        assert src.error == "f: stream ended after 4 frames (4 of the 10 announced)"
    tries = Backoff(initial=0.01, max_delay=0.01, max_attempts=2)
    with _source([FileCapture(5), FileCapture(3)], "auto", notices, tries) as src:  # live
        assert not src.finite and src.is_live and src.frame_count is None
        got = 0
        with pytest.raises(SourceError, match=r"f: stream dropped and \d+ reconnection"):
            while src.read(timeout=PATIENCE) is not None:
                got += 1
        assert src.reconnects == 1 and got == src.captured - src.dropped
    assert len(notices) == 3, notices
    assert notices[0] == ("f: stream dropped after 5 frames; reconnecting (waits 0.01 s doubling "
                          "to 0.01 s, gives up after 30 s or 2 tries)")
    assert notices[1].startswith("f: reconnected after 1 attempt in ") and "resuming" not in notices[1]
    assert notices[2].startswith("f: stream dropped after 8 frames; reconnecting")


def test_notices_go_to_the_logger_by_default(caplog: pytest.LogCaptureFixture):
    with caplog.at_level(logging.WARNING, logger="livetrack.io"):
        src = LiveSource("f", iter([FileCapture(2), FileCapture(2)]).__next__, label="f",
                         hint="-", reconnect="auto", backoff=Backoff(initial=0.01, max_delay=0.01,
                                                                     max_attempts=1))
        with src, pytest.raises(SourceError):
            while src.read(timeout=PATIENCE) is not None:
                pass
    assert [r.getMessage().split(";")[0] for r in caplog.records] == [
        "f: stream dropped after 2 frames", caplog.records[1].getMessage().split(";")[0],
        "f: stream dropped after 4 frames"]


# -- the command line -----------------------------------------------------------------------


def _run(args: list[str], capsys: pytest.CaptureFixture) -> tuple[int, str, str]:
    code = main(args)
    out, err = capsys.readouterr()
    return code, out, err


def test_cli_run_auto_ends_a_finite_http_file(clip_url: str, tmp_path: Path, capsys):
    out = tmp_path / "out"
    code, stdout, err = _run(["run", clip_url, "--out", str(out), "--no-db", "--no-video",
                              "--quiet", "--reconnect", "auto"], capsys)
    assert code == 0, err
    assert stdout.startswith(f"{N} frames, ") and "warning" not in err
    summary = json.loads((out / "summary.json").read_text())
    assert (summary["frames"], summary["error"], summary["interrupted"]) == (N, None, False)
    rows = (out / "tracks.txt").read_text()
    assert rows.endswith("\n") and max(int(r.split(",")[0]) for r in rows.splitlines()) <= N


def test_cli_run_always_loops_a_finite_http_file(clip_url: str, tmp_path: Path, capsys):
    out = tmp_path / "out"
    code, stdout, err = _run(["run", clip_url, "--out", str(out), "--no-db", "--no-video",
                              "--quiet", "--reconnect", "always", "--max-frames", str(3 * N)],
                             capsys)
    assert code == 0, err
    assert json.loads((out / "summary.json").read_text())["frames"] == 3 * N
    with pytest.raises(SystemExit) as exc:
        main(["run", clip_url, "--reconnect", "sometimes"])
    assert exc.value.code == 2
    assert "argument --reconnect: invalid choice: 'sometimes'" in capsys.readouterr().err


def test_cli_detect_never_ends_when_the_mjpeg_server_stops(mjpeg, tmp_path: Path, capsys):
    server = mjpeg(grey=90)
    out = tmp_path / "out"
    args = ["detect", server.url, "--out", str(out), "--no-video", "--quiet",
            "--reconnect", "never"]
    with ThreadPoolExecutor(1) as pool:
        job = pool.submit(main, args)
        # waits on progress, not on the clock: a stream that delivers nothing ends the job
        # (its read timeout), and a job that ends early fails here
        while len(list((out / "masks").glob("*.png"))) < 5:
            assert not job.done(), f"detect ended early: {job.result()}"
            time.sleep(0.02)
        server.stop()
        code = job.result(timeout=PATIENCE)
    stdout, err = capsys.readouterr()
    assert code == 0, err
    lines = [x for x in err.replace("\r", "\n").splitlines() if "warning" in x]
    assert len(lines) == 1 and lines[0].startswith(
        f"livetrack: warning: {server.url}: stream ended after "), err
    captured = int(lines[0].split(" after ")[1].split()[0])
    summary = json.loads((out / "summary.json").read_text())
    assert summary["error"] == lines[0].removeprefix("livetrack: warning: ")
    assert 5 <= summary["frames"] <= captured
    assert len(list((out / "masks").glob("*.png"))) == summary["frames"]
