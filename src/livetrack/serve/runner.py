"""uvicorn serving the dashboard: in the foreground (``livetrack serve``) or in a thread.

One job: start and stop the ASGI server around :func:`livetrack.serve.app.create_app`.
:class:`ServerThread` is what the tests and the benchmark use: it binds a free
port on 127.0.0.1 (or the given host), waits until the server accepts
connections, and stops it (and its cameras) on exit.  This module implements
no paper.
"""

from __future__ import annotations

import socket
import threading
import time
from typing import Any

from livetrack.errors import ConfigError


def check_port(host: str, port: int) -> None:
    """Raise :class:`ConfigError` when ``host:port`` cannot be bound (in use, no such address)."""
    family = socket.AF_INET6 if ":" in host else socket.AF_INET
    with socket.socket(family, socket.SOCK_STREAM) as s:
        s.setsockopt(socket.SOL_SOCKET, socket.SO_REUSEADDR, 1)
        try:
            s.bind((host, port))
        except OSError as exc:
            raise ConfigError(f"--host {host} --port {port}: cannot listen there "
                              f"({exc.strerror or exc}); choose another --port") from None


def free_port(host: str = "127.0.0.1") -> int:
    """A TCP port that is free on ``host`` now."""
    with socket.socket(socket.AF_INET, socket.SOCK_STREAM) as s:
        s.bind((host, 0))
        return int(s.getsockname()[1])


def _config(app: Any, host: str, port: int) -> Any:
    import uvicorn

    return uvicorn.Config(app, host=host, port=port, log_level="warning", ws="websockets-sansio",
                          lifespan="on", timeout_graceful_shutdown=3, ws_ping_interval=20)


def serve_forever(app: Any, host: str, port: int) -> None:
    """Serve ``app`` until Ctrl-C or SIGTERM (the cameras are stopped on the way out)."""
    import uvicorn

    uvicorn.Server(_config(app, host, port)).run()


class ServerThread:
    """The dashboard served by uvicorn in a background thread.

    Parameters
    ----------
    app : FastAPI
        From :func:`livetrack.serve.app.create_app`.
    host : str
        Address to bind (127.0.0.1 by default).
    port : int, optional
        Default: a free port.

    Examples
    --------
    ``with ServerThread(create_app(site)) as server: requests.get(server.url + "/api/cameras")``
    """

    def __init__(self, app: Any, host: str = "127.0.0.1", port: int | None = None) -> None:
        import uvicorn

        self.host = host
        self.port = port or free_port(host)
        self.server = uvicorn.Server(_config(app, host, self.port))
        self.server.install_signal_handlers = lambda: None  # type: ignore[method-assign]
        self._thread = threading.Thread(target=self.server.run, name="livetrack-serve",
                                        daemon=True)

    @property
    def url(self) -> str:
        """``http://host:port``."""
        return f"http://{self.host}:{self.port}"

    def start(self, timeout: float = 30.0) -> ServerThread:
        """Start serving; return once the server accepts connections."""
        self._thread.start()
        end = time.monotonic() + timeout
        while not self.server.started:
            if not self._thread.is_alive() or time.monotonic() > end:
                raise RuntimeError(f"the dashboard did not start on {self.url}")
            time.sleep(0.02)
        return self

    def stop(self) -> None:
        """Stop serving (the app's shutdown stops the cameras) and join the thread."""
        self.server.should_exit = True
        self._thread.join(30)

    def __enter__(self) -> ServerThread:
        return self.start()

    def __exit__(self, *exc: Any) -> None:
        self.stop()
