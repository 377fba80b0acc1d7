"""Accuracy floors of the classical models and model options on CDnet 2014 highway.

Every model sees the first ``FRAMES`` frames of baseline/highway with its
default parameters (the temporal ROI starts at frame 470, so 231 frames are
scored).  Floors sit a little below the measured F-measure, recorded next to
each.  CDnet: Goyette et al., CVPRW 2012; Wang et al., CVPRW 2014.
"""

from __future__ import annotations

from functools import cache
from pathlib import Path

import cv2
import pytest

from livetrack.eval.cdnet import CdnetResult, evaluate_sequence
from livetrack.motion.registry import build_model
from livetrack.motion.scene_change import SceneCutReset

pytestmark = pytest.mark.slow

FRAMES = 700

# (model, option): F floor; measured F on the first 700 frames in the comment.
FLOORS = {
    ("framediff", ""): 0.78,  # measured 0.802
    ("framediff3", ""): 0.79,  # measured 0.812
    ("gaussian", ""): 0.92,  # measured 0.941
    ("gradient", ""): 0.86,  # measured 0.886
    ("gaussian_gradient", ""): 0.92,  # measured 0.943
    ("median", ""): 0.92,  # measured 0.943
    ("wiener", ""): 0.96,  # measured 0.980
    ("gaussian", "shadows"): 0.91,  # measured 0.932 (grey cars pass the shadow test at times)
    ("gaussian", "illumination"): 0.92,  # measured 0.942
    ("gaussian", "scene_cut"): 0.92,  # measured 0.941
}


def _build(name: str, option: str):
    return build_model(name, **({option: True} if option else {}))


@cache
def _run(seq_dir: str, name: str, option: str) -> tuple[CdnetResult, object]:
    cv2.setNumThreads(1)
    model = _build(name, option)
    return evaluate_sequence(seq_dir, model, max_frames=FRAMES), model


@pytest.mark.parametrize(
    ("name", "option"), list(FLOORS), ids=[f"{n}{'+' + o if o else ''}" for n, o in FLOORS]
)
def test_f_measure_floor_on_highway(highway_dir: Path, name: str, option: str):
    result, _ = _run(str(highway_dir), name, option)
    floor = FLOORS[(name, option)]
    assert result.tp + result.fn > 0, "no ground-truth foreground in the scored frames"
    assert result.f_measure >= floor, (
        f"{name} {option}: F = {result.f_measure:.3f} < {floor} "
        f"on the first {FRAMES} highway frames "
        f"(P = {result.precision:.3f}, R = {result.recall:.3f})"
    )


def test_no_scene_cut_is_detected_on_highway(highway_dir: Path):
    result, model = _run(str(highway_dir), "gaussian", "scene_cut")
    assert isinstance(model, SceneCutReset) and model.cuts == []
    plain, _ = _run(str(highway_dir), "gaussian", "")
    assert (result.tp, result.fp, result.fn) == (plain.tp, plain.fp, plain.fn)
