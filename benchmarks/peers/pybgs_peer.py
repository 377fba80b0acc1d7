"""BGSLibrary (pybgs) peers for the motion benchmarks, run in their own virtualenv.

``benchmarks/peers/setup_pybgs.sh`` builds it.  Each algorithm runs in a
subprocess pinned to one core (``taskset -c 0``); its masks are scored here with
livetrack's own CDnet counting so both sides use one protocol.
"""

from __future__ import annotations

import json
import os
import shutil
import subprocess
import tempfile
from pathlib import Path

import numpy as np

from livetrack.eval.cdnet import CdnetResult, confusion_counts
from livetrack.io.cdnet import read_cdnet_sequence

HERE = Path(__file__).resolve().parent
VENV = Path(os.environ.get("PYBGS_VENV", HERE.parent / ".peers" / "pybgs"))


def pybgs_python() -> Path | None:
    """The pybgs virtualenv's interpreter, or None when it is not built."""
    py = VENV / "bin" / "python"
    if not py.exists():
        return None
    ok = subprocess.run([str(py), "-c", "import pybgs"], capture_output=True).returncode == 0
    return py if ok else None


def run_pybgs_cdnet(seq_dir: str | Path, algorithm: str, max_frames: int | None = None) -> CdnetResult:
    """Score BGSLibrary ``algorithm`` (e.g. ``"SuBSENSE"``) on a CDnet sequence."""
    py = pybgs_python()
    if py is None:
        raise RuntimeError(f"pybgs is not built in {VENV}; run benchmarks/peers/setup_pybgs.sh")
    seq = read_cdnet_sequence(seq_dir)
    last = seq.roi_last if max_frames is None else min(seq.roi_last, max_frames)
    cmd = [str(py), str(HERE / "pybgs_worker.py"), str(seq.root), algorithm, str(last), str(seq.roi_first)]
    if shutil.which("taskset"):
        cmd = ["taskset", "-c", "0", *cmd]
    env = dict(os.environ, OMP_NUM_THREADS="1", OPENBLAS_NUM_THREADS="1")
    with tempfile.TemporaryDirectory() as tmp:
        out = Path(tmp) / "masks.npy"
        proc = subprocess.run([*cmd, str(out)], capture_output=True, text=True, env=env, check=True)
        line = next(x for x in proc.stdout.splitlines() if x.startswith("PYBGS_RESULT "))
        info = json.loads(line.split(" ", 1)[1])
        masks = np.load(out, mmap_mode="r")
        tp = fp = fn = tn = 0
        for i, k in enumerate(range(seq.roi_first, last + 1)):
            a, b, c, d = confusion_counts(np.asarray(masks[i]), seq.read_groundtruth(k))
            tp, fp, fn, tn = tp + a, fp + b, fn + c, tn + d
    return CdnetResult(seq.name, f"bgslibrary-{algorithm}", tp, fp, fn, tn, float(info["fps"]))
