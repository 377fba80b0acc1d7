"""livetrack: live object detection and tracking in video.

The package is organised as a pipeline of small stages (see ``DESIGN``):
frame sources (:mod:`livetrack.io`), background models (:mod:`livetrack.motion`),
detectors (:mod:`livetrack.detect`), trackers (:mod:`livetrack.track`), the
:class:`Pipeline` that composes them, and evaluation protocols (:mod:`livetrack.eval`).

The public names are loaded lazily (PEP 562): ``import livetrack`` imports
neither numpy nor OpenCV, and ``livetrack.MultiTracker`` imports only what the
tracker needs, on first access.  ``__version__`` needs no import at all.
"""

from __future__ import annotations

from livetrack._lazy import lazy_exports

__version__ = "0.1.0"

#: public name -> the module that defines it; one line here exports one more name
_EXPORTS: dict[str, str] = {
    # errors
    "LivetrackError": "livetrack.errors",
    "ConfigError": "livetrack.errors",
    "DatasetError": "livetrack.errors",
    "ModelError": "livetrack.errors",
    "OutputError": "livetrack.errors",
    "SourceError": "livetrack.errors",
    # core types
    "Frame": "livetrack.types",
    "Detections": "livetrack.types",
    "Tracks": "livetrack.types",
    "Track": "livetrack.types",
    "TrackState": "livetrack.types",
    "Event": "livetrack.types",
    "FrameResult": "livetrack.types",
    # sources and detectors
    "open_source": "livetrack.io.sources",
    "MotionDetector": "livetrack.detect.motion",
    "ScaledDetector": "livetrack.detect.scaled",
    "build_model": "livetrack.motion.registry",
    # trackers
    "MultiTracker": "livetrack.track.multi",
    "MultiTrackerConfig": "livetrack.track.config",
    "TargetTracker": "livetrack.track.target",
    "TargetStage": "livetrack.track.target",
    # registries (light modules: listing names imports no algorithm)
    "MODELS": "livetrack.motion.registry",
    "TRACKERS": "livetrack.track.registry",
    "SINGLE_TRACKERS": "livetrack.track.single.registry",
    "FACE_DETECTORS": "livetrack.detect.registry",
    "LIVENESS_MODELS": "livetrack.liveness.registry",
    # the frame loop
    "Pipeline": "livetrack.pipeline",
    # analytics steps
    "ZoneAnalytics": "livetrack.analytics.zones",
    "LineAnalytics": "livetrack.analytics.lines",
    "StationaryAnalytics": "livetrack.analytics.stationary",
    "SpeedAnalytics": "livetrack.analytics.speed",
    "HeatmapAnalytics": "livetrack.analytics.heatmap",
    # sinks
    "AnnotatedVideoSink": "livetrack.io.sinks",
    "MotTracksSink": "livetrack.io.sinks",
    "BoxesCsvSink": "livetrack.io.sinks",
    "MaskFolderSink": "livetrack.io.sinks",
    "EventLog": "livetrack.io.sinks",
    "StoreSink": "livetrack.store",
    # the event store
    "open_store": "livetrack.store",
    "EventStore": "livetrack.store",
    # drawing
    "draw_detections": "livetrack.draw",
    "draw_tracks": "livetrack.draw",
    "MaskAnnotator": "livetrack.draw",
    "DetectionAnnotator": "livetrack.draw",
    "TrackAnnotator": "livetrack.draw",
    "LabelAnnotator": "livetrack.draw",
    "CaptionAnnotator": "livetrack.draw",
}

__all__ = [*_EXPORTS, "__version__"]

__getattr__, __dir__ = lazy_exports(__name__, globals(), _EXPORTS)
