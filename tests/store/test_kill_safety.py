"""A pipeline writing to the event store is killed with SIGKILL: nothing committed is lost.

The child process runs ``Pipeline`` on a synthetic source with a :class:`StoreSink`
committing every 20 ms and logs the sink's committed count after each commit.
After a few commits the parent kills it.  The database must then open, pass
SQLite's integrity check, and hold exactly the events of whole frames 0..k, with
at least every event the child reported committed; re-running the job into the
same database must add each missing event once and no duplicate.
"""

from __future__ import annotations

import os
import signal
import sqlite3
import subprocess
import sys
import time
from pathlib import Path

import livetrack
from livetrack.store import open_store

SRC = Path(livetrack.__file__).resolve().parents[1]
PER_FRAME = 3

CHILD = f"""
import sys
from livetrack.io.sources import open_source
from livetrack.pipeline import Pipeline
from livetrack.store import StoreSink
from livetrack.types import Event

target, log_path, n_frames = sys.argv[1], sys.argv[2], int(sys.argv[3])


def crossings(result):
    f = result.frame
    return [Event("line_cross", f.index, f.timestamp, k,
                  {{"line": "gate", "direction": "in", "class_id": k,
                    "box": [f.index, k, f.index + 10, k + 10]}})
            for k in range({PER_FRAME})]


log = open(log_path, "a")


def logged(committed):
    log.write(f"{{committed}}\\n")
    log.flush()


with open_source(f"synth:n_frames={{n_frames}},width=32,height=32,n_objects=0") as src:
    sink = StoreSink(target, camera="cam", commit_interval=0.02, on_commit=logged)
    Pipeline(src, None, None, [crossings], [sink]).run()
print("finished", sink.committed)
"""


def _child(script: Path, target: str, log: Path, n_frames: int) -> subprocess.Popen:
    env = dict(os.environ, PYTHONPATH=os.pathsep.join([str(SRC), os.environ.get("PYTHONPATH", "")]))
    return subprocess.Popen([sys.executable, str(script), target, str(log), str(n_frames)],
                            env=env, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)


def _logged(log: Path) -> list[int]:
    if not log.exists():
        return []
    return [int(x) for x in log.read_text().split("\n")[:-1]]  # whole lines only


def test_sigkill_mid_run_loses_nothing_committed_and_a_rerun_adds_no_duplicate(
        store_target, tmp_path):
    script = tmp_path / "job.py"
    script.write_text(CHILD)
    log = tmp_path / "commits.log"
    proc = _child(script, store_target, log, 1_000_000)
    try:
        while len(_logged(log)) < 5:  # a child that stops committing ends, and fails here
            assert proc.poll() is None, proc.communicate()
            time.sleep(0.01)
        os.kill(proc.pid, signal.SIGKILL)
    finally:
        if proc.poll() is None:
            proc.kill()
        proc.communicate()
    assert proc.returncode == -signal.SIGKILL
    last_logged = _logged(log)[-1]

    if not store_target.startswith("postgresql"):  # PostgreSQL: the rows below are the check
        with sqlite3.connect(store_target) as conn:
            assert conn.execute("PRAGMA integrity_check").fetchall() == [("ok",)]
    with open_store(store_target, create=False) as store:
        rows = store.events()
    n = len(rows)
    assert n >= last_logged > 0  # every reported commit is there (a later one may be too)
    assert n % PER_FRAME == 0  # commits hold whole frames
    frames = n // PER_FRAME
    assert sorted((r.frame, r.track_id) for r in rows) == [
        (f, k) for f in range(frames) for k in range(PER_FRAME)]

    # the same job again, to the end, a bit longer than what was stored
    total = frames + 20
    log.unlink()
    proc = _child(script, store_target, log, total)
    out, err = proc.communicate(timeout=300)
    assert proc.returncode == 0, err
    assert out.split() == ["finished", str(total * PER_FRAME)]  # every event went through
    with open_store(store_target, create=False) as store:
        rows = store.events()
        assert len(rows) == total * PER_FRAME  # the first frames were not stored twice
        assert sorted((r.frame, r.track_id) for r in rows) == [
            (f, k) for f in range(total) for k in range(PER_FRAME)]
        assert sum(b.count for b in store.counts("day", class_id=0)) == total
