"""The README's pictures of the dashboard, taken by the browser tooling the tests use.

Usage::

    python benchmarks/dashboard_screenshot.py [--out docs]

Serves the packaged example deployment (the synthetic street with its zones,
lines and speed calibration) on 127.0.0.1, opens the camera page and the events
page in Debian's chromium (Playwright) once the scene is busy, and writes
``docs/dashboard.png`` and ``docs/dashboard_events.png``.
"""

from __future__ import annotations

import argparse
import tempfile
import time
from pathlib import Path

from bench_serve import CHROMIUM_ARGS


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--out", default=str(Path(__file__).resolve().parents[1] / "docs"))
    args = ap.parse_args()
    from playwright.sync_api import sync_playwright

    from livetrack.apps.serve import build_site
    from livetrack.serve.app import create_app
    from livetrack.serve.runner import ServerThread

    out = Path(args.out)
    with tempfile.TemporaryDirectory() as tmp:
        site = build_site(out=tmp, speed=1.0)
        with ServerThread(create_app(site)) as server, sync_playwright() as p:
            browser = p.chromium.launch(executable_path="/usr/bin/chromium", args=CHROMIUM_ARGS)
            page = browser.new_page(viewport={"width": 1440, "height": 900})
            page.goto(f"{server.url}/#/camera/street")
            page.wait_for_function("window.livetrack.frames_painted > 10", timeout=60000)
            cam = site.camera("street")
            # frame ~75 of the script: both cars, the walker and the waiting person in view
            while not 72 <= cam.latest.frame % 500 <= 78 or cam.latest.frame < 500:
                time.sleep(0.02)
            page.wait_for_timeout(300)
            page.screenshot(path=str(out / "dashboard.png"))
            page.goto(f"{server.url}/#/events")
            page.wait_for_timeout(2500)
            page.screenshot(path=str(out / "dashboard_events.png"))
            browser.close()
    print(f"wrote {out / 'dashboard.png'} and {out / 'dashboard_events.png'}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
