"""Pipeline sinks: every output a job writes, in one place, all under one write policy.

A sink is anything with ``write(result)`` (a :class:`~livetrack.types.FrameResult`
per frame) and ``close()``; it may also define ``write_events(events)`` for the
events that belong to no frame (the ``track_ended`` of tracks still open when the
stream ends).  The :class:`~livetrack.pipeline.Pipeline` closes every sink once,
also on error or Ctrl-C.  Whole files (video) are written under a temporary name
and moved into place on close; line files (tracks, boxes, events) are written
whole lines at a time and flushed every frame (:mod:`livetrack.io.files`).

=======================  ==========================================================
:class:`AnnotatedVideoSink`  the frames with annotator layers drawn (``annotated.mp4``)
:class:`MotTracksSink`       MOTChallenge ``tracks.txt``
:class:`BoxesCsvSink`        one target's ``boxes.csv`` (single-target jobs)
:class:`MaskFolderSink`      one foreground-mask PNG per frame
:class:`EventLog`            JSON-lines ``events.jsonl``
:class:`StoreSink`           the event store (SQLite / PostgreSQL), :mod:`livetrack.store`
=======================  ==========================================================

``StoreSink`` is loaded on first access, so importing this package imports no SQLAlchemy.

To add a sink, write a class with ``write(result)`` and ``close()`` (see
``CONTRIBUTING.md``) and pass an instance in ``Pipeline(..., sinks=[...])``.
"""

from __future__ import annotations

from livetrack._lazy import lazy_exports
from livetrack.io.sinks.base import Sink
from livetrack.io.sinks.boxes import BOXES_HEADER, BoxesCsvSink
from livetrack.io.sinks.events import EventLog
from livetrack.io.sinks.masks import MaskFolderSink
from livetrack.io.sinks.tracks import MotTracksSink
from livetrack.io.sinks.video import AnnotatedVideoSink, VideoFile

__all__ = [
    "BOXES_HEADER",
    "AnnotatedVideoSink",
    "BoxesCsvSink",
    "EventLog",
    "MaskFolderSink",
    "MotTracksSink",
    "Sink",
    "StoreSink",
    "VideoFile",
]

#: names loaded on first access (their modules import SQLAlchemy)
_LAZY = {"StoreSink": "livetrack.store.sink"}

__getattr__, __dir__ = lazy_exports(__name__, globals(), _LAZY)
