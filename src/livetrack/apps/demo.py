"""``livetrack demo``: the whole chain on the built-in synthetic street, scored against its script.

The example deployment file shipped in the package (``livetrack/data/site_example.toml``:
one camera on the scripted street scene of :mod:`livetrack.scenarios`, with
zones, directed lines, a speed calibration with a limit, stationary and
abandoned objects) runs through ``livetrack run --config``: motion detection,
multi-object tracking, every analytics step, the annotated video, the MOT
tracks, the JSON-lines log and the SQLite event store.  The demo then scores
the tracks against the scene's exact boxes (:class:`livetrack.eval.synthetic.TruthScore`)
and the analytics against the script — which actor crosses which line in which
direction, enters which zone, leaves or takes away an object, drives too fast —
and says where the database is and how to query it.
"""

from __future__ import annotations

import argparse
from collections import Counter
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from livetrack.apps.run import RunSummary, run_track
from livetrack.eval.synthetic import TruthScore
from livetrack.types import FrameResult


@dataclass
class DemoReport:
    """The run's outputs, how well its tracks cover the truth, and analytics against the script."""

    summary: RunSummary
    coverage: float
    id_switches: int
    objects: int
    db: str
    analytics: list[tuple[str, int, int]] = field(default_factory=list)  # (what, found, truth)


def _truth_rows(scene: Any, stages: Any) -> list[tuple[str, Any]]:
    """``(what, truth count)`` for every analytics figure the script can answer."""
    from livetrack.scenarios import line_crossings, zone_visits

    sc = scene.scenario
    size = (scene.config.width, scene.config.height)
    rows: list[tuple[str, Any]] = []
    for ln in stages.lines:
        a, b = ln.pixels(size)
        truth = Counter(c.direction for c in line_crossings(sc, tuple(a), tuple(b),
                                                            scene.config.n_frames))
        for code, name in zip(("a_to_b", "b_to_a"), ln.directions, strict=True):
            rows.append((f"line {ln.name} {name}", truth.get(code, 0)))
    for z in stages.zones:
        visits = zone_visits(sc, [tuple(p) for p in z.pixels(size)], scene.config.n_frames)
        rows.append((f"zone {z.name} entries", len(visits)))
    rows.append(("abandoned objects", len(sc.left_behind())))
    rows.append(("removed objects", len(sc.removed(scene.config.n_frames))))
    return rows


def run_demo(
    out_dir: str | Path = "livetrack_demo",
    method: str | None = None,
    config: str | Path | None = None,
    progress: bool = True,
) -> DemoReport:
    """Run the example deployment (or ``config``) and score it against the scene's truth."""
    from livetrack.apps.site import build_stages
    from livetrack.config import example_config_path, load_config
    from livetrack.io.sources import parse_synth_spec
    from livetrack.synth import SceneConfig, SyntheticScene

    deployment = load_config(config or example_config_path())
    cam = deployment.cameras[0]
    if not cam.source.startswith("synth"):
        from livetrack.errors import ConfigError

        raise ConfigError(f"{deployment.path}: the demo needs a synthetic source (synth:...) "
                          f"to score against; camera {cam.id!r} reads {cam.source!r}")
    scene = SyntheticScene(SceneConfig(**parse_synth_spec(cam.source)))
    # tracking is scored on the actors that move (not the bag once left, nor the parcel,
    # which is part of the background from the first frame)
    moving = None if scene.scenario is None else [
        i for i, a in enumerate(scene.scenario.actors) if a.kind != "bag"]
    score = TruthScore(warmup=10, objects=moving)
    found: Counter[str] = Counter()

    def on_frame(result: FrameResult) -> None:
        truth = scene.render(result.frame.index)[1]
        score.add(result.frame.index, truth, result.tracks, result.events)
        for e in result.events:
            if e.kind == "line_cross":
                found[f"line {e.data['line']} {e.data['direction']}"] += 1
            elif e.kind == "zone_enter":
                found[f"zone {e.data['zone']} entries"] += 1
            elif e.kind in ("abandoned", "removed") and e.phase == "start":
                found[f"{e.kind} objects"] += 1

    out = Path(out_dir)
    db = str(out / "events.sqlite")
    summary = run_track(None, method, None, out / cam.id, config=deployment, db=db,
                        progress=progress, on_frame=on_frame)
    rows = []
    if scene.scenario is not None:
        stages = build_stages(cam, None)
        rows = [(what, found.get(what, 0), truth)
                for what, truth in _truth_rows(scene, stages)]
    switches = sum(score.id_switches().values())
    objects = len(scene.objects) if moving is None else len(moving)
    return DemoReport(summary, score.coverage, switches, objects, db, rows)


def command(args: argparse.Namespace) -> int:
    """Run ``livetrack demo`` and print the scores, where the outputs are and what to try."""
    report = run_demo(args.out, method=args.method, progress=not args.quiet)
    s = report.summary
    print(f"demo: {s.frames} synthetic frames of camera {s.camera!r}, {s.detector} + {s.tracker}, "
          f"{s.fps:.0f} fps end to end")
    print(f"tracks against exact ground truth: {report.coverage:.1%} of moving objects' boxes "
          f"tracked (IoU >= 0.5), {report.id_switches} identity switches over {report.objects} "
          "objects")
    if report.analytics:
        print("analytics against the scene's script (found / truth):")
        for what, got, truth in report.analytics:
            print(f"  {what:<34} {got:>3} / {truth}")
    for name, path in s.outputs.items():
        print(f"{name + ':':<9}{path}")
    print(f"database: {report.db}")
    print(f"try:      livetrack events {report.db} --kind line_cross")
    print(f"          livetrack counts {report.db} --by 15min")
    print(f"          livetrack report {report.db} --out {Path(args.out) / 'report'}")
    return 0
