"""``livetrack bench pipeline``: end-to-end frames per second of ``livetrack run`` beside decoding.

What a camera system must sustain is the whole loop: decode, detect, track,
analytics, outputs.  This benchmark makes one clip per frame size from the
shared data's real road video (``videos/bgslibrary_video.avi``, 640x360,
upscaled with bicubic interpolation to 1280x720 and 1920x1080, MPEG-4 part 2
as most cameras' recordings; the synthetic scene when the data is absent),
then measures on one core, in the same run and interleaved:

- **decode**: reading every frame through :func:`livetrack.io.sources.open_source`
  and nothing else, the ceiling of any job on that file;
- **run**: ``livetrack run`` with the default detector and tracker, at full
  resolution and with a working resolution (``--detect-size``), each with the
  annotated-video sink off (``--no-video``) and on.

Each figure is the median over ``repeats`` runs, frames per second of the frame
loop (source read included, model set-up excluded), with its ratio to decode.
"""

from __future__ import annotations

import contextlib
import os
import shutil
import statistics
import tempfile
import time
from collections.abc import Iterator, Sequence
from pathlib import Path
from typing import Any

import cv2

from livetrack.apps.progress import frame_bar
from livetrack.apps.timing import one_core
from livetrack.errors import ConfigError
from livetrack.paths import shared_data_dir

#: frame sizes measured by default
SIZES: tuple[tuple[int, int], ...] = ((640, 360), (1280, 720), (1920, 1080))
#: working height of the ``--detect-size`` rows
DETECT_HEIGHT = 180
#: the pipeline variants: (name, detect at the working size, annotated video on)
VARIANTS: tuple[tuple[str, bool, bool], ...] = (
    ("run", False, False),
    ("run+video", False, True),
    ("run --detect-size", True, False),
    ("run --detect-size +video", True, True),
)


def source_frames(n: int) -> tuple[list[Any], str]:
    """``n`` BGR frames of the real road clip (looped if shorter), or of the synthetic scene."""
    clip = shared_data_dir() / "videos" / "bgslibrary_video.avi"
    frames: list[Any] = []
    if clip.is_file():
        cap = cv2.VideoCapture(str(clip))
        while len(frames) < n:
            ok, image = cap.read()
            if not ok:
                if not frames:
                    break
                cap.release()
                cap = cv2.VideoCapture(str(clip))
                continue
            frames.append(image)
        cap.release()
        if frames:
            return frames, "videos/bgslibrary_video.avi (road, 640x360)"
    from livetrack.synth import SceneConfig, SyntheticScene

    scene = SyntheticScene(SceneConfig(width=640, height=360, n_frames=n, n_objects=6, seed=1))
    return [scene.render(i)[0] for i in range(n)], "the synthetic scene (640x360)"


def make_clip(frames: Sequence[Any], size: tuple[int, int], folder: Path) -> Path:
    """Encode ``frames`` resized to ``size`` as an mp4v file in ``folder``."""
    w, h = size
    path = folder / f"bench_{w}x{h}_{len(frames)}.mp4"
    if path.is_file():
        return path
    tmp = folder / f".{path.name}.partial.mp4"
    writer = cv2.VideoWriter(str(tmp), cv2.VideoWriter_fourcc(*"mp4v"), 25.0, (w, h))
    for image in frames:
        if image.shape[1::-1] != (w, h):
            image = cv2.resize(image, (w, h), interpolation=cv2.INTER_CUBIC)
        writer.write(image)
    writer.release()
    os.replace(tmp, path)
    return path


def decode_fps(path: Path) -> float:
    """Frames per second of reading ``path`` through ``open_source`` alone."""
    from livetrack.io.sources import open_source

    with open_source(str(path)) as src:
        t0 = time.perf_counter()
        n = sum(1 for _ in src)
        return n / max(time.perf_counter() - t0, 1e-9)


def run_fps(path: Path, detect_height: int | None, video: bool, out: Path) -> tuple[float, float]:
    """Frames per second of ``livetrack run`` on ``path`` and its detect stage's ms per frame."""
    from livetrack.apps.run import run_track

    s = run_track(str(path), out_dir=out, progress=False, video=video, detect_size=detect_height)
    return s.fps, s.timings["detect"]["mean_ms"]


@contextlib.contextmanager
def _workdir(path: str | Path | None) -> Iterator[Path]:
    if path is not None:
        p = Path(path)
        p.mkdir(parents=True, exist_ok=True)
        yield p
        return
    tmp = Path(tempfile.mkdtemp(prefix="livetrack-bench-"))
    try:
        yield tmp
    finally:
        shutil.rmtree(tmp, ignore_errors=True)


def run_pipeline_bench(
    sizes: Sequence[tuple[int, int]] = SIZES,
    frames: int = 200,
    repeats: int = 3,
    detect_height: int = DETECT_HEIGHT,
    workdir: str | Path | None = None,
    progress: bool = True,
) -> list[dict[str, Any]]:
    """Measure decode and every :data:`VARIANTS` row for each size; one row per size.

    Each row has ``size``, ``frames``, ``data``, ``decode_fps`` and, per variant,
    ``fps``, ``ratio`` (to decode) and ``detect_ms``.
    """
    if frames < 10:
        raise ConfigError(f"--frames {frames}: use at least 10 frames")
    if repeats < 1:
        raise ConfigError(f"--repeats {repeats}: must be at least 1")
    images, data = source_frames(frames)
    rows = []
    with _workdir(workdir) as folder, one_core():
        clips = {size: make_clip(images, size, folder) for size in sizes}
        steps = len(sizes) * repeats * (1 + len(VARIANTS))
        with frame_bar(steps, "bench pipeline", progress) as bar:
            for size, clip in clips.items():
                decode: list[float] = []
                runs: dict[str, list[tuple[float, float]]] = {v[0]: [] for v in VARIANTS}
                for _ in range(repeats):  # interleaved, so drift hits every row alike
                    decode.append(decode_fps(clip))
                    bar.update(1)
                    for name, small, video in VARIANTS:
                        runs[name].append(run_fps(clip, detect_height if small else None, video,
                                                  folder / "out"))
                        bar.update(1)
                ref = statistics.median(decode)
                row: dict[str, Any] = {"size": f"{size[0]}x{size[1]}", "frames": frames,
                                       "data": data, "decode_fps": round(ref, 1),
                                       "detect_height": detect_height, "repeats": repeats}
                for name, values in runs.items():
                    fps = statistics.median(v[0] for v in values)
                    row[name] = {"fps": round(fps, 1), "ratio": round(fps / ref, 3),
                                 "detect_ms": round(statistics.median(v[1] for v in values), 2)}
                rows.append(row)
    return rows


def format_table(rows: Sequence[dict[str, Any]]) -> str:
    """A Markdown table: one row per size, fps and ratio to decode per variant."""
    head = "| size | decode fps | " + " | ".join(f"{n} fps (x decode)" for n, _, _ in VARIANTS)
    lines = [head + " |", "|---|---:|" + "---:|" * len(VARIANTS)]
    for r in rows:
        cells = [f"{r[n]['fps']:.1f} ({r[n]['ratio']:.2f})" for n, _, _ in VARIANTS]
        lines.append(f"| {r['size']} | {r['decode_fps']:.1f} | " + " | ".join(cells) + " |")
    if rows:
        lines.append("")
        lines.append("detect ms per frame (full / working resolution): " + ", ".join(
            f"{r['size']} {r['run']['detect_ms']:.2f} / {r['run --detect-size']['detect_ms']:.2f}"
            for r in rows))
    return "\n".join(lines)


def command(args: Any) -> int:
    """``livetrack bench pipeline``: print the table (or JSON rows)."""
    import json

    from livetrack.textvalues import parse_size

    sizes = [parse_size(s) for s in args.sizes.split(",")] if args.sizes else list(SIZES)
    rows = run_pipeline_bench(sizes, frames=args.frames, repeats=args.repeats,
                              detect_height=args.detect_height, workdir=args.workdir,
                              progress=not args.quiet)
    if args.json:
        for r in rows:
            print(json.dumps(r))
    else:
        print(format_table(rows))
    return 0
