"""``livetrack bench sot``: every registered single-object tracker on the shared OTB/VOT sequences.

Each tracker runs with its library defaults through the one-pass protocol of
:mod:`livetrack.eval.sot` (Wu, Lim & Yang, CVPR 2013 / TPAMI 2015) on the four
sequences of the shared data: OTB ``Crossing``, ``Football1``,
``Human3_first199`` and VOT2015 ``ball1`` (Kristan et al., ICCVW 2015).  The
process is pinned to one CPU with OpenCV on one thread; OpenCV's CSRT
(Lukežič et al., CVPR 2017) is always measured in the same run and every
tracker's fps is quoted as a ratio to it.

A registered tracker whose module (or class) does not exist yet is reported
with ``status: "missing"`` instead of stopping the benchmark.
"""

from __future__ import annotations

import argparse
import importlib
import json
from collections.abc import Callable, Sequence
from pathlib import Path
from typing import Any

from livetrack.errors import ConfigError, DatasetError
from livetrack.eval.sot import SotResult

#: the shared sequences, relative to the shared data folder
SEQUENCES = (
    "sot/otb/Crossing",
    "sot/otb/Football1",
    "sot/otb/Human3_first199",
    "sot/vot2015/ball1",
)
REFERENCE = "csrt"


def default_sequences() -> list[Path]:
    """The four shared sequences, or a DatasetError naming the first one that is missing."""
    from livetrack.paths import DATA_ENV, shared_data_dir

    root = shared_data_dir()
    paths = [root / s for s in SEQUENCES]
    for p in paths:
        if not p.is_dir():
            raise DatasetError(f"{p}: sequence not found; set {DATA_ENV} to the shared data folder")
    return paths


def tracker_available(name: str) -> tuple[bool, str]:
    """Whether the registry entry ``name`` can be imported; the reason when not."""
    from livetrack.track.single.registry import SINGLE_TRACKERS

    entry = SINGLE_TRACKERS.entry(name)
    module_name, _, attr = entry.target.partition(":")
    try:
        module = importlib.import_module(module_name)
    except ModuleNotFoundError as exc:
        if exc.name and (module_name == exc.name or module_name.startswith(exc.name + ".")):
            return False, f"module {module_name} does not exist yet"
        raise
    if not hasattr(module, attr):
        return False, f"{module_name} has no {attr} yet"
    return True, ""


def run_sot_bench(
    trackers: Sequence[str] | None = None,
    sequences: Sequence[str | Path] | None = None,
    max_frames: int | None = None,
    on_result: Callable[[SotResult], None] | None = None,
) -> list[dict[str, Any]]:
    """Evaluate trackers on sequences, one core, CSRT included as the speed reference.

    Parameters
    ----------
    trackers : sequence of str, optional
        Registry names (default: every registered single-object tracker).
        ``csrt`` is added when absent: the speed ratios need it.
    sequences : sequence of path, optional
        Sequence folders (default: the four shared sequences, :data:`SEQUENCES`).
    max_frames : int, optional
        Track only the first N frames of each sequence (quick check).
    on_result : callable, optional
        Called with each :class:`SotResult` as it is measured.

    Returns
    -------
    list of dict
        One row per tracker: ``tracker, status`` (``ok`` or ``missing``),
        ``reason``, ``auc`` (by sequence name), ``mean_auc``,
        ``mean_precision20``, ``mean_iou``, ``fps`` (all updates over their
        time), ``fps_ratio_csrt``; ordered as asked, CSRT wherever it falls.
    """
    from livetrack.apps.bench_mot import one_core
    from livetrack.eval.sot import evaluate_sot, mean_row
    from livetrack.io.sot import read_sot_sequence
    from livetrack.track.single.registry import SINGLE_TRACKERS

    names = list(trackers) if trackers else SINGLE_TRACKERS.names()
    for n in names:
        SINGLE_TRACKERS.entry(n)  # unknown names fail before any work
    if REFERENCE not in names:
        names.append(REFERENCE)
    seqs = [read_sot_sequence(s) for s in (sequences or default_sequences())]
    rows: list[dict[str, Any]] = []
    with one_core():
        for name in names:
            ok, reason = tracker_available(name)
            row: dict[str, Any] = {"tracker": name, "status": "ok" if ok else "missing",
                                   "reason": reason}
            if not ok:
                rows.append(row)
                continue
            results = []
            for seq in seqs:
                r = evaluate_sot(seq, SINGLE_TRACKERS.build(name), name=name, max_frames=max_frames)
                results.append(r)
                if on_result is not None:
                    on_result(r)
            m = mean_row(results)
            row.update(
                auc={r.sequence: round(r.auc, 4) for r in results},
                precision20={r.sequence: round(r.precision20, 4) for r in results},
                fps_by_sequence={r.sequence: round(r.fps, 2) for r in results},
                mean_auc=round(m.auc, 4),
                mean_precision20=round(m.precision20, 4),
                mean_iou=round(m.mean_iou, 4),
                fps=round(m.fps, 2),
            )
            rows.append(row)
    ref = next((r["fps"] for r in rows if r["tracker"] == REFERENCE and r["status"] == "ok"), None)
    for r in rows:
        if r["status"] == "ok":
            r["fps_ratio_csrt"] = round(r["fps"] / ref, 2) if ref else None
    return rows


def format_table(rows: Sequence[dict[str, Any]]) -> str:
    """Plain-text table: AUC per sequence, mean AUC, precision@20, fps and ratio to CSRT."""
    seqs = next((list(r["auc"]) for r in rows if r["status"] == "ok"), [])
    width = max(len("tracker"), *(len(r["tracker"]) for r in rows)) + 2
    head = f"{'tracker':<{width}}" + "".join(f"{s[:15]:>16}" for s in seqs)
    head += f"{'mean AUC':>10}{'P@20':>7}{'fps':>9}{'x CSRT':>8}"
    lines = [head]
    for r in rows:
        if r["status"] != "ok":
            lines.append(f"{r['tracker']:<{width}}missing: {r['reason']}")
            continue
        ratio = r.get("fps_ratio_csrt")
        lines.append(
            f"{r['tracker']:<{width}}" + "".join(f"{r['auc'][s]:>16.3f}" for s in seqs)
            + f"{r['mean_auc']:>10.3f}{r['mean_precision20']:>7.3f}{r['fps']:>9.1f}"
            + (f"{ratio:>8.2f}" if ratio is not None else f"{'-':>8}")
        )
    return "\n".join(lines)


def command(args: argparse.Namespace) -> int:
    """Run ``livetrack bench sot`` and print the table or JSON rows."""
    import sys

    text = getattr(args, "trackers", None)
    trackers = [t.strip() for t in text.split(",") if t.strip()] if text else None
    if text is not None and not trackers:
        raise ConfigError(f"--trackers {text!r}: give comma-separated tracker names")
    max_frames = getattr(args, "max_frames", None)
    if max_frames is not None and max_frames < 2:
        raise ConfigError(f"--max-frames {max_frames}: need at least 2 (init + one update)")

    def note(r: SotResult) -> None:
        if not getattr(args, "quiet", False):
            print(f"  {r.tracker} {r.sequence}: AUC {r.auc:.3f}, {r.fps:.1f} fps", file=sys.stderr)

    rows = run_sot_bench(trackers, getattr(args, "sequences", None), max_frames, note)
    if args.json:
        for r in rows:
            print(json.dumps(r))
    else:
        print(format_table(rows))
    return 0
