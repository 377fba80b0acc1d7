"""Tests of the lazy public API of ``livetrack`` (livetrack/__init__.py, PEP 562)."""

import os
import subprocess
import sys
from pathlib import Path

import pytest

import livetrack

SRC = Path(livetrack.__file__).resolve().parents[1]


def _python(code: str) -> subprocess.CompletedProcess:
    env = dict(os.environ, PYTHONPATH=os.pathsep.join([str(SRC), os.environ.get("PYTHONPATH", "")]))
    return subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, env=env,
                          timeout=120)


def test_import_livetrack_imports_neither_numpy_nor_opencv():
    proc = _python(
        "import sys, livetrack\n"
        "assert livetrack.__version__\n"
        "livetrack.LivetrackError, livetrack.MODELS, livetrack.TRACKERS, livetrack.SINGLE_TRACKERS\n"
        "livetrack.FACE_DETECTORS\n"
        "print(sorted(m for m in sys.modules if m.split('.')[0] in ('numpy', 'cv2')))\n"
    )
    assert proc.returncode == 0, proc.stderr
    assert proc.stdout.strip() == "[]"  # errors and registries are light too


def test_every_public_name_resolves_from_its_module():
    import importlib

    assert livetrack.__all__ == [*livetrack._EXPORTS, "__version__"]
    for name, module in livetrack._EXPORTS.items():
        obj = getattr(livetrack, name)
        assert obj is getattr(importlib.import_module(module), name), name
        assert name in vars(livetrack)  # cached: the next access skips __getattr__
    from livetrack import Frame, MultiTracker, Pipeline  # noqa: F401  (the from-import form)

    assert livetrack.FACE_DETECTORS is importlib.import_module("livetrack.detect.faces").FACE_DETECTORS


def test_unknown_attribute_is_an_attribute_error():
    with pytest.raises(AttributeError, match="no attribute 'Nope'"):
        livetrack.Nope  # noqa: B018
    assert not hasattr(livetrack, "nope")
    with pytest.raises(ImportError):
        from livetrack import Nope  # noqa: F401


def test_dir_lists_the_public_names():
    names = dir(livetrack)
    assert set(livetrack.__all__) <= set(names) and names == sorted(names)


def test_subpackages_are_lazy_too():
    proc = _python(
        "import sys\n"
        "import livetrack.motion, livetrack.track, livetrack.track.single\n"
        "print(sorted(m for m in sys.modules if m.split('.')[0] in ('numpy', 'cv2')))\n"
        "from livetrack.motion import BackgroundModel, MODELS\n"
        "from livetrack.track import MultiTracker\n"
        "from livetrack.track.single import SingleTracker, TrackResult\n"
        "print(BackgroundModel.__module__, MultiTracker.__module__, TrackResult.__module__)\n"
    )
    assert proc.returncode == 0, proc.stderr
    first, second = proc.stdout.strip().splitlines()
    assert first == "[]"
    assert second == "livetrack.motion.base livetrack.track.multi livetrack.track.single.base"
