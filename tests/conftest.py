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


def _frames_in(video: Path) -> int:
    cap = cv2.VideoCapture(str(video))
    assert cap.isOpened(), f"{video} does not open"
    n = 0
    while cap.read()[0]:
        n += 1
    cap.release()
    return n


@pytest.fixture(scope="session")
def frames_in():
    """``frames_in(video)``: how many frames OpenCV decodes from the file (fails if it does
    not open), to check that a video a job finished plays whole."""
    return _frames_in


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


# -- one two-node Ray cluster for the session --------------------------------------------------

@pytest.fixture(scope="session")
def ray_batch_clips(shared_data: Path) -> list[str]:
    """What the Ray batch tests process: two synthetic scenes and one real clip."""
    return ["synth:n_frames=120,n_objects=4,seed=11", "synth:n_frames=150,n_objects=5,seed=12",
            str(shared_data / "videos" / "bgslibrary_video.avi")]


@pytest.fixture(scope="session")
def ray_session(ray_batch_clips: list[str], tmp_path_factory) -> dict:
    """Every Ray driver of the tests, run in turn on one loopback-only two-node cluster.

    Starting a cluster costs about 15 s, so the smoke test (``ray_netns_driver.py``), the
    batch tests (``ray_batch_driver.py``) and the ``serve --ray`` tests
    (``ray_serve_driver.py``) share one.  Returns ``{"run": RayRun, "survivors": [...],
    "<driver>": {"rc": exit status, "out": its folder, "log": its output}}``; skips when the
    namespace cannot be made here.
    """
    import shlex
    import sys

    tests = Path(__file__).resolve().parent
    sys.path.insert(0, str(tests / "batch"))
    from ray_netns import ray_cluster_available, run_in_ray_cluster

    ok, why = ray_cluster_available()
    if not ok:
        pytest.skip(why)
    root = tmp_path_factory.mktemp("ray-session")
    clips = ray_batch_clips
    drivers = {
        "netns": f'"$RAY_NETNS_TEMP_DIR" > {shlex.quote(str(root / "netns" / "seen.json"))}',
        "batch": " ".join(shlex.quote(a) for a in [str(root / "batch"), *clips]),
        "serve": shlex.quote(str(root / "serve")),
    }
    lines = []
    for name, args in drivers.items():
        (root / name).mkdir()
        script = tests / ("serve" if name == "serve" else "batch") / f"ray_{name}_driver.py"
        log = shlex.quote(str(root / name / "log.txt"))
        lines.append(f"python {shlex.quote(str(script))} {args} 2>{log}; "
                     f"echo $? > {shlex.quote(str(root / name / 'rc'))}")
    lines.append("exit 3")  # the script's own exit status is what comes back
    done = run_in_ray_cluster("\n".join(lines) + "\n", timeout=900, temp_dir=root / "ray")
    survivors = []  # processes of any namespace that still name the cluster's temp dir
    for proc in Path("/proc").glob("[0-9]*"):
        try:
            cmd = (proc / "cmdline").read_bytes()
        except OSError:
            continue
        if done.temp_dir.encode() in cmd:
            survivors.append(cmd.replace(b"\0", b" ").decode(errors="replace")[:200])
    result: dict = {"run": done, "survivors": survivors}
    for name in drivers:
        rc = root / name / "rc"
        result[name] = {"rc": int(rc.read_text()) if rc.is_file() else None,
                        "out": root / name,
                        "log": (root / name / "log.txt").read_text(errors="replace")[-4000:]}
    return result


@pytest.fixture(scope="session")
def ray_driver_out(ray_session: dict):
    """``get(name)``: the output folder of driver ``name`` of the session cluster; the test
    fails with the driver's log when it did not finish cleanly."""

    def get(name: str) -> Path:
        d = ray_session[name]
        assert ray_session["run"].returncode == 3, ray_session["run"].stderr[-4000:]
        assert d["rc"] == 0, d["log"]
        return d["out"]

    return get
