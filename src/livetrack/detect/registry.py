"""The registry of face detectors: one line per detector.

Kept apart from :mod:`livetrack.detect.faces` (which imports OpenCV and numpy) so
that the command line can offer the names and ``livetrack methods`` can list them
without loading a detector.  :func:`livetrack.detect.faces.build_face_detector`
builds one by name.
"""

from __future__ import annotations

from livetrack.registry import Registry

FACE_DETECTORS = Registry("face detector")
FACE_DETECTORS.add(
    "yunet", "livetrack.detect.faces:YuNetFaceDetector", "YuNet CNN face detector (needs an .onnx)"
)
FACE_DETECTORS.add(
    "haar", "livetrack.detect.faces:HaarFaceDetector", "Viola-Jones Haar cascade (ships with OpenCV)"
)

#: names accepted by :func:`~livetrack.detect.faces.build_face_detector` and ``--face-detector``
FACE_DETECTOR_CHOICES = ("auto", *FACE_DETECTORS.names())
#: what ``auto`` (the default) means
FACE_DETECTOR_AUTO = "auto: yunet when a YuNet model file is found, else haar"
