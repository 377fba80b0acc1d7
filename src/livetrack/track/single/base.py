"""The single-object tracker interface and its box checks.

A tracker is initialised on one frame with the target's box and then follows
it frame by frame.  Boxes are ``xyxy`` float pixels (x2, y2 exclusive, as
``cv2.boundingRect``), like everywhere inside livetrack; :func:`check_box`
validates one and :func:`clip_box` / :func:`clip_region` clip one to an image.
"""

from __future__ import annotations

from abc import ABC, abstractmethod
from dataclasses import dataclass
from typing import ClassVar

import numpy as np

from livetrack.errors import ConfigError
from livetrack.motion.base import as_uint8_image


@dataclass(frozen=True, slots=True)
class TrackResult:
    """What a single-object tracker reports for one frame.

    Attributes
    ----------
    box : np.ndarray
        ``(4,)`` float32 ``xyxy`` estimate (the last good box when ``ok`` is False).
    score : float
        Tracker-specific confidence in ``[0, 1]`` (e.g. peak correlation, Bhattacharyya coefficient).
    ok : bool
        False when the tracker believes it has lost the target.
    """

    box: np.ndarray
    score: float
    ok: bool


def check_box(box: np.ndarray | tuple | list, image_shape: tuple[int, ...], who: str) -> np.ndarray:
    """Validate an ``xyxy`` box against an image and return it as float32.

    Raises
    ------
    ConfigError
        For a box of the wrong length, empty (zero or negative size) or lying
        entirely outside the image.
    """
    b = np.asarray(box, dtype=np.float64).reshape(-1)
    if b.size != 4 or not np.all(np.isfinite(b)):
        raise ConfigError(f"{who}: a box needs 4 finite numbers x1,y1,x2,y2; got {box!r}")
    h, w = image_shape[:2]
    if b[2] - b[0] < 1 or b[3] - b[1] < 1:
        raise ConfigError(f"{who}: empty box {b.tolist()} (width and height must be at least 1 pixel)")
    if b[2] <= 0 or b[3] <= 0 or b[0] >= w or b[1] >= h:
        raise ConfigError(f"{who}: box {b.tolist()} lies outside the {w}x{h} image")
    return b.astype(np.float32)


def clip_box(box: np.ndarray, shape: tuple[int, ...]) -> np.ndarray:
    """``box`` (``xyxy``) clipped to an image of ``shape``, as float64."""
    h, w = shape[:2]
    return np.array([max(0.0, box[0]), max(0.0, box[1]), min(float(w), box[2]),
                     min(float(h), box[3])], np.float64)


def clip_region(box: np.ndarray, shape: tuple[int, ...]) -> tuple[int, int, int, int]:
    """The integer pixel region ``x1, y1, x2, y2`` covering ``box`` clipped to the image."""
    c = clip_box(box, shape)
    return (int(np.floor(c[0])), int(np.floor(c[1])), int(np.ceil(c[2])), int(np.ceil(c[3])))


class SingleTracker(ABC):
    """Base class: validates inputs, keeps the state flag, delegates to ``_init``/``_update``."""

    #: registry name, set by subclasses
    name: str = ""
    #: ranges :meth:`livetrack.registry.Registry.check` enforces before a tracker is built
    #: (:mod:`livetrack.params`): the parameters whose sizes reach memory, loops or divisions
    param_ranges: ClassVar[dict[str, tuple[float | None, float | None]]] = {
        "max_iter": (1, 1000), "bins": (2, 256), "seed": (0, None),
    }

    def __init__(self) -> None:
        self._initialised = False

    def init(self, image: np.ndarray, box: np.ndarray | tuple | list) -> None:
        """Start tracking the target inside ``box`` (``xyxy``) of ``image``."""
        image = as_uint8_image(image, self.name or type(self).__name__)
        b = check_box(box, image.shape, self.name or type(self).__name__)
        self._init(image, b)
        self._initialised = True

    def update(self, image: np.ndarray) -> TrackResult:
        """Locate the target in the next frame."""
        if not self._initialised:
            raise ConfigError(f"{self.name or type(self).__name__}: call init(image, box) before update()")
        image = as_uint8_image(image, self.name or type(self).__name__)
        return self._update(image)

    @abstractmethod
    def _init(self, image: np.ndarray, box: np.ndarray) -> None:
        """Tracker-specific initialisation; ``box`` is a validated float32 ``xyxy``."""

    @abstractmethod
    def _update(self, image: np.ndarray) -> TrackResult:
        """Tracker-specific step."""
