"""Tracker presets of the registry: :class:`MultiTracker` with another motion model, or SORT.

Each preset is marked with :func:`~livetrack.registry.configured_by` and
:class:`~livetrack.track.config.MultiTrackerConfig`, so that the registry checks
and documents its own parameters followed by the other fields of the config.
"""

from __future__ import annotations

from typing import TYPE_CHECKING, Any

from livetrack.registry import configured_by
from livetrack.track.config import MultiTrackerConfig

if TYPE_CHECKING:
    from livetrack.track.multi import MultiTracker


@configured_by(MultiTrackerConfig, fixed=("motion_model",))
def kalman_ca(
    process_noise: float | tuple[float, float] = (0.001, 0.001),
    init_rate_std: float = 0.1,
    **params: Any,
) -> MultiTracker:
    """Constant-acceleration Kalman tracker (``motion_model="ca"``).

    For objects that speed up, slow down or turn within a few frames; on the walking
    pedestrians of MOT15 the extra state mostly adds noise (see ``benchmarks/mot_sweep.py``).

    Parameters
    ----------
    process_noise : float or (float, float)
        Standard deviation of the white jerk of the centre and of the size, in box sizes per
        frame cubed (smaller than the constant-velocity model's acceleration noise because it
        is integrated once more).
    init_rate_std : float
        Standard deviation of a new track's unknown velocity and acceleration.
    **params
        Any other :class:`~livetrack.track.multi.MultiTracker` parameter.
    """
    from livetrack.track.multi import MultiTracker

    return MultiTracker(
        motion_model="ca", process_noise=process_noise, init_rate_std=init_rate_std, **params
    )


@configured_by(MultiTrackerConfig, fixed=("motion_model",))
def kalman_rw(
    process_noise: float | tuple[float, float] = (0.002, 0.002),
    **params: Any,
) -> MultiTracker:
    """Random velocity and acceleration Kalman tracker (``motion_model="rw_va"``).

    The constant-acceleration state driven by continuous white noise on both the acceleration
    and the jerk (Bar-Shalom et al. 2001, section 6.2): velocity and acceleration both wander.

    Parameters
    ----------
    process_noise : float or (float, float)
        Power spectral density (as a standard deviation) of both white noises, for the centre
        and the size, in box sizes.
    **params
        Any other :class:`~livetrack.track.multi.MultiTracker` parameter.
    """
    from livetrack.track.multi import MultiTracker

    return MultiTracker(motion_model="rw_va", process_noise=process_noise, **params)


@configured_by(MultiTrackerConfig)
def sort(
    min_hits: int = 3,
    max_misses: int = 1,
    max_cost: float = 0.7,
    size: str = "area_aspect",
    size_scaled: bool = False,
    process_noise: float | tuple[float, float] = 0.1,
    measurement_noise: float | tuple[float, float] = (1.0, 10**0.5),
    init_rate_std: float = 100.0,
    cost: str = "iou",
    high_score: float = 0.0,
    new_track_score: float = 0.0,
    score_threshold: float = 0.0,
    report_coasting: int = 0,
    confirm_at_start: bool = True,
    **params: Any,
) -> MultiTracker:
    """SORT-like reference configuration (Bewley et al., ICIP 2016).

    Area + aspect state with constant pixel noise (the noise of SORT's ``R``: 1 px on the
    centre, sqrt(10) on area and aspect), ``1 - IoU`` cost with IoU >= 0.3, one association
    pass over all detections, tracks confirmed by 3 consecutive hits (at once in the first
    3 frames), deleted after 1 missed frame and never reported while coasting.  Differences
    from the original: the process noise follows the discrete white-noise acceleration model
    instead of SORT's hand-set diagonal, the aspect has a rate, a re-acquired track is
    reported at once, and the assignment is the gated optimum rather than the plain optimum
    with expensive pairs cut afterwards.

    Parameters
    ----------
    min_hits : int
        Consecutive matches needed to report a track.
    max_misses : int
        Frames a track survives without a match (SORT's ``max_age``).
    max_cost : float
        Largest ``1 - IoU`` of a match (SORT's ``iou_threshold`` 0.3).
    size : str
        Box state: SORT's area and aspect (``"area_aspect"``).
    size_scaled : bool
        Constant pixel noise, as SORT (``False``).
    process_noise : float or (float, float)
        Standard deviation of the white acceleration, in pixels.
    measurement_noise : float or (float, float)
        SORT's ``R``: 1 px on the centre, sqrt(10) on area and aspect.
    init_rate_std : float
        Standard deviation of a new track's unknown velocity, in pixels per frame (SORT's
        large initial velocity covariance).
    cost : str
        Association cost ``1 - IoU`` (``"iou"``).
    high_score : float
        0: one association pass over all detections (no low-score second pass).
    new_track_score : float
        0: any unmatched detection starts a track.
    score_threshold : float
        0: no detection is ignored.
    report_coasting : int
        0: a track is never reported while coasting.
    confirm_at_start : bool
        Confirm tracks born in the first ``min_hits`` frames at once, as SORT does.
    **params
        Any other :class:`~livetrack.track.multi.MultiTracker` parameter.
    """
    from livetrack.track.multi import MultiTracker

    return MultiTracker(
        min_hits=min_hits,
        max_misses=max_misses,
        max_cost=max_cost,
        size=size,
        size_scaled=size_scaled,
        process_noise=process_noise,
        measurement_noise=measurement_noise,
        init_rate_std=init_rate_std,
        cost=cost,
        high_score=high_score,
        new_track_score=new_track_score,
        score_threshold=score_threshold,
        report_coasting=report_coasting,
        confirm_at_start=confirm_at_start,
        **params,
    )
