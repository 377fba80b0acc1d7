"""Fixtures of the event store tests: every case runs on SQLite and on PostgreSQL."""

from __future__ import annotations

import pytest


@pytest.fixture(params=["sqlite", "postgresql"])
def store_target(request, tmp_path) -> str:
    """A store location that does not exist yet: a SQLite file, or a fresh PostgreSQL database."""
    if request.param == "sqlite":
        return str(tmp_path / "out" / "events.sqlite")
    return request.getfixturevalue("postgres_url")
