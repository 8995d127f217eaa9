"""J⁻ᵀ mapping, causal SMA, metrics, preprocessing."""

from __future__ import annotations

import numpy as np
import pytest

from forceest.core.filters import StreamingSMA, sma, sma_delay
from forceest.core.forces import to_sensor_frame, wrench_from_residual
from forceest.core.metrics import block_starts, bootstrap_mean_square, force_range, pct_of_range, rmse
from forceest.data import preprocess, schema
from helpers import synthetic


def test_inverse_transpose_jacobian_recovers_a_known_force(si):
    rng = np.random.default_rng(0)
    qs = [np.array([0.2, -0.1, 0.15, 0.3, 0.2, -0.1]) + rng.normal(0, 0.05, 6) for _ in range(5)]
    J = np.stack([si.spatial_jacobian(q) for q in qs])
    wrench = rng.normal(0, 10, (5, 6))
    tau = np.einsum("nji,nj->ni", J, wrench)  # τ = Jᵀ w
    np.testing.assert_allclose(wrench_from_residual(tau, J), wrench, atol=1e-8)


def test_tip_force_from_tip_torque_equals_the_applied_force(si):
    q = np.array([0.3, 0.2, 0.1, 0.0, 0.4, -0.3])
    force = np.array([5.0, -12.0, 20.0])
    tau = si.tip_jacobian(q)[:3].T @ force  # a pure force at the tip
    w = wrench_from_residual(tau[None], si.spatial_jacobian(q)[None])[0]
    np.testing.assert_allclose(w[:3], force, atol=1e-8)


def test_damped_least_squares_handles_a_singular_jacobian():
    J = np.eye(6)
    J[5, 5] = 0.0  # singular
    w = wrench_from_residual(np.ones((1, 6)), J[None], damping=1e-4, cond_threshold=1e3)
    assert np.all(np.isfinite(w))
    np.testing.assert_allclose(w[0, :5], 1.0, rtol=1e-3)


def test_wrong_jacobian_shape_is_named():
    with pytest.raises(ValueError, match="jacobian"):
        wrench_from_residual(np.ones((3, 6)), np.ones((3, 5, 6)))


def test_sensor_frame_rotation():
    pose = np.eye(4)
    pose[:3, :3] = [[0, -1, 0], [1, 0, 0], [0, 0, 1]]  # sensor x = base y
    np.testing.assert_allclose(to_sensor_frame(np.array([[0.0, 2.0, 3.0]]), pose), [[2.0, 0.0, 3.0]])


def test_sma_is_a_causal_trailing_mean_within_episodes():
    rng = np.random.default_rng(1)
    x = rng.normal(size=(50, 3))
    eps = np.repeat([0, 1], 25)
    y = sma(x, 5, eps)
    for i in range(50):
        start = 25 if i >= 25 else 0
        np.testing.assert_allclose(y[i], x[max(start, i - 4):i + 1].mean(axis=0))
    x2 = x.copy()
    x2[30:] += 100
    np.testing.assert_array_equal(sma(x2, 5, eps)[:30], y[:30])  # the future never leaks back
    s = StreamingSMA(5, 3)
    np.testing.assert_allclose(np.array([s.step(v) for v in x[:25]]), y[:25], atol=1e-12)
    assert sma_delay(30, 200.0) == pytest.approx(0.0725)


def test_metrics_shape_and_values():
    truth = np.array([[0.0, 0, 0], [10, 5, 2], [0, 0, 0], [10, 5, 2]])
    est = truth + np.array([1.0, -2.0, 0.5])
    np.testing.assert_allclose(rmse(est, truth), [1.0, 2.0, 0.5])
    np.testing.assert_allclose(force_range(truth), [10, 5, 2])
    np.testing.assert_allclose(pct_of_range(rmse(est, truth), force_range(truth)), [10, 40, 25])
    rng = np.random.default_rng(2)
    t = rng.normal(size=(2000, 3))
    e = t + rng.normal(0, 1.0, size=(2000, 3))
    boots = np.sqrt(bootstrap_mean_square((e - t) ** 2, block_starts(len(t), 50, 200, 0), 50))  # the claims' bootstrap
    lo, hi = np.quantile(boots, [0.025, 0.975], axis=0)
    r = rmse(e, t)
    assert np.all(lo < r) and np.all(r < hi) and np.all(hi - lo < 0.2)


def test_resample_is_causal_and_keeps_streams_aligned():
    rec = synthetic(3000, rate=1000.0, seed=3)
    out = preprocess.resample(rec, 200.0)
    assert out.rate_hz == 200.0 and len(out.frame) == 600
    f = rec.frame.copy()
    f.loc[2000:, schema.TAU] += 0.2  # a step well inside every drive's range
    changed = preprocess.resample(schema.Recording(f, rec.meta), 200.0)
    before = out.frame["t"] < f["t"].iloc[2000] - 1e-9
    np.testing.assert_allclose(changed.frame.loc[before, schema.TAU], out.frame.loc[before, schema.TAU])
    # a 2 Hz tone passes with the filter's small causal delay, equal on every column
    lag = np.argmax(np.correlate(out.frame["q1"] - out.frame["q1"].mean(),
                                 np.interp(out.frame["t"], rec.frame["t"], rec.frame["q1"])
                                 - out.frame["q1"].mean(), "full")) - (len(out.frame) - 1)
    assert 0 <= lag <= 2


def test_resample_refuses_upsampling():
    with pytest.raises(schema.RecordingError, match="rate_hz"):
        preprocess.resample(synthetic(100, rate=200.0), 1000.0)


def test_split_is_contiguous_and_window_aligned():
    rec = synthetic(12000, seed=4, episodes=4)
    parts = preprocess.split(rec, (0.8, 0.1, 0.1), window=1000)
    t_tr, t_va, t_te = (p.frame["t"] for p in (parts.train, parts.val, parts.test))
    assert t_tr.max() < t_va.min() and t_va.max() < t_te.min()
    assert len(t_tr) + len(t_va) + len(t_te) == 12000
    start_in_episode = rec.frame.groupby("episode").cumcount().to_numpy()
    for cut in (len(t_tr), len(t_tr) + len(t_va)):
        assert start_in_episode[cut] % 1000 == 0
    X, Y = preprocess.windows(parts.train, 1000)
    assert X.shape[1:] == (1000, 12) and Y.shape[1:] == (1000, 6)


def test_split_needs_enough_data():
    with pytest.raises(schema.RecordingError, match="window"):
        preprocess.split(synthetic(1000), window=1000)
