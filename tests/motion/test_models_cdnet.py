"""Accuracy floors of the kde, mog, flow and OpenCV peer models on CDnet 2014 highway.

The models see the first ``FRAMES`` frames of baseline/highway (the temporal ROI
starts at frame 470, so 231 frames are scored for 700); the slow ones see a
shorter stretch to keep this file under about 40 s.  Floors sit a little below
the measured F-measure, recorded next to each.  CDnet: Goyette et al., CVPRW
2012; Wang et al., CVPRW 2014.
"""

from __future__ import annotations

from functools import cache
from pathlib import Path

import cv2
import pytest

from livetrack.eval.cdnet import CdnetResult, evaluate_sequence
from livetrack.motion.registry import MODELS

pytestmark = pytest.mark.slow

# name: (frames, F floor); measured F on that stretch in the comment.
FLOORS = {
    "mog": (700, 0.91),  # measured 0.934
    "mog2": (700, 0.47),  # measured 0.491 (OpenCV defaults, shadows 127)
    "knn": (700, 0.75),  # measured 0.776
    "cnt": (700, 0.70),  # measured 0.723
    "flow": (700, 0.43),  # measured 0.459
    "kde": (600, 0.96),  # measured 0.982
    "gsoc": (600, 0.94),  # measured 0.966
}


@cache
def _run(seq_dir: str, name: str, frames: int) -> CdnetResult:
    cv2.setNumThreads(1)
    return evaluate_sequence(seq_dir, MODELS.build(name), name, max_frames=frames)


@pytest.mark.parametrize("name", list(FLOORS))
def test_f_measure_floor_on_highway(highway_dir: Path, name: str):
    frames, floor = FLOORS[name]
    result = _run(str(highway_dir), name, frames)
    assert result.tp + result.fn > 0, "no ground-truth foreground in the scored frames"
    assert result.f_measure >= floor, (
        f"{name}: F = {result.f_measure:.3f} < {floor} on the first {frames} highway frames "
        f"(P = {result.precision:.3f}, R = {result.recall:.3f})"
    )


def test_mixture_of_gaussians_at_least_opencv_mog2(highway_dir: Path):
    # Both with library defaults, on the same frames.
    ours = _run(str(highway_dir), "mog", 700)
    peer = _run(str(highway_dir), "mog2", 700)
    assert ours.f_measure >= peer.f_measure, (ours.as_dict(), peer.as_dict())
