"""The registry of multi-object trackers: one line per configuration.

``TRACKERS.build("kalman", report_coasting=0)`` builds a tracker; ``livetrack
methods`` lists every entry with its documented parameters.  ``"kalman"`` is
:class:`~livetrack.track.multi.MultiTracker` with its tuned defaults; the
presets change the motion model (``"kalman_ca"``, ``"kalman_rw"``) or
reproduce SORT (``"sort"``, Bewley et al., ICIP 2016) for comparison; the
preset functions live in :mod:`livetrack.track.presets`, so that this module
imports nothing but the registry.  Every preset accepts any other :class:`MultiTracker` parameter as a keyword: it is marked
with :func:`~livetrack.registry.configured_by` and
:class:`~livetrack.track.config.MultiTrackerConfig`, so that the registry checks
and documents its own parameters followed by the other fields of the config.
"""

from __future__ import annotations

from livetrack.registry import Registry

TRACKERS = Registry("tracker")

_T = "livetrack.track"
TRACKERS.add("kalman", f"{_T}.multi:MultiTracker", "Kalman (constant velocity) + GIoU assignment + lifecycle, tuned on MOT15")
TRACKERS.add("kalman_ca", f"{_T}.presets:kalman_ca", "the same tracker with a constant-acceleration Kalman model")
TRACKERS.add("kalman_rw", f"{_T}.presets:kalman_rw", "the same tracker with a random-walk velocity and acceleration model")
TRACKERS.add("sort", f"{_T}.presets:sort", "SORT (Bewley et al. 2016): IoU >= 0.3, 3 hits, 1 frame of coasting, no output while coasting")

#: what the pipeline and ``livetrack track`` use without ``--tracker``
DEFAULT_TRACKER = "kalman"
