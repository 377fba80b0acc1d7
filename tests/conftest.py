"""Shared fixtures: the real-data folder (skips with a reason when absent)."""

from __future__ import annotations

from pathlib import Path

import pytest

from livetrack.paths import DATA_ENV, shared_data_dir


@pytest.fixture(scope="session")
def shared_data() -> Path:
    """The shared benchmark data folder, or skip with the reason."""
    root = shared_data_dir()
    if not root.is_dir():
        pytest.skip(f"shared data folder {root} is absent; set {DATA_ENV} to its path")
    return root


@pytest.fixture(scope="session")
def highway_dir(shared_data: Path) -> Path:
    """CDnet 2014 baseline/highway sequence."""
    path = shared_data / "cdnet2014" / "baseline" / "highway"
    if not (path / "input").is_dir():
        pytest.skip(f"CDnet highway not found under {path}")
    return path


@pytest.fixture(scope="session")
def crops_a(shared_data: Path):
    """The liveness face crops of one person (``liveness/crops_a``), read once per session."""
    from livetrack.liveness.dataset import load_crops

    folder = shared_data / "liveness" / "crops_a"
    if not folder.is_dir():
        pytest.skip(f"liveness crops not found under {folder}")
    return load_crops(folder)
