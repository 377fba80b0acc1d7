"""Tests of livetrack.apps.bench_pipeline: the rows are complete and consistent (no timing floors)."""

from __future__ import annotations

import pytest

from livetrack.apps import bench_pipeline as bp
from livetrack.cli import main
from livetrack.errors import ConfigError


def test_rows_have_every_variant_and_ratios_to_decode(tmp_path):
    rows = bp.run_pipeline_bench([(320, 180)], frames=12, repeats=1, detect_height=90,
                                 workdir=tmp_path, progress=False)
    (row,) = rows
    assert row["size"] == "320x180" and row["frames"] == 12 and row["decode_fps"] > 0
    for name, _, _ in bp.VARIANTS:
        v = row[name]
        assert v["fps"] > 0 and v["ratio"] == pytest.approx(v["fps"] / row["decode_fps"], abs=2e-3)
        assert v["detect_ms"] > 0
    assert (tmp_path / "bench_320x180_12.mp4").is_file()  # the clip is kept in --workdir
    table = bp.format_table(rows)
    assert table.splitlines()[0].startswith("| size | decode fps |") and "320x180" in table


def test_bad_counts_are_one_line_errors(tmp_path):
    with pytest.raises(ConfigError, match="--frames 3"):
        bp.run_pipeline_bench([(320, 180)], frames=3, workdir=tmp_path, progress=False)
    with pytest.raises(ConfigError, match="--repeats 0"):
        bp.run_pipeline_bench([(320, 180)], repeats=0, workdir=tmp_path, progress=False)


def test_cli_json(tmp_path, capsys):
    assert main(["bench", "pipeline", "--sizes", "160x90", "--frames", "10", "--repeats", "1",
                 "--detect-height", "45", "--workdir", str(tmp_path), "--json", "--quiet"]) == 0
    assert '"size": "160x90"' in capsys.readouterr().out
