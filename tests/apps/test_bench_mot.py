"""Tests of ``livetrack bench mot`` (livetrack.apps.bench_mot): workloads and the row format."""

from __future__ import annotations

import argparse
import json

import numpy as np
import pytest

from livetrack.apps import bench_mot
from livetrack.apps.bench_mot import (
    command,
    mot15_workloads,
    run_mot_bench,
    save_workloads,
    synthetic_workload,
)
from livetrack.cli.arguments import add_bench_mot_arguments as add_arguments
from livetrack.errors import ConfigError


def test_synthetic_workload_is_seeded_and_has_misses_and_clutter():
    a = synthetic_workload(frames=200, seed=3)
    b = synthetic_workload(frames=200, seed=3)
    assert len(a) == 200 and all(np.array_equal(x, y) for x, y in zip(a, b, strict=True))
    assert not all(
        np.array_equal(x, y) for x, y in zip(a, synthetic_workload(frames=200, seed=4), strict=True)
    )
    counts = np.array([len(f) for f in a])
    # 20 objects, 10 % missed, Poisson(1) false positives: about 19 per frame, not constant.
    assert 18.0 < counts.mean() < 20.0 and counts.min() < 20 < counts.max()
    boxes = np.vstack(a)
    assert (
        boxes.shape[1] == 5
        and (boxes[:, 2] > boxes[:, 0]).all()
        and (boxes[:, 3] > boxes[:, 1]).all()
    )
    assert boxes[:, 4].min() >= 0.3 and boxes[:, 4].max() <= 1.0


def test_save_workloads_layout(tmp_path):
    frames = synthetic_workload(frames=5, seed=1)
    data = np.load(save_workloads(tmp_path / "w.npz", {"syn": frames}))
    off = data["syn.offsets"]
    assert len(off) == 6
    for k, f in enumerate(frames):
        np.testing.assert_array_equal(data["syn.boxes"][off[k] : off[k + 1]], f)


def test_mot15_workloads_every_frame(shared_data):
    w = mot15_workloads(shared_data / "mot" / "mot15")
    if "TUD-Campus" not in w:
        pytest.skip("MOT15 detections absent")
    assert len(w["TUD-Campus"]) == 71 and sum(len(f) for f in w["TUD-Campus"]) == 321
    assert mot15_workloads(shared_data / "nowhere") == {}


def test_run_rows_and_ratio(monkeypatch):
    monkeypatch.setattr(bench_mot, "norfair_python", lambda: None)  # the venv is optional
    rows = run_mot_bench(
        repeats=1, workloads=["synthetic"], peers=["motpy", "norfair"], synthetic_frames=40
    )
    assert [r["workload"] for r in rows] == ["synthetic-20"]
    r = rows[0]
    assert r["frames"] == 40 and r["livetrack_ups"] > 0
    assert r["norfair_ups"] is None and "setup_norfair.sh" in r["note"]
    if r["motpy_ups"] is not None:
        # the ratio is of the unrounded rates, rounded to 2 places; the rates are rounded too
        assert r["ratio_to_motpy"] == pytest.approx(r["livetrack_ups"] / r["motpy_ups"], rel=0.01)
    text = bench_mot.format_table(rows)
    assert "synthetic-20" in text and "x motpy" in text


def test_norfair_worker_when_available():
    if bench_mot.norfair_python() is None:
        pytest.skip("norfair venv absent; run benchmarks/peers/setup_norfair.sh")
    res = bench_mot.time_norfair({"syn": synthetic_workload(frames=30)}, repeats=1)
    assert res is not None and res["results"]["syn"]["ups"] > 0 and res["numpy"].startswith("1.")


def test_command_json_and_errors(capsys, monkeypatch):
    monkeypatch.setattr(bench_mot, "norfair_python", lambda: None)
    p = argparse.ArgumentParser()
    add_arguments(p)
    assert (
        command(
            p.parse_args(
                [
                    "--workloads",
                    "synthetic",
                    "--peers",
                    "none",
                    "--repeats",
                    "1",
                    "--frames",
                    "20",
                    "--json",
                ]
            )
        )
        == 0
    )
    rec = json.loads(capsys.readouterr().out.strip())
    assert rec["workload"] == "synthetic-20" and rec["motpy_ups"] is None
    with pytest.raises(ConfigError, match="unknown workload"):
        run_mot_bench(repeats=1, workloads=["video"])
    with pytest.raises(ConfigError, match="unknown peer"):
        run_mot_bench(repeats=1, workloads=["synthetic"], peers=["sort"])
    with pytest.raises(ConfigError, match="repeats"):
        run_mot_bench(repeats=0)
