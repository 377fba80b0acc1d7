"""Moving-object detector: a background model followed by the blob stage.

Background subtraction (Piccardi, "Background subtraction techniques: a
review", SMC 2004; the seed thesis, chapter 6) gives a per-pixel foreground
mask; :func:`livetrack.motion.blobs.mask_to_detections` turns it into one box
per object.  The detector learns online, one frame per :meth:`MotionDetector.detect`.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from livetrack.errors import ConfigError
from livetrack.motion.base import BackgroundModel
from livetrack.motion.blobs import BlobConfig
from livetrack.motion.registry import DEFAULT_MODEL, build_model
from livetrack.types import Detections, Frame


class MotionDetector:
    """Detect moving objects with a background model and connected components.

    Parameters
    ----------
    model : BackgroundModel or str
        A background model instance, or its registry name (see ``livetrack
        methods``), built with :func:`livetrack.motion.registry.build_model`.
    blobs : BlobConfig or None
        Morphology, merging and size parameters of the blob stage; ``None``
        uses the :class:`~livetrack.motion.blobs.BlobConfig` defaults.
    **model_params
        Parameters for :func:`~livetrack.motion.registry.build_model` when
        ``model`` is a name: the model's own parameters and the wrapper options
        ``shadows``, ``illumination`` and ``scene_cut``.

    Attributes
    ----------
    model : BackgroundModel
        The background model (learns from every frame given to :meth:`detect`).
    blobs : BlobConfig
        The blob-stage parameters.
    last_mask : np.ndarray or None
        The model's mask (uint8 0 / 127 / 255) of the last frame, ``None``
        before the first frame.

    Raises
    ------
    ConfigError
        When the name is unknown, a parameter is invalid, or ``model_params``
        are given together with a model instance.

    Examples
    --------
    >>> det = MotionDetector("mog2", history=100)
    >>> frame = np.zeros((48, 64, 3), np.uint8)
    >>> boxes = det.detect(frame)
    >>> det.last_mask.shape, det.last_mask.dtype
    ((48, 64), dtype('uint8'))
    """

    def __init__(
        self,
        model: BackgroundModel | str = DEFAULT_MODEL,
        blobs: BlobConfig | None = None,
        **model_params: Any,
    ) -> None:
        if isinstance(model, str):
            model = build_model(model, **model_params)
        elif not isinstance(model, BackgroundModel):
            raise ConfigError(
                f"MotionDetector: model must be a BackgroundModel or a registry name, "
                f"got {type(model).__name__}"
            )
        elif model_params:
            names = ", ".join(sorted(model_params))
            raise ConfigError(
                f"MotionDetector: parameters {names} apply only when the model is given by name; "
                "set them on the model instance instead"
            )
        if blobs is not None and not isinstance(blobs, BlobConfig):
            raise ConfigError(
                f"MotionDetector: blobs must be a BlobConfig, got {type(blobs).__name__}"
            )
        self.model: BackgroundModel = model
        self.blobs: BlobConfig = blobs if blobs is not None else BlobConfig()
        self.last_mask: np.ndarray | None = None

    def detect(self, image: np.ndarray | Frame) -> Detections:
        """Update the background model with ``image`` and return its moving objects.

        Parameters
        ----------
        image : np.ndarray or Frame
            ``H x W x 3`` uint8 BGR or ``H x W`` uint8 gray image (or a
            :class:`~livetrack.types.Frame` holding one); the size must not
            change between calls without :meth:`reset`.

        Returns
        -------
        Detections
            One box per object, ``class_id`` 0, score from the blob stage.
        """
        if isinstance(image, Frame):
            image = image.image
        mask = self.model.apply(image)
        self.last_mask = mask
        return self.blobs.apply(mask)

    def reset(self) -> None:
        """Forget the learned background (for a new source or a scene cut)."""
        self.model.reset()
        self.last_mask = None
