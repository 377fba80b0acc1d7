"""Batched Kalman filter over all tracks, with the kinematic motion models of the seed thesis.

One job: predict and correct the boxes of *every* track at once.  The state of
track ``i`` is row ``i`` of ``x`` (shape ``(N, n)``) and its covariance is
``P[i]`` (shape ``(N, n, n)``); :meth:`BatchKalman.predict` and
:meth:`BatchKalman.update` are a handful of ``matmul`` / ``einsum`` calls with
no Python loop over tracks.

The filter in five lines
------------------------
A Kalman filter (Kalman, 1960) keeps a Gaussian belief ``N(x, P)`` about a
hidden state and alternates two steps:

* **predict** -- push the belief through the linear motion model
  ``x' = F x + w`` with ``w ~ N(0, Q)``:  ``x <- F x``, ``P <- F P F^T + Q``.
  The covariance grows: we are less sure where the object is now.
* **update** -- fuse a measurement ``z = H x + v`` with ``v ~ N(0, R)``.  The
  *innovation* ``y = z - H x`` has covariance ``S = H P H^T + R``; the *gain*
  ``K = P H^T S^-1`` says how much to trust the measurement over the
  prediction (``R`` small -> follow the detector, ``Q`` small -> follow the
  model); ``x <- x + K y``, ``P <- P - K S K^T``.

``y^T S^-1 y`` (the squared Mahalanobis distance of a detection from the
prediction) is chi-square distributed with ``dim z`` degrees of freedom when
the detection really belongs to the track, which is what
:func:`livetrack.track.assignment.mahalanobis_cost` gates on.

State layout
------------
The measurement is a box ``z = (cx, cy, w, h)``: centre and size in pixels
(``size="wh"``, the default), or ``(cx, cy, s, r)`` with area ``s = w h`` and
aspect ``r = w / h`` (``size="area_aspect"``, the state of SORT, Bewley et
al. 2016).  Width and height are the default because both change linearly
when an object approaches the camera, whereas the area changes quadratically
and SORT keeps the aspect without a rate.  Each of the four coordinates gets
the same kinematic model of order ``k`` (1 = position only, 2 = plus velocity,
3 = plus acceleration), stacked by derivative::

    x = [cx, cy, w, h,  cx', cy', w', h',  cx'', cy'', w'', h'']   (k = 3)

so ``F = F1 (x) I4`` and ``H = [I4 0 ...]`` (``H x`` is simply ``x[:, :4]``).
The noise of each coordinate is scaled by the object's size when
``size_scaled=True`` (Wojke et al. 2017, "DeepSORT"; Aharon et al. 2022,
"BoT-SORT"): a tall pedestrian near the camera moves and jitters more pixels
per frame than a far one, so ``Q`` and ``R`` use standard deviations in
*box sizes*, multiples of ``sqrt(w h)`` (of the predicted box, every frame).

Because ``F``, ``Q`` and ``R`` never couple two coordinates and a new track
starts with a diagonal ``P``, the four coordinates stay uncorrelated: ``S`` is
diagonal and the gain needs no matrix inverse (:meth:`BatchKalman.update`;
the tests check it against the textbook formulas track by track).

Motion models (Bar-Shalom, Li & Kirubarajan 2001, chapter 6)
------------------------------------------------------------
All matrices are per coordinate; ``q`` is the noise intensity (``sigma**2``)
and ``T`` the frame interval ``dt``.

``"rw"``
    Random-walk position (Brownian motion), ``k = 1``: ``F = [1]``,
    ``Q = q T``.  For near-static objects.
``"cv"``
    Constant velocity with *discrete* white-noise acceleration (DWNA, section
    6.3.2): the acceleration is constant during a frame and independent
    between frames, ``Q = q g g^T`` with ``g = [T^2/2, T]``.
``"rw_velocity"``
    Random-walk velocity: constant velocity driven by *continuous* white-noise
    acceleration (CWNA, section 6.2.2), so the velocity is a Wiener process,
    ``Q = q [[T^3/3, T^2/2], [T^2/2, T]]``.
``"ca"``
    Constant acceleration with discrete white-noise jerk (discrete Wiener
    process acceleration, section 6.3.3), ``Q = q g g^T``,
    ``g = [T^2/2, T, 1]``.
``"rw_acceleration"``
    Random-walk acceleration: constant acceleration driven by continuous
    white-noise jerk (continuous Wiener process acceleration, section 6.2.3),
    ``Q = q [[T^5/20, T^4/8, T^3/6], [T^4/8, T^3/3, T^2/2], [T^3/6, T^2/2, T]]``.
``"rw_va"``
    Random velocity and acceleration: the CA state with two independent white
    noises of the same intensity, one on the acceleration (so the velocity
    random-walks, as in ``"rw_velocity"``) and one on the jerk (so the
    acceleration random-walks, as in ``"rw_acceleration"``); ``Q`` is the sum
    of the two continuous-model matrices.

References
----------
R. E. Kalman, "A new approach to linear filtering and prediction problems",
Trans. ASME J. Basic Engineering 82(1), 1960.
Y. Bar-Shalom, X. R. Li, T. Kirubarajan, "Estimation with Applications to
Tracking and Navigation", Wiley 2001 (chapter 5: the filter; chapter 6:
kinematic models and their process noise).
R. Labbe, "Kalman and Bayesian Filters in Python" (filterpy), 2015 -- the
teaching style of this docstring.

Examples
--------
>>> kf = BatchKalman("cv")
>>> kf.initiate(np.array([[100.0, 50.0, 20.0, 40.0]]))
>>> for t in range(1, 20):
...     kf.predict()
...     kf.update(np.array([0]), np.array([[100.0 + 2 * t, 50.0, 20.0, 40.0]]))
>>> bool(abs(kf.x[0, 4] - 2.0) < 0.1)   # the centre velocity converged to 2 px/frame
True
"""

from __future__ import annotations

import math

import numpy as np

from livetrack.errors import ConfigError

#: motion model name -> kinematic order (number of derivatives kept per coordinate, plus one)
MOTION_MODELS: dict[str, int] = {
    "rw": 1,
    "cv": 2,
    "rw_velocity": 2,
    "ca": 3,
    "rw_acceleration": 3,
    "rw_va": 3,
}

#: box parametrisations of the measured coordinates
SIZE_MODES = ("wh", "area_aspect")

_DIM_Z = 4


def _check_model(model: str) -> int:
    try:
        return MOTION_MODELS[model]
    except KeyError:
        raise ConfigError(
            f"unknown motion model {model!r}; choose one of: {', '.join(MOTION_MODELS)}"
        ) from None


def transition_1d(model: str, dt: float = 1.0) -> np.ndarray:
    """Per-coordinate state transition matrix ``F1`` of ``model`` for interval ``dt``.

    Parameters
    ----------
    model : str
        One of :data:`MOTION_MODELS`.
    dt : float
        Time between two updates, in the unit the noise intensities use (frames by default).

    Returns
    -------
    np.ndarray
        ``(k, k)`` upper-triangular Taylor matrix ``F1[i, j] = dt**(j-i) / (j-i)!``.
    """
    k = _check_model(model)
    f = np.eye(k)
    for i in range(k):
        for j in range(i + 1, k):
            f[i, j] = dt ** (j - i) / math.factorial(j - i)
    return f


def process_noise_1d(model: str, dt: float = 1.0, q: float = 1.0) -> np.ndarray:
    """Per-coordinate process noise ``Q1`` of ``model`` (Bar-Shalom et al. 2001, chapter 6).

    Parameters
    ----------
    model : str
        One of :data:`MOTION_MODELS` (see the module docstring for each formula).
    dt : float
        Frame interval.
    q : float
        Noise intensity: the variance of the discrete white noise (``"cv"``, ``"ca"``) or the
        power spectral density of the continuous white noise (``"rw*"`` models).

    Returns
    -------
    np.ndarray
        ``(k, k)`` symmetric positive semi-definite matrix.
    """
    _check_model(model)
    t = float(dt)
    if model == "rw":
        m = np.array([[t]])
    elif model == "cv":
        g = np.array([t * t / 2.0, t])
        m = np.outer(g, g)
    elif model == "rw_velocity":
        m = np.array([[t**3 / 3.0, t**2 / 2.0], [t**2 / 2.0, t]])
    elif model == "ca":
        g = np.array([t * t / 2.0, t, 1.0])
        m = np.outer(g, g)
    elif model == "rw_acceleration":
        m = _cwpa(t)
    else:  # "rw_va"
        m = _cwpa(t)
        m[:2, :2] += np.array([[t**3 / 3.0, t**2 / 2.0], [t**2 / 2.0, t]])
    return q * m


def _cwpa(t: float) -> np.ndarray:
    return np.array(
        [
            [t**5 / 20.0, t**4 / 8.0, t**3 / 6.0],
            [t**4 / 8.0, t**3 / 3.0, t**2 / 2.0],
            [t**3 / 6.0, t**2 / 2.0, t],
        ]
    )


def xyxy_to_z(xyxy: np.ndarray, size: str = "wh") -> np.ndarray:
    """Boxes ``(N, 4)`` ``x1, y1, x2, y2`` -> measurements ``(cx, cy, w, h)`` or ``(cx, cy, s, r)``."""
    b = np.asarray(xyxy, dtype=np.float64)
    lo = b[:, :2]
    hi = b[:, 2:]
    z = np.concatenate(((lo + hi) * 0.5, hi - lo), axis=1)
    if size == "area_aspect":
        w = z[:, 2].copy()
        h = np.maximum(z[:, 3], 1e-6)
        z[:, 2] = w * h
        z[:, 3] = w / h
    return z


def z_to_xyxy(z: np.ndarray, size: str = "wh") -> np.ndarray:
    """Measurements ``(N, 4)`` (as :func:`xyxy_to_z` returns them) -> ``x1, y1, x2, y2`` boxes."""
    z = np.asarray(z, dtype=np.float64)
    if size == "area_aspect":
        s = np.maximum(z[:, 2], 0.0)
        r = np.maximum(z[:, 3], 1e-6)
        half = np.stack([np.sqrt(s * r), np.sqrt(s / r)], axis=1) * 0.5
    else:
        half = np.maximum(z[:, 2:4], 0.0) * 0.5
    c = z[:, :2]
    return np.concatenate((c - half, c + half), axis=1)


def _pair(value: float | tuple[float, float] | list[float], name: str) -> np.ndarray:
    """``float`` or ``(centre, size)`` pair -> per-coordinate ``(4,)`` standard deviations."""
    arr = np.asarray(value, np.float64).reshape(-1)
    if arr.size == 1:
        arr = np.repeat(arr, 2)
    if arr.size != 2 or not np.all(np.isfinite(arr)) or np.any(arr < 0):
        raise ConfigError(
            f"Kalman {name}={value!r} must be a non-negative number or a (centre, size) pair"
        )
    return np.array([arr[0], arr[0], arr[1], arr[1]])


class BatchKalman:
    """Kalman filter for ``N`` boxes at once, one kinematic model per coordinate.

    Parameters
    ----------
    model : str
        Motion model: ``"cv"`` (default), ``"ca"``, ``"rw"``, ``"rw_velocity"``,
        ``"rw_acceleration"`` or ``"rw_va"`` (formulas in the module docstring).
    dt : float
        Time between two updates (1 = one frame); ``Q`` and ``F`` are derived from it.
    process_noise : float or (float, float)
        Standard deviation ``sigma`` of the driving white noise (``q = sigma**2``) of the centre
        and of the size coordinates (one number for both), in box sizes per ``dt**order`` when
        ``size_scaled`` else in pixels.
    measurement_noise : float or (float, float)
        Standard deviation of the detector's error on the centre and on the size, in box sizes
        when ``size_scaled`` else in pixels.
    init_rate_std : float
        Standard deviation of the unknown initial centre velocity (and acceleration) of a new
        track, in the units of ``process_noise``; the size rates start with this times the
        size-to-centre ratio of ``process_noise``.
    size_scaled : bool
        Scale every noise with the box size ``sqrt(w h)`` (``sqrt(s)`` for ``"area_aspect"``,
        whose area and aspect are scaled by themselves); ``False`` uses constant pixel noise as
        SORT does.
    size : str
        ``"wh"`` (centre, width, height) or ``"area_aspect"`` (centre, area, aspect; SORT).

    Notes
    -----
    The size scale is the geometric mean of width and height for every coordinate, not the
    width for ``cx`` and the height for ``cy``: on the MOT15 pedestrian detections the centre
    error is about 0.08 ``sqrt(w h)`` on both axes and the size error about twice that, so one
    isotropic scale fits both axes while per-axis scaling under-weights the horizontal error of
    thin objects.
    """

    def __init__(
        self,
        model: str = "cv",
        dt: float = 1.0,
        process_noise: float | tuple[float, float] = (0.02, 0.01),
        measurement_noise: float | tuple[float, float] = (0.08, 0.16),
        init_rate_std: float = 0.1,
        size_scaled: bool = True,
        size: str = "wh",
    ) -> None:
        self.k = _check_model(model)
        if size not in SIZE_MODES:
            raise ConfigError(f"unknown box size mode {size!r}; choose one of: {', '.join(SIZE_MODES)}")
        self._q_std = _pair(process_noise, "process_noise")
        self._r_std = _pair(measurement_noise, "measurement_noise")
        if np.any(self._r_std <= 0):
            raise ConfigError(f"Kalman measurement_noise={measurement_noise!r} must be positive")
        if not (np.isfinite(init_rate_std) and init_rate_std >= 0):
            raise ConfigError(f"Kalman init_rate_std={init_rate_std!r} must be a non-negative number")
        self.model = model
        self.size = size
        self.size_scaled = bool(size_scaled)
        self.init_rate_std = float(init_rate_std)
        ratio = self._q_std[2] / self._q_std[0] if self._q_std[0] > 0 else 1.0
        self._v0_std = self.init_rate_std * np.array([1.0, 1.0, ratio, ratio])
        self.n = _DIM_Z * self.k
        self._eye_z = np.eye(_DIM_Z, dtype=bool)
        self._diag_n = np.arange(self.n)
        self._diag_z = np.arange(_DIM_Z)
        self._r_var_unit = self._r_std**2
        self._min_size = np.array([1.0, 1.0]) if size == "wh" else np.array([1.0, 1e-3])
        self.set_dt(dt)
        self.x = np.zeros((0, self.n))
        self.P = np.zeros((0, self.n, self.n))

    # ------------------------------------------------------------------ setup
    def set_dt(self, dt: float) -> None:
        """Rebuild ``F`` and the unit process noise pattern for a new frame interval."""
        if not np.isfinite(dt) or dt <= 0:
            raise ConfigError(f"Kalman dt={dt!r} must be a positive finite number")
        self.dt = float(dt)
        eye = np.eye(_DIM_Z)
        self.F = np.kron(transition_1d(self.model, dt), eye)
        self.Ft = np.ascontiguousarray(self.F.T)
        #: Q of unit scale: kron(Q1, I4) with each coordinate's sigma folded in
        qv = np.tile(self._q_std, self.k)
        self._q_pattern = np.kron(process_noise_1d(self.model, dt), eye) * np.outer(qv, qv)

    def __len__(self) -> int:
        return len(self.x)

    def _scale(self, z: np.ndarray) -> np.ndarray:
        """Per-coordinate noise scale ``(N, 4)`` of boxes ``z`` (ones when not size-scaled)."""
        if not self.size_scaled:
            return np.ones((len(z), _DIM_Z))
        if self.size == "wh":
            g = np.sqrt(np.maximum(z[:, 2] * z[:, 3], 1.0))
            return np.repeat(g[:, None], _DIM_Z, axis=1)
        s = np.maximum(np.abs(z[:, 2]), 1.0)
        r = np.maximum(np.abs(z[:, 3]), 1e-3)
        g = np.sqrt(s)
        return np.stack([g, g, s, r], axis=1)

    def measurement_std(self, z: np.ndarray) -> np.ndarray:
        """Standard deviation ``(N, 4)`` of the measurement error of boxes ``z`` (``sqrt(diag R)``)."""
        return self._scale(z) * self._r_std

    def _r_var(self, z: np.ndarray) -> np.ndarray:
        """``diag R`` ``(N, 4)`` at boxes ``z`` (the fast path of ``measurement_std ** 2``)."""
        if self.size_scaled and self.size == "wh":
            return (z[:, 2] * z[:, 3])[:, None] * self._r_var_unit  # sizes are >= 1
        r = self.measurement_std(z)
        return r * r

    # -------------------------------------------------------------- lifecycle
    def initiate(self, z: np.ndarray) -> None:
        """Append new tracks at measurements ``z`` ``(M, 4)`` with zero rates."""
        z = np.asarray(z, np.float64).reshape(-1, _DIM_Z)
        m = len(z)
        if m == 0:
            return
        x = np.zeros((m, self.n))
        x[:, :_DIM_Z] = z
        sc = self._scale(z)
        std = np.concatenate([sc * self._r_std] + [sc * self._v0_std] * (self.k - 1), axis=1)
        P = np.zeros((m, self.n, self.n))
        P[:, self._diag_n, self._diag_n] = std * std
        self.x = np.concatenate([self.x, x])
        self.P = np.concatenate([self.P, P])

    def reinitiate(self, index: np.ndarray, z: np.ndarray) -> None:
        """Restart tracks ``index`` at measurements ``z`` ``(M, 4)``, keeping their centre velocity.

        The box, the size rates and every higher derivative are reset and ``P`` gets the
        uncertainty of a new track (:meth:`initiate`); only the centre velocity survives.  For
        a track re-acquired after a long gap, whose coasted state (and its covariance, scaled
        by a possibly collapsed box) says little about where the object now is.
        """
        index = np.asarray(index, np.intp)
        if not len(index):
            return
        z = np.asarray(z, np.float64).reshape(-1, _DIM_Z)
        x = np.zeros((len(index), self.n))
        x[:, :_DIM_Z] = z
        if self.k > 1:
            x[:, _DIM_Z : _DIM_Z + 2] = self.x[index, _DIM_Z : _DIM_Z + 2]
        sc = self._scale(z)
        std = np.concatenate([sc * self._r_std] + [sc * self._v0_std] * (self.k - 1), axis=1)
        P = np.zeros((len(index), self.n, self.n))
        P[:, self._diag_n, self._diag_n] = std * std
        self.x[index] = x
        self.P[index] = P

    def keep(self, mask: np.ndarray) -> None:
        """Keep only the tracks where ``mask`` (bool ``(N,)`` or index array) selects."""
        self.x = self.x[mask]
        self.P = self.P[mask]

    # ----------------------------------------------------------------- filter
    def predict(self) -> None:
        """Propagate every track one ``dt``: ``x <- F x``, ``P <- F P F^T + Q``.

        Widths and heights (areas and aspects) are kept >= 1 (1e-3) so that a coasting box
        whose size was shrinking cannot turn inside out.
        """
        if not len(self.x):
            return
        x = self.x @ self.Ft
        size = x[:, 2:4]
        np.maximum(size, self._min_size, out=size)
        P = self.F @ self.P @ self.Ft
        if not self.size_scaled:
            P += self._q_pattern
        elif self.size == "wh":  # isotropic scale g = sqrt(w h): Q = pattern * g^2
            P += self._q_pattern * (x[:, 2] * x[:, 3])[:, None, None]
        else:
            sv = np.tile(self._scale(x[:, :_DIM_Z]), self.k)  # (N, n) scale per state row
            P += self._q_pattern * (sv[:, :, None] * sv[:, None, :])
        self.x = x
        self.P = P

    def innovation_var(self, index: np.ndarray | None = None) -> np.ndarray:
        """Diagonal ``(N, 4)`` of the innovation covariance ``S = H P H^T + R``.

        ``S`` *is* diagonal: ``F = F1 (x) I4``, ``Q`` and ``R`` are block-diagonal per coordinate
        and new tracks start with a diagonal ``P``, so the four coordinates never become
        correlated.  This is what makes the batched update cheap (``S^-1`` is elementwise).
        """
        if index is None:
            x, P = self.x, self.P
        else:
            x, P = self.x[index], self.P[index]
        return P[:, self._diag_z, self._diag_z] + self._r_var(x[:, :_DIM_Z])

    def project(self) -> tuple[np.ndarray, np.ndarray]:
        """Predicted measurements ``H x`` ``(N, 4)`` and innovation covariances ``S`` ``(N, 4, 4)``."""
        z = self.x[:, :_DIM_Z]
        S = self.P[:, :_DIM_Z, :_DIM_Z].copy()
        S[:, self._eye_z] += self._r_var(z)
        return z, S

    def update(self, index: np.ndarray, z: np.ndarray) -> None:
        """Correct tracks ``index`` ``(M,)`` with their measurements ``z`` ``(M, 4)``.

        ``K = P H^T S^-1``, ``x += K (z - H x)``, ``P -= K H P`` on the selected rows only, with
        ``R`` taken at the predicted box size and ``S`` diagonal (see :meth:`innovation_var`).
        """
        index = np.asarray(index, np.intp)
        if not len(index):
            return
        x = self.x[index]
        P = self.P[index]
        s = P[:, self._diag_z, self._diag_z] + self._r_var(x)  # diag(S), (M, 4)
        K = P[:, :, :_DIM_Z] / s[:, None, :]  # P H^T S^-1, (M, n, 4)
        y = np.asarray(z, np.float64) - x[:, :_DIM_Z]
        self.x[index] = x + (K @ y[:, :, None])[:, :, 0]
        self.P[index] = P - K @ P[:, :_DIM_Z, :]  # P - K H P

    def boxes(self) -> np.ndarray:
        """Current box estimates ``(N, 4)`` ``xyxy``."""
        return z_to_xyxy(self.x[:, :_DIM_Z], self.size)
