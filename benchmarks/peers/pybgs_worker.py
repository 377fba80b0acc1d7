"""Run one BGSLibrary algorithm over a CDnet sequence inside the pybgs virtualenv.

Usage: python pybgs_worker.py SEQ_DIR ALGORITHM LAST_FRAME FIRST_SAVED OUT.npy

Writes the masks of frames FIRST_SAVED..LAST_FRAME (1-based) into OUT.npy and
prints one JSON line with the fps of ``apply`` alone.  Images are read with
Pillow so this process loads only BGSLibrary's OpenCV.
"""

import json
import sys
import time
from pathlib import Path

import numpy as np
import pybgs
from PIL import Image


def main() -> None:
    seq_dir, algorithm, last, first_saved, out = sys.argv[1:6]
    last, first_saved = int(last), int(first_saved)
    algo = getattr(pybgs, algorithm)()
    first = np.asarray(Image.open(Path(seq_dir) / "input" / "in000001.jpg"))
    masks = np.lib.format.open_memmap(out, mode="w+", dtype=np.uint8, shape=(last - first_saved + 1, *first.shape[:2]))
    elapsed = 0.0
    for k in range(1, last + 1):
        rgb = np.asarray(Image.open(Path(seq_dir) / "input" / f"in{k:06d}.jpg").convert("RGB"))
        bgr = np.ascontiguousarray(rgb[:, :, ::-1])
        t0 = time.perf_counter()
        mask = algo.apply(bgr)
        elapsed += time.perf_counter() - t0
        if k >= first_saved:
            if mask.ndim == 3:
                mask = mask.max(axis=2)
            masks[k - first_saved] = mask
    masks.flush()
    print("PYBGS_RESULT " + json.dumps({"fps": last / elapsed, "frames": last}), flush=True)


if __name__ == "__main__":
    main()
