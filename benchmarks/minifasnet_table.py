"""MiniFASNet (MiniVision's pretrained pair) per frame on the liveness videos of two people.

Usage::

    python benchmarks/minifasnet_table.py                 # print the tables
    python benchmarks/minifasnet_table.py --write-readme  # also replace them in README.md
    python benchmarks/minifasnet_table.py --fused         # add `liveness run --model minifasnet`

Needs the shared data (``liveness/videos_b``, ``liveness/videos_t``,
``models/yunet``, ``models/minifasnet``).  Protocol, one core
(:func:`livetrack.apps.timing.one_core`):

1. every frame of the four videos through YuNet (``build_face_detector("yunet")``,
   its defaults: confidence 0.6, frames scaled to 640); frames without a face are
   left out;
2. the largest face of each frame scored by
   :class:`livetrack.liveness.minifasnet.MiniFASNetClassifier` on the whole frame
   around the box;
3. a frame is "called real" by the networks' own decision, the argmax of the two
   summed softmaxes (:meth:`~MiniFASNetClassifier.predict_frame`), and, beside it,
   at 0.5 on P(real) (the summed class-1 probability over 2);
4. APCER = share of attack frames called real, BPCER = share of bona fide frames
   called fake, ACER their mean (ISO/IEC 30107-3).  In ``videos_b/fake.mp4`` the
   largest face of frames 0-26 is the presenter's own, real face beside the phone:
   the attack frames are those from frame 27 (as in ``liveness_table.py``);
5. ms per face: CPU time of one face per call (both patches cut, resized, two
   forwards), median over 5 runs of the mean over the first 100 faces of
   ``videos_b/real.mov``, after one warm-up pass.

Nothing is fitted or tuned on these videos: the networks and their decision are
MiniVision's as published.
"""

from __future__ import annotations

import argparse
import statistics
import sys
import time
from dataclasses import dataclass
from pathlib import Path

import cv2
import numpy as np

from livetrack.apps.timing import one_core
from livetrack.detect.faces import build_face_detector, largest_face
from livetrack.liveness.minifasnet import MODELS, MiniFASNetClassifier
from livetrack.paths import shared_data_dir

sys.path.insert(0, str(Path(__file__).resolve().parent))
from readme_tables import cpu_name, write_readme_section  # noqa: E402

#: videos_b/fake.mp4 shows the presenter's own face (the largest) in frames 0-26
FAKE_B_FIRST_ATTACK_FRAME = 27
#: (person, file, truth)
VIDEOS: tuple[tuple[str, str, str], ...] = (
    ("B", "videos_b/real.mov", "real"),
    ("B", "videos_b/fake.mp4", "fake"),
    ("T", "videos_t/real.mp4", "real"),
    ("T", "videos_t/fake.mp4", "fake"),
)


@dataclass
class VideoScores:
    """The largest face of every frame with a face: frame index, argmax verdict, P(real)."""

    person: str
    video: str
    truth: str
    frames: int
    index: np.ndarray
    argmax_real: np.ndarray
    p_real: np.ndarray
    box: list[np.ndarray]

    def attack_mask(self) -> np.ndarray:
        """Frames that count for APCER/BPCER (all, except the presenter's frames of B fake)."""
        if self.video == "videos_b/fake.mp4":
            return self.index >= FAKE_B_FIRST_ATTACK_FRAME
        return np.ones(len(self.index), bool)


def score_video(path: Path, person: str, video: str, truth: str, detector,
                clf: MiniFASNetClassifier) -> VideoScores:
    cap = cv2.VideoCapture(str(path))
    index, argmax_real, p_real, boxes = [], [], [], []
    frames = 0
    try:
        while True:
            ok, frame = cap.read()
            if not ok:
                break
            faces = detector.detect(frame)
            best = largest_face(faces)
            if best is not None:
                box = faces.xyxy[best : best + 1]
                soft = clf.softmax_frame(frame, box)[0]
                index.append(frames)
                argmax_real.append(int(np.argmax(soft)) == 1)
                p_real.append(soft[1] / len(clf.models))
                boxes.append(box[0])
            frames += 1
    finally:
        cap.release()
    return VideoScores(person, video, truth, frames, np.array(index, int),
                       np.array(argmax_real, bool), np.array(p_real, float), boxes)


def error_rates(real: VideoScores, fake: VideoScores, rule: str) -> dict[str, float]:
    def called(v: VideoScores) -> np.ndarray:
        return v.argmax_real if rule == "argmax" else v.p_real >= 0.5

    apcer = float(called(fake)[fake.attack_mask()].mean())
    bpcer = float(1.0 - called(real)[real.attack_mask()].mean())
    return {"apcer": apcer, "bpcer": bpcer, "acer": (apcer + bpcer) / 2}


def ms_per_face(path: Path, detector, clf: MiniFASNetClassifier, repeats: int = 5,
                limit: int = 100) -> float:
    """Median over ``repeats`` runs of the mean CPU ms of one ``predict_real_frame`` call per face.

    CPU time (``time.process_time``) of this process pinned to one core with one OpenCV
    thread: other jobs on a shared machine do not inflate it as they do wall time.
    """
    cap = cv2.VideoCapture(str(path))
    items = []
    while len(items) < limit:
        ok, frame = cap.read()
        if not ok:
            break
        faces = detector.detect(frame)
        best = largest_face(faces)
        if best is not None:
            items.append((frame, faces.xyxy[best : best + 1]))
    cap.release()
    for frame, box in items:  # warm-up: cv2.dnn's first forwards allocate
        clf.predict_real_frame(frame, box)
    runs = []
    for _ in range(repeats):
        t0 = time.process_time()
        for frame, box in items:
            clf.predict_real_frame(frame, box)
        runs.append(1000 * (time.process_time() - t0) / len(items))
    return statistics.median(runs)


def fused_runs(root: Path) -> list[dict]:
    from livetrack.apps.liveness import run_liveness

    rows = []
    for person, video, truth in VIDEOS:
        s = run_liveness(str(root / video), "minifasnet", None)
        tracks = ", ".join(f"#{t['track_id']} {t['label']} ({t['frames']} fr)"
                           for t in s.tracks if t["frames"] >= 10)
        rows.append({"person": person, "video": video, "truth": truth, "verdict": s.verdict,
                     "tracks": tracks, "fps": s.fps})
    return rows


def _pct(v: float) -> str:
    return f"{100 * v:.1f} %"


def format_tables(scores: list[VideoScores], rates: dict[str, dict[str, dict[str, float]]],
                  speed: dict[str, float], fused: list[dict] | None) -> str:
    out = [
        "MiniFASNet (`--model minifasnet`: MiniVision's pretrained MiniFASNetV2 + MiniFASNetV1SE, "
        "fed the frame around each YuNet box), per frame, largest face, on the videos of two "
        "people it never saw; nothing fitted or tuned on them. Regenerate: "
        "`python benchmarks/minifasnet_table.py --write-readme`.",
        "",
        "| person | video | frames with a face | called real (argmax) | called real (P ≥ 0.5) "
        "| mean P(real) |",
        "|---|---|---:|---:|---:|---:|",
    ]
    for v in scores:
        rows = [(f"`{v.video}`", np.ones(len(v.index), bool))]
        if v.video == "videos_b/fake.mp4":
            rows.append((f"`{v.video}`, frames {FAKE_B_FIRST_ATTACK_FRAME}- (the attack alone)",
                         v.attack_mask()))
        for name, mask in rows:
            out.append(f"| {v.person} | {name} | {int(mask.sum())} of {v.frames} | "
                       f"{v.argmax_real[mask].mean():.2f} | {(v.p_real[mask] >= 0.5).mean():.2f} | "
                       f"{v.p_real[mask].mean():.2f} |")
    out += [
        "",
        "| person | decision | APCER | BPCER | ACER |",
        "|---|---|---:|---:|---:|",
    ]
    for person, by_rule in rates.items():
        for rule, r in by_rule.items():
            label = "argmax of the summed softmaxes" if rule == "argmax" else "P(real) ≥ 0.5"
            out.append(f"| {person} | {label} | {_pct(r['apcer'])} | {_pct(r['bpcer'])} | "
                       f"{_pct(r['acer'])} |")
    out += [
        "",
        f"Speed, CPU time on one core of {cpu_name()}, OpenCV {cv2.__version__}, one face "
        "per call, median of 5 runs: "
        + ", ".join(f"{name} {ms:.2f} ms per face" for name, ms in speed.items()) + ".",
    ]
    if fused:
        out += [
            "",
            "`livetrack liveness run VIDEO --model minifasnet` (scores fused with the motion "
            "cues per face track):",
            "",
            "| person | video | verdict | right | face tracks (>= 10 frames) | fps |",
            "|---|---|---|:-:|---|---:|",
        ]
        for r in fused:
            right = "yes" if r["verdict"] == r["truth"] else "**no**"
            out.append(f"| {r['person']} | `{r['video']}` | {r['verdict']} | {right} | "
                       f"{r['tracks']} | {r['fps']:.1f} |")
    return "\n".join(out)


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--write-readme", action="store_true",
                    help="replace the minifasnet-table section of README.md")
    ap.add_argument("--fused", action="store_true",
                    help="also run `liveness run --model minifasnet` on the four videos")
    args = ap.parse_args(argv)
    root = shared_data_dir() / "liveness"
    missing = [v for _, v, _ in VIDEOS if not (root / v).is_file()]
    if missing:
        raise SystemExit(f"liveness videos {missing} not found under {root}; set LIVETRACK_DATA")
    with one_core():
        detector = build_face_detector("yunet")
        pair = MiniFASNetClassifier()
        scores = []
        for person, video, truth in VIDEOS:
            t0 = time.perf_counter()
            scores.append(score_video(root / video, person, video, truth, detector, pair))
            print(f"  {video}: {len(scores[-1].index)} faces in {time.perf_counter() - t0:.1f} s",
                  file=sys.stderr)
        rates = {}
        for person in ("B", "T"):
            real, fake = (v for v in scores if v.person == person)
            rates[person] = {rule: error_rates(real, fake, rule) for rule in ("argmax", "p05")}
        speed = {"pair": ms_per_face(root / VIDEOS[0][1], detector, pair)}
        for name in MODELS:
            speed[name] = ms_per_face(root / VIDEOS[0][1], detector,
                                      MiniFASNetClassifier(models=[name]))
        fused = fused_runs(root) if args.fused else None
    table = format_tables(scores, rates, speed, fused)
    print(table)
    if args.write_readme:
        write_readme_section("minifasnet-table", table)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
