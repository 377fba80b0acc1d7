"""Tests of livetrack.liveness.cues on synthetic scenes with exact geometry.

A textured plane moved by exact homographies (cv2.warpPerspective) stands for a
photo or a screen; a textured ellipsoid (depth 0.6 of its radius, about a face's
nose-to-cheek relief over its half-width) ray-cast through a pinhole camera
(cv2.remap) stands for a 3-D face.  Both turn about the vertical axis, scale
and translate in the same way.
"""

from __future__ import annotations

import math

import cv2
import numpy as np
import pytest

from livetrack.errors import ConfigError
from livetrack.liveness.cues import (
    CueSummary,
    FusionParams,
    TrackCues,
    count_blinks,
    frame_variation,
    fuse,
    homography_residual,
    planar_flow,
)

SIZE = 256  # image side
F = 500.0  # focal length in pixels
Z0 = 500.0  # object distance (world units: 1 unit ~ 1 pixel at Z0)
RADIUS = 100.0  # ellipsoid half-width; the plane is textured over the same extent
DEPTH = 0.6  # ellipsoid depth semi-axis / RADIUS
TEX = 320  # texture side (texture pixel = 1 world unit)
NOISE = 2.0  # grey-level sensor noise
HALF = 80.0  # half side of the face box at Z0 (a face box covers most of the head's width)


def _texture(seed: int = 0) -> np.ndarray:
    rng = np.random.default_rng(seed)
    t = cv2.GaussianBlur(rng.uniform(0, 255, (TEX, TEX)).astype(np.float32), (0, 0), 2.0)
    t = (t - t.min()) / (t.max() - t.min()) * 255.0
    return t.astype(np.float32)


def _rot_y(theta: float) -> np.ndarray:
    c, s = math.cos(theta), math.sin(theta)
    return np.array([[c, 0.0, s], [0.0, 1.0, 0.0], [-s, 0.0, c]])


def _pose(t: int, rate: float) -> tuple[np.ndarray, np.ndarray]:
    """Rotation about the vertical axis by ``rate`` rad per frame, drift right and closer."""
    rot = _rot_y(-0.15 + rate * t)
    centre = np.array([1.0 * t, 0.5 * t, Z0 - 3.0 * t])
    return rot, centre


def _noisy(img: np.ndarray, rng: np.random.Generator) -> np.ndarray:
    return np.clip(img + rng.normal(0.0, NOISE, img.shape), 0, 255).astype(np.uint8)


def render_plane(tex: np.ndarray, rot: np.ndarray, centre: np.ndarray) -> np.ndarray:
    """The texture on the plane z_obj = 0, posed by (rot, centre), through the pinhole."""
    k = np.array([[F, 0, SIZE / 2], [0, F, SIZE / 2], [0, 0, 1.0]])
    a = np.array([[1.0, 0, -TEX / 2], [0, 1.0, -TEX / 2], [0, 0, 1.0]])
    h = k @ np.column_stack([rot[:, 0], rot[:, 1], centre]) @ a
    return cv2.warpPerspective(tex, h, (SIZE, SIZE), flags=cv2.INTER_LINEAR,
                               borderMode=cv2.BORDER_REFLECT)


def render_ellipsoid(tex: np.ndarray, rot: np.ndarray, centre: np.ndarray) -> np.ndarray:
    """Ray-cast the ellipsoid x^2 + y^2 + (z / DEPTH)^2 = RADIUS^2 (texture painted along z)."""
    ys, xs = np.mgrid[0:SIZE, 0:SIZE].astype(np.float64)
    d = np.stack([(xs - SIZE / 2) / F, (ys - SIZE / 2) / F, np.ones_like(xs)], axis=-1)
    scale = np.array([1.0, 1.0, 1.0 / DEPTH])
    dd = (d @ rot) * scale  # rot^T d per pixel, z squashed to a sphere
    oo = (rot.T @ centre) * scale
    a = np.sum(dd * dd, axis=-1)
    b = dd @ oo
    c = oo @ oo - RADIUS**2
    disc = b * b - a * c
    hit = disc > 0
    s = (b - np.sqrt(np.where(hit, disc, 0.0))) / a
    p = s[..., None] * (d @ rot) - rot.T @ centre  # object-frame point
    mx = np.where(hit, p[..., 0] + TEX / 2, -1e4).astype(np.float32)
    my = np.where(hit, p[..., 1] + TEX / 2, -1e4).astype(np.float32)
    return cv2.remap(tex, mx, my, cv2.INTER_LINEAR, borderMode=cv2.BORDER_CONSTANT,
                     borderValue=0)


def sequence(kind: str, n: int, rate: float = 0.035, seed: int = 0) -> list[np.ndarray]:
    """``n`` noisy uint8 frames of the plane or the ellipsoid turning at ``rate`` rad/frame."""
    tex = _texture(seed)
    rng = np.random.default_rng(seed + 1)
    render = render_plane if kind == "plane" else render_ellipsoid
    return [_noisy(render(tex, *_pose(t, rate)), rng) for t in range(n)]


def box_at(t: int) -> np.ndarray:
    """The face box following the projected centre of the pose at frame ``t``."""
    _, centre = _pose(t, 0.0)
    cx = SIZE / 2 + F * centre[0] / centre[2]
    cy = SIZE / 2 + F * centre[1] / centre[2]
    half = HALF * Z0 / centre[2]
    return np.array([cx - half, cy - half, cx + half, cy + half])


def _residuals(frames: list[np.ndarray]) -> np.ndarray:
    return np.array([homography_residual(frames[t], frames[t + 1], box_at(t))[0]
                     for t in range(len(frames) - 1)])


# ---------------------------------------------------------------- planarity
def test_plane_flow_is_explained_by_a_homography_and_an_ellipsoid_is_not():
    # Measured (noise 2, 2 deg/frame): plane 1.1e-4 (0.026 px, the tracking noise),
    # ellipsoid 2.2e-3 (parallax), i.e. about 19x.
    plane = _residuals(sequence("plane", 6))
    bump = _residuals(sequence("ellipsoid", 6))
    assert np.all(np.isfinite(plane)) and np.all(np.isfinite(bump))
    assert plane.max() < 4e-4
    assert bump.min() > 1e-3
    assert np.median(bump) > 8.0 * np.median(plane)


def test_planar_flow_reports_points_motion_and_scale_free_residual():
    frames = sequence("plane", 2)
    r = planar_flow(frames[0], frames[1], box_at(0))
    assert r.n_points >= 60
    assert 0.8 < r.flow < 3.0  # the pose drifts about 1.2 px per frame
    assert r.diagonal == pytest.approx(math.hypot(2 * HALF, 2 * HALF))
    assert r.residual * r.diagonal < 0.1  # pixels
    # the same scene at twice the size: the same residual in box-diagonal units (noise aside)
    big = [cv2.resize(f, None, fx=2, fy=2, interpolation=cv2.INTER_LINEAR) for f in frames]
    r2 = planar_flow(big[0], big[1], box_at(0) * 2)
    assert r2.residual < 4e-4


def test_no_motion_gives_no_parallax_and_no_flow():
    tex = _texture(0)
    img = render_ellipsoid(tex, *_pose(0, 0.0))
    rng = np.random.default_rng(5)
    r = planar_flow(_noisy(img, rng), _noisy(img, rng), box_at(0))
    assert r.flow < 0.1
    assert r.residual < 4e-4  # a still face is as planar as a photo: hence the motion gate


def test_textureless_box_gives_nan():
    flat = np.full((120, 120), 128, np.uint8)
    res, n = homography_residual(flat, flat, np.array([20, 20, 100, 100]))
    assert math.isnan(res) and n < 8


def test_bad_inputs_raise_config_error():
    a = np.zeros((50, 50), np.uint8)
    with pytest.raises(ConfigError):
        homography_residual(a, np.zeros((40, 50), np.uint8), np.array([0, 0, 10, 10]))
    with pytest.raises(ConfigError):
        homography_residual(a, a, np.array([0, 0, np.nan, 10]))
    with pytest.raises(ConfigError):
        homography_residual(a.astype(np.float32), a, np.array([0, 0, 10, 10]))


# ---------------------------------------------------------------- variation
def test_frame_variation_still_vs_moving():
    tex = _texture(1)
    img = render_plane(tex, *_pose(0, 0.0))
    crop = (slice(60, 200), slice(60, 200))
    assert frame_variation(img.astype(np.uint8)[crop], img.astype(np.uint8)[crop]) == 0.0
    rng = np.random.default_rng(2)
    still = frame_variation(_noisy(img, rng)[crop], _noisy(img, rng)[crop])
    moved = render_plane(tex, *_pose(1, 0.0))  # 1.2 px drift
    moving = frame_variation(_noisy(img, rng)[crop], _noisy(moved, rng)[crop])
    assert still < 0.06  # measured 0.046: sensor noise only
    assert moving > 4 * still
    # a global gain/offset change is no variation
    brighter = np.clip(img * 0.8 + 30, 0, 255).astype(np.uint8)
    assert frame_variation(img.astype(np.uint8)[crop], brighter[crop]) < 0.02


def test_frame_variation_accepts_bgr_and_different_sizes():
    rng = np.random.default_rng(0)
    g = cv2.GaussianBlur(rng.integers(0, 256, (80, 60), dtype=np.uint8), (0, 0), 2)
    bgr = cv2.cvtColor(g, cv2.COLOR_GRAY2BGR)
    assert frame_variation(bgr, cv2.resize(g, (90, 120))) < 0.05
    with pytest.raises(ConfigError):
        frame_variation(g, g, size=1)


# ---------------------------------------------------------------- blinks
BLINK = np.array([0.24, 0.14, 0.09, 0.12, 0.22])  # a 5-frame (0.33 s) closure at 15 fps


def _ear(n_blinks: int, seed: int, n: int = 150) -> np.ndarray:
    rng = np.random.default_rng(seed)
    ear = 0.30 + rng.normal(0.0, 0.01, n)
    for k in range(n_blinks):
        start = 20 + k * 40 + int(rng.integers(0, 8))
        ear[start:start + BLINK.size] = BLINK * (1 + rng.normal(0, 0.05, BLINK.size))
    return ear


@pytest.mark.parametrize("n_blinks", [0, 1, 3])
@pytest.mark.parametrize("seed", range(4))
def test_count_blinks_exact(n_blinks, seed):
    assert count_blinks(_ear(n_blinks, seed), fps=15.0) == n_blinks


def test_slow_drift_long_closure_and_cut_dips_are_not_blinks():
    rng = np.random.default_rng(7)
    t = np.arange(150)
    drift = 0.32 - 0.12 * t / 150 + rng.normal(0, 0.01, 150)  # slow fall by 40%
    assert count_blinks(drift, fps=15.0) == 0
    slow_dip = 0.3 * (1 - 0.35 * np.exp(-0.5 * ((t - 75) / 15.0) ** 2))  # 2 s dip
    assert count_blinks(slow_dip, fps=15.0) == 0
    closed = np.full(150, 0.3)
    closed[60:75] = 0.1  # eyes closed for 1 s
    assert count_blinks(closed, fps=15.0) == 0
    cut = np.full(60, 0.3)
    cut[:3] = 0.1  # started before the series
    cut[-2:] = 0.1  # not reopened yet
    assert count_blinks(cut, fps=15.0) == 0
    gap = _ear(1, 0)
    i = int(np.flatnonzero(gap < 0.2)[0])
    gap[i + 4:i + 6] = np.nan  # landmarks lost before the eye was seen to reopen
    assert count_blinks(gap, fps=15.0) == 0
    assert count_blinks(np.full(5, np.nan), fps=15.0) == 0


def test_count_blinks_rejects_bad_parameters():
    with pytest.raises(ConfigError):
        count_blinks(np.ones(10), fps=0.0)
    with pytest.raises(ConfigError):
        count_blinks(np.ones(10), fps=15.0, drop=1.5)


# ---------------------------------------------------------------- accumulator
def _track(kind: str, n: int, rate: float, window: int = 45, ear=None) -> TrackCues:
    cues = TrackCues(window=window, fps=15.0)
    for t, frame in enumerate(sequence(kind, n, rate=rate)):
        cues.update(frame, box_at(t), None if ear is None else float(ear[t]))
    return cues


def test_track_cues_accumulates_and_is_bounded():
    cues = _track("plane", 5, 0.035)
    s = cues.summary()
    assert s.frames == 5 and len(cues) == 5
    assert s.moving_frames == 4  # the first frame has no predecessor
    assert math.isnan(cues.values()["residual"][0])
    assert s.ear_frames == 0 and s.blinks == 0
    assert s.planarity < 4e-4 and 0.8 < s.flow < 3.0
    ear = _ear(0, 0, n=30)
    bounded = _track("plane", 30, 0.035, window=20, ear=ear)
    assert len(bounded) == 20 and bounded.summary().frames == 20
    assert all(v.size == 20 for v in bounded.values().values())
    assert bounded.summary().ear_frames == 20
    bounded.reset()
    assert len(bounded) == 0 and bounded.summary().frames == 0


def test_track_cues_still_face_is_not_moving_and_box_changes_are_handled():
    tex = _texture(0)
    img = render_ellipsoid(tex, *_pose(0, 0.0))
    rng = np.random.default_rng(0)
    cues = TrackCues(window=10)
    for k in range(8):  # still scene, jittering box of changing size
        box = box_at(0) + np.array([k % 3, -(k % 2), 2 * (k % 4), k % 3], float)
        cues.update(cv2.cvtColor(_noisy(img, rng), cv2.COLOR_GRAY2BGR), box)
    s = cues.summary()
    assert s.moving_frames == 0 and math.isnan(s.planarity)
    assert s.variation < 0.06  # noise only: the crops are cut at the same box
    with pytest.raises(ConfigError):
        TrackCues(window=1)


def test_track_cues_counts_blinks_in_the_window():
    ear = _ear(3, 1)
    cues = TrackCues(window=150)
    frame = np.zeros((64, 64), np.uint8)
    for e in ear:
        cues.update(frame, np.array([10, 10, 50, 50]), e)
    assert cues.summary().blinks == 3


def _ellipsoid_over_background(n: int, rate: float, seed: int = 0) -> list[np.ndarray]:
    """The turning ellipsoid in front of a static textured wall (a head in a room)."""
    tex, wall = _texture(seed), _texture(seed + 7)[:SIZE, :SIZE]
    rng = np.random.default_rng(seed + 1)
    frames = []
    for t in range(n):
        pose = _pose(t, rate)
        face = render_ellipsoid(tex, *pose)
        hit = render_ellipsoid(np.full_like(tex, 255.0), *pose) > 0
        frames.append(_noisy(np.where(hit, face, wall), rng))
    return frames


def _jpeg(frames: list[np.ndarray], quality: int = 70) -> list[np.ndarray]:
    return [cv2.imdecode(cv2.imencode(".jpg", f, [cv2.IMWRITE_JPEG_QUALITY, quality])[1], 0)
            for f in frames]


@pytest.mark.parametrize("rate", [0.01, 0.035])
def test_parallax_of_context_separates_a_photo_from_a_head_in_a_room(rate):
    plane = _jpeg(sequence("plane", 8, rate=rate))
    head = _jpeg(_ellipsoid_over_background(8, rate))

    def median_parallax(frames):
        return float(np.median([planar_flow(frames[t], frames[t + 1], box_at(t), expand=0.6,
                                            search=0.9).parallax for t in range(7)]))

    flat, deep = median_parallax(plane), median_parallax(head)
    # measured over 7 frame pairs: plane 0.024-0.029, head 0.29-0.46 (noise 2, JPEG 70)
    assert flat < 0.06 and deep > 0.25
    threshold = FusionParams().parallax_threshold
    assert flat < threshold / 2 and deep > 1.25 * threshold


def test_track_cues_parallax_needs_motion():
    cues = TrackCues(window=20)
    head = _ellipsoid_over_background(8, 0.035)
    for t, frame in enumerate(head):
        cues.update(frame, box_at(t))
    s = cues.summary()
    assert s.parallax_frames >= 5 and s.parallax > FusionParams().parallax_threshold
    still = TrackCues(window=20, min_parallax_flow=50.0)  # nothing moves 50 px
    for t, frame in enumerate(head):
        still.update(frame, box_at(t))
    assert still.summary().parallax_frames == 0 and math.isnan(still.summary().parallax)


# ---------------------------------------------------------------- fusion
def test_fuse_parallax_term_is_bounded_and_signed():
    p = FusionParams()
    base = dict(frames=30, planarity=math.nan, moving_frames=0, variation=0.2, blinks=0,
                ear_frames=0)
    flat = fuse([], CueSummary(**base, parallax=0.03, parallax_frames=20))
    deep = fuse([], CueSummary(**base, parallax=0.6, parallax_frames=20))
    few = fuse([], CueSummary(**base, parallax=0.6, parallax_frames=p.min_parallax_frames - 1))
    assert flat.label == "fake" and -p.parallax_weight <= flat.breakdown["parallax"] < -2.0
    assert deep.label == "real" and 2.0 < deep.breakdown["parallax"] <= p.parallax_weight
    assert few.breakdown["parallax"] == 0.0


def test_fuse_planar_track_is_fake_and_3d_track_is_real():
    plane = _track("plane", 12, 0.07).summary()
    bump = _track("ellipsoid", 12, 0.07).summary()
    assert plane.moving_frames >= 10 and bump.moving_frames >= 10
    w = FusionParams().planarity_weight
    d = fuse([0.2] * 12, plane)
    assert d.label == "fake" and d.breakdown["planarity"] < -0.75 * w
    d = fuse([0.8] * 12, bump)
    assert d.label == "real" and d.breakdown["planarity"] > 0.5 * w
    # the motion cue overrides a mildly wrong classifier both ways
    assert fuse([0.6] * 12, plane).label == "fake"
    assert fuse([0.4] * 12, bump).label == "real"
    assert 0.0 <= d.score <= 1.0
    assert d.breakdown["total"] == pytest.approx(sum(
        v for k, v in d.breakdown.items() if k != "total"))


def test_fuse_unknown_and_cue_rules():
    few = CueSummary(frames=5, planarity=1e-4, moving_frames=4, variation=0.2, blinks=0,
                     ear_frames=0)
    assert fuse([0.9] * 5, few).label == "unknown"
    nothing = CueSummary(frames=30, planarity=math.nan, moving_frames=0, variation=math.nan,
                         blinks=0, ear_frames=0)
    assert fuse([], nothing).label == "unknown"
    assert fuse([0.7], nothing).label == "real"
    # too few moving frames: planarity is ignored
    still = CueSummary(frames=30, planarity=1e-5, moving_frames=2, variation=0.2, blinks=0,
                       ear_frames=30)
    assert fuse([0.5], still).breakdown["planarity"] == 0.0
    # a still photo (variation at the noise level) is fake evidence; a moving face is neutral
    photo = CueSummary(frames=30, planarity=math.nan, moving_frames=0, variation=0.005,
                       blinks=0, ear_frames=30)
    assert fuse([0.6], photo).label == "fake"
    assert abs(fuse([0.6], still).breakdown["variation"]) < 0.01
    # a blink is mild real evidence, bounded by its weight
    blink = CueSummary(frames=30, planarity=math.nan, moving_frames=0, variation=0.2, blinks=2,
                       ear_frames=30)
    p = FusionParams()
    assert fuse([0.5], blink).breakdown["blinks"] == p.blink_weight
    assert fuse([0.2], blink).label == "fake"
