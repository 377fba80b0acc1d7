"""A looping RTSP stream on 127.0.0.1 from Debian's GStreamer RTSP server, for ``test_rtsp.py``.

Run it with Debian's ``/usr/bin/python3`` (packages ``python3-gi``,
``gir1.2-gst-rtsp-server-1.0``, ``gstreamer1.0-plugins-good``), not the virtualenv::

    /usr/bin/python3 tests/io/rtsp_server.py PORT 'frames/f%03d.jpg' [FPS]

serves the numbered JPEG frames (``%03d`` matches any number), looped forever at FPS
frames per second, as ``rtsp://127.0.0.1:PORT/clip`` (RTP/JPEG, RFC 2435); every client
starts at the first frame.  It prints ``ready`` once it listens and stops on SIGTERM or
SIGINT.
``--check`` prints what is missing and exits 1, or exits 0 when everything is there.
GStreamer is imported inside the functions, so that pytest's doctest collection
can import this file from the virtualenv.
"""

from __future__ import annotations

import glob
import signal
import sys
from pathlib import Path

#: GStreamer elements the stream needs (gstreamer1.0-plugins-base and -good)
ELEMENTS = ("appsrc", "rtpjpegpay")


def _gst():
    import gi

    gi.require_version("Gst", "1.0")
    gi.require_version("GstRtspServer", "1.0")
    from gi.repository import GLib, Gst, GstRtspServer

    Gst.init(None)
    return GLib, Gst, GstRtspServer


def jpeg_size(data: bytes) -> tuple[int, int]:
    """``(width, height)`` from a JPEG's start-of-frame segment (``rtpjpegpay`` wants them in
    the caps).

    >>> jpeg_size(bytes.fromhex("ffd8ffc0000b08003000400301002200"))
    (64, 48)
    """
    i = 2
    while i + 9 <= len(data) and data[i] == 0xFF:
        marker, length = data[i + 1], int.from_bytes(data[i + 2:i + 4], "big")
        if 0xC0 <= marker <= 0xCF and marker not in (0xC4, 0xC8, 0xCC):
            return int.from_bytes(data[i + 7:i + 9], "big"), int.from_bytes(data[i + 5:i + 7], "big")
        i += 2 + length
    raise ValueError("not a JPEG with a start-of-frame segment")


def check() -> int:
    """0 when the server can run here; else print what is missing and return 1."""
    try:
        _, gst, _ = _gst()
    except (ImportError, ValueError) as exc:
        print(f"GStreamer RTSP server bindings missing ({exc})")
        return 1
    missing = [e for e in ELEMENTS if gst.ElementFactory.find(e) is None]
    if missing:
        print(f"GStreamer elements missing: {', '.join(missing)}")
        return 1
    return 0


def serve(port: str, pattern: str, fps: int) -> int:
    """Serve ``pattern``'s frames, looped, on ``rtsp://127.0.0.1:port/clip`` until a signal."""
    glib, gst, rtsp = _gst()
    frames = [Path(p).read_bytes() for p in sorted(glob.glob(pattern.replace("%03d", "*")))]
    if not frames:
        print(f"no frames match {pattern}", file=sys.stderr, flush=True)
        return 1
    width, height = jpeg_size(frames[0])
    step = gst.SECOND // fps

    def need_data(src, _length, state) -> None:
        i = state["next"]
        buf = gst.Buffer.new_wrapped(frames[i % len(frames)])
        buf.pts, buf.duration = i * step, step
        state["next"] = i + 1
        src.emit("push-buffer", buf)

    def configure(_factory, media) -> None:  # one pipeline per client, from the clip's start
        src = media.get_element().get_by_name("src")
        src.connect("need-data", need_data, {"next": 0})

    server = rtsp.RTSPServer()
    server.set_address("127.0.0.1")
    server.set_service(port)
    factory = rtsp.RTSPMediaFactory()
    factory.set_launch(f'( appsrc name=src format=time caps="image/jpeg,width={width},height={height},'
                       f'framerate={fps}/1" ! rtpjpegpay name=pay0 pt=26 )')
    factory.connect("media-configure", configure)
    server.get_mount_points().add_factory("/clip", factory)
    if server.attach(None) == 0:
        print(f"cannot listen on 127.0.0.1:{port}", file=sys.stderr, flush=True)
        return 1
    loop = glib.MainLoop()
    for sig in (signal.SIGTERM, signal.SIGINT):
        glib.unix_signal_add(glib.PRIORITY_DEFAULT, sig, loop.quit)
    print("ready", flush=True)
    loop.run()
    return 0


def main(argv: list[str]) -> int:
    if argv[:1] == ["--check"]:
        return check()
    if len(argv) not in (2, 3):
        print(__doc__, file=sys.stderr)
        return 2
    return serve(argv[0], argv[1], int(argv[2]) if len(argv) == 3 else 25)


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
