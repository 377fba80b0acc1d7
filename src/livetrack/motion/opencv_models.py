"""OpenCV's background subtractors behind the livetrack ``BackgroundModel`` interface.

These are the peers livetrack's own models are measured against.  Library
defaults are OpenCV's defaults, so the numbers they give reproduce the
published OpenCV results:

- ``OpenCVMOG2``: ``cv2.createBackgroundSubtractorMOG2`` (Zivkovic, ICPR 2004;
  Zivkovic & van der Heijden, Pattern Recognition Letters 2006).
- ``OpenCVKNN``: ``cv2.createBackgroundSubtractorKNN`` (Zivkovic & van der
  Heijden, 2006, the K-nearest-neighbour variant).
- ``OpenCVCNT``: ``cv2.bgsegm.createBackgroundSubtractorCNT`` (Sagi Zeevi's
  pixel-stability counting subtractor, opencv_contrib).
- ``OpenCVGSOC``: ``cv2.bgsegm.createBackgroundSubtractorGSOC`` (the sample
  based subtractor written for Google Summer of Code 2017, opencv_contrib).

Shadows (MOG2 and KNN with ``detect_shadows=True``) are marked ``SHADOW``
(127) in the mask; CNT and GSOC produce only 0 and 255.
"""

from __future__ import annotations

from typing import Any

import cv2
import numpy as np

from livetrack.errors import ConfigError, ModelError
from livetrack.motion.base import SHADOW, BackgroundModel


class _OpenCVSubtractor(BackgroundModel):
    """Common wrapper: build the OpenCV object, apply it, match the input's shape."""

    def __init__(self, learning_rate: float = -1.0) -> None:
        super().__init__()
        if not (learning_rate == -1.0 or 0.0 <= learning_rate <= 1.0):
            raise ConfigError(
                f"{self.name}: learning_rate={learning_rate} is invalid; use -1 (automatic) or a value in [0, 1]"
            )
        self.learning_rate = float(learning_rate)
        self._subtractor = self._create()
        self._seen = False

    def _create(self) -> Any:  # pragma: no cover - overridden
        raise NotImplementedError

    def _apply(self, image: np.ndarray) -> np.ndarray:
        mask = self._subtractor.apply(image, learningRate=self.learning_rate)
        self._seen = True
        return mask

    def _reset(self) -> None:
        self._subtractor = self._create()
        self._seen = False

    def background(self) -> np.ndarray:
        """OpenCV's ``getBackgroundImage()``, converted to the input's number of channels.

        Raises
        ------
        ModelError
            When no frame has been applied yet.
        """
        if not self._seen or self._shape is None:
            # OpenCV asserts (KNN even crashes) on an empty model; refuse first.
            raise self._not_learned()
        bg = self._subtractor.getBackgroundImage()
        if bg is None or bg.size == 0:
            raise ModelError(f"{self.name}: OpenCV returned no background image; apply more frames first")
        if len(self._shape) == 3 and bg.ndim == 2:
            bg = cv2.cvtColor(bg, cv2.COLOR_GRAY2BGR)
        elif len(self._shape) == 2 and bg.ndim == 3:
            bg = cv2.cvtColor(bg, cv2.COLOR_BGR2GRAY)
        return bg


class OpenCVMOG2(_OpenCVSubtractor):
    """OpenCV MOG2: adaptive Gaussian mixture with automatic number of components.

    Zivkovic, "Improved adaptive Gaussian mixture model for background
    subtraction", ICPR 2004; Zivkovic & van der Heijden, PRL 27(7), 2006.

    Parameters
    ----------
    history : int
        Number of frames the learning rate corresponds to (rate 1/history).
    var_threshold : float
        Squared Mahalanobis distance below which a pixel matches a component.
    detect_shadows : bool
        Mark shadows 127 (Prati et al. chromaticity test); slower when on.
    learning_rate : float
        ``apply`` learning rate; -1 lets OpenCV choose 1/min(frames, history).
    n_mixtures : int
        Maximum number of Gaussian components per pixel.
    background_ratio : float
        Cumulative weight of the components that form the background.
    var_threshold_gen : float
        Squared distance below which an existing component is updated
        instead of a new one created.
    var_init : float
        Initial variance of a new component.
    complexity_reduction_threshold : float
        Dirichlet prior that prunes components (Zivkovic's ``c_T``).
    shadow_threshold : float
        Darkening ratio limit for a shadow (a pixel this much darker is not a shadow).
    """

    name = "mog2"
    param_ranges = {**BackgroundModel.param_ranges, "n_mixtures": (1, 255)}

    def __init__(
        self,
        history: int = 500,
        var_threshold: float = 16.0,
        detect_shadows: bool = True,
        learning_rate: float = -1.0,
        n_mixtures: int = 5,
        background_ratio: float = 0.9,
        var_threshold_gen: float = 9.0,
        var_init: float = 15.0,
        complexity_reduction_threshold: float = 0.05,
        shadow_threshold: float = 0.5,
    ) -> None:
        if history < 1:
            raise ConfigError(f"mog2: history={history} must be >= 1")
        if var_threshold <= 0 or n_mixtures < 1:
            raise ConfigError(
                f"mog2: var_threshold={var_threshold} must be > 0 and n_mixtures={n_mixtures} >= 1"
            )
        self.history = int(history)
        self.var_threshold = float(var_threshold)
        self.detect_shadows = bool(detect_shadows)
        self.n_mixtures = int(n_mixtures)
        self.background_ratio = float(background_ratio)
        self.var_threshold_gen = float(var_threshold_gen)
        self.var_init = float(var_init)
        self.complexity_reduction_threshold = float(complexity_reduction_threshold)
        self.shadow_threshold = float(shadow_threshold)
        super().__init__(learning_rate)

    def _create(self) -> Any:
        m = cv2.createBackgroundSubtractorMOG2(
            history=self.history, varThreshold=self.var_threshold, detectShadows=self.detect_shadows
        )
        m.setNMixtures(self.n_mixtures)
        m.setBackgroundRatio(self.background_ratio)
        m.setVarThresholdGen(self.var_threshold_gen)
        m.setVarInit(self.var_init)
        m.setComplexityReductionThreshold(self.complexity_reduction_threshold)
        m.setShadowThreshold(self.shadow_threshold)
        m.setShadowValue(SHADOW)
        return m


class OpenCVKNN(_OpenCVSubtractor):
    """OpenCV KNN: per-pixel sample set, foreground when fewer than k samples are near.

    Zivkovic & van der Heijden, "Efficient adaptive density estimation per
    image pixel for the task of background subtraction", PRL 27(7), 2006.

    Parameters
    ----------
    history : int
        Number of frames the sample lifetime corresponds to.
    dist2_threshold : float
        Squared distance below which a sample is near the pixel.
    detect_shadows : bool
        Mark shadows 127; slower when on.
    learning_rate : float
        ``apply`` learning rate; -1 lets OpenCV choose.
    n_samples : int
        Number of samples per pixel in each of the three update chains.
    knn_samples : int
        Number of near samples needed for background (the k of k-NN).
    shadow_threshold : float
        Darkening ratio limit for a shadow.
    """

    name = "knn"

    def __init__(
        self,
        history: int = 500,
        dist2_threshold: float = 400.0,
        detect_shadows: bool = True,
        learning_rate: float = -1.0,
        n_samples: int = 7,
        knn_samples: int = 2,
        shadow_threshold: float = 0.5,
    ) -> None:
        if history < 1 or dist2_threshold <= 0:
            raise ConfigError(
                f"knn: history={history} must be >= 1 and dist2_threshold={dist2_threshold} > 0"
            )
        if not 1 <= knn_samples <= n_samples:
            raise ConfigError(f"knn: need 1 <= knn_samples ({knn_samples}) <= n_samples ({n_samples})")
        self.history = int(history)
        self.dist2_threshold = float(dist2_threshold)
        self.detect_shadows = bool(detect_shadows)
        self.n_samples = int(n_samples)
        self.knn_samples = int(knn_samples)
        self.shadow_threshold = float(shadow_threshold)
        super().__init__(learning_rate)

    def _create(self) -> Any:
        m = cv2.createBackgroundSubtractorKNN(
            history=self.history, dist2Threshold=self.dist2_threshold, detectShadows=self.detect_shadows
        )
        m.setNSamples(self.n_samples)
        m.setkNNSamples(self.knn_samples)
        m.setShadowThreshold(self.shadow_threshold)
        m.setShadowValue(SHADOW)
        return m


class OpenCVCNT(_OpenCVSubtractor):
    """OpenCV contrib CNT: a pixel is background once its value is stable long enough.

    Sagi Zeevi, "BackgroundSubtractorCNT" (opencv_contrib bgsegm, 2016).

    Parameters
    ----------
    min_pixel_stability : int
        Number of frames a pixel must keep its value to be background.
    use_history : bool
        Give a pixel credit for having been stable for a long time.
    max_pixel_stability : int
        Maximum credit a stable pixel can accumulate.
    is_parallel : bool
        Let OpenCV split the frame over threads (``cv2.setNumThreads`` still rules).
    learning_rate : float
        ``apply`` learning rate; -1 lets OpenCV choose.
    """

    name = "cnt"

    def __init__(
        self,
        min_pixel_stability: int = 15,
        use_history: bool = True,
        max_pixel_stability: int = 15 * 60,
        is_parallel: bool = True,
        learning_rate: float = -1.0,
    ) -> None:
        if not 1 <= min_pixel_stability <= max_pixel_stability:
            raise ConfigError(
                f"cnt: need 1 <= min_pixel_stability ({min_pixel_stability}) <= "
                f"max_pixel_stability ({max_pixel_stability})"
            )
        self.min_pixel_stability = int(min_pixel_stability)
        self.use_history = bool(use_history)
        self.max_pixel_stability = int(max_pixel_stability)
        self.is_parallel = bool(is_parallel)
        super().__init__(learning_rate)

    def _create(self) -> Any:
        return cv2.bgsegm.createBackgroundSubtractorCNT(
            minPixelStability=self.min_pixel_stability,
            useHistory=self.use_history,
            maxPixelStability=self.max_pixel_stability,
            isParallel=self.is_parallel,
        )


class OpenCVGSOC(_OpenCVSubtractor):
    """OpenCV contrib GSOC: sample-based subtractor with blinking suppression.

    Written by Vladislav Samsonov for Google Summer of Code 2017 (opencv_contrib
    bgsegm); not from a paper.  The best OpenCV subtractor on CDnet 2014.

    Parameters
    ----------
    camera_motion_compensation : bool
        Compensate global camera motion (``LSBP_CAMERA_MOTION_COMPENSATION_LK``).
    n_samples : int
        Number of samples kept per pixel.
    replace_rate : float
        Probability of replacing an old sample (how fast the model adapts).
    propagation_rate : float
        Probability of propagating a sample to a neighbour.
    hits_threshold : int
        Hits a sample needs before it can be a replacement.
    alpha : float
        Scale coefficient of the threshold.
    beta : float
        Bias coefficient of the threshold.
    blinking_supression_decay : float
        Decay factor of the blinking suppression.
    blinking_supression_multiplier : float
        Multiplier of the blinking suppression.
    noise_removal_threshold_fac_bg : float
        Strength of the noise removal for background points.
    noise_removal_threshold_fac_fg : float
        Strength of the noise removal for foreground points.
    learning_rate : float
        ``apply`` learning rate; -1 lets OpenCV choose.
    """

    name = "gsoc"
    param_ranges = {**BackgroundModel.param_ranges, "blinking_supression_decay": (1e-6, 1.0)}

    def __init__(
        self,
        camera_motion_compensation: bool = False,
        n_samples: int = 20,
        replace_rate: float = 0.003,
        propagation_rate: float = 0.01,
        hits_threshold: int = 32,
        alpha: float = 0.01,
        beta: float = 0.0022,
        blinking_supression_decay: float = 0.1,
        blinking_supression_multiplier: float = 0.1,
        noise_removal_threshold_fac_bg: float = 0.0004,
        noise_removal_threshold_fac_fg: float = 0.0008,
        learning_rate: float = -1.0,
    ) -> None:
        if n_samples < 1 or hits_threshold < 1:
            raise ConfigError(f"gsoc: n_samples={n_samples} and hits_threshold={hits_threshold} must be >= 1")
        if not 2 <= n_samples <= 1023:  # OpenCV's own bounds (an assertion there)
            raise ConfigError(f"gsoc: n_samples={n_samples} must lie in [2, 1023]")
        for pname, value in (("replace_rate", replace_rate), ("propagation_rate", propagation_rate)):
            if not 0.0 <= value <= 1.0:
                raise ConfigError(f"gsoc: {pname}={value} must be a probability in [0, 1]")
        if not 0.0 < blinking_supression_decay < 1.0:
            raise ConfigError(
                f"gsoc: blinking_supression_decay={blinking_supression_decay} must lie in (0, 1)"
            )
        for pname, value in (
            ("noise_removal_threshold_fac_bg", noise_removal_threshold_fac_bg),
            ("noise_removal_threshold_fac_fg", noise_removal_threshold_fac_fg),
        ):
            if not 0.0 <= value < 0.5:
                raise ConfigError(f"gsoc: {pname}={value} must lie in [0, 0.5)")
        self.camera_motion_compensation = bool(camera_motion_compensation)
        self.n_samples = int(n_samples)
        self.replace_rate = float(replace_rate)
        self.propagation_rate = float(propagation_rate)
        self.hits_threshold = int(hits_threshold)
        self.alpha = float(alpha)
        self.beta = float(beta)
        self.blinking_supression_decay = float(blinking_supression_decay)
        self.blinking_supression_multiplier = float(blinking_supression_multiplier)
        self.noise_removal_threshold_fac_bg = float(noise_removal_threshold_fac_bg)
        self.noise_removal_threshold_fac_fg = float(noise_removal_threshold_fac_fg)
        super().__init__(learning_rate)

    def _create(self) -> Any:
        mc = (
            cv2.bgsegm.LSBP_CAMERA_MOTION_COMPENSATION_LK
            if self.camera_motion_compensation
            else cv2.bgsegm.LSBP_CAMERA_MOTION_COMPENSATION_NONE
        )
        return cv2.bgsegm.createBackgroundSubtractorGSOC(
            mc=mc,
            nSamples=self.n_samples,
            replaceRate=self.replace_rate,
            propagationRate=self.propagation_rate,
            hitsThreshold=self.hits_threshold,
            alpha=self.alpha,
            beta=self.beta,
            blinkingSupressionDecay=self.blinking_supression_decay,
            blinkingSupressionMultiplier=self.blinking_supression_multiplier,
            noiseRemovalThresholdFacBG=self.noise_removal_threshold_fac_bg,
            noiseRemovalThresholdFacFG=self.noise_removal_threshold_fac_fg,
        )
