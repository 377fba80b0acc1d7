"""The background-model interface every motion method implements.

A background model learns online, one frame at a time, so it runs on a live
camera.  ``apply(image)`` returns a uint8 mask with three values:
``BACKGROUND`` (0), ``SHADOW`` (127) and ``FOREGROUND`` (255).
"""

from __future__ import annotations

from abc import ABC, abstractmethod
from typing import ClassVar

import numpy as np

from livetrack.errors import ModelError
from livetrack.params import KERNEL_SIZE, SAMPLE_COUNT, SIGMA

BACKGROUND: int = 0
SHADOW: int = 127
FOREGROUND: int = 255


def as_uint8_image(image: np.ndarray, who: str) -> np.ndarray:
    """Check that ``image`` is an H x W or H x W x 3 uint8 array and return it.

    Raises
    ------
    ModelError
        With a message naming ``who`` when the array has the wrong type or shape.
    """
    if not isinstance(image, np.ndarray):
        raise ModelError(f"{who}: expected a numpy image, got {type(image).__name__}")
    if image.dtype != np.uint8:
        raise ModelError(f"{who}: expected a uint8 image, got dtype {image.dtype}; convert with np.clip(...).astype(np.uint8)")
    if image.ndim == 3 and image.shape[2] == 1:
        image = image[:, :, 0]
    if image.ndim not in (2, 3) or (image.ndim == 3 and image.shape[2] != 3):
        raise ModelError(f"{who}: expected an H x W gray or H x W x 3 BGR image, got shape {image.shape}")
    return image


def to_uint8_image(values: np.ndarray) -> np.ndarray:
    """Round a float image (a learned mean, say) to the nearest uint8, clipped to 0-255."""
    return np.clip(values + 0.5, 0, 255).astype(np.uint8)


class BackgroundModel(ABC):
    """Online background model: ``apply`` a frame, get a foreground mask.

    Subclasses implement :meth:`_apply` and :meth:`background`; :meth:`apply`
    validates the input and checks that the frame size does not change.
    """

    #: registry name, set by subclasses
    name: str = ""
    #: ranges :meth:`livetrack.registry.Registry.check` enforces before a model is built
    #: (:mod:`livetrack.params`): the parameters models share by name; subclasses extend it
    param_ranges: ClassVar[dict[str, tuple[float | None, float | None]]] = {
        **dict.fromkeys(("median_size", "post_median", "post_close", "close_size"), KERNEL_SIZE),
        **dict.fromkeys(("min_sigma", "max_sigma", "init_sigma", "initial_sigma"), SIGMA),
        "n_samples": SAMPLE_COUNT,
    }

    def __init__(self) -> None:
        self._shape: tuple[int, ...] | None = None

    def apply(self, image: np.ndarray) -> np.ndarray:
        """Update the model with ``image`` and return its mask (0 / 127 / 255, uint8, H x W)."""
        image = as_uint8_image(image, self.name or type(self).__name__)
        if self._shape is None:
            if min(image.shape[:2]) < 2:
                raise ModelError(f"{self.name or type(self).__name__}: a {image.shape[1]}x"
                                 f"{image.shape[0]} frame is too small; background models need "
                                 "at least 2x2 pixels")
            self._shape = image.shape
        elif image.shape != self._shape:
            raise ModelError(
                f"{self.name or type(self).__name__}: frame shape changed from {self._shape} to {image.shape}; "
                "call reset() when the source changes"
            )
        return self._apply(image)

    def reset(self) -> None:
        """Forget everything learned; the next frame starts a new background."""
        self._shape = None
        self._reset()

    @abstractmethod
    def _apply(self, image: np.ndarray) -> np.ndarray:
        """Model-specific update; ``image`` is validated and of constant shape."""

    def _not_learned(self) -> ModelError:
        """The error for asking a model that has seen no frame for what it learned."""
        return ModelError(f"{self.name or type(self).__name__}: no background yet; "
                          "call apply() with a frame first")

    @abstractmethod
    def _reset(self) -> None:
        """Model-specific state reset."""

    @abstractmethod
    def background(self) -> np.ndarray:
        """Current background estimate as a uint8 image of the input's shape."""
