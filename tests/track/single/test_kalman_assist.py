"""Tests of livetrack.track.single.kalman_assist: prediction through occlusion, gating, relocation."""

from __future__ import annotations

import doctest

import numpy as np
import pytest

import livetrack.track.single.kalman_assist as ka
from livetrack.errors import ConfigError, ModelError
from livetrack.synth import SyntheticScene
from livetrack.track.single.base import SingleTracker, TrackResult
from livetrack.track.single.kalman_assist import KalmanAssisted
from livetrack.track.single.registry import SINGLE_TRACKERS

IMAGE = np.zeros((240, 320, 3), np.uint8)


class Scripted(SingleTracker):
    """Replays scripted answers (``None`` = lost); records every ``init`` box."""

    name = "scripted"

    def __init__(self, boxes: list[np.ndarray | None], score: float = 0.9) -> None:
        super().__init__()
        self.boxes = boxes
        self.score = score
        self.inits: list[np.ndarray] = []
        self.t = 0
        self.last = np.zeros(4, np.float32)

    def _init(self, image: np.ndarray, box: np.ndarray) -> None:
        self.inits.append(box.copy())
        self.last = box.copy()

    def _update(self, image: np.ndarray) -> TrackResult:
        b = self.boxes[self.t]
        self.t += 1
        if b is None:
            return TrackResult(self.last.copy(), 0.05, False)
        self.last = np.asarray(b, np.float32)
        return TrackResult(self.last.copy(), self.score, True)


def _box(cx: float, cy: float, w: float = 20.0, h: float = 20.0) -> np.ndarray:
    return np.array([cx - w / 2, cy - h / 2, cx + w / 2, cy + h / 2], np.float32)


def _centre(b: np.ndarray) -> np.ndarray:
    return np.array([(b[0] + b[2]) / 2, (b[1] + b[3]) / 2])


def _always(image: np.ndarray, box: np.ndarray) -> float:
    return 1.0


def test_module_doctest() -> None:
    assert doctest.testmod(ka).failed == 0


@pytest.mark.parametrize("model, bound", [("ca", 0.5), ("cv", None)])
def test_predicts_an_accelerating_target_through_a_gap(model: str, bound: float | None) -> None:
    # x = 50 + t + 0.05 t^2: measured for 40 frames, then 10 frames without a measurement.
    xs = 50.0 + np.arange(51) + 0.05 * np.arange(51) ** 2
    script = [_box(x, 100) for x in xs[1:41]] + [None] * 10
    kt = KalmanAssisted(Scripted(script), model=model)
    kt.init(IMAGE, _box(xs[0], 100))
    errors = []
    for t in range(1, 51):
        r = kt.update(IMAGE)
        errors.append(abs(_centre(r.box)[0] - xs[t]))
        assert r.ok  # 10 coasted frames < max_coast
    assert kt.coasting == 10
    assert max(errors[:40]) < 0.01  # measurements are reported as they are
    if bound is not None:  # constant acceleration follows the parabola through the gap
        assert max(errors[40:]) < bound
    else:  # constant velocity lags behind it: what CA is for
        assert errors[-1] > 4.0


def test_coasting_reports_the_prediction_then_gives_up() -> None:
    xs = 100.0 + 3.0 * np.arange(30)
    script = [_box(x, 100) for x in xs[1:11]] + [None] * 19
    inner = Scripted(script)
    kt = KalmanAssisted(inner, model="cv", max_coast=5)
    kt.init(IMAGE, _box(xs[0], 100))
    oks = []
    for t in range(1, 30):
        r = kt.update(IMAGE)
        oks.append(r.ok)
        if t > 10:
            assert abs(_centre(r.box)[0] - xs[t]) < 1.0  # straight on at 3 px/frame
            assert kt.last_reason == "the inner tracker reports no target"
            # the inner tracker was moved to the prediction
            assert np.allclose(_centre(inner.inits[-1]), _centre(r.box), atol=1.0)
        if t >= 12:
            assert r.score < 0.9  # decays while predicting
    assert oks == [True] * 15 + [False] * 14  # 10 measured + 5 coasted frames are ok
    assert len(inner.inits) == 1 + 19  # one relocation per coasted frame


def test_prediction_leaving_the_image_is_not_ok() -> None:
    xs = 280.0 + 8.0 * np.arange(12)
    script = [_box(x, 100) for x in xs[1:5]] + [None] * 7
    kt = KalmanAssisted(Scripted(script), model="cv")
    kt.init(IMAGE, _box(xs[0], 100))
    results = [kt.update(IMAGE) for _ in range(11)]
    outside = [r for r in results if r.box[0] >= 320]
    assert outside and not any(r.ok for r in outside)


def test_reacquisition_is_gated_by_position_size_and_score() -> None:
    far = _box(250, 200)
    wide = _box(104, 100, w=60)
    right = _box(105, 100)
    script = [_box(101, 100), _box(102, 100), None, far, wide, right, right]
    kt = KalmanAssisted(Scripted(script), model="cv", verify=_always)
    kt.init(IMAGE, _box(100, 100))
    reasons = []
    for _ in range(len(script)):
        kt.update(IMAGE)
        reasons.append(kt.last_reason)
    assert reasons[2] == "the inner tracker reports no target"
    assert reasons[3].startswith("gated:")
    assert reasons[4].startswith("size 60x20")
    assert reasons[5].startswith("re-acquired: appearance 1.00")
    assert reasons[6].startswith("score")
    assert kt.coasting == 0


def test_low_score_is_rejected_relative_to_the_running_mean() -> None:
    script = [_box(100 + t, 100) for t in range(1, 11)]
    inner = Scripted(script)
    kt = KalmanAssisted(inner, model="cv", relative_score=0.5)
    kt.init(IMAGE, _box(100, 100))
    for _ in range(8):
        kt.update(IMAGE)
    assert kt.threshold == pytest.approx(0.45, abs=1e-6)
    inner.score = 0.3
    r = kt.update(IMAGE)
    assert kt.coasting == 1 and kt.last_reason == "score 0.30 < 0.45"
    assert r.ok and np.allclose(_centre(r.box), [109, 100], atol=0.5)


def test_verification_rejects_a_different_looking_reacquisition() -> None:
    rng = np.random.default_rng(0)
    image = rng.integers(0, 255, (240, 320), np.uint8)
    script = [_box(100, 100), None, _box(100, 100)]
    kt = KalmanAssisted(Scripted(script), model="cv")  # default: NCC with the key patch
    kt.init(image, _box(100, 100))
    kt.update(image)
    kt.update(image)
    other = rng.integers(0, 255, (240, 320), np.uint8)
    kt.update(other)
    assert kt.coasting == 2 and kt.last_reason.startswith("appearance")
    assert kt.last_similarity is not None and kt.last_similarity < 0.45  # threshold 0.5


def test_mark_lost_rewinds_the_wrong_measurements() -> None:
    xs = 100.0 + 2.0 * np.arange(20)
    drifted = [_box(x + 30, 100) for x in xs[11:14]]  # confident but on something else
    script = [_box(x, 100) for x in xs[1:11]] + drifted + [None] * 3
    kt = KalmanAssisted(Scripted(script), model="cv")
    kt.init(IMAGE, _box(xs[0], 100))
    for _ in range(13):
        kt.update(IMAGE)
    assert kt.coasting == 0 and _centre(kt.predicted_box)[0] > xs[13] + 10
    kt.mark_lost(rewind=3)
    assert kt.coasting == 1 and kt.last_reason == "declared lost"
    assert abs(_centre(kt.predicted_box)[0] - xs[13]) < 0.5  # as if they had never come
    r = kt.update(IMAGE)
    assert abs(_centre(r.box)[0] - xs[14]) < 0.5 and kt.coasting == 2


def test_relocate_hook_is_used_when_the_tracker_has_one() -> None:
    class Movable(Scripted):
        def relocate(self, box: np.ndarray) -> None:
            self.moved = np.asarray(box).copy()

    inner = Movable([_box(102, 100), None])
    kt = KalmanAssisted(inner, model="cv")
    kt.init(IMAGE, _box(100, 100))
    kt.update(IMAGE)
    r = kt.update(IMAGE)
    assert np.allclose(inner.moved, r.box) and len(inner.inits) == 1


def test_filtered_output_and_relock() -> None:
    script = [_box(100 + 2 * t, 100) for t in range(1, 6)]
    kt = KalmanAssisted(Scripted(script), model="cv", output="filtered")
    kt.init(IMAGE, _box(100, 100))
    for _ in range(5):
        r = kt.update(IMAGE)
    assert np.allclose(r.box, kt.predicted_box)
    kt.relock(IMAGE, _box(200, 150), keep_motion=False)
    assert np.allclose(kt.predicted_box, _box(200, 150)) and np.allclose(kt.velocity, 0)


@pytest.fixture(scope="module")
def pillar_run() -> dict[str, list]:
    """The small object of an occluder scene (fully hidden for 11 frames), dcf bare and wrapped."""
    scene = SyntheticScene(n_frames=150, n_objects=3, seed=2, occluder=True)
    target = next(o.id for o in scene.objects if o.role == "hider")
    frames = [scene.render(i) for i in range(60, 150)]
    out: dict[str, list] = {"hidden": []}
    for label in ("bare", "wrapped"):
        inner = SINGLE_TRACKERS.build("dcf")
        trk = KalmanAssisted(inner, model="cv") if label == "wrapped" else inner
        image, truth = frames[0]
        trk.init(image, truth.boxes[list(truth.ids).index(target)])
        errors, ious = [], []
        for image, truth in frames[1:]:
            r = trk.update(image)
            if target in truth.hidden_ids:
                gt = truth.hidden_boxes[list(truth.hidden_ids).index(target)]
            else:
                gt = truth.full_boxes[list(truth.ids).index(target)]
            errors.append(float(np.linalg.norm(_centre(r.box) - _centre(gt))))
            inter = np.clip(np.minimum(r.box[2:], gt[2:]) - np.maximum(r.box[:2], gt[:2]), 0, None)
            union = np.prod(r.box[2:] - r.box[:2]) + np.prod(gt[2:] - gt[:2]) - np.prod(inter)
            ious.append(float(np.prod(inter) / union))
            if label == "bare":
                out["hidden"].append(target in truth.hidden_ids)
        out[label] = errors
        out[label + "_iou"] = ious
    return out


def test_wrapper_predicts_through_a_full_occlusion(pillar_run: dict[str, list]) -> None:
    hidden = np.array(pillar_run["hidden"])
    assert hidden.sum() >= 10  # a gap of at least 10 frames with the object fully hidden
    wrapped, bare = np.array(pillar_run["wrapped"]), np.array(pillar_run["bare"])
    assert wrapped[hidden].max() < 5.0  # measured: 1.9 px
    assert bare[hidden][-1] > 10.0  # the bare tracker stays behind at the pillar
    last = np.flatnonzero(hidden)[-1]
    after = np.array(pillar_run["wrapped_iou"])[last + 10:]
    assert len(after) > 10 and after.min() > 0.7  # back on the object after it reappears
    assert np.array(pillar_run["bare_iou"])[last + 10:].max() < 0.1


def test_build_by_name_and_errors() -> None:
    kt = KalmanAssisted("ncc", model="ca", tracker_params={"update": "fixed"})
    assert type(kt.inner).__name__ == "TemplateTracker" and kt.name == "kalman_ncc"
    assert KalmanAssisted.name == "kalman_dcf" and KalmanAssisted().name == "kalman_dcf"
    with pytest.raises(ConfigError, match="unknown single-object tracker"):
        KalmanAssisted("nope")
    with pytest.raises(ConfigError, match="model='rw'"):
        KalmanAssisted(Scripted([]), model="rw")
    with pytest.raises(ConfigError, match="tracker_params"):
        KalmanAssisted(Scripted([]), tracker_params={"a": 1})
    with pytest.raises(ConfigError, match="verify_threshold"):
        KalmanAssisted(Scripted([]), verify_threshold=2.0)
    with pytest.raises(ConfigError, match="call init"):
        KalmanAssisted(Scripted([])).update(IMAGE)
    kt = KalmanAssisted(Scripted([None]))
    kt.init(IMAGE, _box(100, 100))
    with pytest.raises(ModelError, match="frame shape"):
        kt.update(IMAGE[:100])
