"""Turn a foreground mask into :class:`~livetrack.types.Detections` (one box per object).

The classic blob stage of a background-subtraction detector (Cucchiara et al.,
"Detecting moving objects, ghosts and shadows in video streams", TPAMI 2003;
the seed thesis, chapter 6): clean the mask with morphology, label connected
components (Wu, Otoo & Suzuki, "Optimizing two-pass connected-component
labeling algorithms", 2009, as implemented by ``cv2.connectedComponentsWithStats``),
merge the fragments of one object, and drop what is too small.

Steps of :func:`mask_to_detections`:

1. **Binarise.** A uint8 mask is foreground where its value is above
   ``SHADOW`` (127); with ``include_shadow`` the shadow value counts too.  A
   bool mask is used as is; a float mask is foreground above 0.5.
2. **Opening** with an elliptical ``open_size`` kernel removes speckle smaller
   than the kernel; **closing** with a ``close_size`` kernel joins the pieces of
   an object split by thin gaps.
3. **Hole filling** (optional): background regions that do not touch the image
   border are filled, so a textureless object interior counts as object.
4. **Connected components** with 8-connectivity.
5. **Merging.** Two boxes whose gap (Euclidean distance between the boxes,
   0 when they touch) is below ``merge_gap`` pixels, or that overlap, belong
   to one object.  Groups are the connected components of that graph
   (``scipy.sparse.csgraph``); the merged boxes are compared again until no
   more merges happen, so merging is transitive and order-free.
6. **Minimum area**: groups with fewer than ``min_area`` foreground pixels are
   dropped (after merging, so an object split into small fragments survives).

The score of each detection is its fill ratio (foreground pixels over box area)
or the mean mask value over its pixels, scaled to ``[0, 1]``.
"""

from __future__ import annotations

from dataclasses import asdict, dataclass, fields
from typing import ClassVar, Literal

import cv2
import numpy as np
from scipy.sparse import coo_matrix
from scipy.sparse.csgraph import connected_components

from livetrack.errors import ConfigError
from livetrack.motion.base import SHADOW
from livetrack.params import KERNEL_SIZE, check_fields, field_hints, normalise
from livetrack.types import Detections

ScoreKind = Literal["fill", "mean"]

#: rows of the box-gap matrix computed at once (bounds memory for very noisy masks)
_GAP_BLOCK = 1024


@dataclass(frozen=True)
class BlobConfig:
    """Parameters of :func:`mask_to_detections`, for detectors and config files.

    Parameters
    ----------
    min_area : int
        Smallest object, in foreground pixels after morphology and merging.
        Default 50: a 7 x 7 blob, well above sensor-noise speckle at 320 x 240.
    open_size : int
        Diameter of the elliptical opening kernel that removes speckle; 0 or 1
        disables the opening.  Default 3.
    close_size : int
        Diameter of the elliptical closing kernel that joins the pieces of an
        object; 0 or 1 disables the closing.  Default 5.
    merge_gap : float
        Boxes closer than this many pixels (or overlapping) are merged into one
        object; 0 merges overlapping boxes only; a negative value disables
        merging.  Default 8.
    fill_holes : bool
        Fill background regions enclosed by foreground.  Default True.
    include_shadow : bool
        Count shadow pixels (value 127) as foreground.  Default False.
    score : {"fill", "mean"}
        ``"fill"``: foreground pixels over box area; ``"mean"``: mean mask value
        over the object's pixels (for soft masks).  Default ``"fill"``.
    masks : bool
        Also return one H x W bool mask per detection.  Default False.
    """

    min_area: int = 50
    open_size: int = 3
    close_size: int = 5
    merge_gap: float = 8.0
    fill_holes: bool = True
    include_shadow: bool = False
    score: ScoreKind = "fill"
    masks: bool = False
    #: ranges checked with the kinds (:mod:`livetrack.params`): kernel sides stay small
    param_ranges: ClassVar[dict[str, tuple[float | None, float | None]]] = {
        "open_size": KERNEL_SIZE, "close_size": KERNEL_SIZE}

    def __post_init__(self) -> None:
        check_fields(BlobConfig, {f.name: getattr(self, f.name) for f in fields(self)}, "blobs")
        for name, hint in field_hints(BlobConfig).items():  # min_area = 50.0 -> 50
            object.__setattr__(self, name, normalise(hint, getattr(self, name)))
        _check_params(self.min_area, self.open_size, self.close_size, self.score)

    def apply(self, mask: np.ndarray) -> Detections:
        """Run :func:`mask_to_detections` on ``mask`` with these parameters."""
        return mask_to_detections(mask, **asdict(self))


def _check_params(min_area: int, open_size: int, close_size: int, score: str) -> None:
    if min_area < 0:
        raise ConfigError(f"blobs: min_area={min_area} must be >= 0")
    if open_size < 0 or close_size < 0:
        raise ConfigError(
            f"blobs: open_size={open_size} and close_size={close_size} must be >= 0 (0 disables)"
        )
    if score not in ("fill", "mean"):
        raise ConfigError(f"blobs: score={score!r} is not one of 'fill', 'mean'")


def _binarise(mask: np.ndarray, include_shadow: bool) -> np.ndarray:
    """Foreground as uint8 0/255 (one OpenCV pass for uint8 masks)."""
    if not isinstance(mask, np.ndarray) or mask.ndim != 2:
        shape = getattr(mask, "shape", None)
        raise ConfigError(f"blobs: expected an H x W mask array, got shape {shape}")
    if mask.dtype == np.uint8:
        cut = SHADOW - 1 if include_shadow else SHADOW
        return cv2.threshold(mask, cut, 255, cv2.THRESH_BINARY)[1]
    if mask.dtype == bool:
        return mask.astype(np.uint8) * 255
    if np.issubdtype(mask.dtype, np.floating):
        return (mask > 0.5).astype(np.uint8) * 255
    raise ConfigError(
        f"blobs: mask dtype {mask.dtype} is not supported; use uint8 (0/127/255), bool or float"
    )


def _values(mask: np.ndarray) -> np.ndarray:
    """The mask's values scaled to ``[0, 1]`` (float32), for the ``"mean"`` score."""
    if mask.dtype == np.uint8:
        return mask.astype(np.float32) * (1.0 / 255.0)
    if mask.dtype == bool:
        return mask.astype(np.float32)
    return np.clip(mask, 0.0, 1.0).astype(np.float32)


def _ellipse(size: int) -> np.ndarray:
    return cv2.getStructuringElement(cv2.MORPH_ELLIPSE, (size, size))


def _fill_holes(binary: np.ndarray) -> np.ndarray:
    """Fill background regions of a 0/255 mask that do not touch the border."""
    h, w = binary.shape
    padded = np.zeros((h + 2, w + 2), np.uint8)
    padded[1:-1, 1:-1] = binary
    flood = padded.copy()
    cv2.floodFill(flood, np.zeros((h + 4, w + 4), np.uint8), (0, 0), 255)
    holes = flood[1:-1, 1:-1] == 0  # neither foreground nor reachable from outside
    out = binary.copy()
    out[holes] = 255
    return out


def _merge_pairs(boxes: np.ndarray, merge_gap: float) -> tuple[np.ndarray, np.ndarray]:
    """Index pairs ``(i, j)``, ``i < j``, of boxes that overlap or lie closer than ``merge_gap``.

    Boxes are ``x1, y1, x2, y2`` with exclusive ``x2, y2``, so the gap along an
    axis is the number of empty pixel columns (rows) between the boxes.
    """
    n = len(boxes)
    rows, cols = [], []
    for start in range(0, n, _GAP_BLOCK):
        b = boxes[start : start + _GAP_BLOCK, None, :]
        gx = np.maximum(b[..., 0], boxes[None, :, 0]) - np.minimum(b[..., 2], boxes[None, :, 2])
        gy = np.maximum(b[..., 1], boxes[None, :, 1]) - np.minimum(b[..., 3], boxes[None, :, 3])
        overlap = (gx < 0) & (gy < 0)
        gap = np.hypot(np.maximum(gx, 0), np.maximum(gy, 0))
        near = overlap | (gap < merge_gap)
        i, j = np.nonzero(near)
        i = i + start
        keep = i < j
        rows.append(i[keep])
        cols.append(j[keep])
    return np.concatenate(rows), np.concatenate(cols)


def _group_boxes(boxes: np.ndarray, merge_gap: float) -> np.ndarray:
    """Group label of every box after transitive merging until stable."""
    n = len(boxes)
    labels = np.arange(n)
    if merge_gap < 0 or n < 2:
        return labels
    current = boxes.astype(np.float64)
    while True:
        m = len(current)
        i, j = _merge_pairs(current, merge_gap)
        if len(i) == 0:
            return labels
        graph = coo_matrix((np.ones(len(i), np.int8), (i, j)), shape=(m, m))
        k, group = connected_components(graph, directed=False)
        labels = group[labels]
        merged = np.empty((k, 4))
        merged[:, :2] = np.inf
        merged[:, 2:] = -np.inf
        np.minimum.at(merged[:, 0], group, current[:, 0])
        np.minimum.at(merged[:, 1], group, current[:, 1])
        np.maximum.at(merged[:, 2], group, current[:, 2])
        np.maximum.at(merged[:, 3], group, current[:, 3])
        current = merged


def mask_to_detections(
    mask: np.ndarray,
    *,
    min_area: int = 50,
    open_size: int = 3,
    close_size: int = 5,
    merge_gap: float = 8.0,
    fill_holes: bool = True,
    include_shadow: bool = False,
    score: ScoreKind = "fill",
    masks: bool = False,
) -> Detections:
    """Find the objects of a foreground mask: morphology, components, merging, size.

    Parameters
    ----------
    mask : np.ndarray
        ``H x W`` uint8 mask (0 background, 127 shadow, 255 foreground; any
        value above 127 counts as foreground), bool mask, or float mask in
        ``[0, 1]`` (foreground above 0.5).  Not modified.
    min_area : int
        Smallest object in foreground pixels (after morphology and merging).
    open_size : int
        Elliptical opening kernel diameter (speckle removal); 0 or 1 disables.
    close_size : int
        Elliptical closing kernel diameter (joins pieces); 0 or 1 disables.
    merge_gap : float
        Merge boxes that overlap or whose Euclidean gap is below this many
        pixels, transitively; 0 merges overlapping boxes only, negative disables.
    fill_holes : bool
        Fill background regions enclosed by foreground.
    include_shadow : bool
        Count shadow pixels (127) of a uint8 mask as foreground.
    score : {"fill", "mean"}
        ``"fill"``: object pixels over box area; ``"mean"``: mean of the input
        mask value (scaled to ``[0, 1]``) over the object's pixels.
    masks : bool
        Return a ``(N, H, W)`` bool mask per detection in ``Detections.mask``.

    Returns
    -------
    Detections
        Boxes ``x1, y1, x2, y2`` in pixels with exclusive ``x2, y2`` (a blob on
        columns 10..19 has ``x1 = 10, x2 = 20``), sorted top to bottom then left
        to right; ``class_id`` 0.

    Raises
    ------
    ConfigError
        When the mask is not a 2-D array of a supported dtype or a parameter is
        out of range.

    Examples
    --------
    >>> m = np.zeros((40, 40), np.uint8); m[5:15, 10:30] = 255
    >>> mask_to_detections(m).xyxy
    array([[10.,  5., 30., 15.]], dtype=float32)
    """
    _check_params(min_area, open_size, close_size, score)
    binary = _binarise(mask, include_shadow)
    if open_size > 1:
        binary = cv2.morphologyEx(binary, cv2.MORPH_OPEN, _ellipse(open_size))
    if close_size > 1:
        binary = cv2.morphologyEx(binary, cv2.MORPH_CLOSE, _ellipse(close_size))
    if fill_holes:
        binary = _fill_holes(binary)
    # Grana's block-based labelling: the same components as OpenCV's default, 2-3x faster
    # with statistics on this build (Grana, Borghesani & Cucchiara, TIP 2010)
    n, labels, stats, _ = cv2.connectedComponentsWithStatsWithAlgorithm(
        binary, 8, cv2.CV_32S, cv2.CCL_GRANA)
    if n <= 1:
        return _empty(mask.shape, masks)
    stats = stats[1:]
    boxes = np.empty((n - 1, 4), np.float64)
    boxes[:, 0] = stats[:, cv2.CC_STAT_LEFT]
    boxes[:, 1] = stats[:, cv2.CC_STAT_TOP]
    boxes[:, 2] = boxes[:, 0] + stats[:, cv2.CC_STAT_WIDTH]
    boxes[:, 3] = boxes[:, 1] + stats[:, cv2.CC_STAT_HEIGHT]

    group = _group_boxes(boxes, merge_gap)
    k = int(group.max()) + 1
    xyxy = np.empty((k, 4))
    xyxy[:, :2] = np.inf
    xyxy[:, 2:] = -np.inf
    np.minimum.at(xyxy[:, 0], group, boxes[:, 0])
    np.minimum.at(xyxy[:, 1], group, boxes[:, 1])
    np.maximum.at(xyxy[:, 2], group, boxes[:, 2])
    np.maximum.at(xyxy[:, 3], group, boxes[:, 3])
    area = np.bincount(group, weights=stats[:, cv2.CC_STAT_AREA], minlength=k)

    group_map = None
    if score == "mean" or masks:
        # Pixel label -> group label + 1 (0 stays background).
        lut = np.concatenate([[0], group + 1]).astype(np.int32)
        group_map = lut[labels]
    if score == "fill":
        box_area = (xyxy[:, 2] - xyxy[:, 0]) * (xyxy[:, 3] - xyxy[:, 1])
        scores = area / box_area
    else:
        total = np.bincount(group_map.ravel(), weights=_values(mask).ravel(), minlength=k + 1)[1:]
        scores = total / np.maximum(area, 1)

    keep = np.nonzero(area >= min_area)[0]
    if len(keep) == 0:
        return _empty(mask.shape, masks)
    keep = keep[np.lexsort((xyxy[keep, 0], xyxy[keep, 1]))]
    out_masks = None
    if masks:
        out_masks = group_map[None, :, :] == (keep + 1)[:, None, None]
    return Detections(
        xyxy[keep].astype(np.float32),
        np.clip(scores[keep], 0.0, 1.0).astype(np.float32),
        np.zeros(len(keep), np.int32),
        out_masks,
    )


def _empty(shape: tuple[int, ...], masks: bool) -> Detections:
    out = Detections.empty()
    if masks:
        out.mask = np.zeros((0, *shape), bool)
    return out
