"""The dashboard's web server: the page, the live WebSocket, MJPEG and the REST API.

:func:`create_app` builds a FastAPI application over a :class:`~livetrack.serve.site.Site`.
FastAPI (on Starlette, served by uvicorn) was chosen because it is the most
used, well-kept ASGI stack in Python: WebSockets, streaming responses, static
files and request validation are built in, and it writes the OpenAPI page
(``/docs``) from the route signatures, so the API documents itself.

The live path never slows a pipeline: each camera thread publishes its newest
frame (:class:`~livetrack.serve.camera.LiveFrame`) and pokes the event loop;
each WebSocket client takes the newest frame of each camera it watches, at
most ``fps`` times a second, and skips the rest (a slow client skips more).
JPEG encodings are shared by clients through
:class:`~livetrack.serve.frames.FrameEncoder`.  The wire format and every route
are described in ``docs/dashboard.md``.  This module implements no paper.
"""

from __future__ import annotations

import asyncio
import contextlib
import dataclasses
import json
import logging
import math
import time
from collections.abc import AsyncIterator
from importlib import resources
from pathlib import Path
from typing import Any

from fastapi import Body, FastAPI, HTTPException, Query, WebSocket, WebSocketDisconnect
from fastapi.responses import FileResponse, HTMLResponse, Response, StreamingResponse
from fastapi.staticfiles import StaticFiles

from livetrack.errors import ConfigError, LivetrackError
from livetrack.serve.camera import KEEP, LiveCamera, dumps
from livetrack.serve.frames import (
    FRAME,
    MASK,
    FrameEncoder,
    binary_message,
    render_overlay_jpeg,
)
from livetrack.serve.security import COOKIE, Guard, safe_file
from livetrack.serve.site import Site

log = logging.getLogger("livetrack.serve")

#: request bodies (module-level, as ruff's B008 asks)
_SETTINGS_BODY = Body(..., examples=[{"detector": {"method": "mog2"}, "detect_size": "320x180"}])
_SHAPE_BODY = Body(..., examples=[{"name": "door", "polygon": [[10, 10], [90, 10], [90, 80]]}])
_CALIBRATION_BODY = Body(..., examples=[{
    "image_points": [[20, 236], [300, 236], [232, 112], [88, 112]],
    "world_points": [[0, 0], [30, 0], [30, 24], [0, 24]]}])
_TARGET_BODY = Body(..., examples=[{"box": [100, 80, 140, 160]}, {"auto": True, "tracker": "dcf"}])

#: defaults of a WebSocket client
DEFAULT_HEIGHT, DEFAULT_FPS = 480, 15.0
MAX_FPS = 60.0


def _static_dir() -> Path:
    return Path(str(resources.files("livetrack.serve") / "static"))


class _Client:
    """One WebSocket client: what it watches and an event the cameras set."""

    def __init__(self, cameras: list[str], height: int, fps: float, mask: bool) -> None:
        self.cameras = cameras
        self.height = height
        self.fps = fps
        self.mask = mask
        self.wake = asyncio.Event()


class Hub:
    """Hands the cameras' "new frame" news from their threads to the event loop's clients."""

    def __init__(self, site: Site) -> None:
        self.site = site
        self.loop: asyncio.AbstractEventLoop | None = None
        self.clients: set[_Client] = set()
        self.skipped: dict[str, int] = dict.fromkeys(site.cameras, 0)
        for cam in site.cameras.values():
            cam.add_listener(self._from_camera)

    def attach(self, loop: asyncio.AbstractEventLoop) -> None:
        self.loop = loop

    def _from_camera(self, camera_id: str, seq: int) -> None:
        loop = self.loop
        if loop is not None and self.clients and not loop.is_closed():
            with contextlib.suppress(RuntimeError):  # the loop closed meanwhile
                loop.call_soon_threadsafe(self._wake, camera_id)

    def _wake(self, camera_id: str) -> None:
        for c in self.clients:
            if camera_id in c.cameras:
                c.wake.set()

    def viewers(self, camera_id: str) -> int:
        return sum(camera_id in c.cameras for c in self.clients)


def _unprocessable(exc: Exception) -> HTTPException:
    return HTTPException(status_code=422, detail=str(exc))


def create_app(site: Site, *, token: str | None = None, start: bool = True) -> Any:
    """The FastAPI application of ``site`` (``start``: run the cameras while it serves).

    Parameters
    ----------
    site : Site
        The cameras, their store and their deployment file.
    token : str, optional
        Required on every request and WebSocket when set (see
        :mod:`livetrack.serve.security`).
    start : bool
        Start the cameras at startup and stop them at shutdown.
    """
    hub = Hub(site)
    encoder = FrameEncoder()
    cpu = {"wall": time.monotonic(), "cpu": time.process_time(), "percent": 0.0}

    @contextlib.asynccontextmanager
    async def lifespan(app: Any) -> AsyncIterator[None]:
        hub.attach(asyncio.get_running_loop())
        if start:
            site.start()
        try:
            yield
        finally:
            if start:
                await asyncio.to_thread(site.stop)

    app = FastAPI(title="livetrack dashboard", version=_version(), lifespan=lifespan,
                  description="Live detection, tracking and scene analytics. Wire format: "
                              "docs/dashboard.md.")
    app.state.site = site
    app.state.hub = hub
    app.state.encoder = encoder
    app.add_middleware(Guard, token=token)
    app.mount("/static", StaticFiles(directory=_static_dir()), name="static")

    def camera_or_404(camera_id: str) -> LiveCamera:
        try:
            return site.camera(camera_id)
        except KeyError:
            raise HTTPException(404, f"no camera {camera_id!r}; cameras: "
                                     f"{', '.join(site.cameras)}") from None

    async def applied(cam: LiveCamera, make: Any) -> dict[str, Any]:
        """Validate and submit a change (422 on a bad one), wait until the camera applied it."""
        try:
            future = make()
        except LivetrackError as exc:
            raise _unprocessable(exc) from None
        try:
            await asyncio.wait_for(asyncio.wrap_future(future), timeout=30)
        except LivetrackError as exc:
            raise _unprocessable(exc) from None
        except TimeoutError:
            raise HTTPException(503, f"camera {cam.id} did not apply the change within 30 s; "
                                     "it may be stuck on its source") from None
        return cam.describe()

    def saved(cam: LiveCamera) -> dict[str, Any]:
        out = cam.describe()
        try:
            out["saved_to"] = str(site.save())
        except LivetrackError as exc:
            raise HTTPException(503, f"applied, but not saved: {exc}") from None
        return out

    # ------------------------------------------------------------------ page

    @app.get("/", response_class=HTMLResponse, include_in_schema=False)
    def index(token_q: str | None = Query(None, alias="token")) -> Any:
        html = (_static_dir() / "index.html").read_text("utf-8")
        response = HTMLResponse(html, headers={"Cache-Control": "no-store"})
        if token is not None and token_q == token:
            response.set_cookie(COOKIE, token, httponly=True, samesite="strict")
        return response

    # ------------------------------------------------------------------ cameras

    @app.get("/api/cameras", summary="Every camera with its status and settings")
    def cameras() -> dict[str, Any]:
        return {"cameras": [c.describe() for c in site.cameras.values()]}

    @app.get("/api/cameras/{camera_id}", summary="One camera")
    def camera(camera_id: str) -> dict[str, Any]:
        return camera_or_404(camera_id).describe()

    @app.patch("/api/cameras/{camera_id}", summary="Change the running pipeline's methods")
    async def patch_camera(camera_id: str, body: dict[str, Any] = _SETTINGS_BODY
                           ) -> dict[str, Any]:
        cam = camera_or_404(camera_id)
        unknown = sorted(set(body) - {"detector", "tracker", "detect_size", "target_tracker"})
        if unknown:
            raise HTTPException(422, f"unknown setting {unknown[0]!r}; settings: detector, "
                                     "tracker, detect_size, target_tracker")
        kwargs: dict[str, Any] = {}
        try:
            if "detector" in body:
                kwargs["detector"] = _detector_settings(cam.config.detector, body["detector"])
            if "tracker" in body:
                kwargs["tracker"] = _tracker_settings(cam.config.tracker, body["tracker"])
        except ConfigError as exc:
            raise _unprocessable(exc) from None
        if "detect_size" in body:
            value = body["detect_size"]
            kwargs["detect_size"] = None if value in (None, "", 0) else value
        if "target_tracker" in body:
            if not isinstance(body["target_tracker"], str):
                raise HTTPException(422, "target_tracker must be a tracker name")
            kwargs["target_tracker"] = body["target_tracker"]
        return await applied(cam, lambda: cam.change_settings(**kwargs))

    @app.post("/api/cameras/{camera_id}/save", summary="Write the settings to the deployment file")
    def save(camera_id: str) -> dict[str, Any]:
        return saved(camera_or_404(camera_id))

    def shape_routes(section: str, plural: str) -> None:
        @app.post(f"/api/cameras/{{camera_id}}/{plural}", name=f"add_{section}",
                  summary=f"Add (or replace by name) a {section}; saved, counted at once")
        async def add(camera_id: str, body: dict[str, Any] = _SHAPE_BODY) -> dict[str, Any]:
            cam = camera_or_404(camera_id)
            name = body.get("name")
            if not isinstance(name, str) or not name.strip():
                raise HTTPException(422, f"a {section} needs a non-empty \"name\"")
            tables = [t for t in cam.config.analytics.get(section, []) if t.get("name") != name]
            await applied(cam, lambda: cam.set_tables(section, [*tables, body]))
            return saved(cam)

        @app.delete(f"/api/cameras/{{camera_id}}/{plural}/{{name}}", name=f"delete_{section}",
                    summary=f"Remove a {section} (saved)")
        async def delete(camera_id: str, name: str) -> dict[str, Any]:
            cam = camera_or_404(camera_id)
            tables = cam.config.analytics.get(section, [])
            if not any(t.get("name") == name for t in tables):
                raise HTTPException(404, f"camera {camera_id} has no {section} {name!r}")
            await applied(cam, lambda: cam.set_tables(
                section, [t for t in tables if t.get("name") != name]))
            return saved(cam)

    shape_routes("zone", "zones")
    shape_routes("line", "lines")

    @app.put("/api/cameras/{camera_id}/calibration", summary="Set the speed calibration (saved)")
    async def put_calibration(camera_id: str, body: dict[str, Any] = _CALIBRATION_BODY
                              ) -> dict[str, Any]:
        cam = camera_or_404(camera_id)
        old = next(iter(cam.config.analytics.get("calibration", [])), {})
        table = {**({"speed": old["speed"]} if "speed" in old else {}), **body}
        await applied(cam, lambda: cam.set_tables("calibration", [table]))
        return saved(cam)

    @app.delete("/api/cameras/{camera_id}/calibration", summary="Remove the speed calibration")
    async def delete_calibration(camera_id: str) -> dict[str, Any]:
        cam = camera_or_404(camera_id)
        await applied(cam, lambda: cam.set_tables("calibration", []))
        return saved(cam)

    @app.post("/api/cameras/{camera_id}/target", summary="Single-target mode")
    async def target(camera_id: str, body: dict[str, Any] = _TARGET_BODY) -> dict[str, Any]:
        cam = camera_or_404(camera_id)
        box = body.get("box")
        if box is None and not body.get("auto"):
            raise HTTPException(422, "give \"box\": [x1, y1, x2, y2] or \"auto\": true")
        tracker = body.get("tracker")
        if tracker is not None and not isinstance(tracker, str):
            raise HTTPException(422, "tracker must be a single-target tracker name")
        return await applied(cam, lambda: cam.start_target(box, tracker))

    @app.delete("/api/cameras/{camera_id}/target", summary="Back to multi-object tracking")
    async def stop_target(camera_id: str) -> dict[str, Any]:
        cam = camera_or_404(camera_id)
        return await applied(cam, cam.stop_target)

    @app.post("/api/cameras/{camera_id}/pause", summary="Freeze the camera's pipeline")
    def pause(camera_id: str) -> dict[str, Any]:
        cam = camera_or_404(camera_id)
        cam.pause(True)
        return cam.describe()

    @app.post("/api/cameras/{camera_id}/resume", summary="Continue the camera's pipeline")
    def resume(camera_id: str) -> dict[str, Any]:
        cam = camera_or_404(camera_id)
        cam.pause(False)
        return cam.describe()

    # ------------------------------------------------------------------ pictures

    def picture_params(fps: float, height: int) -> None:
        if not 0 < fps <= MAX_FPS:
            raise HTTPException(422, f"fps={fps} must be in (0, {MAX_FPS:g}]")
        if not 16 <= height <= 4320:
            raise HTTPException(422, f"height={height} must be in [16, 4320]")

    @app.get("/api/cameras/{camera_id}/latest.jpg", summary="The newest frame with overlays",
             response_class=Response)
    async def latest(camera_id: str, boxes: bool = True, zones: bool = True,
                     motion: bool = False, height: int = 480) -> Response:
        cam = camera_or_404(camera_id)
        picture_params(1.0, height)
        lf = cam.latest
        if lf is None:
            raise HTTPException(503, f"camera {camera_id} has no frame yet ({cam.status}"
                                     f"{': ' + cam.error if cam.error else ''})")
        jpg = await asyncio.to_thread(render_overlay_jpeg, cam, lf, boxes=boxes, zones=zones,
                                      motion=motion, height=height)
        return Response(jpg, media_type="image/jpeg", headers={"Cache-Control": "no-store"})

    @app.get("/api/cameras/{camera_id}/mjpeg", summary="MJPEG stream with overlays",
             response_class=StreamingResponse)
    async def mjpeg(camera_id: str, boxes: bool = True, zones: bool = True, motion: bool = False,
                    fps: float = 5.0, height: int = 480) -> StreamingResponse:
        from livetrack.draw import TrackAnnotator

        cam = camera_or_404(camera_id)
        picture_params(fps, height)
        trails = TrackAnnotator()

        async def parts() -> AsyncIterator[bytes]:
            last = -1
            while True:
                lf = cam.latest
                if lf is not None and lf.seq != last:
                    last = lf.seq
                    jpg = await asyncio.to_thread(render_overlay_jpeg, cam, lf, boxes=boxes,
                                                  zones=zones, motion=motion, height=height,
                                                  annotators=trails)
                    yield (b"--frame\r\nContent-Type: image/jpeg\r\nContent-Length: "
                           + str(len(jpg)).encode() + b"\r\n\r\n" + jpg + b"\r\n")
                await asyncio.sleep(1.0 / fps)

        return StreamingResponse(parts(), media_type="multipart/x-mixed-replace; boundary=frame",
                                 headers={"Cache-Control": "no-store"})

    # ------------------------------------------------------------------ store

    def store() -> Any:
        from livetrack.store import open_store

        if site.store is None:
            raise HTTPException(404, "this server keeps no event store (started with --no-db)")
        if getattr(app.state, "store", None) is None:
            try:
                app.state.store = open_store(site.store)
            except LivetrackError as exc:
                raise HTTPException(503, str(exc)) from None
        return app.state.store

    @app.get("/api/events", summary="Stored events, filtered")
    def get_events(camera: str | None = None, kind: str | None = None, phase: str | None = None,
                   zone: str | None = None, line: str | None = None,
                   class_id: int | None = None, track_id: int | None = None,
                   since: float | None = None, until: float | None = None,
                   limit: int = Query(200, ge=1, le=10000),
                   order: str = Query("desc", pattern="^(asc|desc)$")) -> dict[str, Any]:
        try:
            rows = store().events(camera=camera, kind=kind, phase=phase, zone=zone, line=line,
                                  class_id=class_id, track_id=track_id, since=since, until=until,
                                  limit=limit, newest_first=order == "desc")
        except LivetrackError as exc:
            raise HTTPException(503, str(exc)) from None
        out = []
        for r in rows:
            d = dataclasses.asdict(r)
            d["snapshot"] = f"/api/snapshots/{r.camera}/{r.snapshot}" if r.snapshot else None
            out.append(d)
        return {"events": out}

    @app.get("/api/counts", summary="Events per time bucket, kind, zone, line, direction")
    def get_counts(by: str = "15min", kind: str | None = None, phase: str | None = None,
                   camera: str | None = None, zone: str | None = None, line: str | None = None,
                   since: float | None = None, until: float | None = None) -> dict[str, Any]:
        try:
            buckets = store().counts(by, kind=kind, phase=phase, camera=camera, zone=zone,
                                     line=line, since=since, until=until)
        except ConfigError as exc:
            raise _unprocessable(exc) from None
        except LivetrackError as exc:
            raise HTTPException(503, str(exc)) from None
        return {"buckets": [{**dataclasses.asdict(b), "count": b.count} for b in buckets]}

    @app.get("/api/snapshots/{path:path}", summary="A snapshot file (under the output folder)",
             response_class=FileResponse)
    def snapshot(path: str) -> FileResponse:
        file = safe_file(site.folder, path)
        if file is None or file.suffix.lower() not in (".jpg", ".jpeg", ".png"):
            raise HTTPException(404, f"no snapshot {path!r} under the output folder")
        return FileResponse(file)

    # ------------------------------------------------------------------ methods and stats

    @app.get("/api/methods", summary="Background models and trackers with their parameters")
    def methods() -> dict[str, Any]:
        from livetrack.apps.methods import method_records

        return {kind: method_records(kind=kind) for kind in ("models", "trackers", "single")}

    @app.get("/api/stats", summary="Per-camera fps and stage timings; server CPU")
    def stats() -> dict[str, Any]:
        now, used = time.monotonic(), time.process_time()
        if now - cpu["wall"] >= 0.5:
            cpu["percent"] = round(100.0 * (used - cpu["cpu"]) / (now - cpu["wall"]), 1)
            cpu["wall"], cpu["cpu"] = now, used
        return {
            "cameras": {cid: {**c.stats(), "status": c.status, "clients": hub.viewers(cid),
                              "skipped_for_clients": hub.skipped.get(cid, 0)}
                        for cid, c in site.cameras.items()},
            "clients": len(hub.clients), "cpu_seconds": round(used, 3),
            "cpu_percent": cpu["percent"], "encoded_frames": encoder.encoded,
        }

    # ------------------------------------------------------------------ live

    @app.websocket("/ws")
    async def live(ws: WebSocket) -> None:
        q = ws.query_params
        try:
            client = _Client(_camera_list(q.get("cameras"), site), _int(q.get("height"),
                             DEFAULT_HEIGHT), _fps(q.get("fps")), q.get("mask") in ("1", "true"))
        except ValueError as exc:
            await ws.close(code=1008, reason=str(exc)[:120])
            return
        await ws.accept()
        hub.clients.add(client)
        receiver = asyncio.create_task(_receive(ws, client, site))
        try:
            await ws.send_text(dumps({"type": "hello",
                                      "cameras": [c.describe() for c in site.cameras.values()]}))
            await _send_loop(ws, client, site, hub, encoder, receiver)
        except (WebSocketDisconnect, RuntimeError, ConnectionError):
            pass  # the client left, mid-frame or not: the server goes on
        finally:
            hub.clients.discard(client)
            receiver.cancel()

    return app


async def _receive(ws: Any, client: _Client, site: Site) -> None:
    """Apply the client's ``config`` messages; return when it disconnects."""
    while True:
        try:
            text = await ws.receive_text()
        except (WebSocketDisconnect, RuntimeError, KeyError):
            return
        try:
            msg = json.loads(text)
            if not isinstance(msg, dict) or msg.get("type") != "config":
                raise ValueError("expected {\"type\": \"config\", ...}")
            if "cameras" in msg:
                names = msg["cameras"]
                client.cameras = _camera_list(",".join(names) if isinstance(names, list)
                                              else names, site)
            if "height" in msg:
                client.height = _int(msg["height"], DEFAULT_HEIGHT)
            if "fps" in msg:
                client.fps = _fps(msg["fps"])
            if "mask" in msg:
                client.mask = bool(msg["mask"])
        except (ValueError, TypeError) as exc:
            await ws.send_text(dumps({"type": "error", "detail": str(exc)}))
        client.wake.set()


async def _send_loop(ws: Any, client: _Client, site: Site, hub: Hub, encoder: FrameEncoder,
                     receiver: asyncio.Task[None]) -> None:
    """Send each watched camera's newest frame, at most ``client.fps`` a second."""
    last_seq: dict[str, int] = {}
    last_event: dict[str, int] = {}
    due: dict[str, float] = {}
    status: dict[str, str] = {}
    versions = {cid: site.cameras[cid].version for cid in client.cameras}
    while not receiver.done():
        now = time.monotonic()
        wait = 0.5
        for cid in list(client.cameras):
            cam = site.cameras[cid]
            st = cam.status
            if status.get(cid) != st:
                status[cid] = st
                await ws.send_text(dumps({"type": "status", "camera": cid, "status": st,
                                          "error": cam.error}))
            if versions.setdefault(cid, cam.version) != cam.version:
                versions[cid] = cam.version
                await ws.send_text(dumps({"type": "camera", "camera": cam.describe()}))
            lf = cam.latest
            if lf is None or lf.seq == last_seq.get(cid):
                continue
            if now < due.get(cid, 0.0):
                wait = min(wait, due[cid] - now)
                continue
            if cid not in last_event:
                last_event[cid] = max(0, cam.event_seq - 50)
            prev = last_seq.get(cid)
            if prev is not None and lf.seq > prev + 1:
                hub.skipped[cid] = hub.skipped.get(cid, 0) + lf.seq - prev - 1
            last_seq[cid] = lf.seq
            # the next send is due at the next tick of a grid shared by every client of this
            # frame rate (on the monotonic clock): clients of one camera then take the same
            # newest frame and share its JPEG encoding
            due[cid] = (math.floor(now * client.fps) + 1) / client.fps
            last_event[cid], events = cam.events_since(last_event[cid])
            jpeg = (encoder.cached(cid, lf, FRAME, client.height)
                    or await asyncio.to_thread(encoder.frame, cid, lf, client.height))
            mask = None
            if client.mask and lf.mask is not None:
                mask = (encoder.cached(cid, lf, MASK, client.height)
                        or await asyncio.to_thread(encoder.mask, cid, lf, client.height))
            text = (f'{lf.overlay[:-1]},"sent_ms":{time.time() * 1000.0:.1f},'
                    f'"events":[{",".join(events)}]}}')
            await ws.send_text(text)
            await ws.send_bytes(binary_message(cid, lf.seq, FRAME, jpeg))
            if mask is not None:
                await ws.send_bytes(binary_message(cid, lf.seq, MASK, mask))
        client.wake.clear()
        with contextlib.suppress(TimeoutError):
            await asyncio.wait_for(client.wake.wait(), timeout=max(wait, 0.005))


def _camera_list(text: str | None, site: Site) -> list[str]:
    if not text:
        return list(site.cameras)
    names = [n for n in (s.strip() for s in str(text).split(",")) if n]
    unknown = [n for n in names if n not in site.cameras]
    if unknown:
        raise ValueError(f"no camera {unknown[0]!r}; cameras: {', '.join(site.cameras)}")
    return names


def _int(value: Any, default: int) -> int:
    if value in (None, ""):
        return default
    v = int(value)
    if not 16 <= v <= 4320:
        raise ValueError(f"height={v} must be in [16, 4320]")
    return v


def _fps(value: Any) -> float:
    if value in (None, ""):
        return DEFAULT_FPS
    v = float(value)
    if not 0 < v <= MAX_FPS:
        raise ValueError(f"fps={v} must be in (0, {MAX_FPS:g}]")
    return v


def _detector_settings(current: Any, body: Any) -> Any:
    from livetrack.config import DetectorConfig

    if not isinstance(body, dict):
        raise ConfigError("detector must be an object like {\"method\": \"mog2\", \"params\": {}}")
    fields = {f.name for f in dataclasses.fields(DetectorConfig)}
    bad = sorted(set(body) - fields)
    if bad:
        raise ConfigError(f"detector.{bad[0]} is not a setting; settings: {', '.join(sorted(fields))}")
    method = body.get("method", current.method)
    if not isinstance(method, str):
        raise ConfigError("detector.method must be a background model name")
    params = body.get("params", current.params if method == current.method else {})
    blobs = body.get("blobs", current.blobs)
    if not isinstance(params, dict) or not isinstance(blobs, dict):
        raise ConfigError("detector.params and detector.blobs must be objects")
    flags = {}
    for key in ("shadows", "illumination", "scene_cut"):
        v = body.get(key, getattr(current, key))
        if not isinstance(v, bool):
            raise ConfigError(f"detector.{key} must be true or false")
        flags[key] = v
    return DetectorConfig(method=method, params=dict(params), blobs=dict(blobs), **flags)


def _tracker_settings(current: Any, body: Any) -> Any:
    from livetrack.config import TrackerConfig

    if not isinstance(body, dict):
        raise ConfigError("tracker must be an object like {\"name\": \"kalman\", \"params\": {}}")
    bad = sorted(set(body) - {"name", "params"})
    if bad:
        raise ConfigError(f"tracker.{bad[0]} is not a setting; settings: name, params")
    name = body.get("name", current.name)
    if not isinstance(name, str):
        raise ConfigError("tracker.name must be a tracker name")
    params = body.get("params", current.params if name == current.name else {})
    if not isinstance(params, dict):
        raise ConfigError("tracker.params must be an object")
    return TrackerConfig(name, dict(params))


def _version() -> str:
    try:
        from importlib.metadata import version

        return version("livetrack")
    except Exception:  # noqa: BLE001 - a source checkout without metadata
        return "0"


__all__ = ["KEEP", "Hub", "create_app"]
