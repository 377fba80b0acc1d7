"""Scene-cut detection on the global inter-frame difference, and re-learning after a cut.

``GlobalDifference`` is the cut detector of Nagasaka & Tanaka (1992).  Two
measures are offered:

- ``"histogram"`` (their best): each frame is split into a ``grid x grid``
  array of regions; in each region the colour histogram (``bins`` levels per
  channel, the 2-bit-per-channel colour code of the paper for ``bins=4``) of
  the current and previous frame are compared with the chi-square statistic,
  normalised to ``[0, 1]``; the largest half of the region values is discarded
  (so an object moving through a few regions does not count) and the mean of
  the rest is the frame's score.
- ``"pixels"``: the fraction of pixels whose largest channel difference
  exceeds ``pixel_threshold``.

A cut is reported when the score exceeds ``threshold``.  A sudden global
lighting jump changes every region and is reported as well, which is what a
background model needs: its background is no longer valid.

``SceneCutReset`` wraps any background model: after a reported cut it calls
the model's ``reset()``, lets it start learning from the cut frame, and returns
an all-background mask for that frame.

References
----------
Nagasaka & Tanaka, "Automatic video indexing and full-video search for object
appearances", Visual Database Systems II (IFIP), 1992.
"""

from __future__ import annotations

import numpy as np

from livetrack.errors import ConfigError
from livetrack.motion.base import BackgroundModel, as_uint8_image

MEASURES = ("histogram", "pixels")
_DEFAULT_THRESHOLD = {"histogram": 0.1, "pixels": 0.5}


def _region_index(shape: tuple[int, int], grid: int) -> np.ndarray:
    h, w = shape
    rows = np.minimum(np.arange(h) * grid // h, grid - 1)
    cols = np.minimum(np.arange(w) * grid // w, grid - 1)
    return (rows[:, None] * grid + cols[None, :]).astype(np.int64)


def region_histograms(image: np.ndarray, grid: int = 4, bins: int = 4) -> np.ndarray:
    """Colour histograms of the ``grid x grid`` regions of ``image``.

    Parameters
    ----------
    image : np.ndarray
        ``H x W`` or ``H x W x 3`` uint8.
    grid : int
        Regions per side.
    bins : int
        Quantisation levels per channel (a power of two up to 256).

    Returns
    -------
    np.ndarray
        ``(grid * grid, bins ** channels)`` float64 counts.
    """
    shift = 8 - int(np.log2(bins))
    q = (image >> shift).astype(np.int64)
    if q.ndim == 3:
        code = (q[:, :, 0] * bins + q[:, :, 1]) * bins + q[:, :, 2]
        n_codes = bins**3
    else:
        code = q
        n_codes = bins
    index = _region_index(image.shape[:2], grid) * n_codes + code
    counts = np.bincount(index.ravel(), minlength=grid * grid * n_codes)
    return counts.reshape(grid * grid, n_codes).astype(np.float64)


def histogram_difference(
    previous: np.ndarray, current: np.ndarray, grid: int = 4, bins: int = 4, keep: float = 0.5
) -> float:
    """Nagasaka & Tanaka's robust chi-square difference of two frames, in ``[0, 1]``.

    Per region ``sum (h1 - h2)^2 / (h1 + h2)`` divided by twice the region's
    pixel count (0: same histogram, 1: disjoint); the mean of the smallest
    ``keep`` fraction of the regions is returned.

    Examples
    --------
    >>> a = np.zeros((32, 32), np.uint8); b = np.full((32, 32), 255, np.uint8)
    >>> histogram_difference(a, a), histogram_difference(a, b)
    (0.0, 1.0)
    """
    h1 = region_histograms(previous, grid, bins)
    h2 = region_histograms(current, grid, bins)
    total = h1 + h2
    chi = np.where(total > 0, (h1 - h2) ** 2 / np.maximum(total, 1), 0.0).sum(axis=1)
    chi /= np.maximum(total.sum(axis=1), 1)  # = 2 * pixels per region
    n_keep = max(1, int(round(keep * len(chi))))
    return float(np.sort(chi)[:n_keep].mean())


def pixel_difference(
    previous: np.ndarray, current: np.ndarray, pixel_threshold: float = 30.0
) -> float:
    """Fraction of pixels whose largest channel difference exceeds ``pixel_threshold``."""
    d = np.abs(current.astype(np.int16) - previous.astype(np.int16))
    if d.ndim == 3:
        d = np.maximum(np.maximum(d[:, :, 0], d[:, :, 1]), d[:, :, 2])
    return float(np.count_nonzero(d > pixel_threshold)) / d.size


class GlobalDifference:
    """Scene-cut detector on the global inter-frame difference (Nagasaka & Tanaka, 1992).

    Not a background model: :meth:`update` takes a frame and says whether a
    cut happened between the previous frame and this one.

    Parameters
    ----------
    measure : str
        ``"histogram"`` (region colour histograms, chi-square, largest half
        discarded) or ``"pixels"`` (fraction of changed pixels).
    threshold : float or None
        Score above which a cut is reported; ``None``: 0.1 for ``"histogram"``,
        0.5 for ``"pixels"``.
    grid : int
        Regions per side for ``"histogram"`` (4: the paper's 16 regions).
    bins : int
        Histogram levels per channel for ``"histogram"`` (4: 64 colours).
    pixel_threshold : float
        Grey-level difference that counts a pixel as changed for ``"pixels"``.

    Examples
    --------
    >>> det = GlobalDifference()
    >>> a = np.zeros((48, 64, 3), np.uint8)
    >>> det.update(a), det.update(a), det.update(a + 200)
    (False, False, True)
    """

    def __init__(
        self,
        measure: str = "histogram",
        threshold: float | None = None,
        grid: int = 4,
        bins: int = 4,
        pixel_threshold: float = 30.0,
    ) -> None:
        if measure not in MEASURES:
            raise ConfigError(
                f"GlobalDifference: measure={measure!r} is unknown; use one of {MEASURES}"
            )
        if threshold is None:
            threshold = _DEFAULT_THRESHOLD[measure]
        if not 0 < threshold < 1:
            raise ConfigError(f"GlobalDifference: threshold={threshold} must be in (0, 1)")
        if grid < 1:
            raise ConfigError(f"GlobalDifference: grid={grid} must be at least 1")
        if bins < 2 or bins > 256 or bins & (bins - 1):
            raise ConfigError(f"GlobalDifference: bins={bins} must be a power of two in [2, 256]")
        self.measure = measure
        self.threshold = float(threshold)
        self.grid = int(grid)
        self.bins = int(bins)
        self.pixel_threshold = float(pixel_threshold)
        self.reset()

    def reset(self) -> None:
        """Forget the previous frame."""
        self._previous: np.ndarray | None = None
        #: score of the last :meth:`update` (0 for the first frame)
        self.last_score = 0.0

    def score(self, previous: np.ndarray, current: np.ndarray) -> float:
        """The difference score of two frames (pure)."""
        if self.measure == "histogram":
            return histogram_difference(previous, current, self.grid, self.bins)
        return pixel_difference(previous, current, self.pixel_threshold)

    def update(self, image: np.ndarray) -> bool:
        """Compare ``image`` with the previous frame; ``True`` when a cut is detected.

        Raises
        ------
        ModelError
            When ``image`` is not a uint8 gray or BGR image.
        """
        image = as_uint8_image(image, "GlobalDifference")
        if self._previous is None or self._previous.shape != image.shape:
            self.last_score = 0.0
        else:
            self.last_score = self.score(self._previous, image)
        self._previous = image.copy()
        return self.last_score > self.threshold


class SceneCutReset(BackgroundModel):
    """Re-learn the wrapped model after a scene cut or a sudden lighting jump.

    Each frame goes to a :class:`GlobalDifference` detector first.  On a cut
    the wrapped model is ``reset()`` and fed the cut frame (its first frame of
    the new scene), and the returned mask is all background; otherwise the
    wrapped model's mask is returned unchanged.

    Parameters
    ----------
    model : BackgroundModel
        The model to protect.
    detector : GlobalDifference or None
        The cut detector; ``None``: ``GlobalDifference()`` with its defaults.
    """

    def __init__(self, model: BackgroundModel, detector: GlobalDifference | None = None) -> None:
        super().__init__()
        if not isinstance(model, BackgroundModel):
            raise ConfigError(
                f"SceneCutReset: model must be a BackgroundModel, got {type(model).__name__}"
            )
        self.model = model
        self.detector = detector if detector is not None else GlobalDifference()
        self.name = f"{model.name or type(model).__name__}+scene_cut"
        #: 0-based indices (frames applied since the last reset) of the detected cuts
        self.cuts: list[int] = []
        self._count = 0

    def _apply(self, image: np.ndarray) -> np.ndarray:
        index = self._count
        self._count += 1
        if self.detector.update(image):
            self.cuts.append(index)
            self.model.reset()
            self.model.apply(image)
            return np.zeros(image.shape[:2], np.uint8)
        return self.model.apply(image)

    def _reset(self) -> None:
        self.model.reset()
        self.detector.reset()
        self.cuts = []
        self._count = 0

    def background(self) -> np.ndarray:
        """The wrapped model's background."""
        return self.model.background()
