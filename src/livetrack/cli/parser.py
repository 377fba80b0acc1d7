"""The ``livetrack`` command tree: every sub-command, its help line, options and handler.

:data:`COMMANDS` is the whole tree in help order.  Each :class:`Command` names
its handler as ``"livetrack.apps.<module>:<function>"``; :func:`build_parser`
stores that string in the parsed namespace (``args.handler``) and
:func:`livetrack.cli.main` imports the module only when that command runs, so
parsing, ``--help`` and ``--version`` import no application code.
"""

from __future__ import annotations

import argparse
from collections.abc import Callable
from dataclasses import dataclass
from typing import NoReturn

from livetrack import __version__
from livetrack.cli import arguments as a


@dataclass(frozen=True)
class Command:
    """One leaf of the command tree.

    Parameters
    ----------
    path : tuple of str
        The words that select it: ``("run",)``, ``("eval", "cdnet")``.
    help : str
        Its line in the parent's ``--help``.
    arguments : callable
        ``arguments(parser)`` adds its options (a function of :mod:`livetrack.cli.arguments`).
    handler : str
        ``"module:function"`` called with the parsed namespace; returns the exit code.
    """

    path: tuple[str, ...]
    help: str
    arguments: Callable[[argparse.ArgumentParser], None]
    handler: str


@dataclass(frozen=True)
class Group:
    """A word that takes a further sub-command (``eval``, ``liveness``, ``bench``)."""

    help: str
    dest: str
    metavar: str


_A = "livetrack.apps"

#: the groups, by their word
GROUPS: dict[str, Group] = {
    "eval": Group("benchmark protocols", "protocol", "PROTOCOL"),
    "liveness": Group("face liveness: gather crops, train, evaluate, run live", "step", "STEP"),
    "bench": Group("speed benchmarks", "suite", "SUITE"),
}

#: every sub-command, in the order ``livetrack --help`` lists them
COMMANDS: tuple[Command, ...] = (
    Command(("demo",), "run the main job on the built-in synthetic scene",
            a.add_demo_arguments, f"{_A}.demo:command"),
    Command(("methods",), "list every registry (background models, trackers, face detectors, "
            "liveness models) and their parameters", a.add_methods_arguments, f"{_A}.methods:command"),
    Command(("detect",), "detect moving objects: masks and an annotated video",
            a.add_detect_arguments, f"{_A}.detect:command"),
    Command(("run",), "the main job: detect and track every moving object",
            a.add_run_arguments, f"{_A}.run:command"),
    Command(("track-detections",), "multi-object tracking of a MOTChallenge detection file",
            a.add_track_detections_arguments, f"{_A}.run:track_detections_command"),
    Command(("track",), "follow one target: a given box or the first confirmed moving object",
            a.add_track_arguments, f"{_A}.track:command"),
    Command(("batch",), "run the main job on an archive of videos: worker processes or a Ray "
            "cluster, resumable, one event store", a.add_batch_arguments, f"{_A}.batch:command"),
    Command(("serve",), "the live web dashboard: every camera in the browser with its tracks, "
            "zones and events", a.add_serve_arguments, f"{_A}.serve:command"),
    Command(("events",), "list the events of an event store (SQLite file or PostgreSQL URL)",
            a.add_events_arguments, f"{_A}.events:events_command"),
    Command(("counts",), "count an event store's events per 15 minutes, hour or day",
            a.add_counts_arguments, f"{_A}.events:counts_command"),
    Command(("report",), "plots of an event store (counts, heatmap, dwell, speed) and an index "
            "page", a.add_report_arguments, f"{_A}.report:command"),
    Command(("eval", "cdnet"), "CDnet 2014 pixel-level evaluation of a background model",
            a.add_eval_cdnet_arguments, f"{_A}.eval_cdnet:command"),
    Command(("eval", "mot"), "MOTChallenge evaluation (HOTA, MOTA, IDF1, ...) through TrackEval",
            a.add_eval_mot_arguments, f"{_A}.eval_mot:command"),
    Command(("eval", "sot"), "one-pass single-object evaluation (OTB / VOT layouts)",
            a.add_eval_sot_arguments, f"{_A}.eval_sot:command"),
    Command(("liveness", "gather"), "write face crops of a video to DIR/real or DIR/fake",
            a.add_liveness_gather_arguments, f"{_A}.liveness:gather_command"),
    Command(("liveness", "train"), "train a texture (LBP + SVM) or CNN liveness model",
            a.add_liveness_train_arguments, f"{_A}.liveness:train_command"),
    Command(("liveness", "eval"), "accuracy, APCER, BPCER, ACER of a model on labelled crops",
            a.add_liveness_eval_arguments, f"{_A}.liveness:eval_command"),
    Command(("liveness", "run"), "label every tracked face of a video or camera real / fake",
            a.add_liveness_run_arguments, f"{_A}.liveness:run_command"),
    Command(("bench", "motion"), "fps of every background model on the same frames, one core",
            a.add_bench_motion_arguments, f"{_A}.bench_motion:command"),
    Command(("bench", "mot"), "multi-object tracker updates per second beside motpy (and norfair)",
            a.add_bench_mot_arguments, f"{_A}.bench_mot:command"),
    Command(("bench", "sot"), "every single-object tracker on the SOT sequences beside OpenCV CSRT",
            a.add_bench_sot_arguments, f"{_A}.bench_sot:command"),
    Command(("bench", "pipeline"), "end-to-end fps of `livetrack run` beside decode-only fps, "
            "at three frame sizes", a.add_bench_pipeline_arguments, f"{_A}.bench_pipeline:command"),
)


class OneLineParser(argparse.ArgumentParser):
    """An ``ArgumentParser`` whose usage errors are one stderr line (exit code 2), like every
    other livetrack error: ``livetrack run: error: argument --max-frames: -1 is not an
    integer >= 0 (see livetrack run --help)``.  Sub-parsers are of the same class."""

    def error(self, message: str) -> NoReturn:
        self.exit(2, f"{self.prog}: error: {' '.join(message.split())} "
                     f"(see {self.prog} --help)\n")


def build_parser() -> argparse.ArgumentParser:
    """The ``livetrack`` parser: every command of :data:`COMMANDS`, each setting ``handler``."""
    parser = OneLineParser(prog="livetrack",
                           description="Live object detection and tracking in video.")
    parser.add_argument("--version", action="version", version=f"livetrack {__version__}")
    sub = parser.add_subparsers(dest="command", required=True, metavar="COMMAND")
    groups: dict[str, argparse._SubParsersAction] = {}
    for cmd in COMMANDS:
        *parents, word = cmd.path
        actions = sub
        if parents:
            (group,) = parents
            if group not in groups:
                g = GROUPS[group]
                groups[group] = sub.add_parser(group, help=g.help).add_subparsers(
                    dest=g.dest, required=True, metavar=g.metavar)
            actions = groups[group]
        p = actions.add_parser(word, help=cmd.help)
        cmd.arguments(p)
        p.set_defaults(handler=cmd.handler)
    return parser
