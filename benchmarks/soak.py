"""Soak: ``livetrack run`` and ``livetrack serve`` for a long time on a live source; memory
must stay flat.

Usage::

    python benchmarks/soak.py [--minutes 30] [--sample-s 10] [--out benchmarks/results]
                              [--clip PATH] [--only run|serve]

What it does, all on 127.0.0.1:

1. serves a real clip (default ``videos/bgslibrary_video.avi`` of the shared data) as an
   endless MJPEG stream (``multipart/x-mixed-replace``), looped and paced at the clip's
   frame rate, as an IP camera would send it;
2. starts ``livetrack run URL`` (detection, tracking, annotated video, tracks, event log and
   store) and ``livetrack serve URL`` with one client reading the camera's MJPEG overlay
   stream the whole time, as two processes;
3. samples each process's resident memory (``VmRSS``) every ``--sample-s`` seconds and its
   frame count, for ``--minutes``;
4. writes ``soak.json`` (the samples) and ``soak.png`` (memory against time) to ``--out``,
   and prints the verdict: after a warm-up of the first 5 minutes (or the first sixth of a
   shorter soak), every per-minute median is within 5 % of the warm-up's end.

The issue's target is 8 hours (``--minutes 480``); the table in the README says which
length was run on which machine.
"""

from __future__ import annotations

import argparse
import http.client
import http.server
import json
import os
import signal
import socketserver
import statistics
import subprocess
import sys
import tempfile
import threading
import time
from pathlib import Path

import cv2

sys.path.insert(0, str(Path(__file__).resolve().parent))
from readme_tables import cpu_name  # noqa: E402

DEFAULT_CLIP = "videos/bgslibrary_video.avi"
TOLERANCE = 0.05


class LoopingMjpeg(socketserver.ThreadingMixIn, http.server.HTTPServer):
    """An endless MJPEG stream of ``frames`` (JPEG bytes) at ``fps``, for any number of clients."""

    daemon_threads = True

    def __init__(self, frames: list[bytes], fps: float) -> None:
        self.frames, self.fps = frames, fps
        super().__init__(("127.0.0.1", 0), _MjpegHandler)

    @property
    def url(self) -> str:
        return f"http://127.0.0.1:{self.server_address[1]}/stream.mjpg"


class _MjpegHandler(http.server.BaseHTTPRequestHandler):
    def log_message(self, *args) -> None:  # noqa: ANN002 - quiet
        pass

    def do_GET(self) -> None:  # noqa: N802 - http.server's name
        server: LoopingMjpeg = self.server  # type: ignore[assignment]
        self.send_response(200)
        self.send_header("Content-Type", "multipart/x-mixed-replace; boundary=frame")
        self.end_headers()
        period, t = 1.0 / server.fps, time.monotonic()
        try:
            i = 0
            while True:
                jpg = server.frames[i % len(server.frames)]
                self.wfile.write(b"--frame\r\nContent-Type: image/jpeg\r\n"
                                 + f"Content-Length: {len(jpg)}\r\n\r\n".encode() + jpg + b"\r\n")
                i += 1
                t += period
                time.sleep(max(0.0, t - time.monotonic()))
        except (BrokenPipeError, ConnectionResetError):
            return


def _clip_frames(path: Path) -> tuple[list[bytes], float]:
    cap = cv2.VideoCapture(str(path))
    fps = cap.get(cv2.CAP_PROP_FPS) or 25.0
    frames = []
    while True:
        ok, image = cap.read()
        if not ok:
            break
        frames.append(cv2.imencode(".jpg", image, [cv2.IMWRITE_JPEG_QUALITY, 90])[1].tobytes())
    cap.release()
    if not frames:
        raise SystemExit(f"{path}: no frames; pass --clip with a readable video")
    return frames, fps if 1 <= fps <= 120 else 25.0


def rss_mb(pid: int) -> float | None:
    """Resident memory of ``pid`` in MB, or ``None`` once it is gone."""
    try:
        for line in Path(f"/proc/{pid}/status").read_text().splitlines():
            if line.startswith("VmRSS:"):
                return int(line.split()[1]) / 1024
    except OSError:
        return None
    return None


def _free_port() -> int:
    import socket

    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def _watch_mjpeg(url: str, stop: threading.Event, counter: list[int]) -> None:
    """A dashboard client: read the camera's overlay MJPEG stream until ``stop``."""
    while not stop.is_set():
        try:
            host, _, rest = url.removeprefix("http://").partition("/")
            conn = http.client.HTTPConnection(host, timeout=10)
            conn.request("GET", "/" + rest)
            resp = conn.getresponse()
            while not stop.is_set():
                chunk = resp.read(65536)
                if not chunk:
                    break
                counter[0] += chunk.count(b"\xff\xd8")
            conn.close()
        except OSError:
            time.sleep(1.0)


def verdict(minutes: list[float], warmup: int) -> tuple[bool, float]:
    """Whether every per-minute median after ``warmup`` minutes stays within 5 % of the
    warm-up's last minute; and the largest relative change."""
    if len(minutes) <= warmup:
        return False, float("nan")
    base = minutes[warmup - 1] if warmup > 0 else minutes[0]
    worst = max(abs(m - base) / base for m in minutes[warmup:])
    return worst <= TOLERANCE, worst


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--minutes", type=float, default=30.0)
    ap.add_argument("--sample-s", type=float, default=10.0)
    ap.add_argument("--out", default="benchmarks/results")
    ap.add_argument("--clip", default=None, help=f"video to loop (default shared {DEFAULT_CLIP})")
    ap.add_argument("--only", choices=["run", "serve"], default=None)
    args = ap.parse_args()
    from livetrack.paths import shared_data_dir

    clip = Path(args.clip) if args.clip else shared_data_dir() / DEFAULT_CLIP
    frames, fps = _clip_frames(clip)
    server = LoopingMjpeg(frames, fps)
    threading.Thread(target=server.serve_forever, daemon=True).start()
    work = Path(tempfile.mkdtemp(prefix="livetrack-soak-"))
    procs: dict[str, subprocess.Popen] = {}
    logs = {}
    if args.only in (None, "run"):
        logs["run"] = open(work / "run.log", "w")  # noqa: SIM115 - closed at the end
        procs["run"] = subprocess.Popen(
            [sys.executable, "-m", "livetrack", "run", server.url, "--out", str(work / "run"),
             "--quiet"], stdout=logs["run"], stderr=subprocess.STDOUT)
    port = _free_port()
    stop = threading.Event()
    watched = [0]
    if args.only in (None, "serve"):
        logs["serve"] = open(work / "serve.log", "w")  # noqa: SIM115
        procs["serve"] = subprocess.Popen(
            [sys.executable, "-m", "livetrack", "serve", server.url, "--port", str(port),
             "--out", str(work / "serve")], stdout=logs["serve"], stderr=subprocess.STDOUT)
    samples: dict[str, list[tuple[float, float]]] = {k: [] for k in procs}
    t0 = time.monotonic()
    end = t0 + args.minutes * 60
    client_started = False
    print(f"soak of {', '.join(procs)} for {args.minutes:g} min on {clip.name} looped at "
          f"{fps:g} fps ({len(frames)} frames); work folder {work}", flush=True)
    next_report = t0 + 60
    try:
        while time.monotonic() < end:
            if "serve" in procs and not client_started:
                cam = _first_camera(f"127.0.0.1:{port}")
                if cam is not None:  # the server is up: connect the dashboard client
                    threading.Thread(target=_watch_mjpeg, daemon=True, args=(
                        f"http://127.0.0.1:{port}/api/cameras/{cam}/mjpeg", stop,
                        watched)).start()
                    client_started = True
            now = time.monotonic() - t0
            for name, p in procs.items():
                if p.poll() is not None:
                    raise SystemExit(f"livetrack {name} ended early (exit {p.returncode}); "
                                     f"see {work / (name + '.log')}")
                mb = rss_mb(p.pid)
                if mb is not None:
                    samples[name].append((now, mb))
            if time.monotonic() >= next_report:
                line = ", ".join(f"{k} {v[-1][1]:.0f} MB" for k, v in samples.items() if v)
                print(f"{now / 60:5.1f} min: {line}; client frames {watched[0]}", flush=True)
                next_report += 60
            time.sleep(args.sample_s)
    finally:
        stop.set()
        for p in procs.values():
            p.send_signal(signal.SIGTERM)  # as a service manager stops it (a script run in
            # the background has SIGINT ignored, and its children inherit that)
        for p in procs.values():
            try:
                p.wait(60)
            except subprocess.TimeoutExpired:
                p.kill()
        for f in logs.values():
            f.close()
        server.shutdown()
    frames_done = _frames_done(work)
    report = summarise(samples, args.minutes, frames_done, watched[0], clip.name, fps)
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    (out / "soak.json").write_text(json.dumps(report, indent=2) + "\n")
    plot(samples, report, out / "soak.png")
    for name, r in report["processes"].items():
        print(f"{name}: {r['frames']} frames; RSS {r['warm_mb']:.1f} MB after warm-up, "
              f"{r['last_mb']:.1f} MB at the end; largest change {100 * r['worst']:.1f} % "
              f"-> {'flat' if r['flat'] else 'NOT flat'} within {100 * TOLERANCE:.0f} %")
    print(f"wrote {out / 'soak.json'} and {out / 'soak.png'}")
    return 0 if all(r["flat"] for r in report["processes"].values()) else 1


def _first_camera(host: str) -> str | None:
    """The first camera's id, or ``None`` while the server is not up yet."""
    try:
        conn = http.client.HTTPConnection(host, timeout=10)
        conn.request("GET", "/api/cameras")
        body = json.loads(conn.getresponse().read().decode())
        conn.close()
    except (OSError, ValueError):
        return None
    cams = body.get("cameras", body) if isinstance(body, dict) else body
    return cams[0]["id"] if cams else None


def _frames_done(work: Path) -> dict[str, int | None]:
    done: dict[str, int | None] = {}
    summary = work / "run" / "summary.json"
    done["run"] = json.loads(summary.read_text()).get("frames") if summary.is_file() else None
    done["serve"] = None
    return done


def per_minute(samples: list[tuple[float, float]]) -> list[float]:
    """Median RSS of each whole minute."""
    minutes: dict[int, list[float]] = {}
    for t, mb in samples:
        minutes.setdefault(int(t // 60), []).append(mb)
    return [statistics.median(minutes[m]) for m in sorted(minutes)]


def summarise(samples: dict[str, list[tuple[float, float]]], minutes: float,
              frames: dict[str, int | None], watched: int, clip: str, fps: float) -> dict:
    warmup = 5 if minutes >= 30 else max(1, int(minutes // 6))
    procs = {}
    for name, s in samples.items():
        pm = per_minute(s)
        flat, worst = verdict(pm, warmup)
        procs[name] = {"frames": frames.get(name), "per_minute_mb": [round(m, 1) for m in pm],
                       "warm_mb": pm[warmup - 1] if len(pm) >= warmup else None,
                       "last_mb": pm[-1] if pm else None, "worst": worst, "flat": flat,
                       "samples": [(round(t, 1), round(mb, 1)) for t, mb in s]}
    return {"machine": cpu_name(), "cores": os.cpu_count(), "minutes": minutes,
            "warmup_minutes": warmup, "clip": clip, "fps": fps, "tolerance": TOLERANCE,
            "client_frames": watched, "processes": procs}


def plot(samples: dict[str, list[tuple[float, float]]], report: dict, path: Path) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(8, 3.2), dpi=110)
    for name, s in samples.items():
        if s:
            ax.plot([t / 60 for t, _ in s], [mb for _, mb in s], label=f"livetrack {name}")
    ax.axvline(report["warmup_minutes"], color="grey", ls=":", lw=1)
    ax.set_xlabel("minutes")
    ax.set_ylabel("resident memory (MB)")
    ax.set_ylim(bottom=0)
    ax.set_title(f"Soak, {report['minutes']:g} min on a looped {report['clip']} stream "
                 f"({report['machine']}, {report['cores']} cores)", fontsize=9)
    ax.legend(loc="lower right", fontsize=8)
    ax.grid(alpha=0.3)
    fig.tight_layout()
    fig.savefig(path)
    plt.close(fig)


if __name__ == "__main__":
    raise SystemExit(main())
