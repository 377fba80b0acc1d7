"""Scene analytics: pipeline steps that turn tracks into events (issue 10).

Each step is an analytics step of :class:`livetrack.Pipeline` (``update(result) ->
events``, ``finish(frame) -> events`` at the end of the stream), configured by small
validated dataclasses, and runs after the tracker; each sees the events of the tracker
and of the steps before it in ``result.events`` and leaves its per-frame state in
``result.extras`` (for the dashboard).  Per-frame work is vectorised over tracks x zones
and tracks x lines, with per-track state in arrays indexed by a track-slot map; Python
runs only for the events that fire.  Durations come from frame timestamps.  Every step
takes ``backend="auto" | "numba" | "numpy"``: the per-frame update as one compiled call
(:mod:`.kernels`, the default where numba is installed) or as vectorised numpy, with the
same events (the tests run both).

============================  ==========================================  =================
step (module)                 config                                      ``extras`` key
============================  ==========================================  =================
:class:`ZoneAnalytics`        :class:`Zone` (one per zone)                ``"zones"``
:class:`LineAnalytics`        :class:`Line` (one per line)                ``"lines"``
:class:`StationaryAnalytics`  :class:`StationaryConfig`                   ``"stationary"``
:class:`SpeedAnalytics`       :class:`SpeedConfig`, :class:`Calibration`, ``"speed"``
                              :class:`SpeedLimit`
:class:`HeatmapAnalytics`     :class:`HeatmapConfig`                      (attributes)
============================  ==========================================  =================

Events and their ``data`` keys (every box is ``[x1, y1, x2, y2]`` in pixels, every
duration in seconds of frame timestamps):

- ``zone_enter`` (start), ``zone_exit`` (end) -- :mod:`.zones`: ``zone``, ``class_id``,
  ``score``, ``box``, ``before``, ``after`` (``{"inside": [...], "entered": [...]}``: the
  zones the track is in, and every zone it has entered, before and after the event);
  ``zone_exit`` adds ``dwell_s`` and ``reason`` (``"left"``, ``"track_ended"``,
  ``"end_of_stream"``).
- ``loitering`` (start / end) -- :mod:`.zones`: the same keys plus ``dwell_s``; the end
  adds ``reason``.
- ``line_cross`` (instant) -- :mod:`.lines`: ``line``, ``direction``, ``class_id``,
  ``score``, ``box``.
- ``stationary`` (start / end) -- :mod:`.stationary`: ``class_id``, ``score``, ``box``,
  ``duration_s``; the end adds ``reason`` (``"moved"``, ``"unseen"``, ``"track_ended"``,
  ``"end_of_stream"``).
- ``speeding`` (start / end) -- :mod:`.speed`: ``zone``, ``class_id``, ``score``, ``box``,
  ``speed_kmh``, ``heading_deg``, ``limit_kmh``; the end adds ``max_kmh``, ``duration_s`` and
  ``reason`` (``"slowed"``, ``"left_zone"``, ``"no_speed"``, ``"track_ended"``,
  ``"end_of_stream"``).

:mod:`.heatmap` emits nothing: it keeps the occupancy heatmap and the :class:`Counts` of
the events above per zone / line, direction, class and time bucket.  :mod:`.geometry`
holds the shared tests (polygons, anchors, sides, segment intersection), :mod:`.kernels`
the numba backend.  The names below load on first access.

Examples
--------
>>> from livetrack.analytics import Line, LineAnalytics, Zone, ZoneAnalytics
>>> steps = [ZoneAnalytics([Zone("lot", [[0, 0], [1, 0], [1, 1], [0, 1]], units="fractions")]),
...          LineAnalytics([Line("gate", (0, 100), (320, 100))])]
>>> [type(s).__name__ for s in steps]
['ZoneAnalytics', 'LineAnalytics']
"""

from __future__ import annotations

from livetrack._lazy import lazy_exports

_EXPORTS = {
    "Zone": "livetrack.analytics.zones",
    "ZoneAnalytics": "livetrack.analytics.zones",
    "Line": "livetrack.analytics.lines",
    "LineAnalytics": "livetrack.analytics.lines",
    "StationaryConfig": "livetrack.analytics.stationary",
    "StationaryAnalytics": "livetrack.analytics.stationary",
    "Calibration": "livetrack.analytics.speed",
    "SpeedLimit": "livetrack.analytics.speed",
    "SpeedConfig": "livetrack.analytics.speed",
    "SpeedAnalytics": "livetrack.analytics.speed",
    "HeatmapConfig": "livetrack.analytics.heatmap",
    "HeatmapAnalytics": "livetrack.analytics.heatmap",
    "Counts": "livetrack.analytics.heatmap",
    "speed_of": "livetrack.analytics.speed",
}

__all__ = list(_EXPORTS)

__getattr__, __dir__ = lazy_exports(__name__, globals(), _EXPORTS)
