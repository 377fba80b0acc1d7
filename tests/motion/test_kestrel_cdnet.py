"""Accuracy floors of the Kestrel presets on CDnet 2014 baseline/highway (real data).

The whole sequence (1700 frames, temporal ROI 470-1700) takes a few seconds per
preset.  Floors sit just under the measured values; no speed is asserted here
(``benchmarks/kestrel_sweep.py`` measures it).
"""

from __future__ import annotations

import pytest

from livetrack.eval.cdnet import evaluate_sequence
from livetrack.motion.registry import build_model

pytestmark = pytest.mark.slow


@pytest.mark.parametrize(
    ("name", "f_floor", "p_floor", "r_floor"),
    [
        # measured: F 0.9597, P 0.9327, R 0.9883
        ("kestrel", 0.955, 0.925, 0.98),
        # measured: F 0.9621, P 0.9360, R 0.9897
        ("kestrel_best", 0.957, 0.93, 0.98),
    ],
)
def test_highway_floors(highway_dir, name, f_floor, p_floor, r_floor):
    result = evaluate_sequence(highway_dir, build_model(name), name)
    assert result.tp + result.fn > 0
    assert result.f_measure >= f_floor, result.as_dict()
    assert result.precision >= p_floor, result.as_dict()
    assert result.recall >= r_floor, result.as_dict()


def test_highway_feedback_costs_little_accuracy(highway_dir):
    # Feedback is for dynamic backgrounds; on this static scene it must not hurt.
    # measured on frames 1-800: F 0.9777 with feedback, 0.9799 without.
    with_fb = evaluate_sequence(highway_dir, build_model("kestrel"), max_frames=800)
    without = evaluate_sequence(highway_dir, build_model("kestrel", feedback=False), max_frames=800)
    assert with_fb.f_measure >= without.f_measure - 0.005, (with_fb.f_measure, without.f_measure)
