"""MultiTracker lifecycle on constructed detection sequences, synthetic scenes and the registry."""

from __future__ import annotations

import numpy as np
import pytest

from livetrack.errors import ConfigError
from livetrack.track import MultiTracker
from livetrack.track.registry import DEFAULT_TRACKER, TRACKERS
from livetrack.types import Detections, TrackState


def box(cx: float, cy: float, w: float = 40.0, h: float = 80.0) -> list[float]:
    return [cx - w / 2, cy - h / 2, cx + w / 2, cy + h / 2]


def dets(boxes: list[list[float]], scores: list[float] | None = None) -> Detections:
    if not boxes:
        return Detections.empty()
    s = np.full(len(boxes), 0.95) if scores is None else np.asarray(scores)
    return Detections(np.array(boxes, np.float32), s.astype(np.float32), np.zeros(len(boxes), np.int32))


def kinds(tracker: MultiTracker) -> list[tuple[str, int]]:
    return [(e.kind, e.track_id) for e in tracker.last_events]


def test_confirmation_after_min_hits():
    tr = MultiTracker(min_hits=3, confirm_at_start=False)
    out = [tr.update(dets([box(100 + 2 * t, 100)])) for t in range(5)]
    assert [len(o) for o in out] == [0, 0, 1, 1, 1]
    t = out[2][0]
    assert t.id == 1 and t.state is TrackState.TRACKING and t.hits == 3 and t.age == 2
    assert t.detection_index == 0 and t.misses == 0
    tr.reset()
    tr.update(dets([box(100, 100)]))
    tr.update(dets([box(102, 100)]))
    tr.update(dets([box(104, 100)]))
    assert kinds(tr) == [("track_started", 1)]


def test_locking_track_that_misses_is_dropped_silently_unless_the_window_allows_it():
    seq = [[box(100, 100)], [], [box(104, 100)], [box(106, 100)], [box(108, 100)]]
    strict = MultiTracker(min_hits=3, confirm_at_start=False)
    loose = MultiTracker(min_hits=3, lock_window=4, confirm_at_start=False, report_tentative=True)
    ev_strict, ev_loose = [], []
    for b in seq:
        out_s = strict.update(dets(b))
        out_l = loose.update(dets(b))
        ev_strict += kinds(strict)
        ev_loose += kinds(loose)
    assert ev_strict == [("track_started", 2)]  # id 1 died while locking; id 2 confirmed later
    assert out_s[0].id == 2
    assert ("track_started", 1) in ev_loose and out_l[0].id == 1


def test_first_frames_confirm_at_once_like_sort():
    tr = MultiTracker(min_hits=3)
    out = tr.update(dets([box(50, 50), box(300, 50)]))
    assert [t.id for t in out] == [1, 2] and kinds(tr) == [("track_started", 1), ("track_started", 2)]


def _walk(t: int) -> list[float]:
    return box(100 + 4 * t, 150)


def test_recovery_keeps_the_same_id_after_a_gap():
    tr = MultiTracker(min_hits=2, max_misses=10, report_coasting=3, coast_iou=0.0)
    gap = range(12, 18)  # 6 missed frames
    reported = {}
    events = []
    for t in range(30):
        out = tr.update(dets([] if t in gap else [_walk(t)]))
        reported[t] = out
        events += [(e.kind, e.frame, e.track_id) for e in tr.last_events]
    assert {t.id for o in reported.values() for t in o} == {1}
    assert ("track_lost", 12, 1) in events and ("track_recovered", 18, 1) in events
    # coasting boxes for the first report_coasting missed frames only, in RECOVERY
    assert [len(reported[t]) for t in gap] == [1, 1, 1, 0, 0, 0]
    coast = reported[13][0]
    assert coast.state is TrackState.RECOVERY and coast.detection_index == -1 and coast.misses == 2
    assert abs(coast.xyxy[0] - _walk(13)[0]) < 2.0  # the prediction followed the motion
    assert abs(coast.velocity[0] - 4.0) < 0.5
    back = reported[18][0]
    assert back.state is TrackState.TRACKING and back.misses == 0


def test_deletion_after_the_recovery_time_limit():
    tr = MultiTracker(min_hits=2, max_misses=4)
    events = []
    for t in range(20):
        visible = t < 8 or t >= 15
        tr.update(dets([_walk(t)] if visible else []))
        events += [(e.kind, e.frame, e.track_id) for e in tr.last_events]
    assert ("track_lost", 8, 1) in events
    assert ("track_ended", 12, 1) in events  # 5th missed frame > max_misses=4
    assert ("track_started", 16, 2) in events  # the object came back as a new track
    assert not any(k == "track_recovered" for k, _, _ in events)


def test_two_crossing_objects_keep_their_ids():
    tr = MultiTracker(min_hits=2)
    first = None
    for t in range(40):
        a = box(100 + 6 * t, 200)  # left to right
        b = box(340 - 6 * t, 212)  # right to left, slightly lower: they overlap while crossing
        out = tr.update(dets([a, b]))
        id_of = {o.detection_index: o.id for o in out}
        if t == 2:
            first = id_of
        if t > 2:
            assert id_of == first, t  # detection 0 (object a) always goes to the same track
    assert set(first.values()) == {1, 2}
    assert max(abs(o.velocity[0]) for o in out) == pytest.approx(6.0, abs=0.3)


def test_low_score_detection_keeps_a_track_in_the_second_pass():
    kw = dict(min_hits=2, high_score=0.7, new_track_score=0.9)
    two = MultiTracker(**kw)
    one = MultiTracker(**{**kw, "high_score": 0.6, "score_threshold": 0.6})
    for t in range(10):
        s = [0.95] if t < 5 else [0.55]  # occluded: the detector's score drops
        out2 = two.update(dets([_walk(t)], s))
        out1 = one.update(dets([_walk(t)], s))
    assert out2[0].state is TrackState.TRACKING and out2[0].detection_index == 0
    assert out2[0].score == pytest.approx(0.55)
    assert not out1 or out1[0].state is TrackState.RECOVERY  # 0.55 < score_threshold: ignored


def test_low_score_detections_do_not_start_tracks():
    tr = MultiTracker(min_hits=1, new_track_score=0.9, high_score=0.7)
    assert tr.update(dets([box(10, 10), box(200, 10)], [0.8, 0.95]))[0].id == 1
    assert len(tr) == 1


def test_detection_index_refers_to_the_input_order():
    tr = MultiTracker(min_hits=1)
    tr.update(dets([box(100, 100), box(400, 100)]))
    out = tr.update(dets([box(401, 100), box(300, 300, 20, 20), box(101, 100)]))
    by_id = {t.id: t.detection_index for t in out}
    assert by_id[1] == 2 and by_id[2] == 0


def test_coasting_track_leaving_the_frame_ends():
    tr = MultiTracker(min_hits=2, max_misses=30, report_coasting=10, coast_iou=0.0, frame_size=(320, 240))
    events = []
    for t in range(60):
        cx = 150 + 8 * t
        out = tr.update(dets([box(cx, 120)] if t < 15 else []))
        events += [(e.kind, e.frame) for e in tr.last_events]
        if t >= 15:
            assert all(o.xyxy[2] <= 320 for o in out)  # no coasting box reported past the border
    ended = [f for k, f in events if k == "track_ended"]
    assert ended and ended[0] < 15 + 30  # ended when its centre left, before the time limit


def test_image_sets_the_frame_size():
    tr = MultiTracker()
    tr.update(Detections.empty(), image=np.zeros((48, 64, 3), np.uint8))
    assert tr.frame_size == (64, 48)


def test_timestamps_in_events():
    tr = MultiTracker(min_hits=1)
    tr.update(dets([box(50, 50)]), timestamp=12.5)
    assert tr.events[0].timestamp == 12.5 and tr.events[0].frame == 0
    assert tr.events[0].data["box"] == pytest.approx(box(50, 50))


@pytest.mark.parametrize(
    "kwargs, match",
    [
        (dict(motion_model="spline"), "motion_model"),
        (dict(cost="hamming"), "cost"),
        (dict(min_hits=0), "min_hits"),
        (dict(min_hits=2.5), "min_hits"),
        (dict(min_hits=3, lock_window=2), "lock_window"),
        (dict(max_misses=-1), "max_misses"),
        (dict(high_score=0.4, score_threshold=0.5), "score_threshold <= high_score"),
        (dict(new_track_score=1.5), "new_track_score"),
        (dict(max_cost=-1.0), "max_cost"),
        (dict(gating=1.5), "gating"),
        (dict(output_box="raw"), "output_box"),
        (dict(frame_size=(0, 10)), "frame_size"),
        (dict(process_noise=(-1.0, 0.1)), "process_noise"),
        (dict(size="polygon"), "size"),
        (dict(recovery_gate=-0.5), "recovery_gate"),
        (dict(recovery_size=0.5), "recovery_size"),
        (dict(recovery_min_cos=1.5), "recovery_min_cos"),
    ],
)
def test_bad_parameters_raise_config_error(kwargs, match):
    with pytest.raises(ConfigError, match=match):
        MultiTracker(**kwargs)


def test_update_rejects_other_inputs():
    with pytest.raises(ConfigError, match="Detections"):
        MultiTracker().update(np.zeros((1, 4)))


def _behind_a_pillar(emerge: str = "ahead", other: bool = False) -> list[Detections]:
    """An object walking left at 2 px/frame slides behind a pillar (its box shrinks to a
    sliver at the pillar's edge), is hidden for 8 frames and re-emerges as a sliver further
    along its path (``emerge="ahead"``), or a sliver appears behind it (``"behind"``) or a box
    three times its size appears ahead (``"large"``).  ``other``: a second walker far below."""
    frames = []
    pillar = 200.0  # right edge of the pillar; the object enters it moving left
    for t in range(40):
        cx = 260.0 - 2.0 * t
        x1, x2 = cx - 10.0, cx + 10.0  # 20 x 30 box
        boxes = []
        if x1 >= pillar:
            boxes.append([x1, 100.0, x2, 130.0])
        elif x2 > pillar + 2.0:  # sliding behind: only the part right of the pillar is seen
            boxes.append([pillar, 100.0, x2, 130.0])
        frames.append(boxes)
    # the last sliver (4 px wide) is at t = 33; then 8 frames without it
    last = max(i for i, b in enumerate(frames) if b)
    frames = frames[: last + 1] + [[] for _ in range(8)]
    t0 = len(frames)
    for t in range(t0, t0 + 10):
        cx = 260.0 - 2.0 * t
        if emerge == "ahead":  # re-emerging on the far side, growing from a sliver
            x1, x2 = cx - 10.0, min(cx + 10.0, cx - 4.0 + 2.0 * (t - t0))
            frames.append([[x1, 100.0, x2, 130.0]])
        elif emerge == "behind":  # appears back on the side where it went in
            frames.append([[pillar + 5.0, 100.0, pillar + 25.0, 130.0]])
        else:  # something three times as tall ahead
            frames.append([[cx - 10.0, 70.0, cx + 10.0, 160.0]])
    out = []
    for t, b in enumerate(frames):
        if other:
            b = b + [box(60.0 + 1.5 * t, 300.0, 30.0, 50.0)]
        out.append(dets(b))
    return out


@pytest.mark.parametrize("backend", ["numpy", "numba"])
def test_recovery_pass_re_acquires_an_object_hidden_behind_a_pillar(backend):
    if backend == "numba":
        pytest.importorskip("numba")
    frames = _behind_a_pillar(other=True)
    tr = MultiTracker(frame_size=(400, 400), backend=backend)
    ids, events = [], []
    for d in frames:
        out = tr.update(d)
        ids.append(sorted(t.id for t in out if t.xyxy[1] < 200))
        events += [(e.kind, e.track_id) for e in tr.last_events]
    seen = [i for i in ids if i]
    assert seen[0] == [1] and seen[-1] == [1], ids  # the same id after the gap
    assert ("track_lost", 1) in events and ("track_recovered", 1) in events
    assert ("track_started", 3) not in events  # no new track for the re-emerging object
    # the coasting box had collapsed: without the recovery pass the object gets a new id
    plain = MultiTracker(frame_size=(400, 400), backend=backend, recovery_gate=0.0)
    for d in frames:
        out = plain.update(d)
    assert sorted(t.id for t in out if t.xyxy[1] < 200) == [3]


@pytest.mark.parametrize("emerge", ["behind", "large"])
def test_recovery_pass_checks_direction_and_size(emerge):
    tr = MultiTracker(frame_size=(400, 400))
    for d in _behind_a_pillar(emerge):
        out = tr.update(d)
    assert [t.id for t in out] == [2]  # a new object, not the hidden one


def test_recovery_pass_gives_the_same_tracks_on_both_backends():
    pytest.importorskip("numba")
    for emerge in ("ahead", "behind", "large"):
        frames = _behind_a_pillar(emerge, other=True)
        a = _trace(MultiTracker(frame_size=(400, 400), backend="numpy"), frames)
        b = _trace(MultiTracker(frame_size=(400, 400), backend="numba"), frames)
        assert a == b


@pytest.mark.parametrize("cost", ["iou", "giou", "centre", "mahalanobis"])
def test_every_cost_tracks_two_walkers(cost):
    tr = MultiTracker(cost=cost, min_hits=2, gating=0.999 if cost == "iou" else None)
    for t in range(20):
        out = tr.update(dets([_walk(t), box(500 - 3 * t, 300)]))
    assert sorted(t.id for t in out) == [1, 2]


def test_synthetic_scene_ids_are_consistent():
    from livetrack.synth import SyntheticScene

    scene = SyntheticScene(n_objects=5, seed=3, n_frames=150, empty_frames=0)
    rng = np.random.default_rng(0)
    tr = MultiTracker(frame_size=(scene.config.width, scene.config.height))
    pairs: dict[int, dict[int, int]] = {}
    n_truth = n_found = 0
    for i in range(len(scene)):
        _, truth = scene.render(i)
        keep = rng.random(len(truth.ids)) > 0.1  # 10 % missed detections
        b = truth.boxes[keep] + rng.normal(0, 1.0, (int(keep.sum()), 4)).astype(np.float32)
        out = tr.update(dets(b.tolist()))
        n_truth += len(truth.ids)
        for t in out:
            from livetrack.track.assignment import iou_matrix

            iou = iou_matrix(t.xyxy[None], truth.boxes)[0] if len(truth.ids) else np.zeros(0)
            if len(iou) and iou.max() >= 0.5:
                n_found += 1
                gt = int(truth.ids[iou.argmax()])
                pairs.setdefault(gt, {}).setdefault(t.id, 0)
                pairs[gt][t.id] += 1
    assert n_found >= 0.8 * n_truth
    # each true object is covered mostly by one track id (id purity)
    purity = sum(max(v.values()) for v in pairs.values()) / sum(sum(v.values()) for v in pairs.values())
    assert purity >= 0.9


def test_registry_entries_build_and_document_their_parameters():
    assert DEFAULT_TRACKER == "kalman" and DEFAULT_TRACKER in TRACKERS
    assert set(TRACKERS.names()) >= {"kalman", "kalman_ca", "kalman_rw", "sort"}
    for name in TRACKERS.names():
        tracker = TRACKERS.build(name, frame_size=(640, 480))
        assert isinstance(tracker, MultiTracker)
        assert TRACKERS.summary(name)
    params = TRACKERS.describe("kalman")
    assert len(params) > 15 and all(p.doc for p in params), [p.name for p in params if not p.doc]
    assert TRACKERS.build("sort").max_misses == 1
    assert TRACKERS.build("kalman_ca").motion_model == "ca"
    with pytest.raises(ConfigError):
        TRACKERS.build("kalman", no_such_parameter=1)
    with pytest.raises(ConfigError):
        TRACKERS.build("sort", no_such_parameter=1)


def _trace(tracker: MultiTracker, frames: list[Detections]) -> list:
    out = []
    for d in frames:
        tracks = tracker.update(d)
        out.append(
            (
                [
                    (t.id, t.state, t.xyxy.round(3).tolist(), t.velocity.round(4).tolist(),
                     round(t.score, 5), t.age, t.hits, t.misses, t.detection_index)
                    for t in tracks
                ],
                [(e.kind, e.frame, e.track_id, e.data["box"]) for e in tracker.last_events],
            )
        )
    return out


def _bouncing(n: int = 12, frames: int = 150, seed: int = 0) -> list[Detections]:
    rng = np.random.default_rng(seed)
    p = rng.uniform([0, 0], [600, 440], (n, 2))
    v = rng.normal(0, 4, (n, 2))
    wh = rng.uniform(20, 90, (n, 2))
    out = []
    for _ in range(frames):
        p = p + v
        v[(p[:, 0] < 0) | (p[:, 0] > 600), 0] *= -1
        v[(p[:, 1] < 0) | (p[:, 1] > 440), 1] *= -1
        keep = rng.random(n) > 0.15
        b = np.concatenate([p - wh / 2, p + wh / 2], axis=1)[keep] + rng.normal(0, 2, (int(keep.sum()), 4))
        out.append(dets(b.tolist(), rng.uniform(0.5, 1.0, len(b)).tolist()))
    return out


@pytest.mark.parametrize(
    "kwargs",
    [
        {},
        dict(cost="iou", max_cost=0.8, high_score=0.5, new_track_score=0.5),
        dict(motion_model="ca", min_hits=3, lock_window=5, report_tentative=True),
        dict(size_scaled=False, process_noise=1.0, measurement_noise=(2.0, 4.0), output_box="detection"),
    ],
)
def test_numba_and_numpy_backends_give_the_same_tracks(kwargs):
    pytest.importorskip("numba")
    frames = _bouncing()
    a = MultiTracker(frame_size=(600, 440), backend="numpy", **kwargs)
    b = MultiTracker(frame_size=(600, 440), backend="numba", **kwargs)
    assert (a.backend, b.backend) == ("numpy", "numba")
    ta, tb = _trace(a, frames), _trace(b, frames)
    assert sum(len(t) for t, _ in ta) > 500 and sum(len(e) for _, e in ta) > 20
    assert ta == tb


@pytest.mark.parametrize("seq", ["TUD-Campus", "KITTI-17"])
def test_backends_agree_on_mot15(shared_data, seq):
    pytest.importorskip("numba")
    from livetrack.io.mot import MOT15_SEQINFO, read_mot_detections

    path = shared_data / "mot" / "mot15" / seq / "det" / "det.txt"
    if not path.is_file():
        pytest.skip(f"{path} not found")
    w, h, n = MOT15_SEQINFO[seq]
    d = read_mot_detections(path)
    frames = [d.get(f, Detections.empty()) for f in range(1, n + 1)]
    a = _trace(MultiTracker(frame_size=(w, h), backend="numpy"), frames)
    b = _trace(MultiTracker(frame_size=(w, h), backend="numba"), frames)
    assert a == b


def test_backend_choice():
    with pytest.raises(ConfigError, match="backend"):
        MultiTracker(backend="cuda")
    assert MultiTracker(cost="mahalanobis").backend == "numpy"  # auto falls back
    assert MultiTracker(backend="numpy").backend == "numpy"
    with pytest.raises(ConfigError, match="backend='numba'"):
        MultiTracker(backend="numba", gating=0.99)
