"""Presentation-attack detection metrics: APCER, BPCER, ACER (ISO/IEC 30107-3).

Attack presentations are the "fake" class (photos, screen replays), bona fide
presentations the "real" class.  With decisions at a threshold on P(real):

- APCER: share of attacks accepted as real;
- BPCER: share of bona fide faces rejected as attacks;
- ACER: their mean (the OULU-NPU protocol's summary, Boulkenafet et al., FG 2017).
"""

from __future__ import annotations

from dataclasses import asdict, dataclass
from typing import Any

import numpy as np

from livetrack.errors import ConfigError
from livetrack.liveness.model import FAKE, LABELS, REAL


@dataclass(frozen=True)
class LivenessScores:
    """Classification results on a labelled set.

    ``confusion[i][j]`` counts samples of true class ``i`` predicted ``j``
    (index 0 fake, 1 real, as :data:`livetrack.liveness.model.LABELS`).
    A rate whose class is absent is ``nan``.
    """

    accuracy: float
    apcer: float
    bpcer: float
    acer: float
    n_real: int
    n_fake: int
    confusion: tuple[tuple[int, int], tuple[int, int]]
    threshold: float

    def as_dict(self) -> dict[str, Any]:
        """JSON-ready dict (``nan`` becomes ``None``)."""
        out = asdict(self)
        out["confusion"] = [list(row) for row in self.confusion]
        return {k: (None if isinstance(v, float) and not np.isfinite(v) else v)
                for k, v in out.items()}

    def report(self) -> str:
        """A short human-readable report with the confusion matrix."""
        (ff, fr), (rf, rr) = self.confusion

        def pct(value: float) -> str:
            return "n/a" if not np.isfinite(value) else f"{100 * value:.2f} %"

        head = "true / predicted"
        lines = [
            f"accuracy {pct(self.accuracy)}   APCER {pct(self.apcer)}   BPCER {pct(self.bpcer)}   "
            f"ACER {pct(self.acer)}   ({self.n_real} real, {self.n_fake} fake, threshold "
            f"{self.threshold:g})",
            f"{head:>16}  {LABELS[FAKE]:>6}  {LABELS[REAL]:>6}",
            f"{LABELS[FAKE]:>16}  {ff:>6}  {fr:>6}",
            f"{LABELS[REAL]:>16}  {rf:>6}  {rr:>6}",
        ]
        return "\n".join(lines)


def liveness_scores(labels: np.ndarray, p_real: np.ndarray, threshold: float = 0.5) -> LivenessScores:
    """Score predictions against labels.

    Parameters
    ----------
    labels : np.ndarray
        ``(N,)`` true classes, 1 real (bona fide), 0 fake (attack).
    p_real : np.ndarray
        ``(N,)`` predicted probability of real.
    threshold : float
        A sample is called real when ``p_real >= threshold``; in ``[0, 1]``.

    Raises
    ------
    ConfigError
        For a threshold outside ``[0, 1]``.

    Examples
    --------
    >>> s = liveness_scores(np.array([1, 1, 0, 0]), np.array([0.9, 0.2, 0.1, 0.7]))
    >>> s.accuracy, s.apcer, s.bpcer, s.acer
    (0.5, 0.5, 0.5, 0.5)
    """
    if not 0.0 <= threshold <= 1.0:  # also refuses NaN
        raise ConfigError(f"--threshold {threshold}: must be a probability in [0, 1]")
    labels = np.asarray(labels).reshape(-1)
    p_real = np.asarray(p_real, dtype=np.float64).reshape(-1)
    if len(labels) != len(p_real):
        raise ValueError(f"{len(labels)} labels but {len(p_real)} scores")
    pred = (p_real >= threshold).astype(np.int64)
    real = labels == REAL
    fake = labels == FAKE
    n_real, n_fake = int(real.sum()), int(fake.sum())
    apcer = float(np.mean(pred[fake] == REAL)) if n_fake else float("nan")
    bpcer = float(np.mean(pred[real] == FAKE)) if n_real else float("nan")
    rates = [r for r in (apcer, bpcer) if np.isfinite(r)]
    acer = float(np.mean(rates)) if len(rates) == 2 else float("nan")
    accuracy = float(np.mean(pred == labels)) if len(labels) else float("nan")
    confusion = (
        (int(np.sum(fake & (pred == FAKE))), int(np.sum(fake & (pred == REAL)))),
        (int(np.sum(real & (pred == FAKE))), int(np.sum(real & (pred == REAL)))),
    )
    return LivenessScores(accuracy, apcer, bpcer, acer, n_real, n_fake, confusion, float(threshold))
