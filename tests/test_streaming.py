"""The online estimator equals the batch path."""

from __future__ import annotations

import numpy as np
import pytest

from forceest.core.forces import tip_forces
from forceest.core.streaming import ForceEstimator
from forceest.data import schema
from forceest.estimators import LSTMEstimator
from helpers import synthetic


def test_streaming_equals_batch_to_1e_5(si):
    train = synthetic(2000, seed=0)
    est = LSTMEstimator(hidden=32, head=16, epochs=2, window=200, progress=False).fit(train)
    rec = synthetic(400, seed=1)
    batch = tip_forces(rec, est.predict_torque(rec), robot=si)
    online = ForceEstimator(est, robot=si)
    q, qd, tau = rec.array(schema.Q), rec.array(schema.QD), rec.array(schema.TAU)
    stream = np.array([online.step(q[i], qd[i], tau[i]) for i in range(len(q))])
    np.testing.assert_allclose(stream, batch, atol=1e-5)
    online.reset()
    np.testing.assert_allclose(online.step(q[0], qd[0], tau[0]), batch[0], atol=1e-5)


def _nets(hidden=32):
    import torch

    from forceest.estimators.lstm import JointLSTM

    torch.manual_seed(0)
    nets = [JointLSTM(hidden, 16, 2.0, np.full(12, 0.1), np.full(12, 0.7)).eval() for _ in range(6)]
    return LSTMEstimator.from_networks(nets, progress=False)


def test_an_unfitted_model_is_refused_with_not_fitted_error():
    from forceest.base.errors import NotFittedError
    from forceest.core.streaming import ReferenceForceEstimator

    for cls in (ForceEstimator, ReferenceForceEstimator):
        with pytest.raises(NotFittedError, match="lstm: this estimator is not fitted"):
            cls(LSTMEstimator(hidden=8, head=4, progress=False))
    est = _nets(8)
    assert est.get_params()["hidden"] == 8 and est.get_params()["head"] == 16
    np.testing.assert_array_equal(est.max_torque_, np.full(6, 2.0))


def test_the_fast_step_equals_the_first_implementation(si):
    from forceest.core.streaming import ReferenceForceEstimator

    est = _nets()
    fast, ref = ForceEstimator(est, robot=si, sma_k=5), ReferenceForceEstimator(est, robot=si, sma_k=5)
    rng = np.random.default_rng(1)
    q0 = si.home.copy()
    for i in range(300):
        q = q0 + 0.05 * np.sin(0.02 * i + np.arange(6))
        qd, tau = rng.normal(0, 0.2, 6), rng.normal(0, 1, 6)
        J = si.spatial_jacobian(q)
        if 100 <= i < 150:  # a stretch of singular Jacobians: the damped branch
            J = J.copy()
            J[:, 5] = J[:, 4] * (1 + 1e-9 * i)
        # float32 cells against the float64 reference: agreement to float32 rounding
        np.testing.assert_allclose(fast.step(q, qd, tau, J), ref.step(q, qd, tau, J), atol=1e-5, rtol=1e-5)
    assert fast.svd_count < 300


def test_the_svd_is_skipped_only_when_the_damping_decision_cannot_change():
    """A random walk of J across the threshold: the decision with skipped SVDs equals the one with an SVD at
    every step, and most steps skip it."""
    est = _nets(8)
    fe = ForceEstimator(est, cond_threshold=50.0)
    rng = np.random.default_rng(2)
    U, _ = np.linalg.qr(rng.normal(size=(6, 6)))
    V, _ = np.linalg.qr(rng.normal(size=(6, 6)))
    decisions, truth = [], []
    for i in range(3000):
        cond = 50.0 * np.exp(0.7 * np.sin(i / 150))  # sweeps 25 … 100 across the threshold 50
        J = U @ np.diag([1.0, 0.8, 0.6, 0.5, 0.4, 1.0 / cond]) @ V.T + 1e-5 * rng.normal(size=(6, 6))
        fe.wrench(np.ones(6), J)
        decisions.append(fe._damp)
        truth.append(bool(np.linalg.cond(J) > 50.0))
    assert decisions == truth
    assert 0 < sum(truth) < len(truth), "the walk must cross the threshold to test the rule"
    assert fe.svd_count < 0.5 * len(truth)
