"""Render the README picture: three annotated frames of ``livetrack demo`` side by side.

Usage: ``python benchmarks/demo_strip.py [DEMO_OUT_DIR] [OUT.png]`` (runs the demo first
when DEMO_OUT_DIR has no ``street/annotated.mp4``).
"""

from __future__ import annotations

import sys
from pathlib import Path

import cv2

from livetrack.apps.demo import run_demo


def main() -> int:
    demo = Path(sys.argv[1] if len(sys.argv) > 1 else "livetrack_demo")
    out = Path(sys.argv[2] if len(sys.argv) > 2 else "docs/demo.png")
    video = demo / "street" / "annotated.mp4"
    if not video.exists():
        run_demo(demo, progress=False)
    cap = cv2.VideoCapture(str(video))
    # car_b speeding past the gate, the walker on the counting line, the bag just left
    wanted, frames, i = {60, 148, 262}, [], 0
    while len(frames) < len(wanted):
        ok, image = cap.read()
        if not ok:
            break
        if i in wanted:
            frames.append(image)
        i += 1
    out.parent.mkdir(parents=True, exist_ok=True)
    cv2.imwrite(str(out), cv2.hconcat(frames))
    print(out)
    return 0


if __name__ == "__main__":
    sys.exit(main())
