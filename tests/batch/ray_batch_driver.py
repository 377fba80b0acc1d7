"""The driver the Ray batch tests run inside the loopback-only two-node cluster.

``python ray_batch_driver.py OUT CLIP...`` runs, against ``$RAY_ADDRESS``:

1. ``run_batch`` of the clips on the cluster into ``OUT/plain``;
2. the same into ``OUT/killed`` while SIGKILLing the worker process of the first task
   that reports progress (Ray retries it);
3. a 900-frame synthetic scene cut into 3 segments into ``OUT/cut``;

and writes what it saw to ``OUT/result.json`` (the tests compare the outputs with local
runs made outside the namespace).
"""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
from pathlib import Path

from livetrack.batch import run_batch

LONG = "synth:n_frames=900,n_objects=8,seed=2"


def _kill_one_task_worker() -> list[int]:
    """SIGKILL one Ray worker that is running ``run_task`` (its process title says so)."""
    found = subprocess.run(["pgrep", "-f", "ray::run_task"], capture_output=True, text=True)
    pids = [int(p) for p in found.stdout.split()]
    if pids:
        os.kill(pids[0], signal.SIGKILL)
    return pids[:1]


def main() -> None:
    out, clips = Path(sys.argv[1]), sys.argv[2:]
    address = os.environ["RAY_ADDRESS"]
    result: dict = {}
    s = run_batch(clips, out / "plain", ray=address, progress=False)
    result["plain"] = {"status": [f.status for f in s.files], "hosts": [f.hosts for f in s.files],
                       "executor": s.executor, "workers": s.workers}
    killed: list[int] = []

    def kill_once(key: str, frames: int) -> None:
        if not killed:
            killed.extend(_kill_one_task_worker() or [-1])

    s = run_batch(clips, out / "killed", ray=address, progress=False, on_progress=kill_once)
    result["killed"] = {"status": [f.status for f in s.files], "pids": killed,
                        "errors": [f.error for f in s.files]}
    s = run_batch([LONG], out / "cut", ray=address, progress=False, segment_frames=300,
                  warmup=100)
    result["cut"] = {"status": [f.status for f in s.files], "segments": s.files[0].segments,
                     "hosts": s.files[0].hosts, "name": s.files[0].name}
    (out / "result.json").write_text(json.dumps(result))


if __name__ == "__main__":
    main()
