"""Batched Kalman filter: motion models against closed forms, convergence, batch == loop."""

from __future__ import annotations

import numpy as np
import pytest
from scipy.linalg import expm

from livetrack.errors import ConfigError
from livetrack.track.kalman import (
    MOTION_MODELS,
    BatchKalman,
    process_noise_1d,
    transition_1d,
    xyxy_to_z,
    z_to_xyxy,
)

CONTINUOUS = ("rw", "rw_velocity", "rw_acceleration", "rw_va")


def _van_loan(model: str, dt: float) -> np.ndarray:
    """Discretised continuous white-noise covariance by Van Loan's matrix exponential."""
    k = MOTION_MODELS[model]
    A = np.eye(k, k, 1)  # d/dt of each derivative is the next one
    L = np.zeros((k, k))
    if model == "rw_va":
        L[1, 1] = L[2, 2] = 1.0  # white acceleration and white jerk
    else:
        L[k - 1, k - 1] = 1.0  # white noise on the highest derivative
    M = np.zeros((2 * k, 2 * k))
    M[:k, :k] = -A
    M[:k, k:] = L @ L.T
    M[k:, k:] = A.T
    E = expm(M * dt)
    phi = E[k:, k:].T
    return phi @ E[:k, k:]


@pytest.mark.parametrize("model", list(MOTION_MODELS))
@pytest.mark.parametrize("dt", [0.5, 1.0, 2.0])
def test_transition_is_taylor_and_q_is_symmetric_psd(model, dt):
    F = transition_1d(model, dt)
    k = MOTION_MODELS[model]
    assert F.shape == (k, k)
    assert np.allclose(F, expm(np.eye(k, k, 1) * dt))
    Q = process_noise_1d(model, dt, q=2.0)
    assert np.allclose(Q, Q.T)
    assert np.linalg.eigvalsh(Q).min() > -1e-12


@pytest.mark.parametrize("model", CONTINUOUS)
@pytest.mark.parametrize("dt", [0.5, 1.0, 3.0])
def test_continuous_models_match_van_loan(model, dt):
    assert np.allclose(process_noise_1d(model, dt), _van_loan(model, dt), atol=1e-10)


@pytest.mark.parametrize("dt", [0.5, 2.0])
def test_discrete_models_closed_forms(dt):
    cv = process_noise_1d("cv", dt, q=3.0)
    assert np.allclose(cv, 3.0 * np.array([[dt**4 / 4, dt**3 / 2], [dt**3 / 2, dt**2]]))
    ca = process_noise_1d("ca", dt)
    g = np.array([dt**2 / 2, dt, 1.0])
    assert np.allclose(ca, np.outer(g, g))
    assert np.linalg.matrix_rank(ca) == 1  # one noise per step drives all three states
    rwv = process_noise_1d("rw_velocity", dt)
    assert np.allclose(rwv, [[dt**3 / 3, dt**2 / 2], [dt**2 / 2, dt]])


def test_unknown_model_and_bad_numbers_raise():
    with pytest.raises(ConfigError, match="motion model"):
        transition_1d("jerk")
    with pytest.raises(ConfigError, match="dt"):
        BatchKalman("cv", dt=0)
    with pytest.raises(ConfigError, match="measurement_noise"):
        BatchKalman("cv", measurement_noise=0.0)
    with pytest.raises(ConfigError, match="process_noise"):
        BatchKalman("cv", process_noise=(0.1, 0.2, 0.3))
    with pytest.raises(ConfigError, match="size"):
        BatchKalman("cv", size="xywh")


def test_box_conversions_roundtrip():
    b = np.array([[10.0, 20.0, 50.0, 120.0], [0.0, 0.0, 4.0, 2.0]])
    for size in ("wh", "area_aspect"):
        assert np.allclose(z_to_xyxy(xyxy_to_z(b, size), size), b)
    z = xyxy_to_z(b, "area_aspect")
    assert np.allclose(z[0], [30.0, 70.0, 4000.0, 0.4])


def _track_constant_velocity(model: str, n: int = 40, seed: int = 0):
    rng = np.random.default_rng(seed)
    kf = BatchKalman(model, measurement_noise=(0.05, 0.1), process_noise=(0.01, 0.01))
    v = np.array([3.0, -1.5])
    start = np.array([[100.0, 200.0, 40.0, 80.0]])
    kf.initiate(start)
    for t in range(1, n):
        kf.predict()
        z = start.copy()
        z[0, :2] += v * t
        z[0, :2] += rng.normal(0, 1.0, 2)
        kf.update(np.array([0]), z)
    return kf, v


def test_constant_velocity_target_converges():
    kf, v = _track_constant_velocity("cv")
    assert np.allclose(kf.x[0, 4:6], v, atol=0.3)
    assert np.allclose(kf.x[0, 6:8], 0.0, atol=0.1)  # size rates stay ~0
    # the posterior position std shrank below the measurement noise (2 px at sqrt(wh)=56.6 * .05 = 2.8)
    assert np.sqrt(kf.P[0, 0, 0]) < 2.8


def test_random_walk_model_lags_a_moving_target():
    cv, v = _track_constant_velocity("cv")
    rw, _ = _track_constant_velocity("rw")
    truth = np.array([100.0, 200.0]) + v * 39
    assert np.abs(cv.x[0, :2] - truth).max() < np.abs(rw.x[0, :2] - truth).max()


def test_constant_acceleration_tracks_acceleration():
    rng = np.random.default_rng(1)
    a = np.array([0.4, -0.2])
    filters = {m: BatchKalman(m, process_noise=(0.002, 0.002)) for m in ("ca", "cv")}
    start = np.array([[300.0, 300.0, 50.0, 100.0]])
    errors = {m: [] for m in filters}
    for m, kf in filters.items():
        kf.initiate(start)
        for t in range(1, 40):
            kf.predict()
            true = start[0, :2] + 0.5 * a * t * t
            if t > 20:
                errors[m].append(np.abs(kf.x[0, :2] - true).max())  # prediction error
            z = start.copy()
            z[0, :2] = true + rng.normal(0, 0.5, 2)
            kf.update(np.array([0]), z)
    ca = filters["ca"]
    assert np.allclose(ca.x[0, 8:10], a, atol=0.05)
    assert np.allclose(ca.x[0, 4:6], a * 39, rtol=0.05)
    assert np.mean(errors["ca"]) < 0.3 * np.mean(errors["cv"])


def _textbook_update(x, P, F, Q, R, z, H):
    """One predict + update of a single filter with the general matrix formulas."""
    x = F @ x
    P = F @ P @ F.T + Q
    if z is None:
        return x, P
    S = H @ P @ H.T + R
    K = P @ H.T @ np.linalg.inv(S)
    x = x + K @ (z - H @ x)
    P = (np.eye(len(x)) - K @ H) @ P
    return x, P


@pytest.mark.parametrize("model", ["cv", "ca", "rw_va"])
@pytest.mark.parametrize("size", ["wh", "area_aspect"])
def test_batched_filter_equals_per_track_textbook_filter(model, size):
    rng = np.random.default_rng(7)
    kf = BatchKalman(model, process_noise=(0.03, 0.01), measurement_noise=(0.05, 0.1), size=size)
    boxes = rng.uniform(10, 300, (6, 2))
    boxes = np.concatenate([boxes, boxes + rng.uniform(20, 80, (6, 2))], axis=1)
    z0 = xyxy_to_z(boxes, size)
    kf.initiate(z0)
    xs = [kf.x[i].copy() for i in range(6)]
    Ps = [kf.P[i].copy() for i in range(6)]
    n = kf.n
    H = np.eye(4, n)
    for _ in range(15):
        # reference, one track at a time, with the full matrices
        Fq = kf.F
        for i in range(6):
            xp = Fq @ xs[i]
            sc = kf._scale(xp[None, :4])[0]
            sv = np.tile(sc, kf.k)
            Q = kf._q_pattern * np.outer(sv, sv)
            xs[i], Ps[i] = _textbook_update(xs[i], Ps[i], Fq, Q, None, None, H)
        kf.predict()
        idx = np.flatnonzero(rng.random(6) < 0.6)
        z = z0[idx] + rng.normal(0, 2.0, (len(idx), 4)) * [1, 1, 1, 0.01 if size != "wh" else 1]
        for j, i in enumerate(idx):
            R = np.diag(kf.measurement_std(xs[i][None, :4])[0] ** 2)
            S = H @ Ps[i] @ H.T + R
            K = Ps[i] @ H.T @ np.linalg.inv(S)
            xs[i] = xs[i] + K @ (z[j] - H @ xs[i])
            Ps[i] = (np.eye(n) - K @ H) @ Ps[i]
        kf.update(idx, z)
        assert np.allclose(kf.x, np.array(xs), rtol=1e-9, atol=1e-9)
        assert np.allclose(kf.P, np.array(Ps), rtol=1e-9, atol=1e-9)
    # covariances stay symmetric positive definite
    assert np.allclose(kf.P, np.swapaxes(kf.P, 1, 2), atol=1e-9)
    assert np.linalg.eigvalsh(kf.P).min() > 0


def test_innovation_covariance_is_diagonal_and_matches_project():
    kf = BatchKalman("cv")
    kf.initiate(np.array([[10.0, 10.0, 20.0, 40.0], [50.0, 60.0, 10.0, 30.0]]))
    for _ in range(3):
        kf.predict()
        kf.update(np.array([1]), np.array([[52.0, 61.0, 11.0, 30.0]]))
    _, S = kf.project()
    off = S - np.einsum("nii->ni", S)[:, :, None] * np.eye(4)
    assert np.abs(off).max() == 0.0
    assert np.allclose(kf.innovation_var(), np.einsum("nii->ni", S))


def test_dt_scales_prediction_and_noise():
    a = BatchKalman("cv", dt=2.0)
    b = BatchKalman("cv", dt=1.0)
    for kf in (a, b):
        kf.initiate(np.array([[0.0, 0.0, 10.0, 10.0]]))
        kf.x[0, 4] = 1.5
    a.predict()
    b.predict()
    b.predict()
    assert np.allclose(a.x, b.x)  # same mean after the same time
    assert a.P[0, 0, 0] > 0 and not np.allclose(a.P, b.P)  # one coarse step != two fine ones


def test_keep_and_empty_filter():
    kf = BatchKalman("ca")
    kf.predict()  # no tracks: no-op
    kf.update(np.zeros(0, np.intp), np.zeros((0, 4)))
    kf.initiate(np.array([[0.0, 0.0, 5.0, 5.0], [9.0, 9.0, 5.0, 5.0]]))
    kf.keep(np.array([False, True]))
    assert len(kf) == 1 and kf.x[0, 0] == 9.0 and kf.P.shape == (1, 12, 12)
