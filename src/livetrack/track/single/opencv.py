"""OpenCV's own single-object trackers as :class:`SingleTracker` peers, with OpenCV defaults.

One job: let the benchmark and the CLI run OpenCV's trackers through the same
interface as livetrack's, so that they are measured on the same frames, in the
same process, by the same protocol.  No parameter is tuned: each wrapper builds
the tracker with OpenCV's default parameters.

- :class:`OpenCVCSRT`: discriminative correlation filter with channel and
  spatial reliability (Lukežič et al., "Discriminative Correlation Filter with
  Channel and Spatial Reliability", CVPR 2017), ``cv2.TrackerCSRT``;
- :class:`OpenCVKCF`: kernelized correlation filter (Henriques et al.,
  "High-Speed Tracking with Kernelized Correlation Filters", TPAMI 2015),
  ``cv2.TrackerKCF``;
- :class:`OpenCVMIL`: multiple-instance learning (Babenko, Yang & Belongie,
  "Visual Tracking with Online Multiple Instance Learning", CVPR 2009),
  ``cv2.TrackerMIL``;
- from ``cv2.legacy`` (opencv-contrib): :class:`OpenCVMOSSE` (Bolme et al.,
  CVPR 2010), :class:`OpenCVMedianFlow` (Kalal, Mikolajczyk & Matas, ICPR
  2010), :class:`OpenCVBoosting` (Grabner, Grabner & Bischof, BMVC 2006) and
  :class:`OpenCVTLD` (Kalal, Mikolajczyk & Matas, TPAMI 2012).

OpenCV takes and returns integer-or-float ``(x, y, w, h)`` rectangles; the
wrappers convert from and to livetrack's ``xyxy`` float32.  OpenCV reports no
confidence for these trackers (``getTrackingScore()`` is -1), so ``score`` is
1.0 while OpenCV says the target is found and 0.0 otherwise; when lost the
last good box is returned, as the interface asks.

Two properties of these peers in OpenCV 5.1 worth knowing when reading their
scores: KCF stops for good once its peak response falls below its default
``detect_thresh`` (0.5), which on the shared OTB/VOT sequences happens within
the first frames (it then reports ``ok=False`` with its last box); and MIL
draws its samples from an internal random generator that ``cv2.setRNGSeed``
does not reset, so its score varies between instances in one process (VOT
ball1: AUC 0.14 to 0.80 over five runs).
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

import cv2
import numpy as np

from livetrack.errors import ModelError
from livetrack.track.single.base import SingleTracker, TrackResult


def _factory(path: str) -> Callable[[], Any]:
    """``"TrackerCSRT"`` -> ``cv2.TrackerCSRT.create``; ``"legacy.TrackerMOSSE"`` -> legacy."""
    module: Any = cv2
    *parents, cls = path.split(".")
    for part in parents:
        module = getattr(module, part, None)
        if module is None:
            break
    klass = getattr(module, cls, None) if module is not None else None
    create = getattr(klass, "create", None) or getattr(module, f"{cls}_create", None)
    if create is None:
        raise ModelError(
            f"cv2.{path} is not available in OpenCV {cv2.__version__}; "
            "install opencv-contrib-python-headless"
        )
    return create


def _to_cv_rect(box: np.ndarray, shape: tuple[int, ...]) -> tuple[int, int, int, int]:
    """``xyxy`` float -> integer ``(x, y, w, h)`` clipped to the image, at least 1x1."""
    h_img, w_img = shape[:2]
    x1 = int(np.clip(np.floor(box[0] + 0.5), 0, w_img - 1))
    y1 = int(np.clip(np.floor(box[1] + 0.5), 0, h_img - 1))
    x2 = int(np.clip(np.floor(box[2] + 0.5), x1 + 1, w_img))
    y2 = int(np.clip(np.floor(box[3] + 0.5), y1 + 1, h_img))
    return x1, y1, x2 - x1, y2 - y1


class _OpenCVTracker(SingleTracker):
    """Shared wrapper: subclasses name the OpenCV class in ``_cv_class``."""

    _cv_class = ""
    _legacy_class = ""

    def __init__(self, legacy: bool = False) -> None:
        super().__init__()
        path = self._legacy_class if legacy else self._cv_class
        if not path:
            raise ModelError(f"{type(self).__name__}: no legacy variant in OpenCV; use legacy=False")
        self._create = _factory(path)
        self.legacy = legacy
        self._cv: Any = None
        self._last = np.zeros(4, dtype=np.float32)

    def _init(self, image: np.ndarray, box: np.ndarray) -> None:
        self._cv = self._create()
        rect = _to_cv_rect(box, image.shape)
        try:
            result = self._cv.init(image, rect)
        except cv2.error as exc:
            raise ModelError(f"{self.name}: OpenCV could not initialise on box {rect}: {exc}") from None
        if result is False:  # the legacy API returns a flag
            raise ModelError(f"{self.name}: OpenCV could not initialise on box {rect}")
        self._last = np.asarray(box, dtype=np.float32).copy()

    def _update(self, image: np.ndarray) -> TrackResult:
        try:
            found, rect = self._cv.update(image)
        except cv2.error:
            found, rect = False, None
        if found and rect is not None:
            x, y, w, h = (float(v) for v in rect)
            if w > 0 and h > 0 and np.isfinite([x, y, w, h]).all():
                self._last = np.array([x, y, x + w, y + h], dtype=np.float32)
                return TrackResult(self._last.copy(), 1.0, True)
        return TrackResult(self._last.copy(), 0.0, False)


class OpenCVCSRT(_OpenCVTracker):
    """OpenCV CSRT (Lukežič et al., CVPR 2017) with OpenCV's default parameters.

    Parameters
    ----------
    legacy : bool
        Use ``cv2.legacy.TrackerCSRT`` instead of ``cv2.TrackerCSRT``.
    """

    name = "csrt"
    _cv_class = "TrackerCSRT"
    _legacy_class = "legacy.TrackerCSRT"


class OpenCVKCF(_OpenCVTracker):
    """OpenCV KCF (Henriques et al., TPAMI 2015) with OpenCV's default parameters.

    Parameters
    ----------
    legacy : bool
        Use ``cv2.legacy.TrackerKCF`` instead of ``cv2.TrackerKCF``.
    """

    name = "kcf"
    _cv_class = "TrackerKCF"
    _legacy_class = "legacy.TrackerKCF"


class OpenCVMIL(_OpenCVTracker):
    """OpenCV MIL (Babenko et al., CVPR 2009) with OpenCV's default parameters.

    Parameters
    ----------
    legacy : bool
        Use ``cv2.legacy.TrackerMIL`` instead of ``cv2.TrackerMIL``.
    """

    name = "mil"
    _cv_class = "TrackerMIL"
    _legacy_class = "legacy.TrackerMIL"


class _LegacyOnly(_OpenCVTracker):
    def __init__(self) -> None:
        super().__init__(legacy=True)


class OpenCVMOSSE(_LegacyOnly):
    """OpenCV legacy MOSSE (Bolme et al., CVPR 2010), ``cv2.legacy.TrackerMOSSE``."""

    name = "mosse"
    _legacy_class = "legacy.TrackerMOSSE"


class OpenCVMedianFlow(_LegacyOnly):
    """OpenCV legacy Median Flow (Kalal et al., ICPR 2010), ``cv2.legacy.TrackerMedianFlow``."""

    name = "medianflow"
    _legacy_class = "legacy.TrackerMedianFlow"


class OpenCVBoosting(_LegacyOnly):
    """OpenCV legacy online Boosting (Grabner et al., BMVC 2006), ``cv2.legacy.TrackerBoosting``."""

    name = "boosting"
    _legacy_class = "legacy.TrackerBoosting"


class OpenCVTLD(_LegacyOnly):
    """OpenCV legacy TLD (Kalal et al., TPAMI 2012), ``cv2.legacy.TrackerTLD``."""

    name = "tld"
    _legacy_class = "legacy.TrackerTLD"
