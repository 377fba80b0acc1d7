"""Cameras of the dashboard that run as Ray actors on a cluster: ``livetrack serve --ray``.

One job: run each camera's :class:`~livetrack.serve.camera.LiveCamera` inside a
Ray actor (Moritz et al., "Ray: A Distributed Framework for Emerging AI
Applications", OSDI 2018) placed on some node of the cluster (``SPREAD``), and
give the web server a :class:`RemoteCamera` with the interface of a local
camera.

- Frames and overlays come from the actor that owns the camera: a poll thread
  per camera calls the actor directly (Ray's actor calls go from the caller's
  worker to the actor's, and large results are pulled from the actor's node
  object store, never relayed through the head node).  Only frames newer than
  the last one are sent, and only while someone watches the camera (a viewer
  read its newest frame in the last :data:`WANTED_S` seconds); otherwise the
  poll carries status and events, twice a second.
- Ray restarts an actor whose process or node dies (``max_restarts=-1``).  The
  new actor starts with the settings the camera had when the server last saw
  it (the proxy hands them over), reconnects its source, and numbers its frames
  after the last one in the shared store (``EventStore.last_frame``), so its
  events continue.  Meanwhile the camera shows as ``offline`` with the reason.
- Events go from each actor to the shared store (a PostgreSQL URL for a
  cluster of machines, or a SQLite file every node can reach); snapshots are
  written on the actor's node, under the same output folder path (shared
  storage serves them from any node).

This module implements no other paper.
"""

from __future__ import annotations

import dataclasses
import os
import threading
import time
import uuid
from collections import deque
from collections.abc import Callable
from concurrent.futures import Future
from pathlib import Path
from typing import Any

from livetrack.config import CameraConfig
from livetrack.errors import ConfigError, LivetrackError
from livetrack.serve.camera import EVENT_RING, LiveCamera, LiveFrame

#: longest wait for an actor's answer to a change
CHANGE_TIMEOUT_S = 30.0
#: a poll that takes longer than this marks the camera offline
POLL_TIMEOUT_S = 5.0
#: frames are fetched while someone read :attr:`RemoteCamera.latest` this recently
WANTED_S = 3.0
#: poll period (status, events) of a camera nobody watches
IDLE_POLL_S = 0.5


class CameraActor:
    """The body of a camera actor (wrapped by ``ray.remote`` in :func:`actor_class`).

    Parameters
    ----------
    config : CameraConfig
        The camera (its settings as last seen by the server after a restart).
    folder : str
        The camera's output folder on the actor's node (snapshots).
    store, speed, snapshot_base
        As :class:`LiveCamera`.
    """

    def __init__(self, config: CameraConfig, folder: str, store: str | None, speed: float,
                 snapshot_base: str) -> None:
        import ray

        self.camera = LiveCamera(config, Path(folder), store=store, speed=speed,
                                 snapshot_base=snapshot_base)
        self.camera.start()
        ctx = ray.get_runtime_context()
        self.where = {"node_ip": ray.util.get_node_ip_address(), "node_id": ctx.get_node_id(),
                      "pid": os.getpid(), "boot": uuid.uuid4().hex, "since": time.time()}

    def place(self) -> dict[str, Any]:
        """Where the actor runs: node IP and id, process id, a boot id new at every restart."""
        return dict(self.where)

    def restore(self, config: CameraConfig, target_tracker: str) -> None:
        """After a restart: run with the settings the camera had (``config``)."""
        cam = self.camera
        if cam.config != config:
            cam.stop()
            self.camera = LiveCamera(config, cam.folder, store=cam.store, speed=cam.speed,
                                     snapshot_base=cam.snapshot_base)
            self.camera.target_tracker = target_tracker
            self.camera.start()

    def poll(self, seq: int, event_seq: int, version: int, frame: bool = True) -> dict[str, Any]:
        """The news since the caller's ``seq`` / ``event_seq`` / ``version`` (``frame``:
        with the newest frame when it is newer than ``seq``)."""
        cam = self.camera
        latest = cam.latest if frame else None
        newest, events = cam.events_since(event_seq)
        out: dict[str, Any] = {
            "boot": self.where["boot"], "latest": latest if latest and latest.seq > seq else None,
            "event_seq": newest, "events": events, "version": cam.version,
            "status": cam.status, "error": cam.error, "stats": cam.stats(),
            "describe": cam.describe(), "frames": cam.frames,
        }
        if cam.version != version:
            out["config"] = cam.config
            out["target_tracker"] = cam.target_tracker
        return out

    def change(self, method: str, args: tuple, kwargs: dict[str, Any]) -> dict[str, Any]:
        """Call ``LiveCamera.<method>`` and wait until the camera applied it."""
        cam = self.camera
        result = getattr(cam, method)(*args, **kwargs)
        if isinstance(result, Future):
            result.result(timeout=CHANGE_TIMEOUT_S)
        return {"config": cam.config, "version": cam.version, "describe": cam.describe(),
                "target_tracker": cam.target_tracker}

    def stop(self) -> None:
        """Stop the camera (events committed)."""
        self.camera.stop()


def actor_class(num_cpus: float = 1.0) -> Any:
    """:class:`CameraActor` as a Ray actor class, restarted whenever it dies."""
    import ray

    return ray.remote(num_cpus=num_cpus, max_restarts=-1, max_task_retries=-1,
                      max_concurrency=4)(CameraActor)


class RemoteCamera:
    """A camera whose pipeline runs in a Ray actor; the server uses it like a LiveCamera.

    Parameters
    ----------
    config : CameraConfig
        The camera.
    folder : Path
        Its output folder (the same path on every node).
    store : str or None
        The shared event store.
    speed : float
        Playback speed of files and synthetic scenes.
    num_cpus : float
        CPUs the actor reserves on its node.
    """

    def __init__(self, config: CameraConfig, folder: Path, *, store: str | None = None,
                 speed: float = 1.0, snapshot_base: str = "", num_cpus: float = 1.0) -> None:
        import ray

        if not ray.is_initialized():
            raise ConfigError("RemoteCamera: connect to the cluster first (ray.init)")
        self._ray = ray
        self.config = config
        self.folder = Path(folder)
        self.store = store
        self.speed = float(speed)
        self.snapshot_base = snapshot_base or f"/api/snapshots/{config.id}"
        self.target_tracker = "dcf"
        self.mode = "motion"
        self.version = 0
        self.error: str | None = None
        self.frames = 0
        self.paused = False
        self.place: dict[str, Any] = {}
        self.restarts = 0
        self._num_cpus = num_cpus
        self._actor: Any = None
        self._boot: str | None = None
        self._remote_seq = 0
        self._remote_event_seq = 0
        self._remote_version = -1
        self._seq = 0
        self._latest: LiveFrame | None = None
        self._events: deque[tuple[int, str]] = deque(maxlen=EVENT_RING)
        self._event_seq = 0
        self._status = "starting"
        self._describe: dict[str, Any] = {}
        self._stats: dict[str, Any] = {"fps": 0.0, "frames": 0, "stages_ms": {}}
        self._listeners: list[Callable[[str, int], None]] = []
        self._lock = threading.RLock()
        self._halt = threading.Event()
        self._thread: threading.Thread | None = None
        self._fps = float(config.fps or 25.0)
        self._layers: tuple[int, list[Any]] | None = None
        self._read_at = time.monotonic()
        self._poll_lock = threading.Lock()

    # ------------------------------------------------------------------ lifetime

    @property
    def id(self) -> str:
        """The camera id."""
        return self.config.id

    def start(self) -> None:
        """Place the actor on the cluster and start polling it (idempotent)."""
        if self._thread is not None:
            return
        cls = actor_class(self._num_cpus)
        self._actor = cls.options(scheduling_strategy="SPREAD").remote(
            self.config, str(self.folder), self.store, self.speed, self.snapshot_base)
        self._thread = threading.Thread(target=self._poll_loop, daemon=True,
                                        name=f"livetrack-remote-{self.id}")
        self._thread.start()

    def stop(self, timeout: float = 10.0) -> None:
        """Stop polling, stop the camera (its events committed) and end the actor."""
        self._halt.set()
        if self._thread is not None:
            self._thread.join(timeout)
        if self._actor is not None:
            try:
                self._ray.get(self._actor.stop.remote(), timeout=timeout)
            except Exception:  # noqa: BLE001 - a dead actor has nothing left to stop
                pass
            self._ray.kill(self._actor, no_restart=True)
        self._status = "stopped"

    def add_listener(self, callback: Callable[[str, int], None]) -> None:
        """Call ``callback(camera_id, seq)`` after each new frame arrives."""
        self._listeners.append(callback)

    # ------------------------------------------------------------------ polling

    def _poll_loop(self) -> None:
        period = 1.0 / max(1.0, min(self._fps * max(self.speed, 1.0), 30.0))
        while not self._halt.is_set():
            wanted = time.monotonic() - self._read_at < WANTED_S
            t0 = time.monotonic()
            try:
                self._poll_once(wanted)
            except Exception as exc:  # noqa: BLE001 - an actor that died or a slow node
                self._status = "offline"
                self.error = (f"camera actor unreachable ({type(exc).__name__}); Ray restarts "
                              "it when its process or node died")
                self._halt.wait(0.5)
            pause = period if wanted else IDLE_POLL_S
            self._halt.wait(max(0.0, pause - (time.monotonic() - t0)))

    def _poll_once(self, frame: bool = True) -> None:
        with self._poll_lock:  # the poll thread, and a viewer's first read after a pause
            self._poll_locked(frame)

    def _poll_locked(self, frame: bool) -> None:
        ray = self._ray
        reply = ray.get(self._actor.poll.remote(self._remote_seq, self._remote_event_seq,
                                                self._remote_version, frame),
                        timeout=POLL_TIMEOUT_S)
        if reply["boot"] != self._boot:
            restarted = self._boot is not None
            self._boot = reply["boot"]
            self.place = ray.get(self._actor.place.remote(), timeout=POLL_TIMEOUT_S)
            self._remote_seq = self._remote_event_seq = 0
            self._remote_version = -1
            if restarted:
                self.restarts += 1
                ray.get(self._actor.restore.remote(self.config, self.target_tracker),
                        timeout=CHANGE_TIMEOUT_S)
                return
        self._take(reply)

    def _take(self, reply: dict[str, Any]) -> None:
        with self._lock:
            if "config" in reply:
                self.config = reply["config"]
                self.target_tracker = reply["target_tracker"]
            if reply["version"] != self._remote_version:
                self._remote_version = reply["version"]
                self.version += 1
            for text in reply["events"]:
                self._event_seq += 1
                self._events.append((self._event_seq, text))
            self._remote_event_seq = reply["event_seq"]
            self._status, self.error = reply["status"], reply["error"]
            self._describe, self._stats = reply["describe"], reply["stats"]
            self.frames = reply["frames"]
            self.mode = self._describe.get("mode", self.mode)
            self.paused = bool(self._describe.get("paused", False))
            latest = reply["latest"]
            if latest is None:
                return
            self._remote_seq = latest.seq
            self._seq += 1
            self._latest = dataclasses.replace(latest, seq=self._seq)
            seq = self._seq
        for cb in self._listeners:
            cb(self.id, seq)

    # ------------------------------------------------------------------ state for viewers

    @property
    def status(self) -> str:
        """As :attr:`LiveCamera.status`; ``offline`` while the actor cannot be reached."""
        return self._status

    @property
    def latest(self) -> LiveFrame | None:
        """The newest frame received from the actor (reading it keeps frames coming).

        The first read after nobody watched for :data:`WANTED_S` seconds fetches the
        newest frame at once, so that a one-off ``latest.jpg`` is not stale.
        """
        now = time.monotonic()
        idle = now - self._read_at >= WANTED_S
        self._read_at = now
        if idle and self._boot is not None:
            try:
                self._poll_once(True)
            except Exception:  # noqa: BLE001 - the poll thread reports the actor's state
                pass
        return self._latest

    def overlay_layers(self) -> list[Any]:
        """Annotators of the camera's zones and lines (geometry; the counts live on the actor)."""
        from livetrack.apps.site import build_stages

        with self._lock:
            if self._layers is None or self._layers[0] != self.version:
                try:
                    stages = build_stages(self.config, self.folder, split=True)
                    self._layers = (self.version, list(stages.annotators))
                except LivetrackError:
                    self._layers = (self.version, [])
            return self._layers[1]

    def events_since(self, event_seq: int) -> tuple[int, list[str]]:
        """As :meth:`LiveCamera.events_since`."""
        with self._lock:
            newest = self._event_seq
            return newest, [e for s, e in self._events if s > event_seq]

    @property
    def event_seq(self) -> int:
        """Sequence number of the newest event received."""
        return self._event_seq

    def stats(self) -> dict[str, Any]:
        """The actor's fps and per-stage timings."""
        return dict(self._stats)

    def describe(self) -> dict[str, Any]:
        """The CAMERA object of the API, plus ``node`` (where its actor runs)."""
        with self._lock:
            d = dict(self._describe) or {"id": self.id, "source": self.config.source,
                                         "mode": self.mode, "settings": {}, "zones": [],
                                         "lines": [], "calibration": None, "liveness": None,
                                         "size": None, "fps": 0.0, "frame": None, "objects": 0,
                                         "paused": False}
            d.update(status=self.status, error=self.error,
                     node={"ip": self.place.get("node_ip"),
                           "id": (self.place.get("node_id") or "")[:12] or None,
                           "pid": self.place.get("pid"), "restarts": self.restarts})
            return d

    # ------------------------------------------------------------------ changes

    def _change(self, method: str, *args: Any, **kwargs: Any) -> Future[None]:
        """Apply a change on the actor; the Future ends when it did (ConfigError on a bad one)."""
        future: Future[None] = Future()

        def run() -> None:
            try:
                reply = self._ray.get(self._actor.change.remote(method, args, kwargs),
                                      timeout=CHANGE_TIMEOUT_S + 5)
            except LivetrackError as exc:  # Ray re-raises the actor's error as its own type
                cause = getattr(exc, "cause", None)
                future.set_exception(cause if isinstance(cause, LivetrackError) else exc)
                return
            except Exception as exc:  # noqa: BLE001 - the actor died meanwhile
                future.set_exception(LivetrackError(f"camera {self.id}: {type(exc).__name__}"))
                return
            with self._lock:
                self.config, self.target_tracker = reply["config"], reply["target_tracker"]
                self._describe = reply["describe"]
                self.version += 1
            future.set_result(None)

        threading.Thread(target=run, daemon=True).start()
        return future

    def change_settings(self, **kwargs: Any) -> Future[None]:
        """As :meth:`LiveCamera.change_settings`, on the actor."""
        return self._change("change_settings", **kwargs)

    def set_tables(self, section: str, tables: list[dict[str, Any]]) -> Future[None]:
        """As :meth:`LiveCamera.set_tables`, on the actor."""
        return self._change("set_tables", section, tables)

    def start_target(self, box: Any = None, tracker: str | None = None) -> Future[None]:
        """As :meth:`LiveCamera.start_target`, on the actor."""
        return self._change("start_target", box, tracker)

    def stop_target(self) -> Future[None]:
        """As :meth:`LiveCamera.stop_target`, on the actor."""
        return self._change("stop_target")

    def pause(self, paused: bool = True) -> None:
        """As :meth:`LiveCamera.pause`, on the actor (waits for it)."""
        self._change("pause", paused).result(timeout=CHANGE_TIMEOUT_S + 10)
        self.paused = bool(paused)
