"""What the live dashboard costs: capture-to-paint latency, pipeline fps per client, CPU per client.

Usage::

    python benchmarks/bench_serve.py [--seconds 10] [--runs 3] [--write-readme] [--json]

Three measurements on one camera of 1280x720 synthetic frames (detection at a
working height of 180 rows, the deployment a 720p camera would use), served by
``livetrack serve``'s app on 127.0.0.1 in this process:

1. **Latency** in the browser (Debian's chromium through Playwright, the camera
   page at 1600x1000): from the moment the server took the frame from its
   source to the moment the page painted it on the canvas (both clocks are this
   machine's), with the camera paced at its 25 fps.  Median and 90th percentile
   over ``--seconds``.
2. **Pipeline fps with 0, 1 and 4 clients**: the camera unpaced (as fast as it
   goes); the clients are WebSocket clients in a second process that take every
   frame offered at the camera page's defaults (15 fps, the height the page
   asks for).  Rounds interleave the client counts; medians of ``--runs``.
3. **Server CPU per client**: the server process's CPU time per wall second with
   the camera paced at 25 fps and 0, 1 and 4 clients; per client =
   (CPU with 4 - CPU with 0) / 4.

Goals (issue "The live web dashboard"): latency <= 150 ms; fps with 4 clients
>= 90 % of fps with none.
"""

from __future__ import annotations

import argparse
import json
import multiprocessing as mp
import statistics
import sys
import tempfile
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))
from readme_tables import cpu_name, write_readme_section  # noqa: E402

SOURCE = "synth:width=1280,height=720,n_frames=400,n_objects=5,seed=0"
DETECT_HEIGHT = 180
CLIENT_FPS, CLIENT_HEIGHT = 15, 480
CHROMIUM_ARGS = ["--no-sandbox", "--disable-gpu", "--disable-background-networking",
                 "--disable-component-update", "--disable-sync", "--no-first-run",
                 "--disable-quic"]


def _site(folder: Path, speed: float):
    from livetrack.config import CameraConfig
    from livetrack.serve.site import Site

    cam = CameraConfig("cam", SOURCE, detect_size=DETECT_HEIGHT)
    return Site([cam], folder, store=None, save_path=folder / "site.toml", speed=speed)


def _clients(url: str, n: int, ready, stop, cpu) -> None:
    """``n`` WebSocket clients that read everything until ``stop`` is set (own process)."""
    import asyncio

    import websockets

    async def one() -> None:
        async with websockets.connect(f"{url}/ws?cameras=cam&fps={CLIENT_FPS}"
                                      f"&height={CLIENT_HEIGHT}", max_size=None) as ws:
            while not stop.is_set():
                try:
                    await asyncio.wait_for(ws.recv(), 0.5)
                except TimeoutError:
                    pass

    async def main() -> None:
        tasks = [asyncio.create_task(one()) for _ in range(n)]
        await asyncio.sleep(1.0)
        ready.set()
        c0, t0 = time.process_time(), time.monotonic()
        await asyncio.gather(*tasks)
        cpu.value = (time.process_time() - c0) / (time.monotonic() - t0)

    asyncio.run(main())


def _window(cam, seconds: float) -> tuple[float, float]:
    """(camera fps, server CPU seconds per wall second) over ``seconds``."""
    f0, c0, t0 = cam.frames, time.process_time(), time.monotonic()
    time.sleep(seconds)
    f1, c1, t1 = cam.frames, time.process_time(), time.monotonic()
    return (f1 - f0) / (t1 - t0), (c1 - c0) / (t1 - t0)


def measure_clients(seconds: float, runs: int, speed: float) -> dict[int, list[tuple]]:
    """fps and CPU with 0, 1 and 4 clients, interleaved rounds."""
    from livetrack.serve.app import create_app
    from livetrack.serve.runner import ServerThread

    out: dict[int, list[tuple]] = {0: [], 1: [], 4: []}
    ctx = mp.get_context("spawn")
    with tempfile.TemporaryDirectory() as tmp:
        site = _site(Path(tmp), speed)
        with ServerThread(create_app(site)) as server:
            cam = site.camera("cam")
            while cam.frames < 50:  # warm up (numba compilation, the model's first frames)
                time.sleep(0.2)
            for _ in range(runs):
                for n in (0, 1, 4):
                    proc = None
                    cpu = ctx.Value("d", 0.0)
                    if n:
                        ready, stop = ctx.Event(), ctx.Event()
                        proc = ctx.Process(target=_clients, args=(server.url.replace(
                            "http", "ws"), n, ready, stop, cpu))
                        proc.start()
                        ready.wait(60)
                        time.sleep(1.0)
                    fps, server_cpu = _window(cam, seconds)
                    if proc is not None:
                        stop.set()
                        proc.join(30)
                    out[n].append((fps, server_cpu, cpu.value))
    return out


def measure_latency(seconds: float) -> dict[str, float]:
    """Capture-to-paint latency in chromium on the camera page, camera paced at 25 fps."""
    from playwright.sync_api import sync_playwright

    from livetrack.serve.app import create_app
    from livetrack.serve.runner import ServerThread

    with tempfile.TemporaryDirectory() as tmp:
        site = _site(Path(tmp), 1.0)
        with ServerThread(create_app(site)) as server, sync_playwright() as p:
            browser = p.chromium.launch(executable_path="/usr/bin/chromium", args=CHROMIUM_ARGS)
            page = browser.new_page(viewport={"width": 1600, "height": 1000})
            page.goto(f"{server.url}/#/camera/cam")
            page.wait_for_function("window.livetrack && window.livetrack.frames_painted > 30",
                                   timeout=60000)
            page.evaluate("window.livetrack.latencies.length = 0")
            painted0 = page.evaluate("window.livetrack.frames_painted")
            time.sleep(seconds)
            lat = page.evaluate("window.livetrack.latencies.slice()")
            painted = page.evaluate("window.livetrack.frames_painted") - painted0
            height = page.evaluate("document.querySelector('#live').height")
            browser.close()
    lat = sorted(lat)
    return {"median_ms": statistics.median(lat), "p90_ms": lat[int(0.9 * (len(lat) - 1))],
            "frames": len(lat), "paint_fps": painted / seconds, "canvas_height": height}


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--seconds", type=float, default=10.0)
    ap.add_argument("--runs", type=int, default=3)
    ap.add_argument("--write-readme", action="store_true")
    ap.add_argument("--json", action="store_true")
    ap.add_argument("--no-browser", action="store_true", help="skip the latency measurement")
    args = ap.parse_args()
    latency = ({"median_ms": float("nan"), "p90_ms": float("nan"), "frames": 0,
                "canvas_height": 0} if args.no_browser else measure_latency(args.seconds))
    fps = measure_clients(args.seconds, args.runs, speed=0.0)
    paced = measure_clients(args.seconds, args.runs, speed=1.0)
    med = {n: statistics.median(f for f, _, _ in v) for n, v in fps.items()}
    cpu = {n: statistics.median(c for _, c, _ in v) for n, v in paced.items()}
    client_cpu = {n: statistics.median(c for _, _, c in v) for n, v in fps.items()}
    result = {"latency": latency, "fps": med, "cpu": cpu, "client_process_cpu": client_cpu,
              "fps_ratio_4": med[4] / med[0], "cpu_per_client": (cpu[4] - cpu[0]) / 4}
    if args.json:
        print(json.dumps(result, indent=2))
    rows = [
        "| measure | 0 clients | 1 client | 4 clients | goal |",
        "|---|---:|---:|---:|---|",
        f"| pipeline fps, camera unpaced | {med[0]:.1f} | {med[1]:.1f} ({med[1] / med[0]:.2f}) "
        f"| {med[4]:.1f} (**{med[4] / med[0]:.2f}**) | 4 clients >= 0.90 of none |",
        f"| server CPU, camera at 25 fps (cores) | {cpu[0]:.2f} | {cpu[1]:.2f} | {cpu[4]:.2f} "
        f"| per client: **{(cpu[4] - cpu[0]) / 4:.3f}** cores |",
        f"| the clients' own process, camera unpaced (cores) | - | {client_cpu[1]:.2f} | "
        f"{client_cpu[4]:.2f} | (on the same 2 cores) |",
    ]
    text = "\n".join([
        f"One camera of 1280x720 synthetic frames detected at {DETECT_HEIGHT} rows, the app on "
        f"127.0.0.1 in one process, WebSocket clients in a second process at the camera page's "
        f"{CLIENT_FPS} fps and {CLIENT_HEIGHT} rows; medians of {args.runs} interleaved rounds "
        f"of {args.seconds:g} s; {cpu_name()} (2 cores shared by server, clients and browser). "
        f"Capture-to-paint latency in Debian chromium (camera page, canvas "
        f"{latency['canvas_height']} rows, camera at 25 fps): median "
        f"**{latency['median_ms']:.0f} ms**, 90th percentile {latency['p90_ms']:.0f} ms over "
        f"{latency['frames']} frames (goal <= 150 ms). Regenerate: "
        "`python benchmarks/bench_serve.py --write-readme`.",
        "",
        *rows,
    ])
    print(text)
    if args.write_readme:
        write_readme_section("serve-table", text)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
