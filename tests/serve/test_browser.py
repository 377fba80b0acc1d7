"""The dashboard in a real browser: Debian's chromium driven headless by Playwright.

The server runs in this process on 127.0.0.1 over the synthetic street (known
boxes); the page is the one shipped in ``livetrack/serve/static``.  Skipped
with the reason when chromium or Playwright is missing (``.ci/run`` installs
both).
"""

from __future__ import annotations

import base64
import shutil
import time

import cv2
import httpx
import numpy as np
import pytest
from serve_helpers import STREET_FRAMES, iou, make_site, wait_for

from livetrack.config import load_config

playwright = pytest.importorskip("playwright.sync_api")
CHROMIUM = shutil.which("chromium") or shutil.which("chromium-browser")
pytestmark = pytest.mark.skipif(CHROMIUM is None, reason="Debian's chromium is not installed "
                                "(apt-get install chromium)")
MOG2_CLASS = type(__import__("livetrack.detect.motion", fromlist=["MotionDetector"])
                  .MotionDetector("mog2").model).__name__
ARGS = ["--no-sandbox", "--disable-gpu", "--disable-background-networking",
        "--disable-component-update", "--disable-sync", "--no-first-run", "--disable-quic"]


@pytest.fixture(scope="module")
def browser():
    with playwright.sync_playwright() as p:
        b = p.chromium.launch(executable_path=CHROMIUM, args=ARGS)
        yield b
        b.close()


@pytest.fixture
def served(tmp_path):
    from livetrack.serve.app import create_app
    from livetrack.serve.runner import ServerThread

    site = make_site(tmp_path, speed=1.5)
    with ServerThread(create_app(site)) as server:
        server.site = site
        yield server


@pytest.fixture
def page(browser):
    context = browser.new_context(viewport={"width": 1400, "height": 900})
    pg = context.new_page()
    errors: list[str] = []
    pg.on("pageerror", lambda e: errors.append(str(e)))
    pg.on("console", lambda m: errors.append(m.text) if m.type == "error" else None)
    yield pg
    context.close()
    assert not errors, errors


def open_camera(page, server, camera: str = "street") -> None:
    page.goto(f"{server.url}/#/camera/{camera}")
    page.wait_for_function(f"window.livetrack.last[{camera!r}] && "
                           "window.livetrack.frames_painted > 3", timeout=60000)


def canvas_point(page, camera: str, x: float, y: float) -> tuple[float, float]:
    """Page coordinates of frame pixel (x, y) on the live canvas."""
    cx, cy = page.evaluate("([c, x, y]) => window.livetrack.toCanvas(c, x, y)",
                           [camera, float(x), float(y)])
    box = page.locator("#live").bounding_box()
    return box["x"] + cx, box["y"] + cy


def frame_in(server, lo: int, hi: int, camera: str = "street") -> int:
    cam = server.site.camera(camera)
    return wait_for(lambda: lo <= (cam.latest.frame % STREET_FRAMES) <= hi and cam.latest.frame,
                    timeout=120, what=f"a frame in {lo}..{hi} of the street loop")


def test_the_page_loads_and_the_live_tiles_change(served, page):
    page.goto(served.url + "/")
    page.wait_for_function("window.livetrack.ready && window.livetrack.frames_painted > 3",
                           timeout=60000)
    tile = page.locator("canvas.cam-tile[data-camera=street]")
    first = tile.screenshot()
    n = page.evaluate("window.livetrack.frames_painted")
    page.wait_for_function(f"window.livetrack.frames_painted > {n + 10}", timeout=60000)
    assert tile.screenshot() != first
    assert page.title() and "street" in page.content()


def test_the_overlay_is_drawn_where_the_true_boxes_are(served, page, street_truth):
    open_camera(page, served)
    for layer in ("frame", "motion", "tracks", "trails", "zones", "lines", "speed", "faces"):
        box = page.locator(f"#layer-{layer}")
        if box.is_checked():
            box.uncheck()
    assert page.locator("#layer-detections").is_checked()
    # both cars in view and apart (car_a enters at ~30, car_b leaves at ~87): freeze there
    frame_in(served, 48, 62)
    httpx.post(served.url + "/api/cameras/street/pause")
    painted = wait_for(lambda: _stable(page), what="the page showing the frozen frame")
    frame = page.evaluate("window.livetrack.last.street.frame")
    assert painted and served.site.camera("street").latest.frame == frame
    png = page.evaluate("document.querySelector('#live').toDataURL('image/png')")
    image = cv2.imdecode(np.frombuffer(base64.b64decode(png.split(",")[1]), np.uint8),
                         cv2.IMREAD_COLOR)
    drawn = image.max(axis=2) > 40  # the frame layer is off: everything not black is overlay
    n, _, stats, _ = cv2.connectedComponentsWithStats(drawn.astype(np.uint8))
    boxes = []
    for x, y, w, h, area in stats[1:].tolist():
        if area < 8:
            continue
        x1, y1 = page.evaluate("([x, y]) => window.livetrack.toFrame('street', x, y)", [x, y])
        x2, y2 = page.evaluate("([x, y]) => window.livetrack.toFrame('street', x, y)",
                               [x + w, y + h])
        boxes.append((x1, y1, x2, y2))
    truth = street_truth.boxes(frame)
    assert boxes, "no overlay drawn"
    best = {tid: max(iou(b, t) for b in boxes) for tid, t in truth.items()}
    # both moving cars (truth ids 0 and 1) are boxed; every drawn box is on a true object
    assert best[0] > 0.5 and best[1] > 0.5, (best, boxes)
    assert all(max(iou(b, t) for t in truth.values()) > 0.3 for b in boxes), (boxes, truth)


def _stable(page) -> bool:
    n = page.evaluate("window.livetrack.frames_painted")
    time.sleep(0.6)
    return page.evaluate("window.livetrack.frames_painted") == n


def test_a_zone_drawn_with_the_mouse_is_saved_and_counts_entries(served, page):
    open_camera(page, served)
    lane = [(120, 170), (200, 170), (200, 195), (120, 195)]
    page.fill("#shape-name", "lane")
    page.click("#draw-zone")
    for x, y in lane:
        page.mouse.click(*canvas_point(page, "street", x, y))
    page.click("#finish-drawing")
    cam = served.site.camera("street")
    wait_for(lambda: any(z["name"] == "lane" for z in cam.describe()["zones"]),
             what="the zone on the camera")
    polygon = next(z for z in cam.describe()["zones"] if z["name"] == "lane")["polygon"]
    assert np.abs(np.asarray(polygon, float) - np.asarray(lane, float)).max() <= 2.0
    wait_for(lambda: served.site.save_path.exists() and load_config(
        served.site.save_path).cameras[0].analytics["zone"][-1]["name"] == "lane",
        what="the zone saved to the deployment file")
    events = wait_for(lambda: httpx.get(served.url + "/api/events",
                                        params={"zone": "lane", "kind": "zone_enter"}
                                        ).json()["events"], timeout=120,
                      what="a zone_enter in the drawn zone")
    e = events[0]
    assert 120 <= (e["x1"] + e["x2"]) / 2 <= 200 and 168 <= e["y2"] <= 197
    page.wait_for_function("document.querySelector('#shapes-list').textContent.includes('lane')")


def test_a_box_dragged_on_the_live_view_starts_tracking_that_follows_the_object(
        served, page, street_truth):
    open_camera(page, served)
    frame_in(served, 45, 62)
    page.click("#pause")
    wait_for(lambda: served.site.camera("street").paused and _stable(page),
             what="the camera paused")
    frame = page.evaluate("window.livetrack.last.street.frame")
    x1, y1, x2, y2 = street_truth.boxes(frame)[0]  # car_a
    page.click("#target-select")
    page.mouse.move(*canvas_point(page, "street", x1, y1))
    page.mouse.down()
    page.mouse.move(*canvas_point(page, "street", (x1 + x2) / 2, (y1 + y2) / 2), steps=4)
    page.mouse.move(*canvas_point(page, "street", x2, y2), steps=4)
    page.mouse.up()
    cam = served.site.camera("street")
    wait_for(lambda: cam.mode == "target", what="single-target mode")
    page.click("#resume")
    seen: dict[int, list[float]] = {}
    end = time.monotonic() + 60
    while len(seen) < 25 and time.monotonic() < end:
        msg = page.evaluate("window.livetrack.last.street.message")
        f = msg["frame"]
        truth = street_truth.boxes(f).get(0)
        if f > frame and msg.get("target") and truth is not None and f % STREET_FRAMES < 125:
            seen[f] = msg["target"]["box"]
        time.sleep(0.03)
    overlaps = [iou(b, street_truth.boxes(f)[0]) for f, b in seen.items()]
    assert len(overlaps) >= 15 and np.median(overlaps) > 0.6, overlaps
    page.wait_for_function("document.querySelector('#target-state').textContent.length > 0")


def test_switching_the_background_model_in_the_page_takes_effect(served, page):
    open_camera(page, served)
    page.wait_for_function("document.querySelector('#detector-method').options.length > 3")
    page.select_option("#detector-method", "mog2")
    page.click("#apply-settings")
    cam = served.site.camera("street")
    wait_for(lambda: cam._pipe is not None and type(cam._pipe._base_detector.model).__name__
             == MOG2_CLASS, what="mog2 running on the camera")
    assert cam.config.detector.method == "mog2"
    n = page.evaluate("window.livetrack.frames_painted")
    page.wait_for_function(f"window.livetrack.frames_painted > {n + 5}", timeout=60000)
    # a bad parameter is refused with its reason shown, and nothing changes
    r = httpx.patch(served.url + "/api/cameras/street",
                    json={"detector": {"params": {"history": "long"}}})
    assert r.status_code == 422 and cam.config.detector.method == "mog2"


def test_an_offline_camera_shows_offline_and_comes_back(page, tmp_path, mjpeg):
    from livetrack.serve.app import create_app
    from livetrack.serve.runner import ServerThread, free_port

    port = free_port()
    site = make_site(tmp_path, speed=1.0, example=False, cameras=[
        {"id": "door", "source": f"http://127.0.0.1:{port}/stream.mjpg",
         "detector": {"method": "framediff"}}])
    with ServerThread(create_app(site)) as server:
        page.goto(f"{server.url}/#/camera/door")
        page.wait_for_function("document.querySelector('#camera-status') && "
                               "document.querySelector('#camera-status').textContent"
                               ".includes('offline')", timeout=60000)
        mjpeg(port=port, fps=25, size=(160, 120))
        page.wait_for_function("window.livetrack.last.door && "
                               "!document.querySelector('#camera-status').textContent"
                               ".includes('offline')", timeout=90000)
        page.goto("about:blank")  # leave before the server stops
