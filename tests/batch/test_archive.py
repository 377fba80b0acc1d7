"""``run_batch`` with local worker processes: outputs identical to ``livetrack run`` per file,
one store without duplicates, resumable, a bad file reported without stopping the others,
a killed worker retried, and a cut file stitched like the uncut one."""

from __future__ import annotations

import json
import multiprocessing as mp
import os
import signal
from collections import Counter
from pathlib import Path

import numpy as np
import pytest

from livetrack.apps.run import run_track
from livetrack.batch import find_inputs, run_batch
from livetrack.batch.executors import LocalExecutor
from livetrack.batch.stitch import parse_rows
from livetrack.errors import ConfigError
from livetrack.store import open_store

# short clips: a few seconds each on this machine's 2 cores
SYNTH = ["synth:n_frames=120,n_objects=4,seed=11", "synth:n_frames=150,n_objects=5,seed=12"]


@pytest.fixture(scope="module")
def clips(shared_data: Path) -> list[str]:
    return [*SYNTH, str(shared_data / "videos" / "bgslibrary_video.avi")]


@pytest.fixture(scope="module")
def reference(clips: list[str], tmp_path_factory: pytest.TempPathFactory) -> dict[str, Path]:
    """``livetrack run`` on each clip alone (no store, no video)."""
    out = {}
    for item in find_inputs(clips):
        folder = tmp_path_factory.mktemp("ref") / item.name
        run_track(item.source, out_dir=folder, progress=False, video=False, store=False)
        out[item.name] = folder
    return out


def _same_outputs(batch_dir: Path, reference: dict[str, Path]) -> None:
    for name, ref in reference.items():
        for f in ("tracks.txt", "events.jsonl"):
            assert (batch_dir / name / f).read_bytes() == (ref / f).read_bytes(), (name, f)


def _stored(db: Path) -> dict[str, int]:
    store = open_store(db, create=False)
    try:
        return {cam: len(store.events(camera=cam, limit=None)) for cam in store.cameras()}
    finally:
        store.close()


def _logged(folder: Path) -> int:
    return len((folder / "events.jsonl").read_text().splitlines())


def test_two_workers_give_the_outputs_of_run(clips, reference, tmp_path: Path) -> None:
    out = tmp_path / "batch"
    s = run_batch(clips, out, workers=2, progress=False)
    assert [f.status for f in s.files] == ["done"] * 3
    _same_outputs(out, reference)
    # one store, each file's events under its own camera, none twice
    assert _stored(out / "events.sqlite") == {n: _logged(r) for n, r in reference.items()}
    summary = json.loads((out / reference_name(reference, 2) / "summary.json").read_text())
    assert summary["frames"] == 374 and summary["batch"]["settings"]
    table = json.loads((out / "batch.json").read_text())
    assert [f["name"] for f in table["files"]] == list(reference)


def reference_name(reference: dict[str, Path], i: int) -> str:
    return list(reference)[i]


def test_rerun_skips_complete_files_and_redoes_the_rest(clips, reference, tmp_path: Path) -> None:
    out = tmp_path / "batch"
    run_batch(SYNTH, out, workers=1, progress=False)
    first, second = (out / n / "tracks.txt" for n in list(reference)[:2])
    stamp = first.stat().st_mtime_ns
    (out / list(reference)[1] / "summary.json").unlink()  # as if killed before its summary
    s = run_batch(SYNTH, out, workers=1, progress=False)
    assert [f.status for f in s.files] == ["skipped", "done"]
    assert first.stat().st_mtime_ns == stamp  # not rewritten
    assert second.read_bytes() == (reference[list(reference)[1]] / "tracks.txt").read_bytes()
    # redone files store nothing twice
    assert _stored(out / "events.sqlite") == {n: _logged(reference[n]) for n in list(reference)[:2]}
    s = run_batch(SYNTH, out, workers=1, progress=False, detector="mog2")  # other settings
    assert [f.status for f in s.files] == ["done", "done"]


def test_bad_file_is_reported_and_the_others_finish(clips, reference, tmp_path: Path) -> None:
    bad = tmp_path / "broken.mp4"
    bad.write_bytes(b"\x00\x00\x00\x18ftypmp42" + os.urandom(2000))
    out = tmp_path / "batch"
    s = run_batch([SYNTH[0], str(bad)], out, workers=2, progress=False)
    assert [f.status for f in s.files] == ["done", "failed"]
    (failed,) = s.failed
    assert str(bad) in failed.error and "\n" not in failed.error
    assert not (out / "broken").exists()
    assert "failed: broken:" in s.table()
    _same_outputs(out, {list(reference)[0]: reference[list(reference)[0]]})


def _kill_workers() -> int:
    """SIGKILL this process's pool workers (not the manager that carries progress)."""
    n = 0
    for child in mp.active_children():
        if child.name.startswith(("ForkServerProcess", "SpawnProcess")):
            os.kill(child.pid, signal.SIGKILL)
            n += 1
    return n


def test_killed_worker_is_retried_nothing_lost_or_twice(clips, reference, tmp_path: Path) -> None:
    out = tmp_path / "batch"
    killed = []

    def kill_once(key: str, frames: int) -> None:
        if not killed:  # the first progress report: both tasks are mid-way
            killed.append(_kill_workers())

    ex = LocalExecutor(2)
    s = run_batch(SYNTH, out, executor=ex, progress=False, on_progress=kill_once)
    assert killed and killed[0] >= 1
    assert ex.restarts == 1
    assert [f.status for f in s.files] == ["done", "done"]
    _same_outputs(out, {n: reference[n] for n in list(reference)[:2]})
    assert _stored(out / "events.sqlite") == {n: _logged(reference[n]) for n in list(reference)[:2]}


SITE = """
[[camera]]
id = "synthetic"
source = "synth"

[[camera.line]]
name = "middle"
a = [160.0, 239.0]
b = [160.0, 0.0]
directions = ["left_to_right", "right_to_left"]

[[camera.zone]]
name = "left"
polygon = [[0.0, 0.0], [0.4, 0.0], [0.4, 1.0], [0.0, 1.0]]
units = "fractions"
"""


def _counts(folder: Path) -> Counter:
    events = [json.loads(x) for x in (folder / "events.jsonl").read_text().splitlines()]
    return Counter((e["kind"], e["phase"], e["data"].get("direction", e["data"].get("zone", "")))
                   for e in events)


def test_cut_file_keeps_the_ids_and_counts_of_the_uncut_run(tmp_path: Path) -> None:
    """A 900-frame scene with a counting line and a zone, cut into 3 segments (warm-up 100),
    against the uncut run.

    Tolerance: the identities agree (IDF1 >= 99 %, at most 1 switch) and the events per
    kind, phase and line direction or zone are equal.  While this module was written:
    IDF1 100 / 99.9 / 100 on seeds 1, 2, 5 of a 1500-frame 10-object scene, and equal
    counts (6 line crossings each) on seeds 2, 3, 4 of this one.
    """
    from livetrack.eval.mot import evaluate_mot

    site = tmp_path / "site.toml"
    site.write_text(SITE)
    spec = "synth:n_frames=900,n_objects=8,seed=2"
    whole = run_batch([spec], tmp_path / "whole", config=site, workers=1, segment_frames=None,
                      progress=False)
    cut = run_batch([spec], tmp_path / "cut", config=site, workers=2, segment_frames=300,
                    warmup=100, progress=False)
    assert cut.files[0].segments == 3
    name = whole.files[0].name
    a = parse_rows((tmp_path / "whole" / name / "tracks.txt").read_text())
    gt = np.c_[a[:, :6], np.ones(len(a)), -np.ones((len(a), 3))]
    np.savetxt(tmp_path / "gt.txt", gt, delimiter=",", fmt="%g")
    r = evaluate_mot(tmp_path / "gt.txt", tmp_path / "cut" / name / "tracks.txt", (320, 240))
    assert r["idf1"] >= 99.0 and r["idsw"] <= 1, r
    summary = json.loads((tmp_path / "cut" / name / "summary.json").read_text())
    assert len(summary["segments"]) == 3 and summary["frames"] == 900
    counts = _counts(tmp_path / "whole" / name)
    assert counts == _counts(tmp_path / "cut" / name)
    assert sum(v for k, v in counts.items() if k[0] == "line_cross") >= 4  # the line counts


def test_a_bad_analytics_table_fails_before_any_work(tmp_path: Path) -> None:
    site = tmp_path / "site.toml"
    site.write_text(SITE.replace('"fractions"', '"fraction"'))
    with pytest.raises(ConfigError, match="units 'fraction'"):
        run_batch(SYNTH, tmp_path / "out", config=site, workers=1, progress=False)
    assert not (tmp_path / "out").exists()
