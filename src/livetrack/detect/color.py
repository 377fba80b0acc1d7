"""Colour-rule detector: HSV ranges per named class, size rules, vertical-bounds rule.

The colour-segmentation detector of the seed thesis (chapter 6.4): each class
of object is described by one or more boxes in HSV space (hue is a circle, so
red needs a range at each end of OpenCV's 0..179 hue axis, or one range whose
minimum hue is larger than its maximum); pixels inside a class's ranges form
its mask, which the blob stage (:func:`livetrack.motion.blobs.mask_to_detections`)
turns into boxes.  Two rules then clean the result:

- **Minimum size.** A class may require ``min_area`` foreground pixels and a
  ``min_width`` / ``min_height`` box size in pixels.
- **Vertical bounds.** A class that lists ``suppress_within = ["other"]`` has a
  detection *dropped* when it lies within the vertical bounds of a detection
  of one of the listed classes: detection ``d`` is dropped when some detection
  ``e`` of a listed class has ``e.y1 <= d.y1`` and ``d.y2 <= e.y2`` (the
  vertical extent of ``d`` is contained in that of ``e``; the horizontal
  position plays no part).  The rule is checked against every detection that
  passed the size rules, so its outcome does not depend on the order of the
  classes.  An empty list (the default) disables the rule for that class.

HSV conversion is OpenCV's (Smith, "Color gamut transform pairs", SIGGRAPH
1978): ``H`` in 0..179 (degrees / 2), ``S`` and ``V`` in 0..255.

Classes are read from a TOML file::

    [detector]            # optional; blob-stage and pre-processing settings
    blur = 5              # odd Gaussian kernel size before thresholding (0: none)
    open_size = 3
    close_size = 5
    merge_gap = 4.0
    fill_holes = true

    [[class]]
    name = "ball"
    hsv_min = [20, 120, 120]
    hsv_max = [35, 255, 255]
    min_area = 50

    [[class]]
    name = "shirt"
    ranges = [ { hsv_min = [0, 120, 80], hsv_max = [8, 255, 255] },
               { hsv_min = [172, 120, 80], hsv_max = [179, 255, 255] } ]
    min_height = 20
    suppress_within = ["ball"]
"""

from __future__ import annotations

import tomllib
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import Any

import cv2
import numpy as np

from livetrack.errors import ConfigError
from livetrack.motion.base import as_uint8_image
from livetrack.motion.blobs import BlobConfig
from livetrack.types import Detections

HSV = tuple[int, int, int]
#: the example class file shipped with the package (two teams and a ball)
EXAMPLE_CLASS_FILE = Path(__file__).resolve().parent.parent / "data" / "color_classes.toml"
#: OpenCV's largest value of each HSV channel for uint8 images
HSV_MAX: HSV = (179, 255, 255)

_CLASS_KEYS = (
    "name",
    "hsv_min",
    "hsv_max",
    "ranges",
    "min_area",
    "min_width",
    "min_height",
    "suppress_within",
)
_RANGE_KEYS = ("hsv_min", "hsv_max")
_DETECTOR_KEYS = ("blur", "open_size", "close_size", "merge_gap", "fill_holes")
_DETECTOR_TYPES: dict[str, Any] = {
    "blur": int,
    "open_size": int,
    "close_size": int,
    "merge_gap": (int, float),
    "fill_holes": bool,
}
_TYPE_NAMES = {
    "blur": "an odd integer or 0",
    "open_size": "an integer",
    "close_size": "an integer",
    "merge_gap": "a number",
    "fill_holes": "true or false",
}
_TOP_KEYS = ("class", "detector")


def _check_hsv(value: Any, key: str) -> HSV:
    """``value`` as an (h, s, v) triple of ints within OpenCV's ranges, else ConfigError."""
    if (
        not isinstance(value, Sequence)
        or isinstance(value, str)
        or len(value) != 3
        or not all(isinstance(v, int | np.integer) and not isinstance(v, bool) for v in value)
    ):
        raise ConfigError(f"{key}={value!r} must be three integers [h, s, v]")
    for channel, v, top in zip("hsv", value, HSV_MAX, strict=True):
        if not 0 <= v <= top:
            raise ConfigError(
                f"{key}={list(value)}: {channel}={v} is outside 0..{top} (OpenCV HSV: h 0..179, s, v 0..255)"
            )
    return int(value[0]), int(value[1]), int(value[2])


@dataclass(frozen=True)
class ColorClass:
    """One named colour class: HSV ranges and size / suppression rules.

    Parameters
    ----------
    name : str
        Class name, unique within a detector.
    ranges : sequence of (hsv_min, hsv_max)
        Inclusive HSV boxes ``([h, s, v], [h, s, v])``; a pixel belongs to the
        class when it lies in any of them.  A range whose minimum hue is larger
        than its maximum wraps through 0 (``[170, ..] .. [10, ..]`` is red).
    min_area : int
        Smallest detection in foreground pixels (0: no rule).
    min_width : int
        Smallest box width in pixels (0: no rule).
    min_height : int
        Smallest box height in pixels (0: no rule).
    suppress_within : sequence of str
        Names of other classes: a detection of this class whose vertical extent
        ``[y1, y2]`` lies within that of a detection of one of them is dropped.

    Raises
    ------
    ConfigError
        Naming the offending key when a value is out of range.
    """

    name: str
    ranges: tuple[tuple[HSV, HSV], ...]
    min_area: int = 0
    min_width: int = 0
    min_height: int = 0
    suppress_within: tuple[str, ...] = field(default=())

    def __post_init__(self) -> None:
        if not isinstance(self.name, str) or not self.name:
            raise ConfigError(f"name={self.name!r} must be a non-empty string")
        if not isinstance(self.ranges, Sequence) or len(self.ranges) == 0:
            raise ConfigError(f"class {self.name!r}: ranges must list at least one (hsv_min, hsv_max)")
        checked = []
        for i, pair in enumerate(self.ranges):
            if not isinstance(pair, Sequence) or len(pair) != 2:
                raise ConfigError(f"class {self.name!r}: ranges[{i}] must be (hsv_min, hsv_max)")
            try:
                lo = _check_hsv(pair[0], "hsv_min")
                hi = _check_hsv(pair[1], "hsv_max")
            except ConfigError as exc:
                raise ConfigError(f"class {self.name!r}: {exc}") from None
            if lo[1] > hi[1] or lo[2] > hi[2]:
                raise ConfigError(
                    f"class {self.name!r}: hsv_min={list(lo)} exceeds hsv_max={list(hi)} in s or v "
                    "(only hue may wrap)"
                )
            checked.append((lo, hi))
        object.__setattr__(self, "ranges", tuple(checked))
        for key in ("min_area", "min_width", "min_height"):
            v = getattr(self, key)
            if not isinstance(v, int | np.integer) or isinstance(v, bool) or v < 0:
                raise ConfigError(f"class {self.name!r}: {key}={v!r} must be an integer >= 0")
        sw = self.suppress_within
        if isinstance(sw, str) or not isinstance(sw, Sequence) or not all(isinstance(s, str) for s in sw):
            raise ConfigError(f"class {self.name!r}: suppress_within={sw!r} must be a list of class names")
        if self.name in sw:
            raise ConfigError(
                f"class {self.name!r}: suppress_within names the class itself; list other classes only"
            )
        object.__setattr__(self, "suppress_within", tuple(sw))

    def mask(self, hsv: np.ndarray) -> np.ndarray:
        """uint8 0/255 mask of the pixels of an OpenCV HSV image inside any of the ranges."""
        out = np.zeros(hsv.shape[:2], np.uint8)
        for lo, hi in self.ranges:
            if lo[0] <= hi[0]:
                out |= cv2.inRange(hsv, np.array(lo, np.uint8), np.array(hi, np.uint8))
            else:  # hue wraps through 0: [lo_h, 179] and [0, hi_h]
                out |= cv2.inRange(hsv, np.array(lo, np.uint8), np.array((179, hi[1], hi[2]), np.uint8))
                out |= cv2.inRange(hsv, np.array((0, lo[1], lo[2]), np.uint8), np.array(hi, np.uint8))
        return out


class ColorRuleDetector:
    """Detect objects by colour: one HSV rule set per named class.

    Parameters
    ----------
    classes : sequence of ColorClass
        The classes; ``Detections.class_id`` indexes this list.
    blobs : BlobConfig or None
        Blob-stage parameters shared by all classes (its ``min_area`` is
        replaced by each class's own).  ``None``: defaults with ``merge_gap=4``
        (colour masks are cleaner than motion masks, so less merging).
    blur : int
        Odd Gaussian kernel size applied before the HSV conversion to calm
        texture and sensor noise; 0 disables.

    Attributes
    ----------
    class_names : list of str
        Class names in ``class_id`` order.

    Raises
    ------
    ConfigError
        On duplicate class names, a ``suppress_within`` naming an unknown
        class, or an even ``blur``.
    """

    def __init__(
        self,
        classes: Sequence[ColorClass],
        *,
        blobs: BlobConfig | None = None,
        blur: int = 0,
    ) -> None:
        classes = list(classes)
        if not classes:
            raise ConfigError("ColorRuleDetector: no classes given; define at least one [[class]]")
        names = [c.name for c in classes]
        dupes = sorted({n for n in names if names.count(n) > 1})
        if dupes:
            raise ConfigError(f"ColorRuleDetector: duplicate class name(s) {', '.join(dupes)}")
        for c in classes:
            unknown = [s for s in c.suppress_within if s not in names]
            if unknown:
                raise ConfigError(
                    f"class {c.name!r}: suppress_within names unknown class(es) {', '.join(unknown)}; "
                    f"known: {', '.join(names)}"
                )
        if not isinstance(blur, int) or blur < 0 or (blur > 0 and blur % 2 == 0):
            raise ConfigError(f"ColorRuleDetector: blur={blur!r} must be 0 or an odd integer")
        self.classes: list[ColorClass] = classes
        self.blobs: BlobConfig = blobs if blobs is not None else BlobConfig(merge_gap=4.0)
        self.blur = blur
        #: union of the class masks of the last frame (uint8 0/255), ``None`` before the first
        self.last_mask: np.ndarray | None = None
        self._configs = [
            replace(self.blobs, min_area=c.min_area, masks=False, include_shadow=False)
            for c in classes
        ]
        # suppressor[i] = class ids whose detections suppress class i
        self._suppressors = [
            np.array([names.index(s) for s in c.suppress_within], np.int32) for c in classes
        ]

    @property
    def class_names(self) -> list[str]:
        """Class names in ``class_id`` order."""
        return [c.name for c in self.classes]

    # -- construction from configuration ----------------------------------------------------------

    @classmethod
    def from_toml(cls, path: str | Path) -> ColorRuleDetector:
        """Build a detector from a TOML class file (format in the module docstring).

        Raises
        ------
        ConfigError
            When the file is missing, is not valid TOML, or a key is missing,
            unknown or out of range; the message names the file and the key.
        """
        from livetrack.io.files import read_text

        path = Path(path)
        text = read_text(path, "colour class file", ConfigError)
        try:
            data = tomllib.loads(text)
        except tomllib.TOMLDecodeError as exc:
            raise ConfigError(f"colour class file {path} is not valid TOML: {exc}") from None
        return cls.from_dict(data, source=str(path))

    @classmethod
    def from_dict(cls, data: Mapping[str, Any], source: str = "<dict>") -> ColorRuleDetector:
        """Build a detector from the parsed form of a class file.

        Parameters
        ----------
        data : mapping
            ``{"class": [{...}, ...], "detector": {...}}`` as ``tomllib`` returns it.
        source : str
            Name used in error messages (the file name).
        """

        def fail(msg: str) -> ConfigError:
            return ConfigError(f"colour class file {source}: {msg}")

        unknown = sorted(set(data) - set(_TOP_KEYS))
        if unknown:
            raise fail(f"unknown key {unknown[0]!r}; valid top-level keys: class, detector")
        raw_classes = data.get("class")
        if not isinstance(raw_classes, list) or not raw_classes:
            raise fail("missing key 'class'; define classes as [[class]] tables")
        det_opts = data.get("detector", {})
        if not isinstance(det_opts, Mapping):
            raise fail("key 'detector' must be a table [detector]")
        unknown = sorted(set(det_opts) - set(_DETECTOR_KEYS))
        if unknown:
            raise fail(f"[detector]: unknown key {unknown[0]!r}; valid: {', '.join(_DETECTOR_KEYS)}")

        classes = []
        for i, raw in enumerate(raw_classes):
            where = f"class[{i}]"
            if not isinstance(raw, Mapping):
                raise fail(f"{where} must be a table")
            if "name" in raw:
                where = f"class[{i}] {raw['name']!r}"
            unknown = sorted(set(raw) - set(_CLASS_KEYS))
            if unknown:
                raise fail(f"{where}: unknown key {unknown[0]!r}; valid: {', '.join(_CLASS_KEYS)}")
            if "name" not in raw:
                raise fail(f"{where}: missing key 'name'")
            has_single = "hsv_min" in raw or "hsv_max" in raw
            if has_single and "ranges" in raw:
                raise fail(f"{where}: give either hsv_min/hsv_max or 'ranges', not both")
            if has_single:
                for key in _RANGE_KEYS:
                    if key not in raw:
                        raise fail(f"{where}: missing key {key!r}")
                ranges = [(raw["hsv_min"], raw["hsv_max"])]
            elif "ranges" in raw:
                if not isinstance(raw["ranges"], list) or not raw["ranges"]:
                    raise fail(f"{where}: key 'ranges' must be a non-empty list of tables")
                ranges = []
                for j, r in enumerate(raw["ranges"]):
                    if not isinstance(r, Mapping):
                        raise fail(f"{where}: ranges[{j}] must be a table {{hsv_min, hsv_max}}")
                    bad = sorted(set(r) - set(_RANGE_KEYS))
                    if bad:
                        raise fail(f"{where}: ranges[{j}]: unknown key {bad[0]!r}; valid: hsv_min, hsv_max")
                    for key in _RANGE_KEYS:
                        if key not in r:
                            raise fail(f"{where}: ranges[{j}]: missing key {key!r}")
                    ranges.append((r["hsv_min"], r["hsv_max"]))
            else:
                raise fail(f"{where}: missing key 'hsv_min' (or 'ranges')")
            try:
                classes.append(
                    ColorClass(
                        name=raw["name"],
                        ranges=tuple(ranges),
                        min_area=raw.get("min_area", 0),
                        min_width=raw.get("min_width", 0),
                        min_height=raw.get("min_height", 0),
                        suppress_within=raw.get("suppress_within", ()),
                    )
                )
            except ConfigError as exc:
                msg = str(exc).removeprefix(f"class {raw['name']!r}: ")
                raise fail(f"{where}: {msg}") from None

        for key, value in det_opts.items():
            ok = _DETECTOR_TYPES[key]
            if isinstance(value, bool) != (ok is bool) or not isinstance(value, ok):
                raise fail(f"[detector]: key {key!r}={value!r} must be {_TYPE_NAMES[key]}")
        blur = det_opts.get("blur", 0)
        blob_opts = {k: v for k, v in det_opts.items() if k != "blur"}
        try:
            blobs = replace(BlobConfig(merge_gap=4.0), **blob_opts)
            return cls(classes, blobs=blobs, blur=blur)
        except ConfigError as exc:
            raise fail(str(exc).removeprefix("ColorRuleDetector: ")) from None

    # -- detection --------------------------------------------------------------------------------

    def masks(self, image: np.ndarray) -> np.ndarray:
        """``(C, H, W)`` uint8 0/255 masks, one per class, of a BGR image."""
        image = as_uint8_image(image, "ColorRuleDetector")
        if image.ndim != 3:
            raise ConfigError(
                f"ColorRuleDetector: needs a colour (H x W x 3 BGR) image, got shape {image.shape}"
            )
        if self.blur:
            image = cv2.GaussianBlur(image, (self.blur, self.blur), 0)
        hsv = cv2.cvtColor(image, cv2.COLOR_BGR2HSV)
        return np.stack([c.mask(hsv) for c in self.classes])

    def detect(self, image: np.ndarray) -> Detections:
        """Find the objects of every class in a BGR image.

        Parameters
        ----------
        image : np.ndarray
            ``H x W x 3`` uint8 BGR image.

        Returns
        -------
        Detections
            Boxes after the size and vertical-bounds rules; ``class_id``
            indexes :attr:`class_names`; score is the blob fill ratio.
        """
        per_class = []
        masks = self.masks(image)
        self.last_mask = masks.max(axis=0)
        for k, (cls_mask, cfg, c) in enumerate(
            zip(masks, self._configs, self.classes, strict=True)
        ):
            d = cfg.apply(cls_mask)
            wh = d.xyxy[:, 2:] - d.xyxy[:, :2]
            d = d[(wh[:, 0] >= c.min_width) & (wh[:, 1] >= c.min_height)]
            d.class_id[:] = k
            per_class.append(d)
        kept = []
        for k, d in enumerate(per_class):
            sup = self._suppressors[k]
            if len(d) and len(sup):
                others = np.concatenate([per_class[j].xyxy for j in sup])
                inside = (others[None, :, 1] <= d.xyxy[:, None, 1]) & (
                    d.xyxy[:, None, 3] <= others[None, :, 3]
                )
                d = d[~inside.any(axis=1)]
            kept.append(d)
        return Detections.concatenate(kept)
