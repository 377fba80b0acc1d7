"""A camera of a deployment file as pipeline stages: detector, tracker, analytics, sinks.

One job: turn a :class:`~livetrack.config.CameraConfig` into the objects a
:class:`~livetrack.pipeline.Pipeline` runs, the same way for ``livetrack run
--config``, the demo and the dashboard: the motion detector and the tracker of
the camera, its analytics steps in a fixed order (zones, lines, stationary
objects, speed, abandoned objects, the heatmap, speeds on events, snapshots
last, so every event gets its picture), and its drawing layers (zones and
lines with their counts).  This module implements no paper.
"""

from __future__ import annotations

import json
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from livetrack.config import CameraConfig, build_dataclass
from livetrack.errors import ConfigError
from livetrack.io.files import atomic_write_image, ensure_dir
from livetrack.types import Event, FrameResult

#: drawing colours (BGR)
_ZONE = (80, 200, 80)
_LINE = (0, 200, 255)


def _tables(camera: CameraConfig, key: str) -> list[tuple[dict[str, Any], str]]:
    out = []
    for table in camera.analytics.get(key, []):
        t = dict(table)
        where = t.pop("__where__", f"{camera.where}.{key}")
        out.append((t, where))
    return out


def _int_keys(value: Any) -> Any:
    """TOML table keys are strings: ``{"0": 10}`` -> ``{0: 10}`` for per-class mappings."""
    if isinstance(value, dict):
        try:
            return {int(k): v for k, v in value.items()}
        except ValueError:
            return value
    return value


class SpeedOnEvents:
    """Analytics step: copy each track's current speed into its events' ``speed_kmh``.

    Runs after the speed step, so that a line crossing or a zone entry carries the
    speed of the object at that moment (the report's speed histogram reads it).
    """

    def update(self, result: FrameResult) -> list[Event]:
        speed = result.extras.get("speed")
        if not speed or not result.events:
            return []
        from livetrack.analytics.speed import speed_of

        for e in result.events:
            if e.track_id < 0 or "speed_kmh" in e.data:
                continue
            s = speed_of(speed, e.track_id)
            if s is not None and s.get("speed_kmh") is not None:
                e.data["speed_kmh"] = round(float(s["speed_kmh"]), 2)
        return []


@dataclass
class CameraStages:
    """What :func:`build_stages` made of a camera."""

    analytics: list[Any] = field(default_factory=list)
    #: one key per analytics step: its section and table, so that a rebuild after an edit
    #: can keep the steps (and their state) whose table did not change
    keys: list[str] = field(default_factory=list)
    annotators: list[Any] = field(default_factory=list)
    heatmap: Any = None
    zones: list[Any] = field(default_factory=list)
    lines: list[Any] = field(default_factory=list)


def _key(section: str, table: Any) -> str:
    return section + ":" + json.dumps(table, sort_keys=True, default=str)


def build_stages(camera: CameraConfig, folder: Path | None, *, split: bool = False
                 ) -> CameraStages:
    """The analytics steps and drawing layers of ``camera`` (``folder``: its outputs).

    With ``split`` every zone and every line is a step of its own (the
    dashboard edits one shape at a time and keeps the state of the others).

    Raises
    ------
    ConfigError
        Any invalid analytics table, named by file and key.
    """
    from livetrack.analytics import (
        Calibration,
        HeatmapAnalytics,
        HeatmapConfig,
        Line,
        LineAnalytics,
        SpeedAnalytics,
        SpeedConfig,
        SpeedLimit,
        StationaryAnalytics,
        StationaryConfig,
        Zone,
        ZoneAnalytics,
    )
    from livetrack.analytics.abandoned import AbandonedConfig, AbandonedObjects

    out = CameraStages()
    file = camera.file or "<config>"

    def add(step: Any, section: str, table: Any) -> None:
        out.analytics.append(step)
        out.keys.append(_key(section, table))

    zones, zone_keys = [], []
    for t, where in _tables(camera, "zone"):
        zone_keys.append(dict(t))
        if "loiter_s" in t:
            t["loiter_s"] = _int_keys(t["loiter_s"])
        zones.append(build_dataclass(Zone, t, where, file))
    names = [z.name for z in zones]
    line_tables = _tables(camera, "line")
    lines = [build_dataclass(Line, t, where, file) for t, where in line_tables]
    try:
        if zones:
            ZoneAnalytics(zones)  # one error for the whole set (e.g. two zones with one name)
        if lines:
            LineAnalytics(lines)
    except ConfigError as exc:
        raise ConfigError(f"{file}: {camera.where}: {exc}") from None
    if split:
        for z, t in zip(zones, zone_keys, strict=True):
            add(ZoneAnalytics([z]), "zone", t)
        for ln, (t, _) in zip(lines, line_tables, strict=True):
            add(LineAnalytics([ln]), "line", t)
    else:
        if zones:
            add(ZoneAnalytics(zones), "zones", zone_keys)
        if lines:
            add(LineAnalytics(lines), "lines", [t for t, _ in line_tables])
    for t, where in _tables(camera, "stationary"):
        add(StationaryAnalytics(build_dataclass(StationaryConfig, t, where, file)), "stationary", t)
    cal = _tables(camera, "calibration")
    if cal:
        t, where = cal[0]
        cal_key = _key("calibration", t) + _key("zones", names)
        t = dict(t)
        speed_opts = dict(t.pop("speed", {}) or {})
        calibration = build_dataclass(Calibration, t, where, file,
                                      extra={"name": camera.id} if "name" not in t else None)
        limits = []
        for i, lim in enumerate(speed_opts.pop("limits", []) or []):
            limits.append(build_dataclass(SpeedLimit, lim, f"{where}.speed.limits[{i}]", file))
        cfg = build_dataclass(SpeedConfig, speed_opts, f"{where}.speed", file,
                              extra={"calibration": calibration, "limits": tuple(limits)})
        for lim in limits:
            if isinstance(lim.zone, str) and lim.zone not in names:
                raise ConfigError(f"{file}: {where}.speed.limits: zone {lim.zone!r} is not a "
                                  f"zone of this camera ({', '.join(names) or 'none'})")
        out.analytics.append(SpeedAnalytics(cfg))
        out.keys.append(cal_key)
        add(SpeedOnEvents(), "speed_on_events", None)
    for t, where in _tables(camera, "abandoned"):
        key = dict(t)
        if "person_classes" in t:
            t["person_classes"] = tuple(t["person_classes"])
        add(AbandonedObjects(build_dataclass(AbandonedConfig, t, where, file)), "abandoned", key)
    heat = _tables(camera, "heatmap")
    if heat or zones or lines:
        t, where = heat[0] if heat else ({}, f"{camera.where}.heatmap")
        key = dict(t)
        if "grid" in t:
            t["grid"] = tuple(t["grid"])
        out.heatmap = HeatmapAnalytics(build_dataclass(HeatmapConfig, t, where, file))
        add(out.heatmap, "heatmap", key)
    snap = _tables(camera, "snapshots")
    snap_opts = dict(snap[0][0]) if snap else {}
    bad = sorted(set(snap_opts) - {"enabled", "margin", "quality"})
    if bad:
        raise ConfigError(f"{file}: {snap[0][1]}.{bad[0]} is not a known key; valid: "
                          "enabled, margin, quality")
    if folder is not None and snap_opts.pop("enabled", True):
        from livetrack.analytics.snapshots import Snapshots

        add(Snapshots(folder, **snap_opts), "snapshots", snap_opts)
    out.zones, out.lines = zones, lines
    out.annotators = [GeometryAnnotator(zones, lines)] if zones or lines else []
    return out


class GeometryAnnotator:
    """Drawing layer: zones (with the ids inside) and directed lines (with their counts)."""

    def __init__(self, zones: list[Any], lines: list[Any]) -> None:
        self.zones = zones
        self.lines = lines
        self._pixels: dict[str, np.ndarray] = {}

    def _poly(self, zone: Any, size: tuple[int, int]) -> np.ndarray:
        if zone.name not in self._pixels:
            self._pixels[zone.name] = np.round(zone.pixels(size)).astype(np.int32)
        return self._pixels[zone.name]

    def annotate(self, scene: np.ndarray, result: FrameResult) -> np.ndarray:
        import cv2

        h, w = scene.shape[:2]
        state = result.extras.get("zones") or {}
        for z in self.zones:
            poly = self._poly(z, (w, h))
            inside = len((state.get(z.name) or {}).get("ids", []))
            cv2.polylines(scene, [poly.reshape(-1, 1, 2)], True, _ZONE, 2 if inside else 1)
            x, y = poly[:, 0].min(), poly[:, 1].min()
            cv2.putText(scene, f"{z.name} {inside}", (int(x), max(10, int(y) - 3)),
                        cv2.FONT_HERSHEY_SIMPLEX, 0.35, _ZONE, 1, cv2.LINE_AA)
        counts = result.extras.get("lines") or {}
        for ln in self.lines:
            a, b = (np.round(p).astype(int) for p in ln.pixels((w, h)))
            cv2.arrowedLine(scene, tuple(a), tuple(b), _LINE, 1, cv2.LINE_AA, tipLength=0.04)
            per = counts.get(ln.name) or {}
            text = " ".join(f"{d}:{(per.get(d) or {}).get('total', 0)}" for d in ln.directions)
            cv2.putText(scene, f"{ln.name} {text}", (int(a[0]) + 3, int(a[1]) - 3),
                        cv2.FONT_HERSHEY_SIMPLEX, 0.35, _LINE, 1, cv2.LINE_AA)
        return scene


class CameraAssets:
    """Pipeline sink: a frame of the camera (``frame.jpg``) and, at the end, its heatmap.

    ``livetrack report`` draws the heatmap over that frame.
    """

    def __init__(self, folder: str | Path, heatmap: Any = None, frame_index: int = 0) -> None:
        self.folder = ensure_dir(folder)
        self.heatmap = heatmap
        self.frame_index = frame_index
        self._written = False

    def write(self, result: FrameResult) -> None:
        if not self._written and result.frame.index >= self.frame_index:
            atomic_write_image(self.folder / "frame.jpg", result.frame.image, "camera frame")
            self._written = True

    def close(self) -> None:
        if self.heatmap is None:
            return
        from livetrack.io.files import atomic_path

        with atomic_path(self.folder / "heatmap.npz", "heatmap", suffix=".npz") as tmp:
            with open(tmp, "wb") as f:
                np.savez(f, grid=np.asarray(self.heatmap.heat),
                         cells=np.asarray(self.heatmap.config.grid))
