"""Texture liveness classifier: colour LBP histograms + RBF-kernel SVM.

Method (Boulkenafet, Komulainen & Hadid, "Face anti-spoofing based on color
texture analysis", ICIP 2015): a face crop is resized to a fixed square,
converted to YCrCb and HSV, and each channel is described by uniform (u2)
local-binary-pattern histograms (Ojala, Pietikäinen & Mäenpää, TPAMI 2002)
at several radii (:func:`livetrack.liveness.lbp.lbp_features`).  A print or
screen replay changes the micro-texture and especially the chroma texture
of the face (moiré, colour banding, lost fine detail), which a kernel SVM
separates from bona fide faces.

Classifier: a scikit-learn ``Pipeline`` of ``StandardScaler`` (zero mean,
unit variance per histogram bin, fitted on the training crops) and an SVM
with RBF kernel, ``class_weight="balanced"``, fixed ``random_state``.  Its
decision values are turned into P(real) by Platt's sigmoid (Platt, 1999)
fitted on cross-validated decision values and the SVM is refitted on all
crops: ``CalibratedClassifierCV(SVC(...), method="sigmoid", ensemble=False)``,
which is what ``SVC(probability=True)`` does internally and what
scikit-learn 1.9 recommends now that ``probability=True`` is deprecated.
When ``C`` / ``gamma`` are not given, :func:`train_texture` picks them by a
small stratified cross-validated grid search (accuracy) on the training
crops only.

Saved payload: ``svm.joblib``, the fitted pipeline written with joblib.
**Loading a model folder runs pickle**, which can execute arbitrary code:
only load model folders you trust (ones you trained yourself).  The feature
parameters live in ``model.json`` under ``preprocessing`` so a loaded model
computes exactly the features it was trained on.
"""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np

from livetrack.errors import DatasetError, ModelError
from livetrack.liveness.lbp import MAX_POINTS, feature_length, lbp_features
from livetrack.liveness.model import FAKE, LABELS, REAL, LivenessClassifier, preprocessing_value

PAYLOAD_FILE = "svm.joblib"
FEATURE_NAME = "lbp_u2_color"
#: Keys :meth:`TextureClassifier.preprocessing` writes and loading requires.
PREPROCESSING_KEYS = ("feature", "size", "color_spaces", "radii", "points", "grid")
#: Default grid of :func:`train_texture`: C values and gamma as multiples of 1 / n_features.
C_GRID = (1.0, 10.0, 100.0)
GAMMA_SCALES = (0.1, 1.0, 10.0)


class TextureClassifier(LivenessClassifier):
    """Colour-LBP + RBF-SVM face-liveness classifier (Boulkenafet et al., ICIP 2015).

    Parameters
    ----------
    pipeline : sklearn.pipeline.Pipeline
        Fitted pipeline mapping :func:`lbp_features` vectors to classes
        ``[0, 1]`` (0 fake, 1 real) with ``predict_proba``.
    size : int
        Side of the square each crop is resized to.
    color_spaces : sequence of str
        Colour spaces of the features (see :data:`livetrack.liveness.lbp.COLOR_SPACES`).
    radii : sequence of int
        LBP radii.
    points : int
        LBP sampling points per radius.
    grid : (int, int)
        Histogram cells (rows, cols) per channel and radius.
    meta : dict, optional
        Training summary saved in ``model.json``.
    """

    kind = "texture"

    def __init__(self, pipeline: Any, *, size: int = 64,
                 color_spaces: Sequence[str] = ("ycrcb", "hsv"),
                 radii: Sequence[int] = (1, 2, 3), points: int = 8,
                 grid: Sequence[int] = (1, 1), meta: dict[str, Any] | None = None) -> None:
        super().__init__(meta)
        self.pipeline = pipeline
        self.size = int(size)
        self.color_spaces = tuple(str(c) for c in color_spaces)
        self.radii = tuple(int(r) for r in radii)
        self.points = int(points)
        self.grid = (int(grid[0]), int(grid[1]))
        self.n_features = feature_length(self.color_spaces, self.radii, self.points, self.grid)

    def features(self, crops: Sequence[np.ndarray]) -> np.ndarray:
        """``(N, n_features)`` LBP feature matrix of BGR ``uint8`` crops."""
        return extract_features(crops, size=self.size, color_spaces=self.color_spaces,
                                radii=self.radii, points=self.points, grid=self.grid)

    def predict_real(self, crops: Sequence[np.ndarray]) -> np.ndarray:
        """P(real) of each BGR ``uint8`` crop, ``(N,)`` float64 in ``[0, 1]``."""
        if len(crops) == 0:
            return np.zeros(0, dtype=np.float64)
        proba = self.pipeline.predict_proba(self.features(crops))
        column = int(np.flatnonzero(np.asarray(self.pipeline.classes_) == REAL)[0])
        return np.clip(proba[:, column].astype(np.float64), 0.0, 1.0)

    def preprocessing(self) -> dict[str, Any]:
        """Feature parameters, so :func:`load_model` rebuilds the same features."""
        return {
            "feature": FEATURE_NAME,
            "input": "bgr_uint8",
            "size": self.size,
            "color_spaces": list(self.color_spaces),
            "radii": list(self.radii),
            "points": self.points,
            "grid": list(self.grid),
            "n_features": self.n_features,
        }

    def _save_payload(self, folder: Path) -> None:
        import joblib

        joblib.dump(self.pipeline, folder / PAYLOAD_FILE)

    @classmethod
    def _load_payload(cls, folder: Path, manifest: dict[str, Any]) -> TextureClassifier:
        import joblib

        pre = manifest.get("preprocessing") or {}
        missing = [key for key in PREPROCESSING_KEYS if key not in pre]
        if missing:
            raise ModelError(f"{folder}: model.json preprocessing lacks {', '.join(missing)}; "
                             "retrain the texture model")
        if pre["feature"] != FEATURE_NAME:
            raise ModelError(f"{folder}: feature {pre['feature']!r} is not {FEATURE_NAME!r}; "
                             "retrain the texture model")
        options = {
            "size": preprocessing_value(folder, manifest, "size", int, 4, 1024),
            "color_spaces": preprocessing_value(folder, manifest, "color_spaces", list[str]),
            "radii": preprocessing_value(folder, manifest, "radii", list[int], 1, 64),
            "points": preprocessing_value(folder, manifest, "points", int, 2, MAX_POINTS),
            "grid": preprocessing_value(folder, manifest, "grid", tuple[int, int], 1, 64),
        }
        path = folder / PAYLOAD_FILE
        if not path.is_file():
            raise ModelError(f"{path}: missing SVM payload; retrain the texture model")
        pipeline = joblib.load(path)  # runs pickle: only load model folders you trust
        model = cls(pipeline, meta=manifest.get("meta"), **options)
        # the features of one blank crop: a size too small for the radii and grid fails here,
        # at load, rather than on the first face
        model.features([np.zeros((options["size"], options["size"], 3), np.uint8)])
        classes = list(np.asarray(getattr(pipeline, "classes_", [])).tolist())
        if not hasattr(pipeline, "predict_proba") or classes != [FAKE, REAL]:
            raise ModelError(f"{path}: not a fitted {LABELS} classifier (classes {classes}); "
                             "retrain the texture model")
        n_in = getattr(pipeline, "n_features_in_", model.n_features)
        if n_in != model.n_features:
            raise ModelError(f"{path}: expects {n_in} features but model.json describes "
                             f"{model.n_features}; retrain the texture model")
        return model


def extract_features(crops: Sequence[np.ndarray], *, size: int = 64,
                     color_spaces: Sequence[str] = ("ycrcb", "hsv"),
                     radii: Sequence[int] = (1, 2, 3), points: int = 8,
                     grid: Sequence[int] = (1, 1)) -> np.ndarray:
    """Stack :func:`lbp_features` of every crop into an ``(N, D)`` float64 matrix."""
    n = feature_length(color_spaces, radii, points, grid)
    out = np.empty((len(crops), n), dtype=np.float64)
    for i, crop in enumerate(crops):  # one crop at a time; each is vectorised inside
        out[i] = lbp_features(crop, size=size, color_spaces=color_spaces, radii=radii,
                              points=points, grid=grid)
    return out


def _pipeline(C: float, gamma: float | str, seed: int, calibration_folds: int | None) -> Any:
    from sklearn.calibration import CalibratedClassifierCV
    from sklearn.model_selection import StratifiedKFold
    from sklearn.pipeline import Pipeline
    from sklearn.preprocessing import StandardScaler
    from sklearn.svm import SVC

    svc = SVC(kernel="rbf", C=C, gamma=gamma, class_weight="balanced", random_state=seed)
    if calibration_folds is None:
        return Pipeline([("scale", StandardScaler()), ("svc", svc)])
    cv = StratifiedKFold(calibration_folds, shuffle=True, random_state=seed)
    calibrated = CalibratedClassifierCV(svc, method="sigmoid", cv=cv, ensemble=False)
    return Pipeline([("scale", StandardScaler()), ("svc", calibrated)])


def train_texture(images: Sequence[np.ndarray], labels: np.ndarray, *,
                  C: float | None = None, gamma: float | str | None = None, seed: int = 0,
                  size: int = 64, color_spaces: Sequence[str] = ("ycrcb", "hsv"),
                  radii: Sequence[int] = (1, 2, 3), points: int = 8,
                  grid: Sequence[int] = (1, 1)) -> TextureClassifier:
    """Train the colour-LBP + RBF-SVM liveness classifier on labelled face crops.

    Parameters
    ----------
    images : sequence of np.ndarray
        BGR ``uint8`` face crops.
    labels : np.ndarray
        ``(N,)`` 1 real, 0 fake.
    C, gamma : float, optional
        SVM penalty and RBF width (``gamma`` may be ``"scale"``).  A value left
        ``None`` is chosen by a stratified ``k``-fold grid search on these
        crops (``k = min(5, smallest class count)``): ``C`` in
        :data:`C_GRID`, ``gamma`` in :data:`GAMMA_SCALES` ``/ n_features``;
        ties go to the first pair in grid order (smallest ``C``, then
        smallest ``gamma``: the smoothest decision boundary).
    seed : int
        Seed of the CV shuffles and of the SVM.
    size, color_spaces, radii, points, grid
        Feature parameters, see :func:`livetrack.liveness.lbp.lbp_features`.

    Returns
    -------
    TextureClassifier
        Fitted; ``meta`` records ``C``, ``gamma``, ``cv_accuracy`` (mean CV
        accuracy of the chosen pair, ``None`` when both were given), ``cv_folds``,
        ``n_real``, ``n_fake``, ``train_accuracy`` and ``n_features``.

    Raises
    ------
    DatasetError
        When fewer than 2 crops of either class are given or the counts differ.
    """
    from sklearn.model_selection import GridSearchCV, StratifiedKFold

    labels = np.asarray(labels).astype(np.int64).ravel()
    if len(images) != len(labels):
        raise DatasetError(f"texture training: {len(images)} crops but {len(labels)} labels; "
                           "pass one label per crop")
    bad = set(np.unique(labels).tolist()) - {FAKE, REAL}
    if bad:
        raise DatasetError(f"texture training: labels {sorted(bad)} are not 0 (fake) / 1 (real); "
                           "relabel the crops")
    n_real, n_fake = int(np.sum(labels == REAL)), int(np.sum(labels == FAKE))
    if min(n_real, n_fake) < 2:
        raise DatasetError(f"texture training: {n_real} real and {n_fake} fake crops; needs at "
                           "least 2 of each class, gather more with `livetrack liveness gather`")
    params = dict(size=size, color_spaces=tuple(color_spaces), radii=tuple(radii),
                  points=points, grid=tuple(grid))
    X = extract_features(images, **params)
    folds = min(5, n_real, n_fake)
    cv_accuracy = None
    if C is None or gamma is None:
        grid_c = list(C_GRID) if C is None else [float(C)]
        grid_g = ([s / X.shape[1] for s in GAMMA_SCALES] if gamma is None else [gamma])
        search = GridSearchCV(
            _pipeline(1.0, "scale", seed, None),
            {"svc__C": grid_c, "svc__gamma": grid_g},
            scoring="accuracy",
            cv=StratifiedKFold(folds, shuffle=True, random_state=seed),
            refit=False,
        )
        search.fit(X, labels)
        C = float(search.best_params_["svc__C"])
        gamma = search.best_params_["svc__gamma"]
        cv_accuracy = float(search.best_score_)
    pipeline = _pipeline(float(C), gamma, seed, folds)
    pipeline.fit(X, labels)
    model = TextureClassifier(pipeline, **params)
    proba = pipeline.predict_proba(X)[:, list(pipeline.classes_).index(REAL)]
    model.meta = {
        "C": float(C),
        "gamma": gamma if isinstance(gamma, str) else float(gamma),
        "cv_accuracy": cv_accuracy,
        "cv_folds": folds,
        "n_real": n_real,
        "n_fake": n_fake,
        "n_features": int(X.shape[1]),
        "train_accuracy": float(np.mean((proba >= 0.5).astype(np.int64) == labels)),
        "seed": int(seed),
    }
    return model
