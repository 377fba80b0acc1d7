"""LivenessNet: the seed thesis' small CNN for face liveness, trained in PyTorch, run with OpenCV.

The network is the one of the seed thesis (chapter 7), after Rosebrock's
LivenessNet [1]_: two blocks of ``CONV => RELU => BN => CONV => RELU => BN =>
POOL => DROPOUT`` (widths ``w`` and ``2w``), then ``FC => RELU => BN =>
DROPOUT => FC`` and a softmax over the two classes (index 1 = real).  Batch
normalisation [2]_ and dropout [3]_ keep such a small network trainable on a
few hundred face crops.

Training (:func:`train_cnn`) needs PyTorch, an optional extra
(``pip install 'livetrack[train]'``); torch is imported inside the training
functions only, so this module and :class:`CnnClassifier` import without it.
The trained network is exported to ONNX and inference runs it with
``cv2.dnn`` alone; the preprocessing is written here in numpy so it is the same
at training and at inference time:

1. resize the BGR crop to ``size x size`` (``cv2.INTER_AREA`` when shrinking,
   ``cv2.INTER_LINEAR`` when enlarging; the aspect ratio is not kept, as in [1]_),
2. BGR -> RGB, scale to ``[0, 1]``,
3. subtract :data:`MEAN` and divide by :data:`STD` (the ImageNet channel
   statistics, a fixed convention so a model folder is self-describing),
4. HWC -> NCHW ``float32``.

References
----------
.. [1] A. Rosebrock, "Liveness Detection with OpenCV", PyImageSearch, 2019.
.. [2] S. Ioffe and C. Szegedy, "Batch Normalization: Accelerating Deep Network
   Training by Reducing Internal Covariate Shift", ICML 2015.
.. [3] N. Srivastava, G. Hinton, A. Krizhevsky, I. Sutskever and
   R. Salakhutdinov, "Dropout: A Simple Way to Prevent Neural Networks from
   Overfitting", JMLR 15, 2014.
"""

from __future__ import annotations

import copy
import io
import time
import warnings
from collections.abc import Callable, Sequence
from dataclasses import asdict, dataclass, field
from pathlib import Path
from typing import Any

import cv2
import numpy as np

from livetrack.errors import ConfigError, DatasetError, ModelError
from livetrack.io.files import atomic_path
from livetrack.liveness.model import FAKE, LABELS, REAL, LivenessClassifier, preprocessing_value

#: Per-channel mean subtracted after scaling to [0, 1], in RGB order (ImageNet statistics).
MEAN: tuple[float, float, float] = (0.485, 0.456, 0.406)
#: Per-channel standard deviation divided by after the mean, in RGB order.
STD: tuple[float, float, float] = (0.229, 0.224, 0.225)
#: Input sizes the network is built for (two 2x poolings must leave a whole feature map).
SIZES: tuple[int, ...] = (32, 64)
#: Payload file of a saved CNN model folder.
ONNX_FILE = "net.onnx"
#: ONNX opset of the export; cv2.dnn 5.1 reads it (checked in tests/liveness/test_net.py).
OPSET = 13
#: Threads torch uses while training (the dev machine has 2 cores; 2 threads train ~1.5x faster
#: than 1).  A seed gives the same weights for the same thread count; other counts can differ
#: in the last bits, as float sums are split differently.
TRAIN_THREADS = 2

_TRAIN_HINT = "pip install 'livetrack[train]'"


# --------------------------------------------------------------------------- optional imports
def _import_torch() -> Any:
    try:
        import torch
    except ImportError as exc:
        raise ModelError(f"CNN training needs PyTorch, which is not installed; {_TRAIN_HINT} "
                         "(pins the torch==2.13.0 CPU build)") from exc
    return torch


def _check_size(size: int) -> int:
    if int(size) != size or int(size) not in SIZES:
        raise ConfigError(f"CNN input size {size!r}: must be one of {', '.join(map(str, SIZES))}")
    return int(size)


# --------------------------------------------------------------------------- network
def build_livenessnet(size: int = 32, width: int = 16, dropout: float = 0.25) -> Any:
    """Build LivenessNet [1]_ as a ``torch.nn.Sequential``.

    Layers: two blocks ``[Conv3x3(c) - ReLU - BN - Conv3x3(c) - ReLU - BN -
    MaxPool2 - Dropout(dropout)]`` with ``c = width`` then ``c = 2 * width``
    ("same" padding), then ``Flatten - Linear(64) - ReLU - BN - Dropout(0.5) -
    Linear(2)``.  The output is two logits (fake, real); the softmax is applied
    by the loss in training and by :class:`CnnClassifier` at inference.

    Parameters
    ----------
    size : int
        Input side in pixels, 32 or 64; the input is ``N x 3 x size x size``
        float32, preprocessed as the module docstring says.
    width : int
        Channels of the first block (16 in [1]_); the second block has twice as many.
    dropout : float
        Dropout rate after each convolution block (0.25 in [1]_).

    Returns
    -------
    torch.nn.Sequential
        The untrained network (training mode).

    Raises
    ------
    ConfigError
        For a size other than 32/64, a width below 1 or a dropout outside [0, 1).
    ModelError
        When torch is not installed.
    """
    size = _check_size(size)
    if int(width) != width or width < 1:
        raise ConfigError(f"CNN width {width!r}: must be a positive integer (16 in LivenessNet)")
    if not 0.0 <= dropout < 1.0:
        raise ConfigError(f"CNN dropout {dropout!r}: must be in [0, 1) (0.25 in LivenessNet)")
    torch = _import_torch()
    nn = torch.nn
    w1, w2 = int(width), 2 * int(width)

    def block(c_in: int, c_out: int) -> list[Any]:
        return [
            nn.Conv2d(c_in, c_out, 3, padding=1), nn.ReLU(), nn.BatchNorm2d(c_out),
            nn.Conv2d(c_out, c_out, 3, padding=1), nn.ReLU(), nn.BatchNorm2d(c_out),
            nn.MaxPool2d(2), nn.Dropout(dropout),
        ]

    return nn.Sequential(
        *block(3, w1), *block(w1, w2),
        nn.Flatten(), nn.Linear(w2 * (size // 4) ** 2, 64), nn.ReLU(), nn.BatchNorm1d(64),
        nn.Dropout(0.5), nn.Linear(64, len(LABELS)),
    )


# --------------------------------------------------------------------------- preprocessing
def _as_bgr(crop: np.ndarray, i: int) -> np.ndarray:
    crop = np.asarray(crop)
    if crop.dtype != np.uint8 or crop.ndim not in (2, 3) or crop.size == 0:
        raise ConfigError(f"face crop {i}: expected a non-empty uint8 BGR image, got "
                          f"{crop.dtype} with shape {crop.shape}")
    if crop.ndim == 2:
        return cv2.cvtColor(crop, cv2.COLOR_GRAY2BGR)
    if crop.shape[2] == 4:
        return cv2.cvtColor(crop, cv2.COLOR_BGRA2BGR)
    if crop.shape[2] != 3:
        raise ConfigError(f"face crop {i}: {crop.shape[2]} channels; expected BGR (3)")
    return crop


def _resize(crops: Sequence[np.ndarray], size: int) -> np.ndarray:
    """``(N, size, size, 3)`` uint8 BGR: every crop resized as the module docstring says."""
    out = np.empty((len(crops), size, size, 3), np.uint8)
    for i, crop in enumerate(crops):
        crop = _as_bgr(crop, i)
        shrink = crop.shape[0] >= size and crop.shape[1] >= size
        out[i] = cv2.resize(crop, (size, size),
                            interpolation=cv2.INTER_AREA if shrink else cv2.INTER_LINEAR)
    return out


def _normalise(bgr: np.ndarray, mean: Sequence[float], std: Sequence[float]) -> np.ndarray:
    """``(N, H, W, 3)`` uint8 BGR (or float in [0, 1]) -> ``(N, 3, H, W)`` float32 network input."""
    rgb = bgr[..., ::-1].astype(np.float32)
    if bgr.dtype == np.uint8:
        rgb *= np.float32(1.0 / 255.0)
    rgb -= np.asarray(mean, np.float32)
    rgb /= np.asarray(std, np.float32)
    return np.ascontiguousarray(rgb.transpose(0, 3, 1, 2))


def preprocess(crops: Sequence[np.ndarray], size: int = 32,
               mean: Sequence[float] = MEAN, std: Sequence[float] = STD) -> np.ndarray:
    """Network input for BGR face crops: the blobFromImages of this model, in numpy.

    Parameters
    ----------
    crops : sequence of np.ndarray
        BGR (or gray / BGRA) ``uint8`` crops of any size.
    size : int
        Side of the square input.
    mean, std : sequence of float
        RGB channel statistics applied after scaling to ``[0, 1]``.

    Returns
    -------
    np.ndarray
        ``(N, 3, size, size)`` float32, RGB channel order.
    """
    return _normalise(_resize(crops, size), mean, std)


def _softmax(logits: np.ndarray) -> np.ndarray:
    z = logits.astype(np.float64) - logits.max(axis=1, keepdims=True)
    e = np.exp(z)
    return e / e.sum(axis=1, keepdims=True)


# --------------------------------------------------------------------------- augmentation
def _augment(images: np.ndarray, rng: np.random.Generator) -> np.ndarray:
    """Randomly perturbed copies of ``(N, S, S, 3)`` uint8 crops, as float32 in [0, 1].

    Per crop, one affine warp (``cv2.warpAffine``, reflected border) composes a
    random resized crop (zoom 1-1.15, aspect 0.9-1.1), a rotation of up to
    +-10 degrees, a shift of up to 8 % of the side and a horizontal flip with
    probability 0.5; then brightness (+-0.1) and contrast (x0.8-1.2) jitter is
    applied to the whole batch at once.
    """
    n, s = images.shape[0], images.shape[1]
    zoom = rng.uniform(1.0, 1.15, n)
    aspect = np.exp(rng.uniform(np.log(0.9), np.log(1.1), n))
    angle = np.deg2rad(rng.uniform(-10.0, 10.0, n))
    shift = rng.uniform(-0.08, 0.08, (n, 2)) * s
    flip = rng.random(n) < 0.5
    out = np.empty_like(images)
    c = (s - 1) / 2.0
    for i in range(n):
        sx = zoom[i] * np.sqrt(aspect[i]) * (-1.0 if flip[i] else 1.0)
        sy = zoom[i] / np.sqrt(aspect[i])
        cos, sin = np.cos(angle[i]), np.sin(angle[i])
        a = np.array([[cos * sx, -sin * sy], [sin * sx, cos * sy]])
        t = np.array([c, c]) + shift[i] - a @ np.array([c, c])
        out[i] = cv2.warpAffine(images[i], np.hstack([a, t[:, None]]), (s, s),
                                flags=cv2.INTER_LINEAR, borderMode=cv2.BORDER_REFLECT_101)
    x = out.astype(np.float32) * np.float32(1.0 / 255.0)
    contrast = rng.uniform(0.8, 1.2, (n, 1, 1, 1)).astype(np.float32)
    brightness = rng.uniform(-0.1, 0.1, (n, 1, 1, 1)).astype(np.float32)
    mid = x.mean(axis=(1, 2, 3), keepdims=True)
    return np.clip((x - mid) * contrast + mid + brightness, 0.0, 1.0)


# --------------------------------------------------------------------------- classifier
class CnnClassifier(LivenessClassifier):
    """LivenessNet exported to ONNX, run with ``cv2.dnn``.

    Parameters
    ----------
    onnx_bytes : bytes
        The serialised ONNX network (input ``N x 3 x size x size``, output two logits).
    size : int
        Input side in pixels.
    mean, std : sequence of float
        RGB channel statistics of the preprocessing (module docstring).
    meta : dict, optional
        Training summary saved in ``model.json``.
    batch : int
        Crops per ``cv2.dnn`` forward pass (the export has a dynamic batch axis).
    source : str
        What the bytes came from (the ``net.onnx`` path), named in errors.

    Raises
    ------
    ModelError
        When ``cv2.dnn`` cannot read the network.
    """

    kind = "cnn"

    def __init__(self, onnx_bytes: bytes, *, size: int = 32, mean: Sequence[float] = MEAN,
                 std: Sequence[float] = STD, meta: dict[str, Any] | None = None,
                 batch: int = 256, source: str = "ONNX buffer") -> None:
        super().__init__(meta)
        self.size = _check_size(size)
        self.mean = tuple(float(v) for v in mean)
        self.std = tuple(float(v) for v in std)
        if len(self.mean) != 3 or len(self.std) != 3 or min(self.std) <= 0:
            raise ConfigError(f"CNN preprocessing mean {mean} / std {std}: need 3 values each, "
                              "std > 0")
        self.batch = max(1, int(batch))
        self.onnx_bytes = bytes(onnx_bytes)
        try:
            self._net = cv2.dnn.readNetFromONNX(np.frombuffer(self.onnx_bytes, np.uint8))
        except cv2.error as exc:
            msg = str(exc).strip().splitlines()[-1] if str(exc).strip() else "cv2.error"
            raise ModelError(f"{source}: cv2.dnn cannot read the ONNX network ({msg}); "
                             "retrain the CNN model") from exc

    def logits(self, crops: Sequence[np.ndarray]) -> np.ndarray:
        """Raw ``(N, 2)`` float32 network outputs (fake, real) for BGR crops."""
        out = np.empty((len(crops), len(LABELS)), np.float32)
        for start in range(0, len(crops), self.batch):
            blob = preprocess(crops[start:start + self.batch], self.size, self.mean, self.std)
            self._net.setInput(blob)
            out[start:start + len(blob)] = np.asarray(self._net.forward()).reshape(len(blob), -1)
        return out

    def predict_real(self, crops: Sequence[np.ndarray]) -> np.ndarray:
        """P(real): column ``REAL`` of the softmax over the network's logits."""
        if len(crops) == 0:
            return np.zeros(0, np.float64)
        return _softmax(self.logits(crops))[:, REAL]

    def preprocessing(self) -> dict[str, Any]:
        """Input size, scaling, mean/std, colour order and layout of the network input."""
        return {
            "size": self.size,
            "resize": "area when shrinking, linear when enlarging; aspect not kept",
            "scale": 1.0 / 255.0,
            "mean": list(self.mean),
            "std": list(self.std),
            "color": "RGB",
            "layout": "NCHW",
            "input": "input",
            "output": "logits",
        }

    def _save_payload(self, folder: Path) -> None:
        (folder / ONNX_FILE).write_bytes(self.onnx_bytes)

    @classmethod
    def _load_payload(cls, folder: Path, manifest: dict[str, Any]) -> CnnClassifier:
        path = Path(folder) / ONNX_FILE
        try:
            data = path.read_bytes()
        except OSError as exc:
            raise ModelError(f"{path}: cannot read the CNN network ({exc.strerror}); "
                             "retrain the CNN model") from exc
        size = preprocessing_value(folder, manifest, "size", int, min(SIZES), max(SIZES))
        _check_size(size)
        mean = preprocessing_value(folder, manifest, "mean", tuple[float, float, float], 0, 1)
        std = preprocessing_value(folder, manifest, "std", tuple[float, float, float], 1e-6, 1e3)
        return cls(data, size=size, mean=mean, std=std, meta=manifest.get("meta"),
                   source=str(path))


# --------------------------------------------------------------------------- training
@dataclass
class TrainHistory:
    """Per-epoch metrics of :func:`train_cnn` (val lists are empty without val data).

    Attributes
    ----------
    train_loss, train_acc : list of float
        Mean cross-entropy and accuracy over the augmented training batches.
    val_loss, val_acc : list of float
        Cross-entropy and accuracy on the validation crops (no augmentation).
    best_epoch : int
        0-based epoch whose weights were kept.
    seconds : float
        Wall time of the training loop.
    """

    train_loss: list[float] = field(default_factory=list)
    train_acc: list[float] = field(default_factory=list)
    val_loss: list[float] = field(default_factory=list)
    val_acc: list[float] = field(default_factory=list)
    best_epoch: int = -1
    seconds: float = 0.0

    def to_dict(self) -> dict[str, Any]:
        return asdict(self)


def _check_data(images: Sequence[np.ndarray], labels: np.ndarray, what: str) -> np.ndarray:
    labels = np.asarray(labels).reshape(-1)
    if len(images) != len(labels):
        raise DatasetError(f"{what}: {len(images)} crops but {len(labels)} labels; "
                           "pass one label per crop")
    if labels.size and not np.isin(labels, (FAKE, REAL)).all():
        raise DatasetError(f"{what}: labels must be {FAKE} ({LABELS[FAKE]}) or {REAL} "
                           f"({LABELS[REAL]}), got {sorted(set(labels.tolist()))}")
    return labels.astype(np.int64)


def export_onnx(model: Any, size: int = 32) -> bytes:
    """Serialise a LivenessNet to ONNX bytes that ``cv2.dnn.readNetFromONNX`` reads.

    Uses the legacy TorchScript exporter (``dynamo=False``; the dynamo exporter
    needs onnxscript), opset :data:`OPSET`, input ``"input"`` and output
    ``"logits"`` with a dynamic batch axis (cv2.dnn 5.1 runs any batch size on
    it).  The model is switched to eval mode.

    Raises
    ------
    ModelError
        When torch or the onnx package is not installed.
    """
    size = _check_size(size)
    torch = _import_torch()
    buffer = io.BytesIO()
    try:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")  # the legacy exporter's deprecation notice
            torch.onnx.export(model.eval(), torch.zeros(1, 3, size, size), buffer, dynamo=False,
                              input_names=["input"], output_names=["logits"],
                              opset_version=OPSET,
                              dynamic_axes={"input": {0: "batch"}, "logits": {0: "batch"}})
    except ImportError as exc:  # torch.onnx.export with dynamo=False needs the onnx package
        raise ModelError(f"ONNX export needs the onnx package ({exc}); {_TRAIN_HINT}") from exc
    return buffer.getvalue()


def train_cnn(images: Sequence[np.ndarray], labels: np.ndarray, *,
              val_images: Sequence[np.ndarray] | None = None,
              val_labels: np.ndarray | None = None, size: int = 32, epochs: int = 40,
              batch_size: int = 16, lr: float = 1e-3, weight_decay: float = 1e-4,
              seed: int = 0, progress: Callable[[int, dict], None] | None = None,
              ) -> tuple[CnnClassifier, TrainHistory]:
    """Train LivenessNet [1]_ on face crops and export it for ``cv2.dnn``.

    Each epoch draws a fresh augmentation of every training crop (random
    resized crop, rotation, shift, flip, brightness/contrast jitter; see
    ``_augment``), shuffles and runs Adam on the cross-entropy in mini-batches.
    With validation data the weights of the epoch with the best validation
    accuracy are kept (ties go to the lower validation loss), as in [1]_ and
    the thesis; note the validation set then also selects the epoch, so its
    accuracy is optimistic.  Without validation data the last epoch is kept.

    Training is deterministic for a ``seed``: ``torch.manual_seed(seed)``, a
    ``numpy`` generator seeded with ``seed`` for augmentation and shuffling,
    and ``torch.set_num_threads(TRAIN_THREADS)`` (2; the previous count is
    restored afterwards).

    Parameters
    ----------
    images : sequence of np.ndarray
        BGR ``uint8`` face crops of any size.
    labels : np.ndarray
        ``(N,)`` 1 real, 0 fake.
    val_images, val_labels : optional
        Validation crops and labels (both or neither).
    size : int
        Network input side, 32 or 64.
    epochs : int
        Passes over the training crops (40 here; the tutorial trains 50).
    batch_size : int
        Crops per step (16 as in [1]_); a last batch of one crop is merged into
        the previous one (batch norm needs two).
    lr, weight_decay : float
        Adam learning rate and L2 weight decay.
    seed : int
        Seed of the weights, augmentation and batch order.
    progress : callable, optional
        ``progress(epoch, metrics)`` after each epoch, with ``metrics`` holding
        ``train_loss``, ``train_acc`` and, with validation data, ``val_loss``
        and ``val_acc``.

    Returns
    -------
    classifier : CnnClassifier
        The kept weights, exported to ONNX; ``meta["training"]`` summarises the run.
    history : TrainHistory
        Per-epoch metrics and the kept epoch.

    Raises
    ------
    DatasetError
        When a class has fewer than 2 training crops, or crops and labels disagree.
    ConfigError
        For bad sizes, epochs, batch size or learning rate, or val crops without labels.
    ModelError
        When torch (or onnx) is not installed.
    """
    size = _check_size(size)
    labels = _check_data(images, labels, "training crops")
    for cls in (REAL, FAKE):
        n = int(np.sum(labels == cls))
        if n < 2:
            raise DatasetError(f"training crops: {n} {LABELS[cls]} crop(s); the CNN needs at "
                               f"least 2 of each class (gather more with `livetrack liveness "
                               f"gather VIDEO --label {LABELS[cls]}`)")
    if (val_images is None) != (val_labels is None):
        raise ConfigError("validation: pass both val_images and val_labels, or neither")
    if int(epochs) != epochs or epochs < 1:
        raise ConfigError(f"epochs {epochs!r}: must be a positive integer")
    if int(batch_size) != batch_size or batch_size < 2:
        raise ConfigError(f"batch size {batch_size!r}: must be an integer >= 2 (batch norm)")
    if not lr > 0 or weight_decay < 0:
        raise ConfigError(f"learning rate {lr!r} / weight decay {weight_decay!r}: need lr > 0 "
                          "and weight decay >= 0")
    has_val = val_images is not None and len(val_images) > 0
    if val_images is not None:
        val_labels = _check_data(val_images, val_labels, "validation crops")

    torch = _import_torch()
    threads = torch.get_num_threads()
    torch.set_num_threads(TRAIN_THREADS)
    try:
        torch.manual_seed(seed)
        rng = np.random.default_rng(seed)
        model = build_livenessnet(size)
        opt = torch.optim.Adam(model.parameters(), lr=lr, weight_decay=weight_decay)
        loss_fn = torch.nn.CrossEntropyLoss()
        train_u8 = _resize(images, size)
        y_all = torch.from_numpy(labels)
        if has_val:
            x_val = torch.from_numpy(preprocess(val_images, size))
            y_val = torch.from_numpy(val_labels)
        history = TrainHistory()
        best: tuple[float, float] | None = None
        best_state = None
        n = len(labels)
        start = time.perf_counter()
        for epoch in range(int(epochs)):
            model.train()
            x_all = torch.from_numpy(_normalise(_augment(train_u8, rng), MEAN, STD))
            order = rng.permutation(n)
            cuts = list(range(0, n, int(batch_size)))
            if n - cuts[-1] < 2 and len(cuts) > 1:
                cuts.pop()
            bounds = [*cuts[1:], n]
            total_loss, total_correct = 0.0, 0
            for lo, hi in zip(cuts, bounds, strict=True):
                idx = torch.from_numpy(order[lo:hi])
                xb, yb = x_all[idx], y_all[idx]
                opt.zero_grad()
                out = model(xb)
                loss = loss_fn(out, yb)
                loss.backward()
                opt.step()
                total_loss += float(loss.item()) * len(idx)
                total_correct += int((out.argmax(1) == yb).sum().item())
            metrics = {"train_loss": total_loss / n, "train_acc": total_correct / n}
            history.train_loss.append(metrics["train_loss"])
            history.train_acc.append(metrics["train_acc"])
            if has_val:
                model.eval()
                with torch.no_grad():
                    out = model(x_val)
                    metrics["val_loss"] = float(loss_fn(out, y_val).item())
                    metrics["val_acc"] = float((out.argmax(1) == y_val).double().mean().item())
                history.val_loss.append(metrics["val_loss"])
                history.val_acc.append(metrics["val_acc"])
                key = (metrics["val_acc"], -metrics["val_loss"])
                if best is None or key > best:
                    best, best_state = key, copy.deepcopy(model.state_dict())
                    history.best_epoch = epoch
            if progress is not None:
                progress(epoch, dict(metrics))
        history.seconds = time.perf_counter() - start
        if best_state is not None:
            model.load_state_dict(best_state)
        else:
            history.best_epoch = int(epochs) - 1
        onnx_bytes = export_onnx(model, size)
    finally:
        torch.set_num_threads(threads)
    meta = {"training": {
        "model": "LivenessNet (Rosebrock 2019)", "size": size, "epochs": int(epochs),
        "batch_size": int(batch_size), "lr": lr, "weight_decay": weight_decay, "seed": seed,
        "n_train": n, "n_train_real": int(np.sum(labels == REAL)),
        "n_val": len(val_labels) if has_val else 0,
        "selection": "best val accuracy (ties: lower val loss)" if has_val else "last epoch",
        "best_epoch": history.best_epoch,
        "val_acc": history.val_acc[history.best_epoch] if has_val else None,
        "seconds": round(history.seconds, 3),
    }}
    return CnnClassifier(onnx_bytes, size=size, meta=meta), history


# --------------------------------------------------------------------------- plot
def plot_history(history: TrainHistory, path: str | Path) -> Path:
    """Draw the loss and accuracy curves (train and val) of a training run into one PNG.

    The figure is drawn with matplotlib's Agg canvas (no global backend
    switch) and written atomically: a temporary file beside ``path`` is renamed
    over it (:func:`livetrack.io.files.atomic_path`).

    Parameters
    ----------
    history : TrainHistory
        Output of :func:`train_cnn`.
    path : str or Path
        PNG file to write (its folder is created).

    Returns
    -------
    Path
        ``path``.

    Raises
    ------
    ModelError
        When matplotlib is not installed.
    ConfigError
        When the history is empty or the file cannot be written.
    """
    try:
        from matplotlib.backends.backend_agg import FigureCanvasAgg
        from matplotlib.figure import Figure
    except ImportError as exc:
        raise ModelError(f"plotting the training curves needs matplotlib; {_TRAIN_HINT}") from exc
    path = Path(path)
    if not history.train_loss:
        raise ConfigError(f"{path}: the training history is empty; nothing to plot")
    fig = Figure(figsize=(10, 4), dpi=100)
    FigureCanvasAgg(fig)
    ax_loss, ax_acc = fig.subplots(1, 2)
    epochs = np.arange(1, len(history.train_loss) + 1)
    for ax, key, title in ((ax_loss, "loss", "cross-entropy loss"), (ax_acc, "acc", "accuracy")):
        ax.plot(epochs, getattr(history, f"train_{key}"), label="train")
        val = getattr(history, f"val_{key}")
        if val:
            ax.plot(epochs[:len(val)], val, label="val")
        if 0 <= history.best_epoch < len(epochs):
            ax.axvline(history.best_epoch + 1, color="gray", ls="--", lw=0.8, label="kept epoch")
        ax.set_xlabel("epoch")
        ax.set_title(title)
        ax.grid(alpha=0.3)
        ax.legend()
    ax_acc.set_ylim(-0.02, 1.02)
    fig.tight_layout()
    with atomic_path(path, "plot") as tmp:
        fig.savefig(tmp, format="png")
    return path
