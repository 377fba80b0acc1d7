"""``livetrack batch --ray`` on a real two-node Ray cluster in a loopback-only namespace.

One cluster run (``ray_batch_driver.py``) makes three batches; the tests compare each with
runs made here without Ray: the same files give byte-identical outputs and store rows, a
worker killed mid-task is retried with nothing lost or stored twice, and a cut file keeps
the ids of the uncut run.
"""

from __future__ import annotations

import json
import sys
from pathlib import Path

import numpy as np
import pytest

sys.path.insert(0, str(Path(__file__).resolve().parent))  # tests/ has no packages

from ray_netns import ray_cluster_available  # noqa: E402,I001

from livetrack.batch import run_batch  # noqa: E402
from livetrack.batch.stitch import parse_rows  # noqa: E402
from livetrack.store import open_store  # noqa: E402

_OK, _WHY = ray_cluster_available()
pytestmark = pytest.mark.skipif(not _OK, reason=_WHY)

@pytest.fixture(scope="module")
def clips(ray_batch_clips: list[str]) -> list[str]:
    return ray_batch_clips


@pytest.fixture(scope="module")
def cluster_run(ray_driver_out) -> tuple[Path, dict]:
    """The batches ``ray_batch_driver.py`` made of ``clips`` on the session's cluster."""
    out = ray_driver_out("batch")
    return out, json.loads((out / "result.json").read_text())


@pytest.fixture(scope="module")
def local_run(clips, tmp_path_factory) -> Path:
    out = tmp_path_factory.mktemp("local-batch")
    s = run_batch(clips, out, workers=2, progress=False)
    assert [f.status for f in s.files] == ["done"] * 3
    return out


def _names(folder: Path) -> list[str]:
    return [f["name"] for f in json.loads((folder / "batch.json").read_text())["files"]]


def _assert_same(a: Path, b: Path) -> None:
    names = _names(a)
    assert names == _names(b)
    for name in names:
        for f in ("tracks.txt", "events.jsonl"):
            assert (a / name / f).read_bytes() == (b / name / f).read_bytes(), (name, f)
    stores = []
    for folder in (a, b):
        store = open_store(folder / "events.sqlite", create=False)
        try:
            stores.append(sorted((r.camera, r.kind, r.phase, r.track_id, r.frame)
                                 for r in store.events(limit=None)))
        finally:
            store.close()
    assert stores[0] == stores[1] and stores[0]


def test_cluster_batch_equals_the_local_one(cluster_run, local_run) -> None:
    out, result = cluster_run
    assert result["plain"]["status"] == ["done"] * 3
    assert result["plain"]["executor"] == "ray" and result["plain"]["workers"] == 2
    nodes = {h.split("/")[1] for hosts in result["plain"]["hosts"] for h in hosts}
    assert len(nodes) == 2  # both nodes did work
    assert all(h.startswith("127.0.0.1/") for hosts in result["plain"]["hosts"] for h in hosts)
    _assert_same(out / "plain", local_run)


def test_killed_worker_is_retried_by_ray(cluster_run, local_run) -> None:
    out, result = cluster_run
    assert result["killed"]["pids"] and result["killed"]["pids"][0] > 0
    assert result["killed"]["status"] == ["done"] * 3, result["killed"]["errors"]
    _assert_same(out / "killed", local_run)


def test_cut_file_on_the_cluster_keeps_the_uncut_ids(cluster_run, tmp_path: Path) -> None:
    from livetrack.eval.mot import evaluate_mot

    out, result = cluster_run
    assert result["cut"]["status"] == ["done"] and result["cut"]["segments"] == 3
    name = result["cut"]["name"]
    whole = tmp_path / "whole"
    run_batch(["synth:n_frames=900,n_objects=8,seed=2"], whole, workers=1,
              segment_frames=None, progress=False)
    a = parse_rows((whole / name / "tracks.txt").read_text())
    gt = np.c_[a[:, :6], np.ones(len(a)), -np.ones((len(a), 3))]
    np.savetxt(tmp_path / "gt.txt", gt, delimiter=",", fmt="%g")
    r = evaluate_mot(tmp_path / "gt.txt", out / "cut" / name / "tracks.txt", (640, 480))
    assert r["idf1"] >= 99.0 and r["idsw"] <= 1, r  # tolerance: see test_archive.py
    kinds = [sorted(json.loads(x)["kind"] for x in (p / name / "events.jsonl").read_text()
                    .splitlines()) for p in (whole, out / "cut")]
    assert kinds[0] == kinds[1]
