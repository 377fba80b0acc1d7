"""Tests of livetrack.io.sources and livetrack.io.stream.

Corrupt inputs are made in ``tmp_path`` (an MJPG AVI written with cv2.VideoWriter,
then truncated, emptied or replaced by text).  Live behaviour is tested twice: with
a fake capture (exact drop and backoff accounting) and against a real MJPEG
``multipart/x-mixed-replace`` HTTP stream served on 127.0.0.1 by a thread, stopped
and restarted on the same port.  Every wait has a timeout.
"""

from __future__ import annotations

import os
import time
from pathlib import Path

import cv2
import numpy as np
import pytest

from livetrack.errors import SourceError
from livetrack.io import stream as stream_mod
from livetrack.io.frame_source import Backoff, FrameSource, to_bgr
from livetrack.io.sources import (
    ImageSequenceSource,
    VideoFileSource,
    natural_key,
    open_source,
    parse_value,
)
from livetrack.io.stream import LiveSource

W, H, N = 64, 48, 20


def _frame_image(i: int) -> np.ndarray:
    """A frame whose mean grey level encodes ``i`` (robust to JPEG)."""
    img = np.full((H, W, 3), 10 + 10 * i, np.uint8)
    cv2.rectangle(img, (5 + i, 5), (20 + i, 20), (0, 0, 255), -1)
    return img


def _write_avi(path: Path, n: int = N) -> Path:
    writer = cv2.VideoWriter(str(path), cv2.VideoWriter_fourcc(*"MJPG"), 25.0, (W, H))
    assert writer.isOpened(), "this OpenCV build cannot write MJPG AVI"
    for i in range(n):
        writer.write(_frame_image(i))
    writer.release()
    return path


@pytest.fixture
def avi(tmp_path: Path) -> Path:
    return _write_avi(tmp_path / "clip.avi")


def _check_frames(frames, size=(W, H)):
    for k, f in enumerate(frames):
        assert f.index == k
        assert f.image.dtype == np.uint8 and f.image.shape == (size[1], size[0], 3)


# -- video files -------------------------------------------------------------------------------


def test_video_file_frames_and_attributes(avi: Path):
    with open_source(avi) as src:
        assert isinstance(src, FrameSource) and isinstance(src, VideoFileSource)
        assert (src.fps, src.size, src.frame_count, src.is_live) == (25.0, (W, H), N, False)
        assert src.name == str(avi)
        frames = list(src)
    assert len(frames) == N and src.error is None
    _check_frames(frames)
    assert frames[3].timestamp == pytest.approx(3 / 25)
    means = [f.image[30:, 30:].mean() for f in frames]
    assert np.allclose(means, [10 + 10 * i for i in range(N)], atol=3)
    assert src.read() is None  # stays at the end


def test_video_file_loop_and_fps_override(avi: Path):
    src = open_source(str(avi), loop=True, fps=10.0)
    frames = [src.read() for _ in range(2 * N + 5)]
    src.close()
    assert [f.index for f in frames] == list(range(2 * N + 5))
    assert frames[N + 1].timestamp == pytest.approx((N + 1) / 10)
    assert np.array_equal(frames[N].image, frames[0].image)
    assert src.read() is None  # closed


def test_missing_and_empty_and_text_files(tmp_path: Path):
    with pytest.raises(SourceError, match=r"nope\.avi: no such file; check the path"):
        open_source(tmp_path / "nope.avi")
    empty = tmp_path / "empty.avi"
    empty.write_bytes(b"")
    with pytest.raises(SourceError, match=r"empty\.avi: file is empty \(0 bytes\)"):
        open_source(empty)
    text = tmp_path / "notes.avi"
    text.write_text("this is not a video\n" * 20)
    with pytest.raises(SourceError, match=r"notes\.avi: cannot be opened as video.*ffmpeg"):
        open_source(text)


def test_truncated_video_header_only_raises(avi: Path, tmp_path: Path):
    data = avi.read_bytes()
    bad = tmp_path / "head.avi"
    bad.write_bytes(data[: len(data) // 10])  # header and index stub, no decodable frame
    with pytest.raises(SourceError, match=r"head\.avi: cannot be (decoded|opened) as video"):
        open_source(bad)
    tiny = tmp_path / "tiny.avi"
    tiny.write_bytes(data[:300])
    with pytest.raises(SourceError, match=r"tiny\.avi: cannot be (decoded|opened) as video"):
        open_source(tiny)


def test_truncated_mid_video_yields_good_frames_then_sets_error(avi: Path, tmp_path: Path):
    data = avi.read_bytes()
    bad = tmp_path / "half.avi"
    bad.write_bytes(data[: len(data) // 2])
    with open_source(bad) as src:
        assert src.frame_count == N  # what the container claims
        frames = list(src)
    assert 0 < len(frames) < N - 2
    _check_frames(frames)
    assert src.error is not None and "half.avi: decoding stopped after" in src.error
    assert f"{len(frames)} of {N} frames" in src.error
    assert src.frame_count == len(frames)  # exact once the end is reached
    with open_source(bad, strict=True) as src, pytest.raises(SourceError, match="truncated"):
        list(src)


# -- image folders and globs -------------------------------------------------------------------


def test_folder_natural_order_gray_and_alpha_are_bgr(tmp_path: Path):
    folder = tmp_path / "frames"
    folder.mkdir()
    for i in (1, 2, 10):
        img = np.full((H, W), 20 * i, np.uint8)
        cv2.imwrite(str(folder / f"f{i}.png"), img)  # gray
    bgra = np.zeros((H, W, 4), np.uint8)
    bgra[..., 0], bgra[..., 3] = 200, 128
    cv2.imwrite(str(folder / "f11.png"), bgra)
    (folder / "notes.txt").write_text("ignored")
    (folder / ".hidden.png").write_bytes(b"ignored hidden file")
    with open_source(folder, fps=5) as src:
        assert isinstance(src, ImageSequenceSource)
        assert (src.frame_count, src.size, src.fps) == (4, (W, H), 5.0)
        frames = list(src)
    _check_frames(frames)
    assert [int(f.image[0, 0, 1]) for f in frames] == [20, 40, 200, 0]
    assert frames[-1].image[0, 0].tolist() == [200, 0, 0]
    assert frames[2].timestamp == pytest.approx(2 / 5)


def test_cdnet_sequence_folder_and_glob(tmp_path: Path):
    seq = tmp_path / "seq"
    (seq / "input").mkdir(parents=True)
    (seq / "groundtruth").mkdir()
    cv2.imwrite(str(seq / "ROI.bmp"), np.zeros((H, W), np.uint8))  # beside input/, not a frame
    for k in range(1, 4):
        cv2.imwrite(str(seq / "input" / f"in{k:06d}.jpg"), _frame_image(k))
    with open_source(seq) as a, open_source(seq / "input") as b:
        assert a.frame_count == b.frame_count == 3
    with open_source(str(seq / "input" / "in*.jpg")) as src:
        assert [f.index for f in src] == [0, 1, 2]
    with pytest.raises(SourceError, match=r"glob pattern matches no files"):
        open_source(str(seq / "input" / "*.png"))


def test_empty_folder_and_bad_images(tmp_path: Path):
    empty = tmp_path / "empty"
    empty.mkdir()
    with pytest.raises(SourceError, match=r"empty: folder holds no images"):
        open_source(empty)
    folder = tmp_path / "frames"
    folder.mkdir()
    for i in range(3):
        cv2.imwrite(str(folder / f"{i:03d}.png"), _frame_image(i))
    (folder / "001.png").write_text("not a png")
    src = open_source(folder)
    assert src.read().index == 0
    with pytest.raises(SourceError, match=r"001\.png: cannot be read as an image"):
        src.read()
    (folder / "001.png").write_bytes(b"")
    with pytest.raises(SourceError, match=r"001\.png: image file is empty"):
        open_source(folder)
    cv2.imwrite(str(folder / "001.png"), np.zeros((10, 10, 3), np.uint8))
    src = open_source(folder)
    src.read()
    with pytest.raises(SourceError, match=r"001\.png: image is 10x10 but the sequence is 64x48"):
        src.read()
    (folder / "000.png").write_text("garbage")
    with pytest.raises(SourceError, match=r"000\.png: cannot be read as an image"):
        open_source(folder)


def test_single_image_and_unknown_specs(tmp_path: Path):
    still = tmp_path / "still.png"
    cv2.imwrite(str(still), _frame_image(0))
    with open_source(still) as src:
        assert len(list(src)) == 1
    for bad, pattern in [
        ("no_such_thing", r"no_such_thing: no such file or folder and not a known source spec"),
        ("ftp://127.0.0.1/x", r"unsupported URL scheme 'ftp'"),
        ("", r"empty source spec"),
        ("synthetic", r"synthetic: no such file or folder"),
    ]:
        with pytest.raises(SourceError, match=pattern):
            open_source(bad)
    with pytest.raises(SourceError, match="bool"):
        open_source(True)  # type: ignore[arg-type]


def test_helpers():
    assert sorted(["b10", "b2", "a1", "b1"], key=natural_key) == ["a1", "b1", "b2", "b10"]
    assert [parse_value(v) for v in ["3", "-1.5", "True", "off", "None", "x", '"7"']] == [
        3, -1.5, True, False, None, "x", "7"
    ]
    assert to_bgr(np.zeros((4, 5), np.uint16) + 65535).tolist() == np.full((4, 5, 3), 255).tolist()
    assert to_bgr(np.ones((2, 2, 1), np.float32)).max() == 255
    assert Backoff().delays() == [0.5, 1.0, 2.0, 4.0, 8.0, 8.0, 6.5]
    assert Backoff(initial=1, max_delay=2, timeout=None, max_attempts=4).delays() == [1, 2, 2, 2]
    with pytest.raises(ValueError):
        Backoff(initial=2, max_delay=1)
    with pytest.raises(ValueError):
        Backoff(timeout=None, max_attempts=None)


# -- synthetic scenes --------------------------------------------------------------------------


def test_synth_spec():
    synth = pytest.importorskip("livetrack.synth", reason="livetrack.synth not built yet")
    from livetrack.io.sources import parse_synth_spec

    kw = parse_synth_spec("synth:n_frames=5, seed=3,illumination=none,noise_sigma=0,cut_frame=None")
    assert kw == {"n_frames": 5, "seed": 3, "illumination": "none", "noise_sigma": 0.0,
                  "cut_frame": None}
    assert isinstance(kw["noise_sigma"], float)
    with pytest.raises(SourceError, match=r"unknown scene key 'colour'"):
        open_source("synth:colour=red")
    with pytest.raises(SourceError, match=r"not key=value"):
        open_source("synth:seed")
    with pytest.raises(SourceError, match=r"synth:width=8: invalid scene settings .*width"):
        open_source("synth:width=8")
    with open_source("synth:n_frames=6,empty_frames=0,width=80,height=60,seed=2") as src:
        assert (src.frame_count, src.size, src.fps, src.is_live) == (6, (80, 60), 25.0, False)
        frames = list(src)
        assert src.truth is not None
    _check_frames(frames, (80, 60))
    image, _ = synth.SyntheticScene(synth.SceneConfig(n_frames=6, empty_frames=0, width=80, height=60, seed=2)).render(4)
    assert np.array_equal(frames[4].image, image)
    assert frames[5].timestamp == pytest.approx(5 / 25)
    src = open_source("synth:n_frames=3,empty_frames=1", loop=True)
    assert [src.read().index for _ in range(7)] == list(range(7))
    assert open_source("synth").frame_count == synth.SceneConfig().n_frames


# -- real data ---------------------------------------------------------------------------------


def test_real_video_shop(shared_data: Path):
    path = shared_data / "videos" / "lrslibrary_shop.avi"
    if not path.is_file():
        pytest.skip(f"{path} is absent")
    with open_source(path) as src:
        n = 0
        for frame in src:
            assert frame.image.shape == (144, 192, 3)
            n += 1
    assert n == 157 and src.size == (192, 144) and src.error is None
    assert src.frame_count == 157  # the container claims 158


def test_real_cdnet_highway(highway_dir: Path):
    for spec in (highway_dir / "input", highway_dir):
        with open_source(spec) as src:
            assert src.frame_count == 1700 and src.size == (320, 240)
            first = src.read()
            assert first.index == 0 and first.image.shape == (240, 320, 3)
            expected = cv2.imread(str(highway_dir / "input" / "in000001.jpg"))
            assert np.array_equal(first.image, expected)


# -- live reader with a fake capture -----------------------------------------------------------


class FakeCapture:
    """A capture that delivers ``n`` frames (``None``: forever) every ``period`` s, then fails."""

    def __init__(self, n: int | None = None, period: float = 0.001, opened: bool = True):
        self.n, self.period, self.opened, self.i = n, period, opened, 0
        self.released = False

    def isOpened(self) -> bool:  # noqa: N802
        return self.opened

    def read(self):
        if self.n is not None and self.i >= self.n:
            return False, None
        time.sleep(self.period)
        self.i += 1
        return True, np.full((8, 10), self.i % 256, np.uint8)

    def get(self, prop: int) -> float:
        return 30.0 if prop == cv2.CAP_PROP_FPS else 0.0

    def release(self) -> None:
        self.released = True


def _wait_for(cond, timeout: float = 5.0) -> bool:
    end = time.monotonic() + timeout
    while time.monotonic() < end:
        if cond():
            return True
        time.sleep(0.01)
    return False


def test_live_queue_drops_oldest():
    cap = FakeCapture(n=400, period=0.0005)
    src = LiveSource("fake", lambda: cap, label="fake", hint="-", queue_size=3)
    try:
        assert (src.is_live, src.frame_count, src.fps, src.size) == (True, None, 30.0, (10, 8))
        assert _wait_for(lambda: src.captured == 400)
        assert src.queued == 3 and src.dropped == 397
        frames = [src.read(timeout=2) for _ in range(3)]
        assert [f.index for f in frames] == [397, 398, 399]  # newest kept, gray -> BGR
        assert frames[0].image.shape == (8, 10, 3) and int(frames[0].image[0, 0, 2]) == 398 % 256
        assert src.read(timeout=2) is None  # ended without reconnect: clean end
        assert src.error == "fake: stream ended after 400 frames"
    finally:
        src.close()
    assert cap.released


def test_live_reconnect_backoff_schedule():
    attempts: list[float] = []
    caps = [FakeCapture(n=5)] + [FakeCapture(opened=False)] * 4 + [FakeCapture(n=5)]

    def opener():
        attempts.append(time.monotonic())
        return caps[len(attempts) - 1]

    b = Backoff(initial=0.05, max_delay=0.2, factor=2, timeout=1.5)
    src = LiveSource("fake", opener, label="fake", hint="-", reconnect=True, backoff=b)
    try:
        got = []
        while len(got) < 10:
            got.append(src.read(timeout=5))
        assert src.reconnects == 1 and len(attempts) == 6
        gaps = np.diff(attempts[1:])
        assert all(g >= 0.9 * e for g, e in zip(gaps, [0.1, 0.2, 0.2, 0.2], strict=True)), gaps
        # the second stream gave up after 5 frames; reconnection now fails forever -> raises
        caps.extend([FakeCapture(opened=False)] * 100)
        with pytest.raises(SourceError, match=r"fake: stream dropped and \d+ reconnection attempts"):
            src.read(timeout=10)
        assert src.error is not None
    finally:
        src.close()


def test_live_gives_up_after_max_attempts_and_first_open_errors():
    first = [FakeCapture(n=2)]
    src = LiveSource(
        "fake", lambda: first.pop() if first else FakeCapture(opened=False), label="fake",
        hint="-", reconnect=True, backoff=Backoff(initial=0.01, max_delay=0.02, max_attempts=3),
    )
    assert [src.read(timeout=2).index for _ in range(2)] == [0, 1]
    with pytest.raises(SourceError, match=r"3 reconnection attempts"):
        src.read(timeout=5)
    src.close()
    with pytest.raises(SourceError, match=r"cam: cannot be opened; fix it"):
        LiveSource("x", lambda: FakeCapture(opened=False), label="cam", hint="fix it")
    with pytest.raises(SourceError, match=r"cam: opened but delivered no frame"):
        LiveSource("x", lambda: FakeCapture(n=0), label="cam", hint="fix it")


def test_live_close_is_prompt_and_read_timeout():
    src = LiveSource("slow", lambda: FakeCapture(n=None, period=0.3), label="slow", hint="-")
    assert src.read(timeout=1).index == 0
    with pytest.raises(SourceError, match=r"slow: no frame within 0.05 s"):
        src.read(timeout=0.05)
    src.close()
    assert not src._thread.is_alive()
    assert src.read() is None


def test_camera_specs(monkeypatch: pytest.MonkeyPatch):
    opened: list[int] = []

    def fake_video_capture(index, *args):
        opened.append(index)
        return FakeCapture(n=3)

    monkeypatch.setattr(stream_mod.cv2, "VideoCapture", fake_video_capture)
    for spec in (0, "0", " 1 "):
        with open_source(spec, queue_size=5) as src:
            assert isinstance(src, LiveSource) and src.is_live and src.frame_count is None
            assert [f.index for f in iter(src)] == [0, 1, 2]
    assert opened == [0, 0, 1]
    monkeypatch.setattr(stream_mod.cv2, "VideoCapture", lambda *a: FakeCapture(opened=False))
    with pytest.raises(SourceError, match=r"camera 7: cannot be opened; check it is connected"):
        open_source(7)


# -- live reader against a real MJPEG-over-HTTP stream on 127.0.0.1 ----------------------------


def test_ffmpeg_reads_local_mjpeg_http(mjpeg):
    server = mjpeg(grey=60)
    with open_source(server.url, read_timeout=3, open_timeout=3) as src:
        assert isinstance(src, LiveSource) and src.is_live and src.size == (W, H)
        frames = [src.read(timeout=5) for _ in range(5)]
        assert all(abs(f.image.mean() - 60) < 3 for f in frames)
        assert np.all(np.diff([f.timestamp for f in frames]) >= 0)


def test_http_first_connection_errors(mjpeg):
    server = mjpeg()
    url = server.url.replace("stream.mjpg", "missing.mjpg")  # 404
    with pytest.raises(SourceError, match=rf"^{url}: cannot be opened; check the URL"):
        open_source(url, open_timeout=3, read_timeout=3)
    server.stop()
    with pytest.raises(SourceError, match=rf"^{server.url}: cannot be opened"):
        open_source(server.url, open_timeout=2, read_timeout=2)  # connection refused


def test_http_stream_reconnects_after_server_restart_then_gives_up(mjpeg):
    server = mjpeg(grey=60)
    backoff = Backoff(initial=0.1, max_delay=0.4, timeout=1.5)
    src = open_source(server.url, backoff=backoff, read_timeout=3, open_timeout=3)
    try:
        assert abs(src.read(timeout=5).image.mean() - 60) < 3
        server.stop()
        time.sleep(0.3)
        server.grey = 180  # the restarted server sends brighter frames, same port
        server.start()
        deadline = time.monotonic() + 10
        frame = src.read(timeout=5)
        while abs(frame.image.mean() - 180) > 3 and time.monotonic() < deadline:
            frame = src.read(timeout=5)
        assert abs(frame.image.mean() - 180) < 3 and src.reconnects == 1
        server.stop()  # for good: reconnection gives up after ~1.5 s and read raises
        t0 = time.monotonic()
        with pytest.raises(SourceError, match=rf"^{server.url}: stream dropped and \d+ reconnection"):
            while time.monotonic() - t0 < 10:
                src.read(timeout=10)
    finally:
        src.close()


def test_http_stalled_stream_counts_as_dropped(mjpeg):
    server = mjpeg(stall_after=3)
    src = open_source(server.url, backoff=Backoff(initial=0.05, max_delay=0.1, timeout=5),
                      read_timeout=1.0, open_timeout=2.0)
    try:
        assert _wait_for(lambda: src.reconnects >= 1, timeout=8), "read timeout did not fire"
    finally:
        src.close()


def test_http_slow_consumer_drops_oldest(mjpeg):
    server = mjpeg(fps=100)
    with open_source(server.url, queue_size=2, read_timeout=3, open_timeout=3) as src:
        assert _wait_for(lambda: src.captured >= 20, timeout=5)
        frames = [src.read(timeout=5), src.read(timeout=5)]
        assert src.dropped >= 15
        assert frames[0].index >= src.dropped - 2 and frames[1].index == frames[0].index + 1


def test_no_camera_raises_cleanly():
    if any(os.path.exists(f"/dev/video{i}") for i in range(4)):
        pytest.skip("a camera device exists on this machine")
    with pytest.raises(SourceError, match=r"camera 0: cannot be opened"):
        open_source("0")
