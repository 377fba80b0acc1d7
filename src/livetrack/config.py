"""The deployment file: cameras, their pipelines and their analytics, in one TOML file.

One job: read and validate a site description, so that ``livetrack run SOURCE
--config site.toml``, ``livetrack demo`` and the dashboard build the same
pipelines from it.  Every mistake ends in one :class:`~livetrack.errors.ConfigError`
line that names the file, the key (``camera[0].zone[1].polygon``) and the fix.

The file (see the example shipped as ``livetrack/data/site_example.toml``)::

    [output]
    folder = "livetrack_site"        # outputs of every camera, one sub-folder each
    db = "events.db"                 # SQLite file in the folder, or postgresql://...

    [[camera]]
    id = "street"                    # names the camera in events and the store
    source = "synth:scenario=street,n_frames=500"   # a relative path is relative to this file
    detect_size = 180                # working resolution (WxH or a height), optional
    fps = 25                         # for sources that do not say, optional

    [camera.detector]                # background model and its options
    method = "kestrel"
    shadows = false
    params = { }                     # the model's parameters (livetrack methods NAME)
    blobs = { min_area = 50 }        # blob-stage parameters

    [camera.tracker]
    name = "kalman"
    params = { max_misses = 30 }

    [[camera.zone]]                  # zones, lines, calibration and the other analytics:
    name = "wait"                    # see livetrack.analytics for every key
    polygon = [[66, 194], [113, 194], [121, 159], [82, 159]]

    [[camera.line]]
    name = "gate"
    a = [160, 217]
    b = [160, 120]

Sections that hold the parameters of a configuration dataclass (zones, lines,
calibration, stationary and abandoned objects, heatmap) accept exactly that
dataclass's fields; unknown keys are refused with the list of valid ones.
This module implements no paper.
"""

from __future__ import annotations

import dataclasses
import difflib
import tomllib
import typing
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from livetrack.errors import ConfigError, LivetrackError
from livetrack.params import check_fields

__all__ = [
    "CameraConfig",
    "Deployment",
    "DetectorConfig",
    "OutputConfig",
    "TrackerConfig",
    "build_dataclass",
    "example_config_path",
    "dump_config",
    "load_config",
    "parse_config",
    "save_config",
]


def example_config_path() -> Path:
    """The example deployment file shipped with the package (the demo's)."""
    return Path(__file__).resolve().parent / "data" / "site_example.toml"


class _Table:
    """A TOML table with its file and key path, for one-line errors."""

    def __init__(self, data: Any, where: str, source: str) -> None:
        if not isinstance(data, dict):
            raise ConfigError(f"{source}: {where} must be a table ([section] or {{ key = value }}),"
                              f" got {type(data).__name__}")
        self.data = data
        self.where = where
        self.source = source

    def error(self, key: str, message: str) -> ConfigError:
        return ConfigError(f"{self.source}: {self._key(key)} {message}")

    def _key(self, key: str) -> str:
        return f"{self.where}.{key}" if self.where else key

    def check_keys(self, allowed: typing.Iterable[str]) -> None:
        allowed = list(allowed)
        for key in self.data:
            if key not in allowed:
                near = difflib.get_close_matches(key, allowed, n=1)
                hint = f"did you mean {near[0]!r}? " if near else ""
                raise self.error(key, f"is not a known key; {hint}valid: {', '.join(allowed)}")

    def get(self, key: str, kind: type | tuple[type, ...], default: Any = None,
            required: bool = False) -> Any:
        if key not in self.data:
            if required:
                raise ConfigError(f"{self.source}: {self._key(key)} is missing; add it")
            return default
        value = self.data[key]
        kinds = kind if isinstance(kind, tuple) else (kind,)
        ok = isinstance(value, kinds) and not (isinstance(value, bool) and bool not in kinds)
        if float in kinds and isinstance(value, int) and not isinstance(value, bool):
            ok, value = True, float(value)
        if not ok:
            names = " or ".join(k.__name__ for k in kinds)
            raise self.error(key, f"must be {names}, got {value!r}")
        return value

    def table(self, key: str) -> _Table | None:
        if key not in self.data:
            return None
        return _Table(self.data[key], self._key(key), self.source)

    def tables(self, key: str) -> list[_Table]:
        value = self.data.get(key, [])
        if isinstance(value, dict):
            value = [value]
        if not isinstance(value, list):
            raise self.error(key, f"must be a list of tables ([[{self._key(key)}]]), "
                                  f"got {type(value).__name__}")
        return [_Table(v, f"{self._key(key)}[{i}]", self.source) for i, v in enumerate(value)]


def _coerce(value: Any, annotation: Any) -> Any:
    """TOML arrays become tuples (nested too) where the field is not a list or dict."""
    if isinstance(value, list):
        origin = typing.get_origin(annotation) if not isinstance(annotation, str) else None
        if origin is list:
            return value
        return tuple(_coerce(v, None) for v in value)
    return value


def build_dataclass(cls: type, table: Any, where: str, source: str,
                    extra: dict[str, Any] | None = None) -> Any:
    """An instance of dataclass ``cls`` from a TOML table, with one-line errors.

    Keys must be fields of ``cls`` and values of their kinds
    (:func:`livetrack.params.check_fields`); arrays become tuples; ``extra`` adds
    values (e.g. the frame size).  A ``LivetrackError`` or ``TypeError`` /
    ``ValueError`` raised by the dataclass's own validation is reported with the
    file and the section.
    """
    t = _Table(table, where, source)
    fields = {f.name: f for f in dataclasses.fields(cls)}
    t.check_keys([k for k in fields if not (extra and k in extra)])
    hints = typing.get_type_hints(cls) if hasattr(cls, "__annotations__") else {}
    kwargs = {k: _coerce(v, hints.get(k)) for k, v in t.data.items()}
    check_fields(cls, kwargs, f"{source}: {where}")
    kwargs.update(extra or {})
    missing = [k for k, f in fields.items() if k not in kwargs and f.default is
               dataclasses.MISSING and f.default_factory is dataclasses.MISSING and f.init]
    if missing:
        raise ConfigError(f"{source}: {where} is missing {', '.join(missing)}; add "
                          f"{' and '.join(f'{m} = ...' for m in missing)}")
    try:
        return cls(**kwargs)
    except LivetrackError as exc:
        raise ConfigError(f"{source}: {where}: {exc}") from None
    except (TypeError, ValueError) as exc:
        raise ConfigError(f"{source}: {where}: {exc}") from None


# --------------------------------------------------------------------------- the model


@dataclass(frozen=True)
class DetectorConfig:
    """The detector of a camera: a background model, its options and the blob stage."""

    method: str = "kestrel"
    params: dict[str, Any] = field(default_factory=dict)
    shadows: bool = False
    illumination: bool = False
    scene_cut: bool = False
    blobs: dict[str, Any] = field(default_factory=dict)


@dataclass(frozen=True)
class TrackerConfig:
    """The multi-object tracker of a camera: a registry name and its parameters."""

    name: str = "kalman"
    params: dict[str, Any] = field(default_factory=dict)


@dataclass(frozen=True)
class CameraConfig:
    """One camera: where its frames come from, its pipeline and its analytics tables.

    ``analytics`` keeps the raw (already type-checked) tables of the analytics
    sections by kind (``"zone"``, ``"line"``, ``"calibration"``, ...), turned into
    analytics steps by :func:`livetrack.apps.site.build_analytics` once the
    frame size is known (zones may be given in fractions of the frame).
    """

    id: str
    source: str
    detect_size: Any = None
    fps: float | None = None
    detector: DetectorConfig = field(default_factory=DetectorConfig)
    tracker: TrackerConfig = field(default_factory=TrackerConfig)
    analytics: dict[str, list[dict[str, Any]]] = field(default_factory=dict)
    where: str = ""
    file: str = ""


@dataclass(frozen=True)
class OutputConfig:
    """Where a deployment writes: one folder, one event store."""

    folder: str = "livetrack_site"
    db: str = "events.db"

    def db_target(self, base: Path) -> str:
        """The store's URL, or its file path resolved against the output folder ``base``."""
        if "://" in self.db:
            return self.db
        p = Path(self.db)
        return str(p if p.is_absolute() else base / p)


@dataclass(frozen=True)
class Deployment:
    """A validated deployment file."""

    path: str
    cameras: tuple[CameraConfig, ...]
    output: OutputConfig

    def camera(self, camera_id: str) -> CameraConfig:
        """The camera called ``camera_id`` (one error line listing the ids otherwise)."""
        for c in self.cameras:
            if c.id == camera_id:
                return c
        raise ConfigError(f"{self.path}: no camera {camera_id!r}; cameras: "
                          f"{', '.join(c.id for c in self.cameras)}")


#: analytics sections of a camera: key -> list or single table
ANALYTICS_SECTIONS: dict[str, bool] = {
    "zone": True, "line": True, "calibration": False, "stationary": False,
    "abandoned": False, "heatmap": False, "snapshots": False,
    # the face-liveness monitor instead of motion detection (the dashboard's liveness mode)
    "liveness": False,
}
# calibration takes a [camera.calibration.speed] table of SpeedConfig options (and limits)
_CAMERA_KEYS = ("id", "source", "detect_size", "fps", "detector", "tracker",
                *ANALYTICS_SECTIONS)


def _resolve_source(source: str | int, config_file: str) -> str | int:
    """A relative file, folder or glob is relative to the deployment file's folder."""
    if (not isinstance(source, str) or config_file.startswith("<") or source.startswith("synth")
            or "://" in source or source.strip().isdigit() or Path(source).is_absolute()):
        return source
    return str(Path(config_file).resolve().parent / source)


def _camera(t: _Table, index: int) -> CameraConfig:
    t.check_keys(_CAMERA_KEYS)
    cid = t.get("id", str, default=f"camera{index}")
    if not cid or any(ch in cid for ch in "/\\\0") or cid in (".", ".."):
        raise t.error("id", f"{cid!r} must be a non-empty name without slashes")
    source = _resolve_source(t.get("source", (str, int), required=True), t.source)
    detect_size = t.get("detect_size", (str, int), default=None)
    if detect_size is not None:
        from livetrack.detect.scaled import parse_detect_size

        try:
            detect_size = parse_detect_size(detect_size)
        except ConfigError as exc:
            raise t.error("detect_size", str(exc).split(": ", 1)[-1]) from None
    fps = t.get("fps", float, default=None)
    if fps is not None and not 0 < fps <= 1000:
        raise t.error("fps", f"{fps} must be in (0, 1000]")
    detector = DetectorConfig()
    d = t.table("detector")
    if d is not None:
        d.check_keys([f.name for f in dataclasses.fields(DetectorConfig)])
        detector = DetectorConfig(
            method=d.get("method", str, "kestrel"), params=dict(d.get("params", dict, {})),
            shadows=d.get("shadows", bool, False), illumination=d.get("illumination", bool, False),
            scene_cut=d.get("scene_cut", bool, False), blobs=dict(d.get("blobs", dict, {})))
    tracker = TrackerConfig()
    k = t.table("tracker")
    if k is not None:
        k.check_keys([f.name for f in dataclasses.fields(TrackerConfig)])
        tracker = TrackerConfig(k.get("name", str, "kalman"), dict(k.get("params", dict, {})))
    analytics: dict[str, list[dict[str, Any]]] = {}
    for key, many in ANALYTICS_SECTIONS.items():
        if key not in t.data:
            continue
        tables = t.tables(key) if many else [t.table(key)]
        analytics[key] = [{"__where__": x.where, **x.data} for x in tables if x is not None]
    return CameraConfig(str(cid), str(source), detect_size, fps, detector, tracker, analytics,
                        t.where, t.source)


def parse_config(data: dict[str, Any], source: str = "<config>") -> Deployment:
    """Validate a parsed TOML document (see the module docstring)."""
    top = _Table(data, "", source)
    top.check_keys(("output", "camera"))
    output = OutputConfig()
    o = top.table("output")
    if o is not None:
        o.check_keys(("folder", "db"))
        output = OutputConfig(o.get("folder", str, output.folder), o.get("db", str, output.db))
    cams = top.tables("camera")
    if not cams:
        raise ConfigError(f"{source}: no [[camera]] section; add one with at least "
                          "source = \"...\"")
    cameras = tuple(_camera(t, i) for i, t in enumerate(cams))
    ids = [c.id for c in cameras]
    dup = sorted({i for i in ids if ids.count(i) > 1})
    if dup:
        raise ConfigError(f"{source}: camera ids {dup} appear more than once; give each "
                          "camera its own id")
    return Deployment(source, cameras, output)


def load_config(path: str | Path) -> Deployment:
    """Read and validate the deployment file at ``path``.

    Raises
    ------
    ConfigError
        A missing or unreadable file, one that is not UTF-8 or not TOML (with
        the line), or any invalid key or value (named).
    """
    from livetrack.io.files import read_text

    p = Path(path)
    text = read_text(p, "deployment file", ConfigError)
    try:
        data = tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        raise ConfigError(f"{p}: not valid TOML ({exc}); fix that line") from None
    return parse_config(data, str(p))


# --------------------------------------------------------------------------- writing back


def _plain(value: Any) -> Any:
    """Tuples to lists, recursively (TOML arrays), and drop ``None`` values of tables."""
    if isinstance(value, dict):
        return {str(k): _plain(v) for k, v in value.items() if v is not None and k != "__where__"}
    if isinstance(value, list | tuple):
        return [_plain(v) for v in value]
    return value


def _camera_table(c: CameraConfig) -> dict[str, Any]:
    t: dict[str, Any] = {"id": c.id, "source": c.source}
    if c.detect_size is not None:
        t["detect_size"] = (c.detect_size if isinstance(c.detect_size, int)
                            else f"{c.detect_size[0]}x{c.detect_size[1]}")
    if c.fps is not None:
        t["fps"] = c.fps
    d = c.detector
    t["detector"] = {"method": d.method, "params": dict(d.params)}
    for key in ("shadows", "illumination", "scene_cut"):
        if getattr(d, key):
            t["detector"][key] = True
    if d.blobs:
        t["detector"]["blobs"] = dict(d.blobs)
    t["tracker"] = {"name": c.tracker.name, "params": dict(c.tracker.params)}
    for key, many in ANALYTICS_SECTIONS.items():
        tables = c.analytics.get(key)
        if tables:
            t[key] = [dict(x) for x in tables] if many else dict(tables[0])
    return _plain(t)


def dump_config(deployment: Deployment) -> dict[str, Any]:
    """The TOML document of ``deployment`` (what :func:`parse_config` reads back).

    Examples
    --------
    >>> d = parse_config({"camera": [{"id": "a", "source": "synth", "zone": [
    ...     {"name": "z", "polygon": [[0, 0], [9, 0], [9, 9]]}]}]})
    >>> parse_config(dump_config(d)).cameras == d.cameras
    True
    """
    return {"output": {"folder": deployment.output.folder, "db": deployment.output.db},
            "camera": [_camera_table(c) for c in deployment.cameras]}


def save_config(deployment: Deployment, path: str | Path) -> Path:
    """Write ``deployment`` to ``path`` as TOML, atomically (comments are not kept).

    Raises
    ------
    OutputError
        The file cannot be written.
    """
    import tomli_w

    from livetrack.io.files import atomic_write_text

    text = ("# livetrack deployment file, written by the dashboard "
            "(livetrack serve); see livetrack/data/site_example.toml for every key\n\n"
            + tomli_w.dumps(dump_config(deployment)))
    out = Path(path)
    atomic_write_text(out, text, "deployment file")
    return out
