"""The dashboard's API without a browser: cameras, live settings, shapes, target, store, guards."""

from __future__ import annotations

import json
import struct
import time

import cv2
import numpy as np
import pytest
from fastapi.testclient import TestClient
from serve_helpers import STREET_FRAMES, iou, make_site, wait_for

from livetrack.config import load_config
from livetrack.serve.app import create_app


@pytest.fixture
def client(tmp_path):
    site = make_site(tmp_path, speed=2.0)
    with TestClient(create_app(site)) as c:
        wait_for(lambda: site.camera("street").latest is not None, what="a first frame")
        c.site = site
        yield c


def frames_of(ws, n: int, camera: str = "street") -> list[tuple[dict, bytes]]:
    """The next ``n`` (frame message, JPEG) pairs of ``camera`` from a WebSocket."""
    out, pending = [], None
    while len(out) < n:
        msg = ws.receive()
        if msg.get("text") is not None:
            d = json.loads(msg["text"])
            if d["type"] == "frame" and d["camera"] == camera:
                pending = d
        elif msg.get("bytes") is not None and pending is not None:
            data = msg["bytes"]
            seq, kind, n_id = struct.unpack(">IBB", data[:6])
            assert data[6:6 + n_id].decode() == camera and kind == 0 and seq == pending["seq"]
            out.append((pending, data[6 + n_id:]))
            pending = None
    return out


def test_cameras_list_describes_the_running_street(client):
    body = client.get("/api/cameras").json()
    (cam,) = body["cameras"]
    assert cam["id"] == "street" and cam["size"] == [320, 240] and cam["mode"] == "motion"
    assert cam["status"] in ("live", "starting")
    assert cam["settings"]["detector"]["method"] == "kestrel"
    assert {z["name"] for z in cam["zones"]} == {"wait", "road", "bag_area"}
    assert {ln["name"] for ln in cam["lines"]} == {"gate", "crossing"}
    assert client.get("/api/cameras/nope").status_code == 404
    assert "/api/cameras/{camera_id}/mjpeg" in client.get("/openapi.json").json()["paths"]


def test_websocket_frames_carry_jpeg_and_truthful_tracks(client, street_truth):
    with client.websocket_connect("/ws?cameras=street&height=120&fps=30") as ws:
        hello = json.loads(ws.receive_text())
        assert hello["type"] == "hello" and hello["cameras"][0]["id"] == "street"
        pairs = frames_of(ws, 60)
    matched = []
    for msg, jpeg in pairs:
        image = cv2.imdecode(np.frombuffer(jpeg, np.uint8), cv2.IMREAD_COLOR)
        assert image.shape[:2] == (120, 160)  # downscaled to the asked height
        assert msg["size"] == [320, 240] and set(msg["timings"]) >= {"detect", "track"}
        truth = street_truth.boxes(msg["frame"])
        for t in msg["tracks"]:
            if t["state"] == "tracking" and truth:
                matched.append(max(iou(t["box"], b) for b in truth.values()))
    # every confirmed box overlaps a true object (frames taken across the 500-frame loop)
    assert matched and np.median(matched) > 0.5


def test_slow_client_skips_frames_and_never_stops_the_pipeline(client):
    cam = client.site.camera("street")
    with client.websocket_connect("/ws?fps=1") as ws:
        ws.receive_text()  # hello; then read nothing for a while
        before = cam.frames
        wait_for(lambda: cam.frames > before + 40, what="frames while a client does not read")
    with client.websocket_connect("/ws?fps=30") as ws:  # the server still serves
        assert frames_of(ws, 2)


def test_client_that_leaves_mid_frame_leaves_the_server_running(client):
    cam = client.site.camera("street")
    with client.websocket_connect("/ws?fps=30") as ws:
        while json.loads(ws.receive_text())["type"] != "frame":
            pass
        # leave between the JSON and its JPEG
    before = cam.frames
    wait_for(lambda: cam.frames > before + 10, what="frames after a client left")
    assert client.get("/api/stats").json()["clients"] == 0
    with client.websocket_connect("/ws") as ws:
        assert frames_of(ws, 1)


def test_switching_the_background_model_takes_effect_on_the_running_camera(client):
    cam = client.site.camera("street")
    r = client.patch("/api/cameras/street", json={"detector": {"method": "mog2"},
                                                   "detect_size": 120})
    assert r.status_code == 200, r.text
    assert r.json()["settings"]["detector"] == {**r.json()["settings"]["detector"],
                                                "method": "mog2", "params": {}}
    assert r.json()["settings"]["detect_size"] == "120"
    pipe = cam._pipe
    from livetrack.detect.motion import MotionDetector

    assert type(pipe._base_detector.model) is type(MotionDetector("mog2").model)
    assert pipe.detect_size == 120
    start = cam.frames
    wait_for(lambda: cam.frames > start + 5, what="frames with the new model")
    # the detector really runs at the working resolution: its mask is 160x120
    assert cam.latest.mask.shape == (120, 160)


@pytest.mark.parametrize("body, reason", [
    ({"detector": {"method": "nope"}}, "unknown background model 'nope'"),
    ({"detector": {"params": {"bogus": 1}}}, "no parameter bogus"),
    ({"tracker": {"name": "kalman", "params": {"max_misses": "many"}}}, "max_misses"),
    ({"detect_size": "huge"}, "huge"),
    ({"colour": "red"}, "unknown setting 'colour'"),
    ({"detector": "mog2"}, "detector must be an object"),
])
def test_a_malformed_setting_gets_a_422_with_the_reason_and_changes_nothing(client, body, reason):
    cam = client.site.camera("street")
    before = client.get("/api/cameras/street").json()["settings"]
    detector = cam._pipe._base_detector
    r = client.patch("/api/cameras/street", json=body)
    assert r.status_code == 422 and reason in r.json()["detail"], r.text
    assert client.get("/api/cameras/street").json()["settings"] == before
    assert cam._pipe._base_detector is detector


def test_settings_are_saved_back_to_the_deployment_file(client):
    client.patch("/api/cameras/street", json={"tracker": {"params": {"max_misses": 12}}})
    r = client.post("/api/cameras/street/save")
    assert r.status_code == 200
    saved = load_config(r.json()["saved_to"])
    assert saved.cameras[0].tracker.params == {"max_misses": 12}
    assert {z["name"] for z in saved.cameras[0].analytics["zone"]} == {"wait", "road", "bag_area"}


def test_a_new_zone_is_saved_and_counts_the_objects_that_enter_it(client):
    cam = client.site.camera("street")
    # a patch of the near lane that car_a drives through (bottom centres at y = 181)
    lane = [[120, 170], [200, 170], [200, 195], [120, 195]]
    r = client.post("/api/cameras/street/zones", json={"name": "lane", "polygon": lane})
    assert r.status_code == 200, r.text
    assert load_config(r.json()["saved_to"]).cameras[0].analytics["zone"][-1]["name"] == "lane"
    seen: list[dict] = []
    with client.websocket_connect("/ws?fps=60") as ws:
        def entered():
            msg, _ = frames_of(ws, 1)[0]
            seen.extend(e for e in msg["events"] if e["zone"] == "lane")
            return any(e["kind"] == "zone_enter" for e in seen)
        wait_for(entered, timeout=120, what="a zone_enter in the new zone")
    e = next(e for e in seen if e["kind"] == "zone_enter")
    x1, y1, x2, y2 = e["data"]["box"]
    assert 120 <= (x1 + x2) / 2 <= 200 and 170 <= y2 <= 195  # its anchor is inside the zone
    # the other zones kept their steps (and their state): only one step was added
    assert sum(type(s).__name__ == "ZoneAnalytics" for s in cam._pipe.analytics) == 4
    # the store has it too
    wait_for(lambda: client.get("/api/events?zone=lane&kind=zone_enter").json()["events"],
             what="the zone_enter in the store")
    r = client.delete("/api/cameras/street/zones/lane")
    assert r.status_code == 200 and "lane" not in {z["name"] for z in r.json()["zones"]}
    assert client.delete("/api/cameras/street/zones/lane").status_code == 404


@pytest.mark.parametrize("body, reason", [
    ({"name": "bad", "polygon": [[0, 0], [1, 1]]}, "polygon"),
    ({"name": "wait", "polygon": [[0, 0], [9, 0], [9, 9]], "inertia": -1}, "inertia"),
    ({"polygon": [[0, 0], [9, 0], [9, 9]]}, "name"),
    ({"name": "z", "polygon": [[0, 0], [9, 0], [9, 9]], "colour": 1}, "colour"),
])
def test_a_bad_zone_is_refused_and_changes_nothing(client, body, reason):
    before = client.get("/api/cameras/street").json()["zones"]
    r = client.post("/api/cameras/street/zones", json=body)
    assert r.status_code == 422 and reason in r.json()["detail"], r.text
    assert client.get("/api/cameras/street").json()["zones"] == before


def test_a_line_and_a_calibration_from_the_api(client):
    r = client.post("/api/cameras/street/lines",
                    json={"name": "mid", "a": [150, 230], "b": [150, 100],
                          "directions": ["east", "west"]})
    assert r.status_code == 200, r.text
    assert r.json()["lines"][-1]["name"] == "mid"
    bad = client.put("/api/cameras/street/calibration", json={"image_points": [[0, 0]]})
    assert bad.status_code == 422
    r = client.put("/api/cameras/street/calibration", json={
        "image_points": [[20, 236], [300, 236], [232, 112], [88, 112]],
        "world_points": [[0, 0], [30, 0], [30, 24], [0, 24]]})
    assert r.status_code == 200 and r.json()["calibration"]["world_points"][1] == [30, 0]


def test_a_box_starts_single_target_tracking_that_follows_the_object(client, street_truth):
    cam = client.site.camera("street")
    # wait for car_a (truth id 0) in full view, then freeze the view and box it
    wait_for(lambda: 45 <= cam.latest.frame % STREET_FRAMES <= 70, timeout=120,
             what="car_a in view")
    client.post("/api/cameras/street/pause")
    frame = cam.latest.frame
    box = street_truth.boxes(frame)[0]
    r = client.post("/api/cameras/street/target", json={"box": box.tolist(), "tracker": "dcf"})
    assert r.status_code == 200 and r.json()["mode"] == "target", r.text
    client.post("/api/cameras/street/resume")
    overlaps = []
    with client.websocket_connect("/ws?fps=60") as ws:
        for msg, _ in frames_of(ws, 40):
            if msg["frame"] <= frame or "target" not in msg:
                continue
            truth = street_truth.boxes(msg["frame"]).get(0)
            if truth is not None and msg["frame"] % STREET_FRAMES < 125:
                overlaps.append(iou(msg["target"]["box"], truth))
    assert len(overlaps) >= 20 and np.median(overlaps) > 0.6, overlaps
    r = client.delete("/api/cameras/street/target")
    assert r.status_code == 200 and r.json()["mode"] == "motion"


@pytest.mark.parametrize("body", [{"box": [10, 10, 5, 5]}, {"box": [1, 2]}, {"box": [900, 900, 990, 990]},
                                  {}, {"box": [10, 10, 50, 50], "tracker": "nope"}])
def test_a_wrong_box_or_tracker_is_refused(client, body):
    r = client.post("/api/cameras/street/target", json=body)
    assert r.status_code == 422, r.text
    assert client.get("/api/cameras/street").json()["mode"] == "motion"


def test_pictures_mjpeg_and_latest(client):
    r = client.get("/api/cameras/street/latest.jpg?height=120&motion=1")
    assert r.status_code == 200 and r.headers["content-type"] == "image/jpeg"
    assert cv2.imdecode(np.frombuffer(r.content, np.uint8), cv2.IMREAD_COLOR).shape == (120, 160, 3)
    assert client.get("/api/cameras/street/latest.jpg?height=2").status_code == 422
    with client.stream("GET", "/api/cameras/street/mjpeg?fps=20&height=120") as s:
        assert s.headers["content-type"].startswith("multipart/x-mixed-replace")
        data = b""
        for chunk in s.iter_bytes():
            data += chunk
            if data.count(b"--frame") >= 3:
                break
    part = data.split(b"--frame")[1]
    jpeg = part.split(b"\r\n\r\n", 1)[1].rsplit(b"\r\n", 1)[0]
    assert cv2.imdecode(np.frombuffer(jpeg, np.uint8), cv2.IMREAD_COLOR).shape == (120, 160, 3)


def test_events_counts_snapshots_and_stats(client):
    wait_for(lambda: client.get("/api/events?kind=zone_enter").json()["events"], timeout=120,
             what="stored zone entries")
    events = client.get("/api/events?limit=500").json()["events"]
    times = [e["time"] for e in events]
    assert times == sorted(times, reverse=True)  # newest first
    with_snap = [e for e in events if e["snapshot"]]
    assert with_snap
    r = client.get(with_snap[0]["snapshot"])
    assert r.status_code == 200 and r.content[:2] == b"\xff\xd8"
    buckets = client.get("/api/counts?by=15min&phase=start").json()["buckets"]
    assert sum(b["count"] for b in buckets if b["kind"] == "zone_enter") >= 1
    assert client.get("/api/counts?by=week").status_code == 422
    stats = client.get("/api/stats").json()
    assert stats["cameras"]["street"]["fps"] > 0 and "detect" in stats["cameras"]["street"]["stages_ms"]
    methods = client.get("/api/methods").json()
    assert "kestrel" in {m["name"] for m in methods["models"]}
    assert "dcf" in {m["name"] for m in methods["single"]}


@pytest.mark.parametrize("path", ["../site.toml", "..%2Fsite.toml", "%2e%2e/site.toml",
                                  "/etc/passwd", "street/../../site.toml"])
def test_snapshot_routes_refuse_paths_outside_the_output_folder(client, path):
    r = client.get(f"/api/snapshots/{path}")
    assert r.status_code == 404


def test_cross_origin_requests_are_refused(client):
    r = client.patch("/api/cameras/street", json={"detector": {"method": "mog2"}},
                     headers={"Origin": "http://evil.example"})
    assert r.status_code == 403
    assert client.get("/api/cameras/street").json()["settings"]["detector"]["method"] == "kestrel"
    ok = client.get("/api/cameras", headers={"Origin": "http://testserver"})
    assert ok.status_code == 200
    with pytest.raises(Exception):  # noqa: B017 - the handshake is refused
        with client.websocket_connect("/ws", headers={"Origin": "http://evil.example"}) as ws:
            ws.receive_text()


def test_the_token_is_enforced_on_every_request_and_websocket(tmp_path):
    site = make_site(tmp_path, speed=2.0)
    with TestClient(create_app(site, token="s3cret")) as c:
        assert c.get("/api/cameras").status_code == 401
        assert c.get("/").status_code == 401
        assert c.get("/api/cameras", params={"token": "wrong"}).status_code == 401
        assert c.get("/api/cameras", headers={"Authorization": "Bearer s3cret"}).status_code == 200
        page = c.get("/?token=s3cret")
        assert page.status_code == 200 and "livetrack_token" in page.headers["set-cookie"]
        assert c.get("/api/cameras").status_code == 200  # the cookie now carries it
        c.cookies.clear()
        with pytest.raises(Exception):  # noqa: B017 - refused handshake
            with c.websocket_connect("/ws") as ws:
                ws.receive_text()
        with c.websocket_connect("/ws?token=s3cret") as ws:
            assert json.loads(ws.receive_text())["type"] == "hello"


def test_an_unreachable_camera_is_offline_and_comes_back_by_itself(tmp_path, mjpeg):
    from livetrack.serve.runner import free_port

    port = free_port()
    url = f"http://127.0.0.1:{port}/stream.mjpg"
    site = make_site(tmp_path, speed=2.0, example=False,
                     cameras=[{"id": "door", "source": url, "detector": {"method": "framediff"}}])
    with TestClient(create_app(site)) as c:
        wait_for(lambda: c.get("/api/cameras/door").json()["status"] == "offline",
                 what="the camera offline")
        assert "127.0.0.1" in c.get("/api/cameras/door").json()["error"]
        with c.websocket_connect("/ws?cameras=door") as ws:
            ws.receive_text()  # hello
            status = json.loads(ws.receive_text())
            assert status == {**status, "type": "status", "status": "offline"}
        server = mjpeg(port=port, fps=25, size=(64, 48))
        cam = site.camera("door")
        wait_for(lambda: cam.status == "live" and cam.frames > 5, timeout=60,
                 what="the camera back")
        assert c.get("/api/cameras/door").json()["size"] == [64, 48]
        server.stop()
        wait_for(lambda: cam.status == "offline", timeout=60, what="offline after the stream dropped")


def test_a_liveness_camera_reports_each_face(tmp_path, shared_data):
    video = shared_data / "liveness" / "videos_b" / "real.mov"
    if not video.exists():
        pytest.skip(f"{video} is not in the shared data")
    site = make_site(tmp_path, speed=0.0, example=False, cameras=[
        {"id": "desk", "source": str(video), "liveness": {"min_frames": 5}}])
    with TestClient(create_app(site)) as c:
        assert c.get("/api/cameras/desk").json()["mode"] == "liveness"
        faces = []
        with c.websocket_connect("/ws?cameras=desk&fps=60") as ws:
            def labelled():
                msg, _ = frames_of(ws, 1, "desk")[0]
                faces.extend(msg.get("faces") or [])
                return any(f["label"] != "unknown" for f in faces)
            wait_for(labelled, timeout=120, what="a labelled face")
        face = next(f for f in faces if f["label"] != "unknown")
        assert face["label"] in ("real", "fake") and 0 <= face["score"] <= 1 and face["cues"]
        r = c.patch("/api/cameras/desk", json={"detector": {"method": "mog2"}})
        assert r.status_code == 422 and "liveness" in r.json()["detail"]


def test_stopping_the_server_commits_the_events(tmp_path):
    from livetrack.store import open_store

    started = time.time()
    site = make_site(tmp_path, speed=0.0)
    with TestClient(create_app(site)):
        cam = site.camera("street")
        wait_for(lambda: cam.frames > 150, timeout=120, what="150 frames")
    assert cam.status == "stopped"
    with open_store(site.store) as store:
        stored = store.events(camera="street")
    assert any(e.kind == "zone_enter" for e in stored)
    assert stored[-1].time >= started  # stamped by this run's clock, not an old one
