"""Cast-shadow suppression with the HSV rule of Cucchiara et al. (2003).

A cast shadow darkens the background it falls on but keeps its chromaticity.
In HSV, a pixel ``I`` over background ``B`` is a shadow when

    alpha <= V_I / V_B <= beta,   |S_I - S_B| <= tau_s,   |H_I - H_B| <= tau_h

(hue difference taken on the circle).  ``alpha`` bounds how dark a shadow can
be, ``beta < 1`` keeps noise and faint changes out.  Hue is unreliable for
almost grey pixels; the hue test can be skipped where both saturations are
below ``min_saturation`` (off by default: on grey roads it also turns grey
vehicles into "shadows").

``ShadowSuppression`` wraps any background model: of the pixels the wrapped
model calls foreground, those that obey the rule against the wrapped model's
``background()`` are marked ``SHADOW`` (127).

References
----------
Cucchiara, Grana, Piccardi & Prati, "Detecting moving objects, ghosts, and
shadows in video streams", IEEE TPAMI 25(10), 2003.
"""

from __future__ import annotations

import cv2
import numpy as np

from livetrack.errors import ConfigError, ModelError
from livetrack.motion.base import FOREGROUND, SHADOW, BackgroundModel


def _hsv(image: np.ndarray) -> np.ndarray:
    """Float HSV: H in degrees [0, 360), S and V in [0, 1]."""
    if image.ndim == 2:
        image = cv2.cvtColor(image, cv2.COLOR_GRAY2BGR)
    return cv2.cvtColor(image.astype(np.float32) * np.float32(1.0 / 255.0), cv2.COLOR_BGR2HSV)


def shadow_mask(
    image: np.ndarray,
    background: np.ndarray,
    alpha: float = 0.5,
    beta: float = 0.93,
    tau_s: float = 0.1,
    tau_h: float = 40.0,
    min_saturation: float = 0.0,
) -> np.ndarray:
    """Pixels of ``image`` that look like a cast shadow on ``background`` (Cucchiara et al.).

    Parameters
    ----------
    image, background : np.ndarray
        Same-shape uint8 BGR (or gray) images.
    alpha, beta : float
        Bounds of the value ratio ``V_I / V_B`` (``0 < alpha < beta <= 1``).
    tau_s : float
        Largest saturation difference (saturation in ``[0, 1]``).
    tau_h : float
        Largest hue difference in degrees.
    min_saturation : float
        Below this saturation (in both images) the hue test is skipped.

    Returns
    -------
    np.ndarray
        ``H x W`` bool.

    Examples
    --------
    >>> bg = np.full((1, 2, 3), (60, 120, 100), np.uint8)
    >>> img = bg.copy(); img[0, 0] = (36, 72, 60); img[0, 1] = (200, 40, 40)
    >>> shadow_mask(img, bg).tolist()
    [[True, False]]
    """
    if image.shape != background.shape:
        raise ValueError(
            f"shadow_mask: image {image.shape} and background {background.shape} differ in shape"
        )
    hi = _hsv(image)
    hb = _hsv(background)
    v_b = np.maximum(hb[:, :, 2], np.float32(1e-3))
    ratio = hi[:, :, 2] / v_b
    ok = (ratio >= alpha) & (ratio <= beta) & (hb[:, :, 2] > np.float32(8.0 / 255.0))
    ok &= np.abs(hi[:, :, 1] - hb[:, :, 1]) <= tau_s
    dh = np.abs(hi[:, :, 0] - hb[:, :, 0])
    dh = np.minimum(dh, 360.0 - dh)
    grey = (hi[:, :, 1] < min_saturation) & (hb[:, :, 1] < min_saturation)
    ok &= (dh <= tau_h) | grey
    return ok


class ShadowSuppression(BackgroundModel):
    """Mark the wrapped model's foreground pixels that are cast shadows as ``SHADOW`` (127).

    Parameters
    ----------
    model : BackgroundModel
        The model whose mask is refined; its ``background()`` is the reference.
    alpha : float
        Darkest shadow: smallest value ratio ``V_I / V_B``.
    beta : float
        Faintest shadow: largest value ratio ``V_I / V_B`` (below 1).
    tau_s : float
        Largest saturation difference (saturation in ``[0, 1]``).
    tau_h : float
        Largest hue difference in degrees.
    min_saturation : float
        Below this saturation (frame and background) the hue test is skipped (0: always tested).
    """

    def __init__(
        self,
        model: BackgroundModel,
        alpha: float = 0.5,
        beta: float = 0.93,
        tau_s: float = 0.1,
        tau_h: float = 40.0,
        min_saturation: float = 0.0,
    ) -> None:
        super().__init__()
        if not isinstance(model, BackgroundModel):
            raise ConfigError(
                f"ShadowSuppression: model must be a BackgroundModel, got {type(model).__name__}"
            )
        if not 0 < alpha < beta <= 1:
            raise ConfigError(
                f"ShadowSuppression: need 0 < alpha < beta <= 1, got alpha={alpha}, beta={beta}"
            )
        if not 0 <= tau_s <= 1 or not 0 <= tau_h <= 180:
            raise ConfigError(
                f"ShadowSuppression: tau_s={tau_s} must be in [0, 1] and tau_h={tau_h} in [0, 180]"
            )
        self.model = model
        self.alpha = float(alpha)
        self.beta = float(beta)
        self.tau_s = float(tau_s)
        self.tau_h = float(tau_h)
        self.min_saturation = float(min_saturation)
        self.name = f"{model.name or type(model).__name__}+shadows"

    def _apply(self, image: np.ndarray) -> np.ndarray:
        # The reference is the background the model used to classify this frame.
        try:
            background = self.model.background()
        except ModelError:  # no background before the first frame
            background = None
        mask = self.model.apply(image)
        fg = mask == FOREGROUND
        if background is None or not fg.any() or background.shape != image.shape:
            return mask
        shadow = fg & shadow_mask(
            image, background, self.alpha, self.beta, self.tau_s, self.tau_h, self.min_saturation
        )
        out = mask.copy()
        out[shadow] = SHADOW
        return out

    def _reset(self) -> None:
        self.model.reset()

    def background(self) -> np.ndarray:
        """The wrapped model's background."""
        return self.model.background()
