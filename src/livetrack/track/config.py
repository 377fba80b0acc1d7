"""The parameters of the multi-object tracker, validated: :class:`MultiTrackerConfig`.

One job: hold and check every setting of
:class:`livetrack.track.multi.MultiTracker` (motion model, association, lifecycle,
recovery pass, reporting, backend) in one frozen dataclass, so that a
configuration can be built, compared, copied with changes
(:func:`dataclasses.replace`) and documented (``livetrack methods``, through
:class:`livetrack.registry.Registry`) without building a tracker.  The tracker
itself (:mod:`livetrack.track.multi`) documents the lifecycle and the tuning
of these defaults.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from livetrack.errors import ConfigError
from livetrack.track.kalman import MOTION_MODELS, SIZE_MODES, BatchKalman

__all__ = ["BACKENDS", "COST_NAMES", "MultiTrackerConfig"]

#: association costs (their default gates are :data:`livetrack.track.multi.COSTS`)
COST_NAMES = ("iou", "giou", "centre", "mahalanobis")

#: ``backend`` choices
BACKENDS = ("auto", "numpy", "numba")


@dataclass(frozen=True)
class MultiTrackerConfig:
    """Parameters of :class:`~livetrack.track.multi.MultiTracker`; every field has a default.

    Parameters
    ----------
    motion_model : str
        Kalman motion model: ``"cv"`` (constant velocity), ``"ca"`` (constant acceleration),
        ``"rw"``, ``"rw_velocity"``, ``"rw_acceleration"``, ``"rw_va"`` (random-walk variants;
        see :mod:`livetrack.track.kalman`).
    dt : float
        Time between updates in frames (2 when the detector runs every other frame).
    size : str
        Box state: ``"wh"`` (centre, width, height) or ``"area_aspect"`` (SORT's area and aspect).
    process_noise : float or (float, float)
        Standard deviation of the model's white noise (acceleration for ``"cv"``) of the centre
        and of the size, in box sizes ``sqrt(w h)`` per frame squared when ``size_scaled`` else
        in pixels.  Only its ratio to ``measurement_noise`` shapes the estimate: smaller means
        smoother boxes and steadier velocities, larger follows manoeuvres sooner.
    measurement_noise : float or (float, float)
        Standard deviation of the detector's error on the centre and on the size, in box sizes
        (or pixels); the defaults are the errors measured on the MOT15 detections.
    init_rate_std : float
        Standard deviation of a new track's unknown velocity, in box sizes per frame (or pixels).
    size_scaled : bool
        Scale all Kalman noises with the box size (a near object jitters more pixels).
    cost : str
        Association cost: ``"iou"`` (``1 - IoU``), ``"giou"`` (``1 - GIoU``), ``"centre"``
        (centre distance in box sizes) or ``"mahalanobis"`` (squared Mahalanobis distance).
    max_cost : float or None
        Gate: the largest cost a match may have (1.2 = GIoU >= -0.2: boxes may be a little
        apart); ``None`` uses the cost's own default (IoU >= 0.3, GIoU >= 0, 1 box size, the
        99 % chi-square quantile).
    gating : float or None
        If set, additionally forbid pairs whose squared Mahalanobis distance exceeds the
        chi-square quantile of this probability (e.g. 0.999); ``None`` disables it.
    score_threshold : float
        Detections scoring below it are ignored.
    high_score : float
        Detections scoring at least this go to the first association pass; those between
        ``score_threshold`` and ``high_score`` are only offered, in a second pass, to tracks
        still unmatched that were matched in the previous frame (ByteTrack).
    new_track_score : float
        Minimum score of an unmatched detection to start a LOCKING track (at least
        ``high_score``).
    second_pass_iou : float
        Minimum IoU of a second-pass (low-score) match.
    min_hits : int
        Matches needed to confirm a LOCKING track (1 = confirm at once).
    lock_window : int or None
        Frames (from birth) within which those hits must come; ``None`` means ``min_hits``,
        i.e. consecutive hits.
    max_misses : int
        Recovery time limit: frames a confirmed track may coast unmatched before it ends.
    recovery_buffer : float
        IoU gate widening of a coasting track (``cost="iou"`` only): both boxes grow by this
        fraction of their size per missed frame (buffered IoU, for at most 4 frames).  The
        Mahalanobis gate widens by itself as the predicted covariance grows, and GIoU keeps
        scoring boxes that no longer overlap.  0 disables it.
    recovery_gate : float
        Recovery pass (0 disables it): after the other passes, a coasting (RECOVERY) track may
        take a leftover detection whose centre lies within ``recovery_gate + recovery_growth *
        misses`` of its predicted centre, measured in units of the track's *remembered* size
        ``sqrt(w h)`` -- the filtered size at its last match that did not shrink abruptly
        (box area at least 0.9 of the remembered one), i.e. its size before an occlusion
        began.  An object sliding behind a static occluder shrinks to a sliver while still
        matched, so its coasting box collapses and no overlap cost can re-acquire it on the
        far side.  The match must also be size-consistent (``recovery_size``) and, once the
        coasted travel exceeds half a box, lie ahead of the track's last matched position
        along its velocity (``recovery_min_cos``).  A recovered track restarts its Kalman
        state at the detection, keeping its centre velocity.
    recovery_growth : float
        Widening of the recovery gate per missed frame, in remembered box sizes (the
        uncertainty of a coasted position grows with the time coasted).
    recovery_size : float
        Size consistency of a recovery match: the detection's width and height are at most this
        times the remembered ones and its area at least the remembered area over its square
        (a partly visible object re-emerging from the occluder is smaller, never much larger).
    recovery_min_cos : float
        Direction consistency: the least cosine between the track's velocity and the step from
        its last matched centre to the detection (0.5: within 60 degrees; -1 disables it).
    report_coasting : int
        Report a RECOVERY track's predicted box for at most this many missed frames (0 = only
        matched tracks are reported).
    coast_iou : float
        ...and only while the track has been predictable: its running mean IoU between
        predicted and matched boxes (weight 0.3 for the newest frame, so a track needs a few
        good matches) is at least this.
    report_tentative : bool
        Also report LOCKING tracks.
    output_box : str
        ``"filtered"`` (Kalman estimate, smoother) or ``"detection"`` (the matched box as the
        detector gave it) for matched tracks.
    confirm_at_start : bool
        Confirm tracks born in the first ``min_hits`` frames at once, as SORT does: at the start
        of a stream no history exists to lock on, and waiting loses their first frames.
    frame_size : (int, int) or None
        ``(width, height)`` of the frames (taken from ``image`` when :meth:`MultiTracker.update` gets one):
        coasting boxes are reported only while inside the frame, and a coasting track whose
        centre leaves the frame ends.
    backend : str
        ``"numpy"`` (vectorised over tracks), ``"numba"`` (the same arithmetic in six
        compiled kernels, several times faster on the few tracks of a video frame; needs
        ``pip install numba``, and the first update compiles or loads them from numba's cache)
        or ``"auto"`` (numba when it is installed and supports the configuration: ``size="wh"``,
        ``cost`` IoU or GIoU, no ``gating``, no ``recovery_buffer``).  Both give the same tracks.

    Raises
    ------
    ConfigError
        On any invalid value (checked at construction, and again by
        :func:`dataclasses.replace`).

    Examples
    --------
    >>> from dataclasses import replace
    >>> c = MultiTrackerConfig(max_misses=3)
    >>> replace(c, min_hits=3).min_hits, c.max_misses, c.lock_window
    (3, 3, None)
    >>> MultiTrackerConfig(frame_size=[640.0, 480]).frame_size
    (640, 480)
    """

    motion_model: str = "cv"
    dt: float = 1.0
    size: str = "wh"
    process_noise: float | tuple[float, float] = (0.01, 0.01)
    measurement_noise: float | tuple[float, float] = (0.08, 0.16)
    init_rate_std: float = 0.1
    size_scaled: bool = True
    cost: str = "giou"
    max_cost: float | None = 1.2
    gating: float | None = None
    score_threshold: float = 0.5
    high_score: float = 0.7
    new_track_score: float = 0.9
    second_pass_iou: float = 0.5
    min_hits: int = 2
    lock_window: int | None = None
    max_misses: int = 30
    recovery_buffer: float = 0.0
    recovery_gate: float = 0.5
    recovery_growth: float = 0.1
    recovery_size: float = 2.0
    recovery_min_cos: float = 0.5
    report_coasting: int = 5
    coast_iou: float = 0.6
    report_tentative: bool = False
    output_box: str = "filtered"
    confirm_at_start: bool = True
    frame_size: tuple[int, int] | None = None
    backend: str = "auto"

    def __post_init__(self) -> None:
        motion_model, size, cost = self.motion_model, self.size, self.cost
        if motion_model not in MOTION_MODELS:
            raise ConfigError(
                f"unknown motion_model {motion_model!r}; choose one of: {', '.join(MOTION_MODELS)}"
            )
        if size not in SIZE_MODES:
            raise ConfigError(f"unknown size {size!r}; choose one of: {', '.join(SIZE_MODES)}")
        if cost not in COST_NAMES:
            raise ConfigError(f"unknown cost {cost!r}; choose one of: {', '.join(COST_NAMES)}")
        if self.output_box not in ("filtered", "detection"):
            raise ConfigError(f"output_box {self.output_box!r} must be 'filtered' or 'detection'")
        min_hits = self.min_hits
        lock_window = self.lock_window if self.lock_window is not None else min_hits
        for name, value, low in (
            ("min_hits", min_hits, 1),
            ("lock_window", lock_window, 1),
            ("max_misses", self.max_misses, 0),
            ("report_coasting", self.report_coasting, 0),
        ):
            if isinstance(value, bool) or not isinstance(value, int | np.integer) or value < low:
                raise ConfigError(f"MultiTracker {name}={value!r} must be an integer >= {low}")
        if lock_window < min_hits:
            raise ConfigError(f"MultiTracker lock_window={lock_window} must be >= min_hits={min_hits}")
        score_threshold, high_score = self.score_threshold, self.high_score
        new_track_score = self.new_track_score
        for name, value in (
            ("score_threshold", score_threshold),
            ("high_score", high_score),
            ("new_track_score", new_track_score),
            ("second_pass_iou", self.second_pass_iou),
            ("coast_iou", self.coast_iou),
        ):
            if not isinstance(value, int | float) or not 0.0 <= float(value) <= 1.0:
                raise ConfigError(f"MultiTracker {name}={value!r} must be a number in [0, 1]")
        if not score_threshold <= high_score <= new_track_score:
            raise ConfigError(
                "MultiTracker needs score_threshold <= high_score <= new_track_score; got "
                f"{score_threshold}, {high_score}, {new_track_score}"
            )
        max_cost, gating = self.max_cost, self.gating
        if max_cost is not None and not (
            isinstance(max_cost, int | float) and np.isfinite(max_cost) and max_cost > 0
        ):
            raise ConfigError(f"MultiTracker max_cost={max_cost!r} must be a positive number or None")
        if gating is not None and not (isinstance(gating, float) and 0.0 < gating < 1.0):
            raise ConfigError(f"MultiTracker gating={gating!r} must be a probability in (0, 1) or None")
        recovery_buffer = self.recovery_buffer
        if not (isinstance(recovery_buffer, int | float) and 0 <= recovery_buffer < np.inf):
            raise ConfigError(f"MultiTracker recovery_buffer={recovery_buffer!r} must be a number >= 0")
        for name, value, low in (
            ("recovery_gate", self.recovery_gate, 0.0),
            ("recovery_growth", self.recovery_growth, 0.0),
            ("recovery_size", self.recovery_size, 1.0),
            ("recovery_min_cos", self.recovery_min_cos, -1.0),
        ):
            if (
                isinstance(value, bool)
                or not isinstance(value, int | float)
                or not low <= value < np.inf
                or (name == "recovery_min_cos" and value > 1.0)
            ):
                raise ConfigError(
                    f"MultiTracker {name}={value!r} must be a number >= {low}"
                    + (" and <= 1" if name == "recovery_min_cos" else "")
                )
        # frozen: store the normalised (width, height) of ints
        object.__setattr__(self, "frame_size", _check_frame_size(self.frame_size))
        if self.backend not in BACKENDS:
            raise ConfigError(
                f"MultiTracker backend={self.backend!r} must be 'auto', 'numpy' or 'numba'"
            )
        if self.backend == "numba" and not self.numba_supported:
            raise ConfigError(
                "MultiTracker backend='numba' supports size='wh', cost 'iou' or 'giou', no gating "
                "and no recovery_buffer; use backend='numpy' or 'auto' for this configuration"
            )
        # dt and the noises: checked by the filter the tracker will build (its messages)
        BatchKalman(
            model=motion_model, dt=self.dt, process_noise=self.process_noise,
            measurement_noise=self.measurement_noise, init_rate_std=self.init_rate_std,
            size_scaled=self.size_scaled, size=size,
        )

    @property
    def numba_supported(self) -> bool:
        """Whether the compiled kernels (:mod:`livetrack.track.kernels`) cover this configuration."""
        return (
            self.size == "wh"
            and self.cost in ("iou", "giou")
            and self.gating is None
            and self.recovery_buffer == 0
        )


def _check_frame_size(frame_size: tuple[int, int] | None) -> tuple[int, int] | None:
    """``frame_size`` as ``(width, height)`` ints, or None; ConfigError when it is neither."""
    if frame_size is None:
        return None
    try:
        w, h = (int(v) for v in frame_size)
    except (TypeError, ValueError):
        raise ConfigError(f"MultiTracker frame_size={frame_size!r} must be (width, height)") from None
    if w < 1 or h < 1:
        raise ConfigError(f"MultiTracker frame_size={frame_size!r} must be positive")
    return w, h


#: parameters for detections from a motion detector: a blob's score is the fraction of its
#: box that is foreground (a shape measure, not a confidence), so the confidence thresholds,
#: tuned on MOT15 detector scores, are switched off (see :meth:`MultiTracker.for_motion`)
MOTION_TRACKER_PARAMS: dict[str, float] = {
    "score_threshold": 0.0, "high_score": 0.0, "new_track_score": 0.0,
}
