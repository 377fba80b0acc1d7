"""Every algorithm registry of livetrack, by kind: what ``livetrack methods`` lists.

One :class:`Family` per registry (background models, multi-object trackers,
single-object trackers, face detectors, liveness models) with its default and
the options that take its names.  This module imports only the registries, which
import nothing heavy, so the command line reads the kinds from it while parsing.
"""

from __future__ import annotations

from dataclasses import dataclass

from livetrack.detect.registry import FACE_DETECTOR_AUTO, FACE_DETECTORS
from livetrack.liveness.registry import LIVENESS_MODELS
from livetrack.motion.registry import DEFAULT_MODEL, MODELS
from livetrack.registry import Registry
from livetrack.track.registry import DEFAULT_TRACKER, TRACKERS
from livetrack.track.single.registry import DEFAULT_SINGLE_TRACKER, SINGLE_TRACKERS


@dataclass(frozen=True)
class Family:
    """One registry as ``livetrack methods`` shows it.

    Parameters
    ----------
    kind : str
        The ``--kind`` value and the ``kind`` field of ``--json`` records.
    title : str
        Plural heading ("background models").
    singular : str
        One entry's family in messages ("background model").
    registry : Registry
        The names and factories.
    default : str or None
        The entry used when no name is given, if one is.
    options : str
        The command-line options that take these names.
    note : str
        Extra text for the heading (what the default means when it is no entry).
    """

    kind: str
    title: str
    singular: str
    registry: Registry
    default: str | None
    options: str
    note: str = ""


#: kind -> family, in the order ``livetrack methods`` prints them
FAMILIES: dict[str, Family] = {
    f.kind: f
    for f in (
        Family("models", "background models", "background model", MODELS, DEFAULT_MODEL,
               "detect --method, run --detector, track --detector, eval cdnet --method"),
        Family("trackers", "multi-object trackers", "multi-object tracker", TRACKERS,
               DEFAULT_TRACKER, "run --tracker, track-detections --tracker"),
        Family("single", "single-object trackers", "single-object tracker", SINGLE_TRACKERS,
               DEFAULT_SINGLE_TRACKER, "track --tracker, eval sot --tracker"),
        Family("faces", "face detectors", "face detector", FACE_DETECTORS, None,
               "liveness gather/run --face-detector", f"default {FACE_DETECTOR_AUTO}"),
        Family("liveness", "liveness models", "liveness model", LIVENESS_MODELS, None,
               "liveness train --model"),
    )
}

#: the ``--kind`` choices
KINDS: tuple[str, ...] = tuple(FAMILIES)


def find(name: str, kinds: tuple[str, ...] | None = None) -> list[Family]:
    """The families (of ``kinds``, default all) that have an entry called ``name``."""
    return [f for k, f in FAMILIES.items() if (kinds is None or k in kinds) and name in f.registry]
