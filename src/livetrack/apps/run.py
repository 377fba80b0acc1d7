"""``livetrack run`` and ``livetrack track-detections``: the main job from the command line.

``run`` detects moving objects with a background model and the blob stage
(:class:`livetrack.detect.motion.MotionDetector`), tracks them with a
multi-object tracker (the lock / track / recover lifecycle of the seed thesis,
section 3.2; :mod:`livetrack.track.multi`) and writes into ``--out``:

- ``annotated.mp4``: boxes, ids, trails, a dashed box while a track coasts;
- ``tracks.txt``: MOTChallenge rows ``frame,id,x,y,w,h,score,-1,-1,-1``
  (1-based frames; Milan et al., "MOT16: A Benchmark for Multi-Object
  Tracking", arXiv:1603.00831);
- ``events.jsonl``: one JSON object per track started / lost / recovered / ended;
- ``summary.json``: counts, per-stage timings, output paths (written atomically,
  also when the run stops on an error or Ctrl-C).

Without a source it runs on the built-in synthetic scene :data:`DEFAULT_SCENE`
(an occluding pillar and an object that leaves and re-enters).

``track-detections`` runs only the tracker, on a MOTChallenge detection file.
"""

from __future__ import annotations

import argparse
import dataclasses
import sys
from collections.abc import Callable, Iterator
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from livetrack.apps.job import frame_total, run_job
from livetrack.apps.progress import warn
from livetrack.detect.motion import MotionDetector
from livetrack.detect.scaled import parse_detect_size
from livetrack.draw import CaptionAnnotator, DetectionAnnotator, TrackAnnotator
from livetrack.errors import ConfigError, LivetrackError
from livetrack.io.files import ensure_dir
from livetrack.io.sinks import AnnotatedVideoSink, EventLog, MotTracksSink
from livetrack.io.sources import open_source
from livetrack.motion.blobs import BlobConfig
from livetrack.motion.registry import DEFAULT_MODEL, MODELS
from livetrack.pipeline import Pipeline

# the tracker parameters `run` sets for motion blobs (``--param tracker.NAME=...`` overrides)
from livetrack.track.config import MOTION_TRACKER_PARAMS
from livetrack.types import Detections, FrameResult, Tracks, TrackState

#: the scene ``livetrack run`` uses without a SOURCE: 5 objects, one hides behind a pillar,
#: one leaves the image and comes back
DEFAULT_SCENE = "synth:n_frames=300,n_objects=5,seed=0,occluder=True,reenter=True"
#: ``--out`` default
DEFAULT_OUT = "livetrack_run"
#: options every background model accepts (see ``build_model``)
_WRAPPER_OPTIONS = ("shadows", "illumination", "scene_cut")
_PREFIXES = {"detector": "detector", "det": "detector", "model": "detector",
             "tracker": "tracker", "track": "tracker", "blobs": "blobs", "blob": "blobs"}




def _trackers():
    from livetrack.track.registry import DEFAULT_TRACKER, TRACKERS

    return TRACKERS, DEFAULT_TRACKER


def tracker_parameter_names(name: str) -> set[str]:
    """Keyword parameters tracker ``name`` accepts: those
    :meth:`livetrack.registry.Registry.describe` lists (a preset forwarding ``**params`` to
    :class:`~livetrack.track.multi.MultiTracker` lists its own and the other fields of
    :class:`~livetrack.track.config.MultiTrackerConfig`)."""
    trackers, _ = _trackers()
    return {p.name for p in trackers.describe(name)}


# --------------------------------------------------------------------------- parameters


def split_params(
    params: dict[str, Any], detector: str, tracker: str
) -> tuple[dict[str, Any], dict[str, Any], dict[str, Any]]:
    """Route ``--param`` values to the background model, the tracker or the blob stage.

    A name may carry a prefix (``detector.``, ``tracker.``, ``blobs.``); a bare
    name goes to the one stage whose documented parameters include it.

    Returns
    -------
    detector_params, tracker_params, blob_params : dict
        Keyword arguments of each stage.

    Raises
    ------
    ConfigError
        On an unknown prefix, a name no stage has, or a bare name two stages share.
    """
    det_names = {p.name for p in MODELS.describe(detector)} | set(_WRAPPER_OPTIONS)
    trk_names = tracker_parameter_names(tracker)
    blob_names = {f.name for f in dataclasses.fields(BlobConfig)}
    out: dict[str, dict[str, Any]] = {"detector": {}, "tracker": {}, "blobs": {}}
    for key, value in params.items():
        prefix, dot, name = key.rpartition(".") if "." in key else ("", "", key)
        if dot:
            stage = _PREFIXES.get(prefix.lower())
            if stage is None:
                raise ConfigError(
                    f"--param {key}: unknown prefix {prefix!r}; use detector., tracker. or blobs."
                )
        else:
            stages = [s for s, names in (("detector", det_names), ("tracker", trk_names),
                                         ("blobs", blob_names)) if name in names]
            if not stages:
                raise ConfigError(
                    f"--param {key}: neither background model {detector!r}, tracker {tracker!r} "
                    f"nor the blob stage has it; see `livetrack methods {detector}` "
                    f"(blob stage: {', '.join(sorted(blob_names))})"
                )
            if len(stages) > 1:
                raise ConfigError(
                    f"--param {key}: both {' and '.join(stages)} have it; write "
                    f"{stages[0]}.{key}=... or {stages[1]}.{key}=..."
                )
            stage = stages[0]
        out[stage][name] = value
    return out["detector"], out["tracker"], out["blobs"]


def build_tracker(name: str | None = None, *, motion: bool = False, **params: Any):
    """Build a multi-object tracker from :data:`livetrack.track.registry.TRACKERS`.

    Parameters
    ----------
    name : str, optional
        Registry name (default ``DEFAULT_TRACKER``).
    motion : bool
        The detections come from a motion detector: start from
        :data:`MOTION_TRACKER_PARAMS` (for the parameters the tracker accepts).
    **params
        Tracker parameters (they override the motion defaults).
    """
    trackers, default = _trackers()
    name = name or default
    if motion:
        accepted = tracker_parameter_names(name)
        params = {k: v for k, v in MOTION_TRACKER_PARAMS.items() if k in accepted} | params
    return trackers.build(name, **params)


def build_detector(name: str = DEFAULT_MODEL, blobs: dict[str, Any] | None = None,
                   **params: Any) -> MotionDetector:
    """Build a :class:`MotionDetector` on background model ``name``."""
    try:
        blob_config = BlobConfig(**(blobs or {}))
    except TypeError as exc:
        raise ConfigError(f"blob stage: {exc}") from None
    return MotionDetector(name, blobs=blob_config, **params)


# --------------------------------------------------------------------------- run


@dataclass
class RunSummary:
    """What ``livetrack run`` produced (also written to ``summary.json``)."""

    source: str
    detector: str
    tracker: str
    frames: int
    detections: int
    tracks: int
    events: dict[str, int]
    fps: float
    timings: dict[str, dict[str, float]]
    outputs: dict[str, str]
    params: dict[str, dict[str, Any]] = dataclasses.field(default_factory=dict)
    detect_size: Any = None
    camera: str = ""
    db: str | None = None
    out: str = ""
    stopped: bool = False
    error: str | None = None
    interrupted: bool = False

    @classmethod
    def from_dict(cls, d: dict[str, Any]) -> RunSummary:
        """From the summary dict of :func:`livetrack.apps.job.run_job`."""
        names = {f.name for f in dataclasses.fields(cls)}
        return cls(**{k: v for k, v in d.items() if k in names})


def run_track(
    source: str | int | None = None,
    detector: str | None = None,
    tracker: str | None = None,
    out_dir: str | Path | None = None,
    *,
    params: dict[str, Any] | None = None,
    max_frames: int | None = None,
    progress: bool = True,
    video: bool = True,
    detect_size: tuple[int, int] | int | None = None,
    config: str | Path | Any = None,
    camera: str | None = None,
    db: str | None = None,
    store: bool = True,
    on_frame: Callable[[FrameResult], None] | None = None,
    frame_range: tuple[int, int | None] | None = None,
    finish: bool = True,
    reconnect: str | None = None,
) -> RunSummary:
    """Detect and track moving objects in ``source``; write the outputs into ``out_dir``.

    Parameters
    ----------
    source : str, int or None
        Any spec :func:`livetrack.io.sources.open_source` accepts; ``None`` runs
        the camera's source of ``config``, or :data:`DEFAULT_SCENE` without one.
    detector : str, optional
        Background model name (``livetrack methods``); default the camera's in
        ``config``, else :data:`~livetrack.motion.registry.DEFAULT_MODEL`.
    tracker : str, optional
        Tracker name in :data:`livetrack.track.registry.TRACKERS`; default the
        camera's, else ``DEFAULT_TRACKER``.
    out_dir : str or Path, optional
        Output folder (created); default ``<output.folder>/<camera id>`` with a
        ``config``, else :data:`DEFAULT_OUT`.
    params : dict, optional
        Stage parameters, routed by :func:`split_params`, on top of the camera's.
        The tracker starts from :data:`MOTION_TRACKER_PARAMS`.
    max_frames : int, optional
        Stop after this many frames.
    progress : bool
        Progress bar with fps on stderr.
    video : bool
        Write ``annotated.mp4``.
    detect_size : (int, int) or int, optional
        Run the detector at this working resolution (or height); tracks and
        outputs stay in full-resolution pixels.  Default the camera's.
    config : str, Path or Deployment, optional
        A deployment file (:mod:`livetrack.config`): the camera's pipeline,
        zones, lines, calibration and other analytics.
    camera : str, optional
        Which camera of ``config`` (default the first).
    db : str, optional
        The event store: a SQLite path or a ``postgresql://`` URL; default the
        deployment's ``output.db``, else ``events.sqlite`` in ``out_dir``.
    store : bool
        Write the events to the store too (besides ``events.jsonl``).
    on_frame : callable, optional
        Called with each :class:`livetrack.types.FrameResult`.
    frame_range : (int, int or None), optional
        Run only frames ``start <= index < stop`` of a file, folder or synthetic
        source (:class:`~livetrack.io.frame_range.FrameRange`); indices in the
        outputs stay those of the whole source.  ``stop=None``: to the end.
    finish : bool
        End the open tracks (``track_ended``) and the analytics' open events when
        the source ends (default).  ``False`` for a segment that another continues.
    reconnect : str, optional
        What the source does when it ends or drops: ``"auto"``, ``"always"`` or
        ``"never"`` (see :mod:`livetrack.io.stream`); default that of
        :func:`~livetrack.io.sources.open_source`.  Drops and reconnections are
        printed as ``livetrack: warning: ...`` lines on stderr.

    Returns
    -------
    RunSummary
        Also written to ``out_dir/summary.json``.

    Raises
    ------
    LivetrackError
        On a bad source, name, parameter, deployment file, store or output
        folder.  ``summary.json`` and every output written before a mid-run
        error stay valid; the store keeps every committed event.
    """
    from livetrack.config import Deployment, load_config

    cam = None
    if config is not None:
        deployment = config if isinstance(config, Deployment) else load_config(config)
        cam = deployment.camera(camera) if camera else deployment.cameras[0]
    elif camera is not None:
        raise ConfigError("--camera needs --config; name a camera of a deployment file")
    trackers, default_tracker = _trackers()
    detector = detector or (cam.detector.method if cam else DEFAULT_MODEL)
    tracker = tracker or (cam.tracker.name if cam else default_tracker)
    trackers.entry(tracker)  # unknown name: one line listing the choices
    MODELS.entry(detector)
    if max_frames is not None and max_frames < 0:
        raise ConfigError(f"--max-frames {max_frames}: must be >= 0")
    detect_size = parse_detect_size(detect_size if detect_size is not None else
                                    (cam.detect_size if cam else None))
    merged: dict[str, Any] = {}
    if cam is not None:
        d = cam.detector
        merged.update({f"detector.{k}": v for k, v in d.params.items()})
        merged.update({f"detector.{k}": v for k, v in (("shadows", d.shadows),
                       ("illumination", d.illumination), ("scene_cut", d.scene_cut)) if v})
        merged.update({f"blobs.{k}": v for k, v in d.blobs.items()})
        merged.update({f"tracker.{k}": v for k, v in cam.tracker.params.items()})
    merged.update(params or {})
    det_params, trk_params, blob_params = split_params(merged, detector, tracker)
    det = build_detector(detector, blob_params, **det_params)
    trk = build_tracker(tracker, motion=True, **trk_params)
    if out_dir is None:
        out_dir = (Path(deployment.output.folder) / cam.id) if cam else DEFAULT_OUT
    out = ensure_dir(out_dir)
    spec = source if source is not None else (cam.source if cam else DEFAULT_SCENE)
    camera_id = cam.id if cam else ""
    if db is None and store:
        db = (deployment.output.db_target(Path(deployment.output.folder)) if cam
              else str(out / "events.sqlite"))
    stages = None
    if cam is not None:
        from livetrack.apps.site import build_stages

        stages = build_stages(cam, out)
    paths = {"tracks": out / "tracks.txt", "events": out / "events.jsonl"}
    if video:
        paths["video"] = out / "annotated.mp4"
    meta = {"source": str(spec), "camera": camera_id, "detector": detector, "tracker": tracker,
            "params": {"detector": det_params, "tracker": trk_params, "blobs": blob_params},
            "detect_size": detect_size, "db": None, "out": str(out)}
    opened = open_source(spec, fps=cam.fps if cam else None, reconnect=reconnect, on_notice=warn)
    if frame_range is not None:
        from livetrack.io.frame_range import FrameRange

        try:
            opened = FrameRange(opened, *frame_range)
        except BaseException:
            opened.close()
            raise
        meta["frame_range"] = list(frame_range)
    with opened as src:
        sinks: list[Any] = []
        try:
            sinks.append(MotTracksSink(paths["tracks"]))
            sinks.append(EventLog(paths["events"]))
            if db is not None:
                from livetrack.store import StoreSink

                sink = StoreSink(db, camera=camera_id, live=bool(getattr(src, "is_live", False)))
                meta["db"] = sink.store.label
                sinks.append(sink)
            if video:
                layers: list[Any] = [DetectionAnnotator()]
                layers += stages.annotators if stages else []
                layers += [TrackAnnotator(), CaptionAnnotator(f"{detector} + {tracker}")]
                sinks.append(AnnotatedVideoSink(paths["video"], src.fps, annotators=layers))
            if stages is not None:
                from livetrack.apps.site import CameraAssets

                sinks.append(CameraAssets(out, stages.heatmap))
        except BaseException:
            for s in sinks:
                s.close()
            raise
        pipe = Pipeline(src, det, trk, stages.analytics if stages else (), sinks,
                        detect_size=detect_size, camera=camera_id, finish=finish)
        summary = run_job(pipe, summary_path=out / "summary.json", meta=meta, outputs=paths,
                          desc=f"run {detector}+{tracker}", total=frame_total(src, max_frames),
                          max_frames=max_frames, progress=progress, on_frame=on_frame)
    return RunSummary.from_dict(summary)


def command(args: argparse.Namespace) -> int:
    """``livetrack run``: print where the outputs are; 0 on success."""
    from livetrack.textvalues import parse_params

    s = run_track(
        args.source,
        args.detector,
        args.tracker,
        args.out,
        params=parse_params(args.param),
        max_frames=args.max_frames,
        progress=not args.quiet,
        video=not getattr(args, "no_video", False),
        detect_size=getattr(args, "detect_size", None),
        config=getattr(args, "config", None),
        camera=getattr(args, "camera", None),
        db=getattr(args, "db", None),
        store=not getattr(args, "no_db", False),
        reconnect=getattr(args, "reconnect", None),
    )
    counts = ", ".join(f"{k.removeprefix('track_')} {v}" for k, v in s.events.items()) or "none"
    print(f"{s.frames} frames, {s.detections} detections, {s.tracks} tracks, {s.fps:.0f} fps "
          f"({s.detector} + {s.tracker}); events: {counts}")
    for key in ("video", "tracks", "events"):
        if key in s.outputs:
            print(f"{key + ':':<8} {s.outputs[key]}")
    if s.db:
        print(f"{'db:':<8} {s.db}")
    print(f"summary: {Path(s.out) / 'summary.json'}")
    if s.error:
        print(f"livetrack: warning: {s.error}", file=sys.stderr)
    return 0


# --------------------------------------------------------------------------- track-detections


def _sequence_info(det_path: Path) -> tuple[tuple[int, int] | None, int | None]:
    """Image size and length of the MOTChallenge sequence holding ``<SEQ>/det/det.txt``
    (from its ``seqinfo.ini`` or the known MOT15 sequences), else ``(None, None)``."""
    from livetrack.io.mot import open_mot_sequence

    if det_path.parent.name != "det":
        return None, None
    try:
        seq = open_mot_sequence(det_path.parent.parent)
    except LivetrackError:
        return None, None
    return seq.size, seq.length


def track_detections(
    det_path: str | Path,
    out_path: str | Path,
    tracker: str | None = None,
    *,
    params: dict[str, Any] | None = None,
    frames: int | None = None,
    size: tuple[int, int] | None = None,
    offline: bool = False,
) -> dict[str, Any]:
    """Track a MOTChallenge detection file and write the tracks file.

    Every track the tracker reports is written (confirmed tracks matched in the
    frame and, as the tracker is tuned for, confidently coasting ones).

    Parameters
    ----------
    det_path : str or Path
        ``det.txt`` (``frame,-1,x,y,w,h,score,...``, 1-based frames).
    out_path : str or Path
        Output tracks file (written atomically).
    tracker : str, optional
        Tracker name (default ``DEFAULT_TRACKER``).
    params : dict, optional
        Tracker parameters.
    frames : int, optional
        Sequence length; default the sequence's ``seqLength`` when ``det_path``
        is ``<SEQ>/det/det.txt`` of a known sequence, else the last frame holding
        a detection.  Frames without detections are given to the tracker empty.
    size : (int, int), optional
        Image ``(width, height)``, so that tracks coasting out of the image end;
        default the sequence's size when known, else unknown.
    offline : bool
        Apply the offline pass :func:`livetrack.track.offline.postprocess` (gap
        interpolation, short tracks dropped) before writing.

    Returns
    -------
    dict
        ``tracker``, ``frames``, ``detections``, ``tracks`` (distinct ids),
        ``rows``, ``updates_per_s``, ``out``.

    Raises
    ------
    LivetrackError
        Unknown tracker or parameter, malformed detection line (named), or an
        output that cannot be written; nothing is written then.
    """
    from livetrack.io.mot import UnsortedFramesError

    trackers, default_tracker = _trackers()
    name = tracker or default_tracker
    det_path, out_path = Path(det_path), Path(out_path)
    seq_size, seq_length = _sequence_info(det_path)
    size = size or seq_size
    trk_params = dict(params or {})
    if size is not None and "frame_size" in tracker_parameter_names(name):
        trk_params.setdefault("frame_size", tuple(size))
    trk = trackers.build(name, **trk_params)  # a bad tracker or parameter fails before reading
    if frames is not None and frames < 0:
        raise ConfigError(f"--frames {frames}: must be >= 0")
    ensure_dir(out_path.parent, "output folder of the tracks file")
    n = frames if frames is not None else seq_length
    try:
        return _track_detection_stream(det_path, out_path, trk, name, n, offline, streaming=True)
    except UnsortedFramesError:  # a file out of frame order is read whole, by a fresh tracker
        return _track_detection_stream(det_path, out_path, trackers.build(name, **trk_params),
                                       name, n, offline, streaming=False)


def _track_detection_stream(det_path: Path, out_path: Path, trk: Any, name: str,
                            n: int | None, offline: bool, *, streaming: bool) -> dict[str, Any]:
    """Run ``trk`` over the frames of ``det_path`` (1..``n``, or up to the last frame with a
    detection) and write the reported tracks; the work and memory follow the file's rows.

    Frames come from :func:`livetrack.io.mot.iter_mot_detections` (a block of text at a time)
    or, for a file out of frame order, from the whole file.  Once the tracker holds no live
    track, the empty frames up to the next detection change nothing and are skipped, so a
    frame number of 1e9 costs only its own row.  The rows go, a frame at a time, to a
    temporary file that replaces ``out_path`` when the run is complete (with ``offline``,
    the table is kept and post-processed first).
    """
    import time

    import numpy as np

    from livetrack.io.files import LineWriter, atomic_path
    from livetrack.io.mot import (
        format_mot_lines,
        iter_mot_detections,
        read_mot_detections,
    )

    if streaming:
        stream: Iterator[tuple[int, Detections]] = iter_mot_detections(det_path)
    else:
        stream = iter(read_mot_detections(det_path).items())
    reported_codes = Tracks.codes((TrackState.TRACKING, TrackState.RECOVERY))
    empty = Detections.empty()
    has_len = hasattr(trk, "__len__")
    kept: list[np.ndarray] = []
    counts = {"det": 0, "rows": 0, "updates": 0}
    ids: set[int] = set()
    elapsed = 0.0

    with atomic_path(out_path, "tracks file") as tmp:
        writer = LineWriter(tmp, "tracks file", shown_as=out_path)

        def step(f: int, d: Detections) -> bool:
            """One tracker update; whether the tracker still holds a track."""
            nonlocal elapsed
            t0 = time.perf_counter()
            tracks = trk.update(d)
            elapsed += time.perf_counter() - t0
            counts["updates"] += 1
            counts["det"] += len(d)
            tracks = Tracks.coerce(tracks)
            live = tracks[np.isin(tracks.state, reported_codes)]
            if len(live):
                xyxy = live.xyxy.astype(np.float64)  # w, h in float64, as track_rows has them
                rows = np.column_stack([np.full(len(live), float(f)), live.id.astype(np.float64),
                                        xyxy[:, :2], xyxy[:, 2:] - xyxy[:, :2],
                                        live.score.astype(np.float64)])
                rows = rows[np.argsort(rows[:, 1], kind="stable")]
                ids.update(int(i) for i in rows[:, 1])
                counts["rows"] += len(rows)
                if offline:
                    kept.append(rows)
                else:
                    writer.write_lines(format_mot_lines(rows))
            return not has_len or len(trk) > 0

        f = 1  # the next frame to give the tracker
        last = 0
        try:
            for frame, d in stream:
                if n is not None and frame > n:
                    break
                while f < frame:  # empty frames, while a track is alive to coast
                    alive = step(f, empty)
                    f += 1
                    if not alive:
                        f = frame
                step(frame, d)
                f, last = frame + 1, frame
            end = n if n is not None else last
            while f <= end and step(f, empty):
                f += 1
            if offline:
                from livetrack.track.offline import postprocess

                table = postprocess(np.concatenate(kept) if kept else np.zeros((0, 7)))
                table = table[np.lexsort((table[:, 1], table[:, 0]))] if len(table) else table
                writer.write_lines(format_mot_lines(table))
                counts["rows"] = len(table)
                ids = set(np.unique(table[:, 1]).astype(int).tolist())
        finally:
            writer.close()
    return {"tracker": name, "frames": end, "detections": counts["det"],
            "tracks": len(ids), "rows": counts["rows"],
            "updates_per_s": round(counts["updates"] / elapsed, 1) if elapsed > 0 else 0.0,
            "out": str(out_path)}


def _next_at_or_after(frames: list[int], f: int, end: int) -> int:
    """The first of the sorted ``frames`` at or after ``f``, else ``end``."""
    import bisect

    i = bisect.bisect_left(frames, f)
    return frames[i] if i < len(frames) else end


def track_detections_command(args: argparse.Namespace) -> int:
    """``livetrack track-detections``: print the counts; 0 on success."""
    from livetrack.textvalues import parse_params, parse_size

    r = track_detections(args.det_txt, args.out, args.tracker, params=parse_params(args.param),
                         frames=args.frames, size=parse_size(args.size) if args.size else None,
                         offline=args.offline)
    print(f"{r['frames']} frames, {r['detections']} detections -> {r['tracks']} tracks "
          f"({r['rows']} rows, {r['updates_per_s']:.0f} updates/s, {r['tracker']}): {r['out']}")
    return 0
