"""Adaptive mixture of Gaussians per pixel (Stauffer & Grimson, CVPR 1999), vectorised numpy.

Each pixel keeps ``K`` Gaussians with a weight ``w``, a mean ``mu`` (one value
per channel) and one variance ``sigma^2`` shared by the channels (the paper's
``Sigma = sigma^2 I``).  For every new value ``X``:

1. The components are ranked by ``w / sigma``; ``X`` matches the highest
   ranked component within ``match_sigma`` (2.5) standard deviations,
   ``|X - mu| < 2.5 sigma``.
2. The background is the first ``B`` components of that ranking, ``B`` the
   smallest number whose cumulative weight exceeds ``background_ratio`` (``T``).
   ``X`` is foreground when it matches no component or a component outside
   the first ``B``.
3. Weights move by ``w <- (1 - alpha) w + alpha M`` (``M`` = 1 for the matched
   component) and are renormalised; the matched component updates
   ``mu <- (1 - rho) mu + rho X`` and
   ``sigma^2 <- (1 - rho) sigma^2 + rho (X - mu)^T (X - mu)``.
4. With no match, the least probable component (lowest ``w / sigma``) is
   replaced by one centred on ``X`` with a high variance and a low weight.

No per-pixel sort is needed: the rank test "is the matched component among
the first ``B``" is the same as "the weight of the components ranked above it
is at most ``T``", which is a sum over ``K`` vectorised comparisons.

Two standard enhancements (both documented in the literature) are used:

- ``rho = alpha / w`` for the matched component instead of the paper's
  ``alpha * eta(X | mu, sigma)``, which is vanishingly small and makes the
  means almost frozen (Power & Schoonees, "Understanding background mixture
  models for foreground segmentation", IVCNZ 2002).
- The learning rate of the first frames is ``1 / t`` (``t`` = frames seen)
  until it reaches ``alpha``, the "expected sufficient statistics" start of
  KaewTraKulPong & Bowden, "An improved adaptive background mixture model
  for real-time tracking with shadow detection", AVBS 2001.  The model is
  usable after a few frames instead of ``1 / alpha``.

Post-processing: a ``post_median`` x ``post_median`` median filter on the mask
(3 by default; 0 or 1 switches it off) removes isolated noise pixels.

Defaults: ``K = 3``, ``alpha = 0.005``, ``T = 0.7`` and ``2.5`` sigma follow the
paper.  The variance floor ``min_sigma = 10`` is the one setting tuned on data
(CDnet 2014 highway, full sequence): because the paper's variance update sums
the squared error of all channels, ``sigma`` is about ``sqrt(3)`` times the
per-channel noise, so 10 is a per-channel floor near 6 grey levels.  Measured
F on highway: 0.774 with a floor of 4, 0.867 with 8, 0.897 with 10, 0.881
with 15.
"""

from __future__ import annotations

import cv2
import numpy as np

from livetrack.errors import ConfigError
from livetrack.motion.base import FOREGROUND, BackgroundModel, to_uint8_image


class MixtureOfGaussians(BackgroundModel):
    """Stauffer–Grimson adaptive mixture of Gaussians, vectorised over pixels.

    Stauffer & Grimson, "Adaptive background mixture models for real-time
    tracking", CVPR 1999, with the ``alpha / w`` mean/variance rate of Power &
    Schoonees (2002) and the ``1 / t`` start of KaewTraKulPong & Bowden (2001).

    Parameters
    ----------
    n_components : int
        ``K``, Gaussians per pixel (the paper uses 3 to 5).
    learning_rate : float
        ``alpha``, the weight learning rate after the start-up frames.
    background_ratio : float
        ``T``, the cumulative weight of the components that form the background.
    match_sigma : float
        A value matches a component within this many standard deviations.
    initial_sigma : float
        Standard deviation (grey levels) of a newly created component.
    initial_weight : float
        Weight of a newly created component (before renormalisation).
    min_sigma : float
        Floor on every component's standard deviation, so that a perfectly
        still pixel does not become infinitely strict.
    post_median : int
        Size of the median filter applied to the mask (odd; 0 or 1 for none).

    Examples
    --------
    >>> model = MixtureOfGaussians()
    >>> frame = np.full((4, 6, 3), 100, np.uint8)
    >>> for _ in range(20):
    ...     mask = model.apply(frame)
    >>> int(mask.max())
    0
    """

    name = "mog"
    param_ranges = {**BackgroundModel.param_ranges, "n_components": (1, 16)}

    def __init__(
        self,
        n_components: int = 3,
        learning_rate: float = 0.005,
        background_ratio: float = 0.7,
        match_sigma: float = 2.5,
        initial_sigma: float = 30.0,
        initial_weight: float = 0.05,
        min_sigma: float = 10.0,
        post_median: int = 3,
    ) -> None:
        super().__init__()
        if n_components < 1:
            raise ConfigError(f"mog: n_components={n_components} must be >= 1 (the paper uses 3 to 5)")
        if not 0.0 < learning_rate <= 1.0:
            raise ConfigError(f"mog: learning_rate={learning_rate} must be in (0, 1], e.g. 0.005")
        if not 0.0 < background_ratio <= 1.0:
            raise ConfigError(f"mog: background_ratio={background_ratio} must be in (0, 1], e.g. 0.7")
        if match_sigma <= 0 or initial_sigma <= 0 or min_sigma <= 0:
            raise ConfigError(
                f"mog: match_sigma={match_sigma}, initial_sigma={initial_sigma} and "
                f"min_sigma={min_sigma} must all be > 0"
            )
        if not 0.0 < initial_weight < 1.0:
            raise ConfigError(f"mog: initial_weight={initial_weight} must be in (0, 1), e.g. 0.05")
        if post_median not in (0, 1) and (post_median < 3 or post_median % 2 == 0):
            raise ConfigError(f"mog: post_median={post_median} must be 0, 1 or an odd size >= 3")
        self.n_components = int(n_components)
        self.learning_rate = float(learning_rate)
        self.background_ratio = float(background_ratio)
        self.match_sigma = float(match_sigma)
        self.initial_sigma = float(initial_sigma)
        self.initial_weight = float(initial_weight)
        self.min_sigma = float(min_sigma)
        self.post_median = int(post_median)
        self._reset()

    def _reset(self) -> None:
        # Planar layout: every (component, channel) plane is a contiguous run of P pixels,
        # so each step below is a handful of dense vector operations per component.
        self._w: np.ndarray | None = None  # (K, P) weights
        self._mu: np.ndarray | None = None  # (K, C, P) means
        self._var: np.ndarray | None = None  # (K, P) shared variances
        self._t = 0

    def _init_state(self, x: np.ndarray) -> None:
        k = self.n_components
        c, p = x.shape
        self._mu = np.zeros((k, c, p), np.float32)
        self._mu[0] = x
        self._var = np.full((k, p), self.initial_sigma**2, np.float32)
        self._w = np.zeros((k, p), np.float32)
        self._w[0] = 1.0

    def _apply(self, image: np.ndarray) -> np.ndarray:
        h, w = image.shape[:2]
        p = h * w
        x = np.ascontiguousarray(image.reshape(p, -1).T, dtype=np.float32)  # (C, P)
        if self._w is None:
            self._init_state(x)
            self._t = 1
            return np.zeros((h, w), np.uint8)
        self._t += 1
        weights, mu, var = self._w, self._mu, self._var  # set by _init_state
        thr2 = np.float32(self.match_sigma**2)

        # 1. Match: the highest-ranked component within match_sigma standard deviations.
        #    Rank key w / sigma; w^2 / sigma^2 orders the same and needs no sqrt.
        diffs, d2s, scores = [], [], []
        best = np.zeros(p, np.int8)
        best_score = np.full(p, -1.0, np.float32)
        for k in range(self.n_components):
            diff = x - mu[k]
            d2 = np.einsum("cp,cp->p", diff, diff)
            score = weights[k] * weights[k] / var[k]
            better = (d2 < thr2 * var[k]) & (score > best_score)
            np.copyto(best_score, score, where=better)
            best[better] = k
            diffs.append(diff)
            d2s.append(d2)
            scores.append(score)
        matched = best_score >= 0.0

        # 2. Background test: weight of the components ranked above the match <= T.
        above = np.zeros(p, np.float32)
        for k in range(self.n_components):
            above += np.where(scores[k] > best_score, weights[k], np.float32(0.0))
        foreground = ~matched | (above > self.background_ratio)

        # 3. Update the matched component (classify first, then learn from the frame).
        alpha = np.float32(max(self.learning_rate, 1.0 / self._t))
        weights *= np.float32(1.0) - alpha
        min_var = np.float32(self.min_sigma**2)
        for k in range(self.n_components):
            sel = matched & (best == k)
            weights[k] += alpha * sel
            rho = np.where(sel, np.minimum(alpha / np.maximum(weights[k], alpha), 1.0), 0.0)
            rho = rho.astype(np.float32, copy=False)
            mu[k] += rho * diffs[k]
            # Paper's variance update with the new mean: X - mu_new = (1 - rho)(X - mu_old).
            one_m = np.float32(1.0) - rho
            new_var = one_m * var[k] + rho * one_m * one_m * d2s[k]
            np.maximum(new_var, min_var, out=new_var)
            np.copyto(var[k], new_var, where=sel)

        # 4. No match: replace the least probable component by one centred on X.
        unmatched = ~matched
        if unmatched.any():
            worst = np.zeros(p, np.int8)
            worst_score = scores[0].copy()
            for k in range(1, self.n_components):
                lower = scores[k] < worst_score
                np.copyto(worst_score, scores[k], where=lower)
                worst[lower] = k
            for k in range(self.n_components):
                rep = unmatched & (worst == k)
                np.copyto(weights[k], np.float32(self.initial_weight), where=rep)
                np.copyto(mu[k], x, where=rep[None])
                np.copyto(var[k], np.float32(self.initial_sigma**2), where=rep)
            weights /= weights.sum(axis=0, keepdims=True)

        mask = np.where(foreground, np.uint8(FOREGROUND), np.uint8(0)).reshape(h, w)
        if self.post_median >= 3:
            mask = cv2.medianBlur(mask, self.post_median)
        return mask

    def background(self) -> np.ndarray:
        """Mean of each pixel's most probable component (highest ``w / sigma``).

        Raises
        ------
        ModelError
            When no frame has been applied yet.
        """
        if self._w is None or self._shape is None:
            raise self._not_learned()
        best = np.argmax(self._w * self._w / self._var, axis=0)
        mean = np.take_along_axis(self._mu, best[None, None, :], axis=0)[0]  # (C, P)
        return to_uint8_image(mean.T).reshape(self._shape)
