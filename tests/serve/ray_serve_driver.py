"""The driver the ``serve --ray`` test runs inside the loopback-only two-node Ray cluster.

``python ray_serve_driver.py OUT`` serves two synthetic cameras as Ray actors (one per
node), then checks through the HTTP API what a user sees: frames from each actor, the
node each camera runs on, a setting changed live; SIGKILLs one camera's actor process and
watches Ray restart it; and writes what it saw to ``OUT/result.json``.
"""

from __future__ import annotations

import json
import os
import signal
import sys
import time
from pathlib import Path

import httpx

from livetrack.apps.serve import build_site
from livetrack.serve.app import create_app
from livetrack.serve.runner import ServerThread
from livetrack.store import open_store

SOURCES = ["synth:n_frames=250,n_objects=5,seed=21", "synth:n_frames=250,n_objects=5,seed=22"]


def wait(what: str, check, timeout: float = 90.0):
    t0 = time.monotonic()
    while time.monotonic() - t0 < timeout:
        value = check()
        if value:
            return value
        time.sleep(0.2)
    raise SystemExit(f"timed out waiting for {what}")


def last_frames(db: Path) -> dict[str, int]:
    store = open_store(db, create=False)
    try:
        return {c: store.last_frame(c) or -1 for c in store.cameras()}
    finally:
        store.close()


def page_feet(url: str) -> list[str] | None:
    """The grid tiles' foot lines in Debian's chromium (None when it is not installed)."""
    import shutil

    exe = shutil.which("chromium")
    if exe is None:
        return None
    from playwright.sync_api import sync_playwright

    with sync_playwright() as p:
        browser = p.chromium.launch(executable_path=exe, args=["--no-sandbox", "--disable-gpu", "--disable-background-networking", "--disable-component-update", "--no-first-run"])
        try:
            page = browser.new_page()
            page.goto(url + "/")
            page.wait_for_function("document.querySelectorAll('.tile-foot').length == 2 && "
                                   "[...document.querySelectorAll('.tile-foot')].every("
                                   "e => e.textContent.includes('node '))", timeout=30_000)
            return [e.text_content() for e in page.query_selector_all(".tile-foot")]
        finally:
            browser.close()


def main() -> None:
    out = Path(sys.argv[1])
    db = out / "events.sqlite"
    site = build_site(SOURCES, out=out, db=str(db), speed=2.0, ray=os.environ["RAY_ADDRESS"])
    result: dict = {}
    with ServerThread(create_app(site)) as server:
        client = httpx.Client(base_url=server.url, timeout=30)

        def cameras():
            return {c["id"]: c for c in client.get("/api/cameras").json()["cameras"]}

        wait("both cameras live", lambda: all(c["status"] == "live" and c["frame"]
                                              for c in cameras().values()))
        cams = cameras()
        result["nodes"] = {cid: c["node"] for cid, c in cams.items()}
        for cid in cams:
            r = client.get(f"/api/cameras/{cid}/latest.jpg")
            result.setdefault("jpeg", {})[cid] = [r.status_code, r.headers.get("content-type"),
                                                  len(r.content)]
        result["page"] = page_feet(server.url)
        first = sorted(cams)[0]
        r = client.patch(f"/api/cameras/{first}", json={"detector": {"method": "mog2"}})
        result["patch"] = [r.status_code, r.json()["settings"]["detector"]["method"]]
        r = client.patch(f"/api/cameras/{first}", json={"detector": {"method": "nope"}})
        result["bad_patch"] = [r.status_code, r.json().get("detail", "")]
        wait("events stored", lambda: last_frames(db).get(first, -1) > 0)
        before = last_frames(db)[first]
        pid = cams[first]["node"]["pid"]
        os.kill(pid, signal.SIGKILL)
        result["killed_pid"] = pid
        seen_offline = []

        def restarted():
            c = cameras()[first]
            if c["status"] == "offline":
                seen_offline.append(c.get("error"))
            return c if c["node"]["restarts"] >= 1 and c["node"]["pid"] != pid and \
                c["status"] == "live" else None

        after = wait("the actor restarted", restarted)
        result["after"] = {"node": after["node"], "method":
                           after["settings"]["detector"]["method"]}
        result["offline_seen"] = seen_offline[:1]
        wait("events after the restart", lambda: last_frames(db)[first] > before + 25)
        result["frames"] = {"before_kill": before, "after_restart": last_frames(db)[first]}
        client.close()
    site.stop()
    store = open_store(db, create=False)
    try:
        rows = store.events(camera=first, limit=None)
        keys = [(r.kind, r.phase, r.track_id, r.frame) for r in rows]
        result["stored"] = {"events": len(rows), "unique": len(set(keys)),
                            "frames_increase": [r.frame for r in rows if r.kind == "track_started"]}
    finally:
        store.close()
    (out / "result.json").write_text(json.dumps(result))


if __name__ == "__main__":
    main()
