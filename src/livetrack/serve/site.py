"""The cameras the dashboard serves, their output folder, store and deployment file.

One job: hold the :class:`~livetrack.serve.camera.LiveCamera` objects of one
server and write their current settings back to the deployment file.  This
module implements no paper.
"""

from __future__ import annotations

import threading
from collections.abc import Callable, Iterable
from pathlib import Path
from typing import Any

from livetrack.config import CameraConfig, Deployment, OutputConfig, save_config
from livetrack.errors import ConfigError
from livetrack.serve.camera import LiveCamera


class Site:
    """The cameras of one dashboard.

    Parameters
    ----------
    cameras : iterable of CameraConfig
        The cameras (ids must differ).
    folder : Path
        The output folder: ``folder/<camera id>/`` holds each camera's snapshots.
    store : str or None
        The event store every camera writes (SQLite path or URL); None: none.
    save_path : Path
        Where :meth:`save` writes the deployment file.
    output : OutputConfig, optional
        The ``[output]`` table written back with the cameras.
    speed : float
        Playback speed of files and synthetic scenes (see :class:`LiveCamera`).
    make_camera : callable
        ``make_camera(config, folder, store=..., speed=...)`` builds each camera:
        :class:`LiveCamera` (a thread here, the default) or
        :class:`~livetrack.serve.remote.RemoteCamera` (a Ray actor on a cluster).
    """

    def __init__(self, cameras: Iterable[CameraConfig], folder: str | Path, *,
                 store: str | None, save_path: str | Path, output: OutputConfig | None = None,
                 speed: float = 1.0, make_camera: Callable[..., Any] = LiveCamera) -> None:
        self.folder = Path(folder)
        self.store = store
        self.save_path = Path(save_path)
        self.output = output or OutputConfig(folder=str(self.folder))
        self.cameras: dict[str, LiveCamera] = {}
        for c in cameras:
            if c.id in self.cameras:
                raise ConfigError(f"camera id {c.id!r} appears twice; give each camera its own id")
            self.cameras[c.id] = make_camera(c, self.folder / c.id, store=store, speed=speed)
        if not self.cameras:
            raise ConfigError("no camera to serve; give a SOURCE or a --config with [[camera]]")
        self._save_lock = threading.Lock()

    def camera(self, camera_id: str) -> LiveCamera:
        """The camera called ``camera_id`` (KeyError otherwise)."""
        return self.cameras[camera_id]

    def start(self) -> None:
        """Start every camera's pipeline."""
        for cam in self.cameras.values():
            cam.start()

    def stop(self) -> None:
        """Stop every camera (their events are committed)."""
        for cam in self.cameras.values():
            cam.stop()

    def deployment(self) -> Deployment:
        """The cameras' current settings and geometry as a deployment."""
        return Deployment(str(self.save_path), tuple(c.config for c in self.cameras.values()),
                          self.output)

    def save(self) -> Path:
        """Write :meth:`deployment` to :attr:`save_path` atomically; return the path."""
        with self._save_lock:
            return save_config(self.deployment(), self.save_path)
