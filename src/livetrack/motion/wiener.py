"""Per-pixel linear prediction of the background: the pixel level of Wallflower.

Toyama, Krumm, Brumitt & Meyers predict each pixel's next background value from
its last ``p`` values with a one-step Wiener (linear prediction) filter,

    I^_t = mu + sum_{j=1..p} a_j (x_{t-j} - mu),

and call the pixel foreground when the actual value deviates from the
prediction by more than ``k`` times the expected prediction error
``sqrt(E[e_t^2])``.  The coefficients are fitted per pixel from the history
window: the autocorrelation ``R(0..p)`` of the mean-removed history gives the
Toeplitz normal equations, solved with the Levinson-Durbin recursion, whose
final error power is exactly the expected squared prediction error.  The
recursion runs for all pixels and channels at once (vectorised over pixels) and
is refreshed every ``refresh`` frames.

A foreground pixel's history is fed with the predicted value instead of the
observed one, so a passing object does not corrupt the model (as in the
paper).  A pixel that stays foreground for ``absorb_frames`` frames is
re-learned from its observed values, so a stopped object or a ghost
eventually becomes background.

References
----------
Toyama, Krumm, Brumitt & Meyers, "Wallflower: principles and practice of
background maintenance", ICCV 1999.

Makhoul, "Linear prediction: a tutorial review", Proc. IEEE 63(4), 1975
(the autocorrelation method and the Levinson-Durbin recursion).
"""

from __future__ import annotations

import cv2
import numpy as np

from livetrack.errors import ConfigError
from livetrack.motion.base import BACKGROUND, FOREGROUND, BackgroundModel, to_uint8_image
from livetrack.params import SAMPLE_COUNT


def autocorrelation(history: np.ndarray, order: int) -> tuple[np.ndarray, np.ndarray]:
    """Mean and biased autocorrelation ``R(0..order)`` along axis 0 of ``history``.

    Parameters
    ----------
    history : np.ndarray
        ``(n, ...)`` float array, oldest sample first.
    order : int
        Largest lag, ``order < n``.

    Returns
    -------
    mean : np.ndarray
        ``history.mean(axis=0)``.
    r : np.ndarray
        ``(order + 1, ...)`` with ``r[k] = sum_t x_t x_{t-k} / n`` of the mean-removed samples.
    """
    n = history.shape[0]
    mean = history.mean(axis=0, dtype=np.float64).astype(history.dtype)
    x = (history - mean).reshape(n, -1)
    r = np.empty((order + 1, x.shape[1]), history.dtype)
    for k in range(order + 1):
        r[k] = np.einsum("ij,ij->j", x[k:], x[: n - k])
    r /= n
    return mean, r.reshape((order + 1,) + history.shape[1:])


def levinson_durbin(r: np.ndarray, order: int) -> tuple[np.ndarray, np.ndarray]:
    """Solve the Toeplitz normal equations of linear prediction for many signals at once.

    Parameters
    ----------
    r : np.ndarray
        ``(order + 1, ...)`` autocorrelations, ``r[0] > 0``.
    order : int
        Number of coefficients ``p``.

    Returns
    -------
    a : np.ndarray
        ``(order, ...)`` coefficients so that ``x^_t = sum_j a[j-1] x_{t-j}``.
    error : np.ndarray
        ``(...)`` expected squared one-step prediction error ``E_p = R(0) prod (1 - k_i^2)``.

    Examples
    --------
    An AR(1) process with coefficient 0.9 has ``R(k) = 0.9**k / (1 - 0.81)``:

    >>> r = np.array([0.9 ** k / 0.19 for k in range(3)])
    >>> a, e = levinson_durbin(r, 2)
    >>> np.round(a, 6).tolist(), round(float(e), 6)
    ([0.9, 0.0], 1.0)
    """
    r = np.asarray(r)
    if r.dtype != np.float32:
        r = r.astype(np.float64)
    shape = r.shape[1:]
    a = np.zeros((order,) + shape, r.dtype)
    error = r[0].copy()
    for i in range(order):
        acc = r[i + 1] - np.einsum("j...,j...->...", a[:i], r[i:0:-1]) if i else r[1].copy()
        kappa = acc / error
        if i:
            a[:i] = a[:i] - kappa * a[i - 1 :: -1][:i]
        a[i] = kappa
        error = error * (1 - kappa * kappa)
    return a, error


class WienerPredictor(BackgroundModel):
    """Wallflower's pixel-level Wiener prediction background model.

    Parameters
    ----------
    order : int
        Number of past values ``p`` each prediction uses.
    window : int
        Length of the history the coefficients are fitted on (``> 2 * order``).
    refresh : int
        Refit the coefficients every this many frames.
    k : float
        Foreground when ``|I - I^| > k * sqrt(expected squared error)`` (4 in the paper).
    min_sigma : float
        Lower bound of the expected error's standard deviation (grey levels).
    max_sigma : float
        Upper bound of the expected error's standard deviation.
    absorb_frames : int
        A pixel foreground this many frames in a row is re-learned (0: never).
    median_size : int
        Odd size of the median filter that cleans the mask (0 or 1: none).
    """

    name = "wiener"
    param_ranges = {**BackgroundModel.param_ranges, "window": (2, SAMPLE_COUNT[1]),
                    "order": (1, 64)}

    def __init__(
        self,
        order: int = 8,
        window: int = 50,
        refresh: int = 50,
        k: float = 4.0,
        min_sigma: float = 4.0,
        max_sigma: float = 40.0,
        absorb_frames: int = 250,
        median_size: int = 5,
    ) -> None:
        super().__init__()
        who = type(self).__name__
        if order < 1:
            raise ConfigError(f"{who}: order={order} must be at least 1")
        if window <= 2 * order:
            raise ConfigError(f"{who}: window={window} must exceed 2 * order = {2 * order}")
        if refresh < 1:
            raise ConfigError(f"{who}: refresh={refresh} must be at least 1")
        if k <= 0 or not 0 < min_sigma <= max_sigma:
            raise ConfigError(
                f"{who}: need k > 0 and 0 < min_sigma <= max_sigma, "
                f"got {k}, {min_sigma}, {max_sigma}"
            )
        if absorb_frames < 0:
            raise ConfigError(f"{who}: absorb_frames={absorb_frames} must be >= 0 (0 disables)")
        if median_size < 0 or (median_size > 1 and median_size % 2 == 0):
            raise ConfigError(f"{who}: median_size={median_size} must be 0, 1 or odd")
        self.order = int(order)
        self.window = int(window)
        self.refresh = int(refresh)
        self.k = float(k)
        self.min_sigma = float(min_sigma)
        self.max_sigma = float(max_sigma)
        self.absorb_frames = int(absorb_frames)
        self.median_size = int(median_size)
        self._reset()

    def _reset(self) -> None:
        self._hist: np.ndarray | None = None  # (window, H, W[, C]) ring buffer of background values
        self._pos = 0  # next slot to write
        self._count = 0  # values stored (<= window)
        self._since_fit = 0
        self._coef: np.ndarray | None = None  # (order, H, W[, C])
        self._mean: np.ndarray | None = None
        self._intercept: np.ndarray | None = None
        self._sigma: np.ndarray | None = None
        self._fg_run: np.ndarray | None = None

    def _push(self, values: np.ndarray) -> None:
        assert self._hist is not None
        self._hist[self._pos] = values
        self._pos = (self._pos + 1) % self.window
        self._count = min(self._count + 1, self.window)

    def _last(self, j: int) -> np.ndarray:
        """The ``j``-th most recent stored value (``j = 1``: the last one)."""
        assert self._hist is not None
        return self._hist[(self._pos - j) % self.window]

    def _fit(self) -> None:
        assert self._hist is not None
        idx = (self._pos - self._count + np.arange(self._count)) % self.window
        history = self._hist[idx]  # oldest first
        mean, r = autocorrelation(history, self.order)
        # White-noise loading keeps constant (e.g. saturated) pixels well posed.
        r[0] = r[0] * np.float32(1.0 + 1e-3) + np.float32(1e-3)
        coef, error = levinson_durbin(r, self.order)
        self._coef = coef.astype(np.float32)
        self._mean = mean
        self._intercept = mean * (np.float32(1.0) - self._coef.sum(axis=0))
        self._sigma = np.clip(
            np.sqrt(np.maximum(error, 0.0)), self.min_sigma, self.max_sigma
        ).astype(np.float32)
        self._since_fit = 0

    def predict(self) -> tuple[np.ndarray, np.ndarray]:
        """Predicted next background value and the expected error's standard deviation.

        Before the first fit the prediction is the last background value with
        ``max_sigma / 2`` as its uncertainty.

        Raises
        ------
        ModelError
            When no frame has been applied yet.
        """
        if self._hist is None or self._count == 0:
            raise self._not_learned()
        if self._coef is None or self._mean is None or self._sigma is None:
            last = self._last(1)
            return last.copy(), np.full(last.shape, self.max_sigma / 2, np.float32)
        # mu + sum_j a_j (x_{t-j} - mu) = mu (1 - sum_j a_j) + sum_j a_j x_{t-j}
        assert self._intercept is not None
        pred = self._intercept.copy()
        term = np.empty_like(pred)
        for j in range(1, self.order + 1):
            np.multiply(self._coef[j - 1], self._last(j), out=term)
            pred += term
        return pred, self._sigma

    def _apply(self, image: np.ndarray) -> np.ndarray:
        frame = image.astype(np.float32)
        if self._hist is None:
            self._hist = np.zeros((self.window,) + frame.shape, np.float32)
            self._fg_run = np.zeros(image.shape[:2], np.int32)
            self._push(frame)
            return np.zeros(image.shape[:2], np.uint8)
        assert self._fg_run is not None
        pred, sigma = self.predict()
        over = np.abs(frame - pred) > np.float32(self.k) * sigma
        if over.ndim == 3:
            over = over[:, :, 0] | over[:, :, 1] | over[:, :, 2]
        mask = np.where(over, FOREGROUND, BACKGROUND).astype(np.uint8)
        if self.median_size > 1:
            mask = cv2.medianBlur(mask, self.median_size)
        fg = mask == FOREGROUND
        self._fg_run = np.where(fg, self._fg_run + 1, 0)
        keep = fg
        if self.absorb_frames:
            keep = fg & (self._fg_run < self.absorb_frames)
        if frame.ndim == 3:
            keep = keep[:, :, None]
        self._push(np.where(keep, pred, frame))
        self._since_fit += 1
        if self._count > 2 * self.order and (self._coef is None or self._since_fit >= self.refresh):
            self._fit()
        return mask

    def background(self) -> np.ndarray:
        """The last background value of each pixel (observed, or predicted under an object).

        Raises
        ------
        ModelError
            When no frame has been applied yet.
        """
        if self._hist is None or self._count == 0:
            raise self._not_learned()
        return to_uint8_image(self._last(1))
