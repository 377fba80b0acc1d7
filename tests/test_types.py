import numpy as np
import pytest

from livetrack.types import Detections, Frame


def test_detections_defaults_and_indexing():
    d = Detections(np.array([[0, 0, 10, 20], [5, 5, 7, 9]]))
    assert len(d) == 2
    assert d.score.tolist() == [1.0, 1.0]
    assert d.class_id.tolist() == [0, 0]
    np.testing.assert_allclose(d.area, [200, 8])
    np.testing.assert_allclose(d.xywh[1], [5, 5, 2, 4])
    one = d[1]
    assert len(one) == 1 and one.xyxy.dtype == np.float32
    assert len(d[np.array([True, False])]) == 1


def test_detections_empty_and_concatenate():
    e = Detections.empty()
    assert len(e) == 0 and e.xyxy.shape == (0, 4)
    d = Detections(np.array([[1, 2, 3, 4]]), np.array([0.5]), np.array([2]))
    c = Detections.concatenate([e, d, d])
    assert len(c) == 2 and c.class_id.tolist() == [2, 2]
    assert len(Detections.concatenate([])) == 0


def test_detections_length_mismatch():
    with pytest.raises(ValueError, match="2 boxes but 1 scores"):
        Detections(np.zeros((2, 4)), np.array([0.1]), np.array([0, 0]))


def test_frame_size():
    f = Frame(np.zeros((24, 32, 3), np.uint8), 3, 0.12)
    assert f.size == (32, 24)


def test_detections_keypoints_follow_indexing_and_concatenation():
    kp = np.arange(2 * 5 * 2, dtype=np.float32).reshape(2, 5, 2)
    d = Detections(np.array([[0, 0, 10, 10], [5, 5, 20, 20]]), keypoints=kp)
    assert d[1].keypoints.shape == (1, 5, 2)
    np.testing.assert_array_equal(d[1].keypoints[0], kp[1])
    both = Detections.concatenate([d, d[0]])
    assert both.keypoints.shape == (3, 5, 2)
    mixed = Detections.concatenate([d, Detections(np.array([[1, 1, 2, 2]]))])
    assert mixed.keypoints is None
    with pytest.raises(ValueError, match="keypoints"):
        Detections(np.array([[0, 0, 1, 1]]), keypoints=np.zeros((2, 5, 2)))
