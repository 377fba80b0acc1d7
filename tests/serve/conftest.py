"""The dashboard tests import their helpers (``serve_helpers``) from this folder."""

from __future__ import annotations

import sys
from pathlib import Path

import pytest

sys.path.insert(0, str(Path(__file__).resolve().parent))

from serve_helpers import StreetTruth  # noqa: E402


@pytest.fixture(scope="session")
def street_truth() -> StreetTruth:
    return StreetTruth()
