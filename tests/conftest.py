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


@pytest.fixture(scope="session")
def postgres_server():
    """A throwaway PostgreSQL server on 127.0.0.1 for the session, or skip with the reason.

    Debian's ``postgresql`` package provides the binaries (``.ci/run`` installs it);
    as root the server runs as an unprivileged user (see ``livetrack.store.throwaway``).
    """
    from livetrack.store.throwaway import ThrowawayPostgres, missing_reason

    reason = missing_reason()
    if reason is not None:
        pytest.skip(reason)
    server = ThrowawayPostgres(fast=True)
    try:
        yield server
    finally:
        server.close()


_databases = iter(range(1, 1 << 30))


@pytest.fixture
def postgres_url(postgres_server) -> str:
    """The URL of a fresh, empty database on the session's PostgreSQL server (dropped after)."""
    name = f"test_{next(_databases)}"
    url = postgres_server.create_database(name)
    yield url
    postgres_server.drop_database(name)
