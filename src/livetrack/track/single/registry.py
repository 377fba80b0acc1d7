"""The registry of single-object trackers: one line per method, and :func:`build_single_tracker`.

``SINGLE_TRACKERS.build("dcf")`` builds a tracker and
``SINGLE_TRACKERS.describe("dcf")`` documents its parameters;
:func:`build_single_tracker` is how a wrapper (``KalmanAssisted``,
``TargetTracker``) takes its inner tracker as an instance or a name.
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import TYPE_CHECKING, Any

from livetrack.errors import ConfigError, ModelError
from livetrack.registry import Registry

if TYPE_CHECKING:
    from livetrack.track.single.base import SingleTracker

SINGLE_TRACKERS = Registry("single-object tracker")

_S = "livetrack.track.single"
SINGLE_TRACKERS.add("ncc", f"{_S}.template:TemplateTracker", "template matching, normalised cross-correlation")
SINGLE_TRACKERS.add("meanshift", f"{_S}.meanshift:MeanShiftTracker", "kernel mean shift on colour histograms")
SINGLE_TRACKERS.add("fast_meanshift", f"{_S}.fast_meanshift:FastMeanShiftTracker", "mean shift on the difference image with integral images")
SINGLE_TRACKERS.add("camshift", f"{_S}.camshift:CamShiftTracker", "CamShift on hue back-projection")
SINGLE_TRACKERS.add("klt", f"{_S}.klt:MedianFlowTracker", "KLT features with forward-backward error (median flow)")
SINGLE_TRACKERS.add("particle", f"{_S}.particle:ParticleFilterTracker", "particle filter with a colour likelihood")
SINGLE_TRACKERS.add("dcf", f"{_S}.dcf:DCFTracker", "discriminative correlation filter with scale estimation")
SINGLE_TRACKERS.add("csrt", f"{_S}.opencv:OpenCVCSRT", "OpenCV CSRT (peer)")
SINGLE_TRACKERS.add("kcf", f"{_S}.opencv:OpenCVKCF", "OpenCV KCF (peer)")
SINGLE_TRACKERS.add("mil", f"{_S}.opencv:OpenCVMIL", "OpenCV MIL (peer)")

SINGLE_TRACKERS.add(
    "kalman_dcf",
    f"{_S}.kalman_assist:KalmanAssisted",
    "dcf inside a Kalman predictor that rides through occlusions (tracker=NAME wraps another)",
)

#: what ``livetrack track`` uses without ``--tracker``
DEFAULT_SINGLE_TRACKER = "dcf"


def build_single_tracker(tracker: SingleTracker | str, params: dict[str, Any] | None,
                         who: str) -> SingleTracker:
    """A :class:`SingleTracker` from an instance or a registry name.

    Parameters
    ----------
    tracker : SingleTracker or str
        An instance (returned as is) or a name of
        :data:`livetrack.track.single.registry.SINGLE_TRACKERS`.
    params : dict or None
        Constructor keyword arguments when ``tracker`` is a name.
    who : str
        Caller name for error messages.

    Raises
    ------
    ConfigError
        For an unknown name, bad parameters, or parameters given with an instance.
    ModelError
        When the name is registered but its module is not installed yet.
    """
    from livetrack.track.single.base import SingleTracker

    if isinstance(tracker, SingleTracker):
        if params:
            raise ConfigError(
                f"{who}: tracker_params apply only when the tracker is given by name; "
                "set them on the tracker instance instead"
            )
        return tracker
    if not isinstance(tracker, str):
        raise ConfigError(
            f"{who}: tracker must be a SingleTracker or a registry name, got {type(tracker).__name__}"
        )
    entry = SINGLE_TRACKERS.entry(tracker)  # ConfigError listing the names when unknown
    try:
        factory = entry.load()
    except (ImportError, AttributeError) as exc:
        raise ModelError(
            f"{who}: single-object tracker {tracker!r} ({entry.target}) is not available: {exc}; "
            "choose another name or pass a SingleTracker instance"
        ) from exc
    if params is not None and not isinstance(params, Mapping):
        raise ConfigError(
            f"{who}: tracker_params={params!r} must be a dict of keyword arguments or None"
        )
    params = dict(params or {})
    SINGLE_TRACKERS.check(tracker, params, factory)
    built = factory(**params)
    if not isinstance(built, SingleTracker):
        raise ModelError(f"{who}: {entry.target} did not build a SingleTracker")
    return built
