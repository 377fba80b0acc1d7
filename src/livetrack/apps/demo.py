"""``livetrack demo``: the whole chain on the built-in synthetic scene, scored against its exact truth.

Motion detection (the default background model with the shadow and illumination
options), multi-object tracking and the event log run on a rendered street
scene with cast shadows, a lighting ramp, a pillar that hides an object and an
object that leaves and comes back; the tracks are then matched to the scene's
exact boxes (:class:`livetrack.eval.synthetic.TruthScore`).
"""

from __future__ import annotations

import argparse
from dataclasses import dataclass
from pathlib import Path

from livetrack.apps.run import RunSummary, run_track
from livetrack.eval.synthetic import TruthScore
from livetrack.io.sources import parse_synth_spec
from livetrack.motion.registry import DEFAULT_MODEL
from livetrack.pipeline import FrameResult
from livetrack.synth import SceneConfig, SyntheticScene

#: the scene ``livetrack demo`` renders
DEMO_SPEC = (
    "synth:n_frames=300,n_objects=5,seed=7,shadows=True,illumination=gradual,occluder=True,reenter=True"
)


@dataclass
class DemoReport:
    """The run's outputs and how well its tracks cover the synthetic ground truth."""

    summary: RunSummary
    coverage: float
    id_switches: int
    objects: int


def run_demo(
    out_dir: str | Path = "livetrack_demo",
    method: str = DEFAULT_MODEL,
    spec: str = DEMO_SPEC,
    progress: bool = True,
) -> DemoReport:
    """Run detection + tracking with ``method`` on ``spec`` and score the tracks.

    Truth boxes are counted after the scene's empty warm-up frames plus 10.
    """
    scene = SyntheticScene(SceneConfig(**parse_synth_spec(spec)))
    score = TruthScore(warmup=scene.config.empty_frames + 10)

    def on_frame(result: FrameResult) -> None:
        truth = scene.render(result.frame.index)[1]
        score.add(result.frame.index, truth, result.tracks, result.events)

    summary = run_track(
        spec,
        method,
        out_dir=out_dir,
        params={"detector.shadows": True, "detector.illumination": True},
        progress=progress,
        on_frame=on_frame,
    )
    switches = sum(score.id_switches().values())
    return DemoReport(summary, score.coverage, switches, len(scene.objects))


def command(args: argparse.Namespace) -> int:
    """Run ``livetrack demo`` and print the score against the truth and where the outputs are."""
    report = run_demo(args.out, method=args.method, progress=not args.quiet)
    s = report.summary
    print(f"demo: {s.frames} synthetic frames, {s.detector} + {s.tracker}, {s.fps:.0f} fps end to end")
    print(
        f"against exact ground truth: {report.coverage:.1%} of object boxes tracked (IoU >= 0.5), "
        f"{report.id_switches} identity switches over {report.objects} objects"
    )
    for name, path in s.outputs.items():
        print(f"{name + ':':<9}{path}")
    return 0
