"""The online estimator equals the batch path."""

from __future__ import annotations

import numpy as np

from forceest.data import schema as S
from forceest.estimators import LSTMEstimator
from forceest.forces import tip_forces
from forceest.streaming import ForceEstimator
from helpers import synthetic


def test_streaming_equals_batch_to_1e_5(si):
    train = synthetic(2000, seed=0)
    est = LSTMEstimator(hidden=32, head=16, epochs=2, window=200, progress=False).fit(train)
    rec = synthetic(400, seed=1)
    batch = tip_forces(rec, est.predict_torque(rec), robot=si)
    online = ForceEstimator(est, robot=si)
    q, qd, tau = rec.array(S.Q), rec.array(S.QD), rec.array(S.TAU)
    stream = np.array([online.step(q[i], qd[i], tau[i]) for i in range(len(q))])
    np.testing.assert_allclose(stream, batch, atol=1e-5)
    online.reset()
    np.testing.assert_allclose(online.step(q[0], qd[0], tau[0]), batch[0], atol=1e-5)
