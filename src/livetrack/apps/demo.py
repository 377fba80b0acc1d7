"""``livetrack demo``: the main job on the built-in synthetic scene, scored against its exact truth."""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np

from livetrack.apps.detect import DetectSummary, run_detect
from livetrack.motion.base import FOREGROUND
from livetrack.motion.registry import DEFAULT_MODEL
from livetrack.synth import SceneConfig, SyntheticScene
from livetrack.types import Detections, Frame

#: the scene ``livetrack demo`` renders: several objects, shadows, noise, a lighting ramp
DEMO_SPEC = "synth:n_frames=300,n_objects=5,seed=7,shadows=True,illumination=gradual"


@dataclass
class DemoReport:
    """Pixel precision / recall of the demo run against the synthetic ground truth."""

    summary: DetectSummary
    precision: float
    recall: float

    @property
    def f_measure(self) -> float:
        p, r = self.precision, self.recall
        return 2 * p * r / (p + r) if p + r else 0.0


def _config_from_spec(spec: str) -> SceneConfig:
    from livetrack.io.sources import parse_synth_spec

    return SceneConfig(**parse_synth_spec(spec))


def run_demo(
    out_dir: str | Path = "livetrack_demo",
    method: str = DEFAULT_MODEL,
    spec: str = DEMO_SPEC,
    progress: bool = True,
) -> DemoReport:
    """Run ``method`` on the synthetic scene ``spec`` and score it against exact masks.

    The scene has cast shadows and a gradual lighting change, so the demo runs
    with the shadow and illumination options on (what a user of a real camera
    would turn on).  The first 30 frames (background learning) are not scored.
    """
    scene = SyntheticScene(_config_from_spec(spec))
    counts = np.zeros(3, np.int64)  # tp, fp, fn

    def score(frame: Frame, mask: np.ndarray, _dets: Detections) -> None:
        if frame.index < 30:
            return
        truth = scene.render(frame.index)[1].mask
        pred = mask == FOREGROUND
        counts[0] += np.count_nonzero(pred & truth)
        counts[1] += np.count_nonzero(pred & ~truth)
        counts[2] += np.count_nonzero(~pred & truth)

    summary = run_detect(
        spec, method, out_dir, shadows=True, illumination=True, progress=progress, on_frame=score
    )
    tp, fp, fn = (int(v) for v in counts)
    return DemoReport(summary, tp / max(tp + fp, 1), tp / max(tp + fn, 1))
