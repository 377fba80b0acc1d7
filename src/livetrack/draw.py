"""Annotation: draw detections and masks onto frames (``annotate(scene, ...) -> scene``)."""

from __future__ import annotations

from collections.abc import Sequence

import cv2
import numpy as np

from livetrack.types import Detections

#: distinct BGR colours for class ids / track ids
PALETTE = np.array(
    [
        (56, 56, 255), (151, 157, 255), (31, 112, 255), (29, 178, 255), (49, 210, 207),
        (10, 249, 72), (23, 204, 146), (134, 219, 61), (52, 147, 26), (187, 212, 0),
        (168, 153, 44), (255, 194, 0), (147, 69, 52), (255, 115, 100), (236, 24, 0),
        (255, 56, 132), (133, 0, 82), (255, 56, 203), (200, 149, 255), (199, 55, 255),
    ],
    dtype=np.uint8,
)


def color_for(key: int) -> tuple[int, int, int]:
    """A stable BGR colour for an integer key."""
    c = PALETTE[int(key) % len(PALETTE)]
    return int(c[0]), int(c[1]), int(c[2])


def overlay_mask(image: np.ndarray, mask: np.ndarray, alpha: float = 0.45) -> np.ndarray:
    """Tint foreground pixels (255) red and shadow pixels (127) blue; returns a new image."""
    out = image.copy() if image.ndim == 3 else cv2.cvtColor(image, cv2.COLOR_GRAY2BGR)
    for value, colour in ((255, (0, 0, 255)), (127, (255, 96, 0))):
        sel = mask == value
        if sel.any():
            out[sel] = ((1 - alpha) * out[sel] + alpha * np.array(colour)).astype(np.uint8)
    return out


def draw_detections(
    image: np.ndarray,
    detections: Detections,
    labels: Sequence[str] | None = None,
    thickness: int = 2,
) -> np.ndarray:
    """Draw boxes (coloured by class id) and optional labels; returns a new image."""
    out = image.copy() if image.ndim == 3 else cv2.cvtColor(image, cv2.COLOR_GRAY2BGR)
    for i, (x1, y1, x2, y2) in enumerate(np.round(detections.xyxy).astype(int)):
        colour = color_for(int(detections.class_id[i]))
        cv2.rectangle(out, (x1, y1), (x2, y2), colour, thickness)
        if labels is not None:
            cv2.putText(out, labels[i], (x1, max(10, y1 - 3)), cv2.FONT_HERSHEY_SIMPLEX, 0.4, colour, 1, cv2.LINE_AA)
    return out


def draw_caption(image: np.ndarray, text: str) -> np.ndarray:
    """Write ``text`` in the top-left corner on a dark band (in place) and return the image."""
    cv2.rectangle(image, (0, 0), (min(image.shape[1], 8 + 7 * len(text)), 16), (0, 0, 0), -1)
    cv2.putText(image, text, (4, 12), cv2.FONT_HERSHEY_SIMPLEX, 0.4, (255, 255, 255), 1, cv2.LINE_AA)
    return image
