"""The registry of single-object trackers: one line per method."""

from __future__ import annotations

from livetrack.registry import Registry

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
