"""Shared fixtures: the real-data folder (skips with a reason when absent), a local MJPEG
stream server, a throwaway PostgreSQL server."""

from __future__ import annotations

import http.server
import socketserver
import threading
from pathlib import Path

import cv2
import numpy as np
import pytest

from livetrack.paths import DATA_ENV, shared_data_dir


@pytest.fixture(scope="session")
def shared_data() -> Path:
    """The shared benchmark data folder, or skip with the reason."""
    root = shared_data_dir()
    if not root.is_dir():
        pytest.skip(f"shared data folder {root} is absent; set {DATA_ENV} to its path")
    return root


@pytest.fixture(scope="session")
def highway_dir(shared_data: Path) -> Path:
    """CDnet 2014 baseline/highway sequence."""
    path = shared_data / "cdnet2014" / "baseline" / "highway"
    if not (path / "input").is_dir():
        pytest.skip(f"CDnet highway not found under {path}")
    return path


@pytest.fixture(scope="session")
def crops_a(shared_data: Path):
    """The liveness face crops of one person (``liveness/crops_a``), read once per session."""
    from livetrack.liveness.dataset import load_crops

    folder = shared_data / "liveness" / "crops_a"
    if not folder.is_dir():
        pytest.skip(f"liveness crops not found under {folder}")
    return load_crops(folder)


@pytest.fixture(scope="session")
def postgres_server():
    """A throwaway PostgreSQL server on 127.0.0.1 for the session, or skip with the reason.

    Debian's ``postgresql`` package provides the binaries (``.ci/run`` installs it);
    as root the server runs as an unprivileged user (see ``livetrack.store.throwaway``).
    """
    from livetrack.store.throwaway import ThrowawayPostgres, missing_reason

    reason = missing_reason()
    if reason is not None:
        pytest.skip(reason)
    server = ThrowawayPostgres(fast=True)
    try:
        yield server
    finally:
        server.close()


_databases = iter(range(1, 1 << 30))


@pytest.fixture
def postgres_url(postgres_server) -> str:
    """The URL of a fresh, empty database on the session's PostgreSQL server (dropped after)."""
    name = f"test_{next(_databases)}"
    url = postgres_server.create_database(name)
    yield url
    postgres_server.drop_database(name)


# -- a live MJPEG-over-HTTP stream on 127.0.0.1 that can be stopped and restarted -------------


class _Handler(http.server.BaseHTTPRequestHandler):
    timeout = 3.0  # socket timeout: a stuck write cannot block the server's shutdown

    def log_message(self, *args) -> None:  # keep test output quiet
        pass

    def do_GET(self) -> None:  # noqa: N802
        srv: _Server = self.server  # type: ignore[assignment]
        if self.path != "/stream.mjpg":
            self.send_error(404)
            return
        self.send_response(200)
        self.send_header("Content-Type", "multipart/x-mixed-replace; boundary=frame")
        self.send_header("Cache-Control", "no-cache")
        self.end_headers()
        sent = 0
        try:
            while not srv.stopping.is_set():
                if srv.stall_after is not None and sent >= srv.stall_after:
                    srv.stopping.wait(0.05)  # connection open, no data
                    continue
                part = (
                    b"--frame\r\nContent-Type: image/jpeg\r\n"
                    + f"Content-Length: {len(srv.jpeg)}\r\n\r\n".encode()
                    + srv.jpeg
                    + b"\r\n"
                )
                self.wfile.write(part)
                self.wfile.flush()
                sent += 1
                srv.stopping.wait(srv.period)
        except OSError:
            return


class _Server(socketserver.ThreadingMixIn, http.server.HTTPServer):
    daemon_threads = False  # server_close() joins the handler threads
    block_on_close = True
    allow_reuse_address = True


class MjpegServer:
    """An MJPEG (multipart/x-mixed-replace) stream on 127.0.0.1 that can be stopped and restarted."""

    def __init__(self, grey: int = 60, fps: float = 50.0, stall_after: int | None = None,
                 size: tuple[int, int] = (64, 48), port: int = 0):
        self.grey, self.fps, self.stall_after, self.port = grey, fps, stall_after, port
        self.size = size
        self._srv: _Server | None = None

    @property
    def url(self) -> str:
        return f"http://127.0.0.1:{self.port}/stream.mjpg"

    def start(self) -> MjpegServer:
        srv = _Server(("127.0.0.1", self.port), _Handler)
        srv.jpeg = cv2.imencode(".jpg", np.full((self.size[1], self.size[0], 3), self.grey, np.uint8))[1].tobytes()
        srv.period, srv.stall_after, srv.stopping = 1 / self.fps, self.stall_after, threading.Event()
        self.port = srv.server_address[1]
        threading.Thread(target=srv.serve_forever, kwargs={"poll_interval": 0.05}, daemon=True).start()
        self._srv = srv
        return self

    def stop(self) -> None:
        if self._srv is not None:
            self._srv.stopping.set()
            self._srv.shutdown()
            self._srv.server_close()
            self._srv = None


@pytest.fixture
def mjpeg():
    servers: list[MjpegServer] = []

    def make(**kw) -> MjpegServer:
        servers.append(MjpegServer(**kw).start())
        return servers[-1]

    yield make
    for s in servers:
        s.stop()
