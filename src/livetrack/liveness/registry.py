"""The registry of liveness classifier kinds: one line per kind.

Each entry points at the kind's trainer, so ``livetrack methods texture`` documents
its training parameters; the classifier class that reads a saved model of the kind
is :data:`livetrack.liveness.model.KINDS` (``load_model`` goes through that table,
not through this registry).  ``livetrack liveness train --model KIND`` offers these
names.  This module imports nothing heavy.
"""

from __future__ import annotations

from livetrack.registry import Registry

LIVENESS_MODELS = Registry("liveness model")

_L = "livetrack.liveness"
LIVENESS_MODELS.add(
    "texture",
    f"{_L}.texture:train_texture",
    "colour-LBP histograms + RBF SVM (Boulkenafet et al., ICIP 2015)",
)
LIVENESS_MODELS.add(
    "cnn",
    f"{_L}.net:train_cnn",
    "LivenessNet small CNN, trained with PyTorch (livetrack[train]), run as ONNX by cv2.dnn",
)
