"""Tests of livetrack.track.target: the lock / track / recover machine on synthetic scenes.

The scenes' exact ground truth tells which object is the target at every frame, also
while it is fully hidden behind the pillar (``truth.hidden_ids``) or outside the view.
"""

from __future__ import annotations

import doctest
import re
from dataclasses import dataclass, field

import numpy as np
import pytest

import livetrack.track.target as target_module
from livetrack.detect.motion import MotionDetector
from livetrack.errors import ConfigError, ModelError
from livetrack.synth import FrameTruth, SyntheticScene
from livetrack.track.assignment import iou_matrix
from livetrack.track.single.registry import SINGLE_TRACKERS
from livetrack.track.target import TargetResult, TargetTracker
from livetrack.types import Frame, TrackState

L, T, R = TrackState.LOCKING, TrackState.TRACKING, TrackState.RECOVERY


@dataclass
class Run:
    """What a scenario produced: one result and one ground truth per processed frame."""

    tracker: TargetTracker
    target: int
    frames: list[int] = field(default_factory=list)
    results: list[TargetResult] = field(default_factory=list)
    truths: list[FrameTruth] = field(default_factory=list)

    def iou_with(self, obj: int) -> np.ndarray:
        """IoU of each reported box with object ``obj``'s whole box (NaN where it is absent)."""
        out = np.full(len(self.results), np.nan)
        for i, (r, t) in enumerate(zip(self.results, self.truths, strict=True)):
            if obj in t.ids:
                out[i] = iou_matrix(r.box[None], t.full_boxes[t.ids == obj])[0, 0]
        return out

    def states(self) -> list[TrackState]:
        return [r.state for r in self.results]


def _fully_inside(scene: SyntheticScene, truth: FrameTruth, obj: int, margin: float = 3) -> bool:
    if obj not in truth.ids:
        return False
    b = truth.full_boxes[truth.ids == obj][0]
    o = scene.objects[obj]
    whole = b[2] - b[0] >= 2 * o.a - 1.5 and b[3] - b[1] >= 2 * o.b - 1.5
    w, h = truth.mask.shape[1], truth.mask.shape[0]
    return bool(whole and b[0] >= margin and b[2] <= w - margin and b[1] >= margin
                and b[3] <= h - margin)


def _run(scene: SyntheticScene, target: int, start: int, tracker: str = "dcf", **params) -> Run:
    """Warm the detector up to ``start``, lock on ``target``'s box there and process the
    rest of the scene."""
    detector = MotionDetector()
    tt = TargetTracker(tracker, detector=detector, **params)
    run = Run(tt, target)
    for i in range(len(scene)):
        image, truth = scene.render(i)
        if i < start:
            detector.detect(image)
            continue
        if i == start:
            r = tt.init(Frame(image, i), truth.boxes[truth.ids == target][0])
        else:
            r = tt.update(Frame(image, i))
        run.frames.append(i)
        run.results.append(r)
        run.truths.append(truth)
    return run


def _start(scene: SyntheticScene, obj: int, after: int) -> int:
    return next(i for i in range(after, len(scene)) if _fully_inside(scene, scene.render(i)[1], obj))


def _check_transition_bookkeeping(run: Run) -> None:
    changed = [r.frame for r in run.results if r.changed]
    assert changed == [t.frame for t in run.tracker.transitions]
    for tr in run.tracker.transitions:
        r = run.results[run.frames.index(tr.frame)]
        assert r.reason == tr.reason and r.state is tr.after
    for r in run.results:
        assert isinstance(r.state, TrackState) and r.reason and 0.0 <= r.score <= 1.0
        assert r.ok == (r.state is T) and r.box.shape == (4,) and r.box.dtype == np.float32


# ----------------------------------------------------------------- behind the pillar


@pytest.fixture(scope="module", params=["dcf", "ncc"])
def pillar(request: pytest.FixtureRequest) -> Run:
    """dcf reports the loss itself; the template tracker ("ncc") stays confident on the
    pillar, and the machine notices the drift from the target's appearance."""
    scene = SyntheticScene(n_frames=150, n_objects=3, seed=0, occluder=True)
    hider = next(o.id for o in scene.objects if o.role == "hider")
    return _run(scene, hider, _start(scene, hider, 40), tracker=request.param)


def test_pillar_states_and_reasons_in_order(pillar: Run) -> None:
    trs = pillar.tracker.transitions
    assert [(t.before, t.after) for t in trs] == [(L, T), (T, R), (R, T)]
    assert trs[0].reason == "locked on the given box"
    lost = {"dcf": r"lost: .+ for 3 frames", "ncc": r"lost: appearance 0\.\d\d < 0\.40 for 3 frames"}
    assert re.fullmatch(lost[pillar.tracker.kalman.inner.name], trs[1].reason)
    assert re.fullmatch(r"re-locked: appearance 0\.\d\d \(.+, after \d+ frames\)", trs[2].reason)
    _check_transition_bookkeeping(pillar)


def test_pillar_predicts_while_hidden_and_relocks_the_same_object(pillar: Run) -> None:
    hidden = np.array([pillar.target in t.hidden_ids for t in pillar.truths])
    assert hidden.sum() >= 8  # the object is fully hidden for several frames
    first_hidden = np.flatnonzero(hidden)[0]
    for k, (r, t, h) in enumerate(zip(pillar.results, pillar.truths, hidden, strict=True)):
        predicting = r.state is R or r.reason.startswith("tracking: predicting")
        if h and (k >= first_hidden + 3 or pillar.tracker.kalman.inner.name == "dcf"):
            # dcf says it has lost the target; a drift onto the pillar takes lost_frames to see
            assert predicting and r.ok == (r.state is T)
        if h and k >= first_hidden + 3:
            assert r.state is R  # lost_frames = 3
        if h and predicting:
            gt = t.hidden_boxes[t.hidden_ids == pillar.target][0]
            centre_error = np.hypot(*((r.box[:2] + r.box[2:]) / 2 - (gt[:2] + gt[2:]) / 2))
            # the Kalman prediction runs behind the pillar with it (measured: at most 2.1 px
            # with dcf; 7-16 px with the template tracker, whose boxes lag as it drifts)
            assert centre_error < {"dcf": 4.0, "ncc": 20.0}[pillar.tracker.kalman.inner.name]
    back = np.flatnonzero(hidden)[-1] + 1  # first frame in which it shows again
    relock = pillar.frames.index(pillar.tracker.transitions[2].frame)
    assert 0 <= relock - back <= 8  # measured: 4 frames (2-5 over six seeds)
    own = pillar.iou_with(pillar.target)[relock:]
    # re-locked while still partly behind the pillar, on the visible part of the same object.
    # Measured over seeds 0-5 with dcf and ncc (two machines differ in the last digits):
    # IoU at the re-lock 0.49-0.69, least IoU from 3 frames later 0.79-0.90, mean 0.84-0.93;
    # the floors keep a margin below the worst of them.
    assert own[0] > 0.3 and np.nanmin(own[3:]) > 0.6 and np.nanmean(own) > 0.75
    for other in range(3):
        if other != pillar.target:
            assert not np.any(pillar.iou_with(other)[relock:] > 0.1)


# --------------------------------------------------------- leaving and re-entering


@pytest.fixture(scope="module")
def reenter() -> Run:
    scene = SyntheticScene(n_frames=200, n_objects=3, seed=0, reenter=True)
    run = _run(scene, 0, 40)
    run.inside = [_fully_inside(scene, t, 0) for t in run.truths]  # type: ignore[attr-defined]
    return run


def test_reenter_relocks_the_same_object(reenter: Run) -> None:
    trs = reenter.tracker.transitions
    assert [(t.before, t.after) for t in trs] == [(L, T), (T, R), (R, T)]
    assert trs[1].reason.startswith("lost: ")
    assert trs[2].reason.startswith("re-locked: appearance ")
    _check_transition_bookkeeping(reenter)
    present = np.array([0 in t.ids for t in reenter.truths])
    gone = np.flatnonzero(~present)
    assert len(gone) >= 15  # it is out of view for a while
    for i in gone:
        assert reenter.results[i].state is R
    inside = np.array(reenter.inside)
    whole_again = gone[-1] + 1 + np.flatnonzero(inside[gone[-1] + 1:])[0]
    relock = reenter.frames.index(trs[2].frame)
    # re-locked once 95 % of it is back in view: measured 2 frames before it is wholly in
    assert -4 <= relock - whole_again <= 4
    own = reenter.iou_with(0)[relock:]
    assert np.nanmin(own) > 0.5 and np.nanmean(own) > 0.85


# ------------------------------------------------------------------ automatic lock


@pytest.fixture(scope="module")
def auto() -> tuple[Run, SyntheticScene]:
    scene = SyntheticScene(n_frames=70, n_objects=3, seed=1)
    tt = TargetTracker("dcf", lock_frames=5)  # no detector: the default one is built
    run = Run(tt, -1)
    for i in range(len(scene)):
        image, truth = scene.render(i)
        run.frames.append(i)
        run.results.append(tt.update(image))
        run.truths.append(truth)
    return run, scene


def test_automatic_lock_on_a_moving_object(auto: tuple[Run, SyntheticScene]) -> None:
    run, scene = auto
    assert isinstance(run.tracker.detector, MotionDetector)
    trs = run.tracker.transitions
    assert trs and (trs[0].before, trs[0].after) == (L, T)
    assert re.fullmatch(r"confirmed after \d+ frames \(IoU >= 0\.30, \d+ candidates\)", trs[0].reason)
    lock = run.frames.index(trs[0].frame)
    assert all(r.state is L and not r.ok and r.reason.startswith("locking: ")
               for r in run.results[:lock])
    first = min(i for i, t in enumerate(run.truths)
                if any(_fully_inside(scene, t, int(k)) for k in t.ids))
    assert lock - first <= 5 + 3  # lock_frames + a few; measured: 7 frames
    truth = run.truths[lock]
    ious = iou_matrix(run.results[lock].box[None], truth.full_boxes)[0]
    assert ious.max() > 0.7
    obj = int(truth.ids[np.argmax(ious)])
    follow = run.iou_with(obj)[lock:lock + 20]
    assert np.nanmin(follow) > 0.5
    _check_transition_bookkeeping(run)


def test_timeout_returns_to_locking() -> None:
    scene = SyntheticScene(n_frames=170, n_objects=1, seed=2)  # the object leaves at frame 143
    run = _run(scene, 0, 60, recovery_timeout=10)
    trs = run.tracker.transitions
    assert [t.after for t in trs] == [T, R, L]
    assert trs[2].reason == "timeout: not re-found in 10 frames"
    assert trs[2].frame - trs[1].frame == 10
    assert run.results[-1].state is L and run.results[-1].reason == "locking: no moving object"
    last_whole = max(f for f, t in zip(run.frames, run.truths, strict=True)
                     if _fully_inside(scene, t, 0))
    assert trs[1].frame >= last_whole - 3  # it was followed until it left


# ------------------------------------------------------------------ API and errors


def test_module_doctest() -> None:
    assert doctest.testmod(target_module).failed == 0


def test_tracker_given_as_factory_instance_or_name() -> None:
    factory = SINGLE_TRACKERS.factory("ncc")
    for spec in (factory, factory(), "ncc"):
        tt = TargetTracker(spec)
        image = np.full((60, 80, 3), 90, np.uint8)
        image[20:40, 30:50] = 200
        r = tt.init(image, [30, 20, 50, 40])
        assert r.state is T and r.ok and tt.kalman is not None
        assert type(tt.kalman.inner).__name__ == "TemplateTracker"


def test_errors() -> None:
    with pytest.raises(ConfigError, match="lock_frames"):
        TargetTracker("ncc", lock_frames=0)
    with pytest.raises(ConfigError, match="relock_threshold"):
        TargetTracker("ncc", relock_threshold=1.5)
    with pytest.raises(ConfigError, match="model"):
        TargetTracker("ncc", model="rw")
    with pytest.raises(ConfigError, match="unknown single-object tracker"):
        TargetTracker("nope")
    with pytest.raises(ConfigError, match="not a SingleTracker"):
        TargetTracker(lambda: object())
    with pytest.raises(ConfigError, match="detector"):
        TargetTracker("ncc", detector="mog2")  # type: ignore[arg-type]
    tt = TargetTracker("ncc")
    image = np.zeros((60, 80, 3), np.uint8)
    with pytest.raises(ConfigError, match="outside"):
        tt.init(image, [100, 100, 120, 120])
    tt.init(image, [10, 10, 30, 30])
    with pytest.raises(ModelError, match="frame size"):
        tt.update(np.zeros((50, 80, 3), np.uint8))


# ----------------------------------------------------------------- as a pipeline stage


def test_target_stage_in_a_pipeline_locks_tracks_and_reports_one_track():
    from livetrack.pipeline import Pipeline
    from livetrack.track.target import TARGET_ID, TargetStage

    scene = SyntheticScene(n_frames=60, n_objects=1, seed=1)
    stage = TargetStage(TargetTracker("ncc"))
    results = list(Pipeline(scene.frames(), MotionDetector(), stage).frames())
    states = [r.extras["target"].state for r in results]
    assert states[0] is L and T in states
    first = states.index(T)
    started = [e for r in results for e in r.events if e.kind == "track_started"]
    assert started and started[0].frame == first and started[0].track_id == TARGET_ID
    for r, s in zip(results, states, strict=True):
        assert len(r.tracks) <= 1
        if s is T:
            assert r.tracks.id.tolist() == [TARGET_ID] and r.tracks.states() == [T]
    assert stage.ok_frames == sum(s is T for s in states)


def test_bare_single_tracker_stage_needs_a_box_and_follows_it():
    from livetrack.track.target import TargetStage

    scene = SyntheticScene(n_frames=20, n_objects=1, seed=1, enter_leave=False, empty_frames=0)
    image, truth = scene.render(0)
    with pytest.raises(ConfigError, match="init_box"):
        TargetStage(SINGLE_TRACKERS.build("ncc"))
    stage = TargetStage(SINGLE_TRACKERS.build("ncc"), init_box=truth.boxes[0])
    ious = []
    for i in range(10):
        image, truth = scene.render(i)
        tracks = stage.update(None, image)
        ious.append(iou_matrix(tracks.xyxy, truth.boxes[:1])[0, 0])
    assert [e.kind for e in stage.last_events] == [] and min(ious) > 0.5
