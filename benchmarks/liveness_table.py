"""Regenerate the README's face-liveness tables.

Usage::

    python benchmarks/liveness_table.py                 # print the tables
    python benchmarks/liveness_table.py --write-readme  # also replace them in README.md

Needs the ``[train]`` extra for the CNN rows and the shared data
(``liveness/crops_a``, ``liveness/videos_b``, ``models/yunet``,
``models/mediapipe``).  Everything runs through the same library calls as
the CLI, one core (``cv2.setNumThreads(1)``, torch one thread):

1. **Within one person** (the thesis' protocol): ``livetrack liveness train
   crops_a --model M --out X`` with its default stratified 75/25 split, seed 0
   (the figure the README quotes), plus the spread over seeds 0-4.
2. **Across people**: crops gathered from ``videos_b`` with ``livetrack
   liveness gather`` (largest face per frame; ``fake.mp4`` from frame 27 on,
   because frames 0-26 show the presenter's own real face beside the phone),
   scored by models trained on all of ``crops_a`` (the CNN keeps its last
   epoch: no crop of the second person is seen before it is scored).
3. **Fused per-video decision**: ``livetrack liveness run`` on both videos of
   ``videos_b`` with each model (and with the motion cues alone): the verdict
   and each face track's label.
4. **Speed** of each stage on the 960x540 frames of ``videos_b``.
"""

from __future__ import annotations

import argparse
import sys
import tempfile
import time
from pathlib import Path

import cv2
import numpy as np

from livetrack.apps.liveness import run_liveness, train_model
from livetrack.detect.faces import build_face_detector
from livetrack.liveness.gather import gather_faces
from livetrack.paths import shared_data_dir

sys.path.insert(0, str(Path(__file__).resolve().parent))
from readme_tables import cpu_name, write_readme_section  # noqa: E402

#: fake.mp4 shows the presenter's own face (the largest) in frames 0-26
FAKE_VIDEO_FIRST_FRAME = 27


def _pct(v: float | None) -> str:
    return "n/a" if v is None else f"{100 * v:.1f}"


def within_person(crops: Path, kinds: list[str], seeds: list[int], work: Path) -> list[dict]:
    rows = []
    for kind in kinds:
        runs = []
        for seed in seeds:
            s = train_model(crops, kind, work / f"{kind}_s{seed}", seed=seed)
            runs.append(s)
            print(f"  {kind} seed {seed}: accuracy {s.validation['accuracy']:.4f} "
                  f"({s.seconds:.1f} s)", file=sys.stderr)
        accs = np.array([r.validation["accuracy"] for r in runs])
        first = runs[0]
        rows.append({"kind": kind, "n_train": first.n_train, "n_val": first.n_val,
                     **first.validation, "acc_mean": float(accs.mean()),
                     "acc_min": float(accs.min()), "acc_max": float(accs.max()),
                     "seconds": float(np.median([r.seconds for r in runs]))})
    return rows


def gather_videos(videos: Path, out: Path) -> dict[str, int]:
    detector = build_face_detector("yunet")
    real = gather_faces(str(videos / "real.mov"), out, "real", detector=detector)
    fake = gather_faces(str(videos / "fake.mp4"), out, "fake", detector=detector,
                        start=FAKE_VIDEO_FIRST_FRAME)
    return {"real": real.written, "fake": fake.written}


def across_people(crops: Path, gathered: Path, kinds: list[str], work: Path) -> list[dict]:
    """Train on all of ``crops`` (the CNN keeps its last epoch: nothing of the other
    person is seen before scoring) and score the gathered crops."""
    from livetrack.apps.liveness import evaluate_model
    from livetrack.liveness.dataset import load_crops

    data = load_crops(crops)
    rows = []
    for kind in kinds:
        if kind == "texture":
            from livetrack.liveness.texture import train_texture

            model = train_texture(data.images, data.labels, seed=0)
        else:
            from livetrack.liveness.net import train_cnn

            model, _ = train_cnn(data.images, data.labels, seed=0)
        folder = model.save(work / f"{kind}_all")
        s = evaluate_model(gathered, folder)
        rows.append({"kind": kind, **s.as_dict(), "model": str(folder)})
    return rows


def fused_videos(videos: Path, models: dict[str, str | None]) -> list[dict]:
    rows = []
    for name, model in models.items():
        for video, truth in (("real.mov", "real"), ("fake.mp4", "fake")):
            t0 = time.perf_counter()
            s = run_liveness(str(videos / video), model, None)
            tracks = ", ".join(f"#{t['track_id']} {t['label']} ({t['frames']} fr)"
                               for t in s.tracks if t["frames"] >= 10)
            rows.append({"model": name, "video": video, "truth": truth, "verdict": s.verdict,
                         "right": s.verdict == truth, "tracks": tracks, "fps": s.fps,
                         "seconds": time.perf_counter() - t0})
    return rows


def speed(videos: Path, models: dict[str, str]) -> list[dict]:
    from livetrack.liveness.landmarks import FaceMesh
    from livetrack.liveness.model import load_model

    cap = cv2.VideoCapture(str(videos / "real.mov"))
    frames = []
    while len(frames) < 60:
        ok, f = cap.read()
        if not ok:
            break
        frames.append(f)
    rows = []

    def timed(name: str, fn, items, unit: str) -> None:
        runs = []
        for _ in range(3):
            t0 = time.perf_counter()
            for it in items:
                fn(it)
            runs.append((time.perf_counter() - t0) / len(items))
        rows.append({"stage": name, "ms": 1000 * float(np.median(runs)), "unit": unit})

    yunet = build_face_detector("yunet")
    timed("face detection, YuNet (960x540, scaled to 640)", yunet.detect, frames, "frame")
    timed("face detection, Haar cascade (960x540, scaled to 640)",
          build_face_detector("haar").detect, frames, "frame")
    faces = [yunet.detect(f) for f in frames]
    boxes = [(f, d.xyxy[0]) for f, d in zip(frames, faces, strict=True) if len(d)]
    from livetrack.detect.faces import crop_face

    crops = [crop_face(f, b) for f, b in boxes]
    for name, path in models.items():
        m = load_model(path)
        timed(f"liveness classifier, {name}", lambda c, m=m: m.predict_real([c]), crops, "face")
    mesh = FaceMesh()
    timed("Face Mesh landmarks (blinks)", lambda fb: mesh.landmarks(*fb), boxes, "face")
    return rows


def format_tables(within, gathered_counts, across, fused, speeds, seeds) -> str:
    cpu = cpu_name()
    out = [
        "Within one person: `crops_a` (99 real, 98 phone-replay crops), stratified 75/25 split "
        f"(seed 0; min-max over seeds {seeds[0]}-{seeds[-1]} beside it). Regenerate: "
        "`python benchmarks/liveness_table.py --write-readme`.",
        "",
        "| model | accuracy | APCER | BPCER | ACER | accuracy over seeds (min-max) | train s |",
        "|---|---:|---:|---:|---:|---:|---:|",
    ]
    for r in within:
        out.append(f"| {r['kind']} | {r['accuracy']:.3f} | {_pct(r['apcer'])} % | "
                   f"{_pct(r['bpcer'])} % | {_pct(r['acer'])} % | {r['acc_min']:.3f}-"
                   f"{r['acc_max']:.3f} | {r['seconds']:.1f} |")
    out += [
        "",
        f"Across people: trained on all of `crops_a`, scored on {gathered_counts['real']} real and "
        f"{gathered_counts['fake']} fake crops gathered from `videos_b` (another person; "
        f"`fake.mp4` from frame {FAKE_VIDEO_FIRST_FRAME}).",
        "",
        "| model | accuracy | APCER | BPCER | ACER |",
        "|---|---:|---:|---:|---:|",
    ]
    for r in across:
        out.append(f"| {r['kind']} | {r['accuracy']:.3f} | {_pct(r['apcer'])} % | "
                   f"{_pct(r['bpcer'])} % | {_pct(r['acer'])} % |")
    out += [
        "",
        "Fused per-video decision (`livetrack liveness run VIDEO --model M`: classifier scores "
        "and motion cues per face track; a video is fake when any face track is):",
        "",
        "| model | video | verdict | right | face tracks (>= 10 frames) | fps |",
        "|---|---|---|:-:|---|---:|",
    ]
    for r in fused:
        out.append(f"| {r['model']} | {r['video']} | {r['verdict']} | "
                   f"{'yes' if r['right'] else '**no**'} | {r['tracks']} | {r['fps']:.1f} |")
    out += [
        "",
        f"Speed, one core of {cpu}, OpenCV {cv2.__version__}, median of 3 runs:",
        "",
        "| stage | ms |",
        "|---|---:|",
    ]
    for r in speeds:
        out.append(f"| {r['stage']} | {r['ms']:.2f} per {r['unit']} |")
    return "\n".join(out)


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--write-readme", action="store_true")
    ap.add_argument("--seeds", type=int, default=5, help="split seeds for the spread (default 5)")
    ap.add_argument("--models", default="texture,cnn")
    args = ap.parse_args(argv)
    cv2.setNumThreads(1)
    try:
        import torch

        torch.set_num_threads(1)
    except ImportError:
        pass
    data = shared_data_dir() / "liveness"
    kinds = [k for k in args.models.split(",") if k]
    seeds = list(range(args.seeds))
    with tempfile.TemporaryDirectory() as tmp:
        work = Path(tmp)
        print("within one person ...", file=sys.stderr)
        within = within_person(data / "crops_a", kinds, seeds, work)
        print("gathering videos_b ...", file=sys.stderr)
        counts = gather_videos(data / "videos_b", work / "videos_b")
        print("across people ...", file=sys.stderr)
        across = across_people(data / "crops_a", work / "videos_b", kinds, work)
        models = {r["kind"]: r["model"] for r in across}
        print("fused per-video decisions ...", file=sys.stderr)
        fused = fused_videos(data / "videos_b", {**models, "motion cues only": None})
        print("speed ...", file=sys.stderr)
        speeds = speed(data / "videos_b", models)
    table = format_tables(within, counts, across, fused, speeds, seeds)
    print(table)
    if args.write_readme:
        write_readme_section("liveness-table", table)
    return 0


if __name__ == "__main__":
    sys.exit(main())
