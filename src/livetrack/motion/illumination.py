"""Global illumination compensation in front of any background model.

A global lighting change (clouds, a lamp switched on, automatic exposure)
multiplies every pixel by about the same gain, and a background model that
compares raw values calls the whole frame foreground.  ``IlluminationCompensation``
estimates that gain between the frame and the wrapped model's background,
robustly, as the median of the per-pixel ratio ``I / B`` over the pixels the
model called background in the previous frame (moving objects are excluded,
and the median ignores the rest of them), and divides the frame by it before
the model sees it.  Where the frame is saturated, the compensated value is
raised to the background's (a clipped value is only a lower bound of the true
one).  The model therefore keeps learning at the brightness it
started with; its ``background()`` seen through the wrapper is rescaled to the
current brightness.

This is the gain normalisation that precedes the comparison in many
illumination-robust subtractors, e.g. the global brightness ratio of
Cucchiara et al. (the ``V_I / V_B`` ratio of their shadow test applied to the
whole frame) and the "light switch" problem of Toyama et al.'s Wallflower.

References
----------
Toyama, Krumm, Brumitt & Meyers, "Wallflower: principles and practice of
background maintenance", ICCV 1999.

Cucchiara, Grana, Piccardi & Prati, "Detecting moving objects, ghosts, and
shadows in video streams", IEEE TPAMI 25(10), 2003.
"""

from __future__ import annotations

import numpy as np

from livetrack.errors import ConfigError, ModelError
from livetrack.motion.base import BACKGROUND, BackgroundModel


def _grey(image: np.ndarray) -> np.ndarray:
    if image.ndim == 2:
        return image.astype(np.float32)
    b, g, r = (image[:, :, c].astype(np.float32) for c in range(3))
    return np.float32(0.114) * b + np.float32(0.587) * g + np.float32(0.299) * r


def estimate_gain(
    image: np.ndarray,
    background: np.ndarray,
    valid: np.ndarray | None = None,
    min_value: float = 10.0,
    max_value: float = 245.0,
    stride: int = 2,
) -> float:
    """Median ratio ``I / B`` of the grey levels over the usable background pixels.

    Parameters
    ----------
    image, background : np.ndarray
        Same-shape uint8 images.
    valid : np.ndarray or None
        ``H x W`` bool pixels allowed to vote (e.g. last frame's background).
    min_value, max_value : float
        Pixels darker or brighter than this in either image do not vote
        (noise dominates dark pixels; saturated pixels hide the gain).
    stride : int
        Use every ``stride``-th pixel in each direction (the median needs few).

    Returns
    -------
    float
        The gain (1.0 when fewer than 16 pixels can vote).

    Examples
    --------
    >>> bg = np.full((8, 8), 100, np.uint8)
    >>> round(estimate_gain((bg * 1.3).astype(np.uint8), bg), 3)
    1.3
    """
    gi = _grey(image[::stride, ::stride])
    gb = _grey(background[::stride, ::stride])
    ok = (gi > min_value) & (gb > min_value) & (gi < max_value) & (gb < max_value)
    if valid is not None:
        sub = valid[::stride, ::stride]
        if np.count_nonzero(ok & sub) >= 16:
            ok &= sub
    if np.count_nonzero(ok) < 16:
        return 1.0
    return float(np.median(gi[ok] / gb[ok]))


class IlluminationCompensation(BackgroundModel):
    """Divide each frame by its global gain against the wrapped model's background.

    Parameters
    ----------
    model : BackgroundModel
        The model protected from global brightness changes.
    min_value : float
        Pixels darker than this do not vote for the gain.
    max_value : float
        Pixels brighter than this (near saturation) do not vote for the gain.
    tolerance : float
        Gains within ``1 +- tolerance`` are treated as 1 (the frame is passed unchanged).
    stride : int
        Subsampling of the pixels that vote (every ``stride``-th row and column).
    """

    def __init__(
        self,
        model: BackgroundModel,
        min_value: float = 10.0,
        max_value: float = 245.0,
        tolerance: float = 0.01,
        stride: int = 2,
    ) -> None:
        super().__init__()
        if not isinstance(model, BackgroundModel):
            raise ConfigError(
                "IlluminationCompensation: model must be a BackgroundModel, "
                f"got {type(model).__name__}"
            )
        if not 0 <= min_value < max_value <= 255:
            raise ConfigError(
                "IlluminationCompensation: need 0 <= min_value < max_value <= 255, "
                f"got {min_value}, {max_value}"
            )
        if not 0 <= tolerance < 1 or stride < 1:
            raise ConfigError(
                f"IlluminationCompensation: tolerance={tolerance} must be in [0, 1) "
                f"and stride={stride} >= 1"
            )
        self.model = model
        self.min_value = float(min_value)
        self.max_value = float(max_value)
        self.tolerance = float(tolerance)
        self.stride = int(stride)
        self.name = f"{model.name or type(model).__name__}+illumination"
        self._last_mask: np.ndarray | None = None
        #: gain of the last frame relative to the model's background
        self.gain = 1.0

    def _apply(self, image: np.ndarray) -> np.ndarray:
        try:
            background = self.model.background()
        except ModelError:  # nothing learned yet
            background = None
        gain = 1.0
        if background is not None and background.shape == image.shape:
            valid = None if self._last_mask is None else self._last_mask == BACKGROUND
            gain = estimate_gain(
                image, background, valid, self.min_value, self.max_value, self.stride
            )
        self.gain = gain
        if abs(gain - 1.0) > self.tolerance and gain > 0:
            frame = np.clip(image.astype(np.float32) * np.float32(1.0 / gain) + 0.5, 0, 255).astype(
                np.uint8
            )
            if gain > 1.0 and background is not None and background.shape == image.shape:
                # A saturated value only says "at least 255 / gain": where the
                # background is brighter than that, the pixel agrees with it.
                saturated = image >= 255
                np.copyto(frame, np.maximum(frame, background), where=saturated)
        else:
            frame = image
        mask = self.model.apply(frame)
        self._last_mask = mask
        return mask

    def _reset(self) -> None:
        self.model.reset()
        self._last_mask = None
        self.gain = 1.0

    def background(self) -> np.ndarray:
        """The wrapped model's background multiplied by the current gain (current brightness)."""
        bg = self.model.background()
        if abs(self.gain - 1.0) <= self.tolerance:
            return bg
        return np.clip(bg.astype(np.float32) * np.float32(self.gain) + 0.5, 0, 255).astype(np.uint8)
