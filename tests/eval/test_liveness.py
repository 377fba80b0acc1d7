import numpy as np
import pytest

from livetrack.eval.liveness import liveness_scores


def test_rates_match_hand_count():
    labels = np.array([1, 1, 1, 1, 0, 0, 0, 0, 0])
    p_real = np.array([0.9, 0.8, 0.4, 0.6, 0.1, 0.2, 0.7, 0.55, 0.3])
    s = liveness_scores(labels, p_real)
    assert s.n_real == 4 and s.n_fake == 5
    assert s.bpcer == pytest.approx(1 / 4)  # one real below 0.5
    assert s.apcer == pytest.approx(2 / 5)  # 0.7 and 0.55 accepted
    assert s.acer == pytest.approx((1 / 4 + 2 / 5) / 2)
    assert s.accuracy == pytest.approx(6 / 9)
    assert s.confusion == ((3, 2), (1, 3))


def test_threshold_and_one_class_sets():
    labels = np.array([1, 1])
    s = liveness_scores(labels, np.array([0.6, 0.7]), threshold=0.65)
    assert s.bpcer == 0.5 and np.isnan(s.apcer) and np.isnan(s.acer)
    d = s.as_dict()
    assert d["apcer"] is None and d["acer"] is None and d["n_fake"] == 0
    assert "n/a" in s.report()


def test_length_mismatch_is_an_error():
    with pytest.raises(ValueError, match="labels"):
        liveness_scores(np.array([1, 0]), np.array([0.5]))
