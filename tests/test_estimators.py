"""Known-answer tests of the four estimators, persistence, determinism."""

from __future__ import annotations

import numpy as np
import pytest

from forceest.data import schema as S
from forceest.estimators import ESTIMATORS, BiasCompensation, LSTMEstimator, MeasuredOnly, VectorSearch
from helpers import synthetic


def test_measured_only_predicts_zero():
    rec = synthetic(500)
    assert np.all(MeasuredOnly().fit(rec).predict_torque(rec) == 0.0)


def test_bias_returns_a_planted_offset():
    offset = np.array([0.3, -1.2, 2.0, 0.01, -0.02, 0.0])
    rec = synthetic(4000, seed=1)
    f = rec.frame
    still = np.zeros(len(f), bool)
    still[1000:1400] = still[3000:3300] = True
    for j in range(6):
        f.loc[still, S.QD[j]] = 0.0
        noise = np.random.default_rng(j).normal(0, 0.01, still.sum())
        f.loc[still, S.TAU[j]] = offset[j] + noise
    est = BiasCompensation(velocity_threshold=1e-6).fit(rec)
    np.testing.assert_allclose(est.bias, offset, atol=3e-3)
    assert est.n_still == still.sum()
    np.testing.assert_allclose(est.predict_torque(rec)[123], est.bias)


@pytest.mark.parametrize("index", ["flat", "ivf"])
def test_vector_search_returns_the_exact_torque_of_a_training_point(index):
    rec = synthetic(3000, seed=2)
    est = VectorSearch(index=index, nlist=16, nprobe=16).fit(rec)
    pred = est.predict_torque(rec)
    np.testing.assert_allclose(pred, rec.array(S.TAU), atol=1e-5)  # float32 table


def test_vector_search_matches_numpy_brute_force_on_new_points():
    train, test = synthetic(2000, seed=3), synthetic(300, seed=4)
    est = VectorSearch().fit(train)
    feats_train = ((train.array(S.Q + S.QD) - est.mean) / est.std)
    feats_test = ((test.array(S.Q + S.QD) - est.mean) / est.std)
    d = ((feats_test[:, None, :] - feats_train[None]) ** 2).sum(-1)
    _, ids = est.search(feats_test.astype(np.float32))
    picked = d[np.arange(len(d)), ids[:, 0]]
    np.testing.assert_allclose(picked, d.min(axis=1), rtol=1e-4, atol=1e-6)  # float32 near-ties only
    assert (ids[:, 0] == d.argmin(axis=1)).mean() > 0.98


def test_lstm_fits_a_known_function_quickly():
    from forceest.data.preprocess import split

    def fn(q, qd):  # a simple known map from (q, q̇) to effort
        return 0.8 * q + 0.3 * qd

    rec = synthetic(8000, seed=5, episodes=4, fn=fn)
    parts = split(rec, (0.8, 0.1, 0.1), window=200)
    est = LSTMEstimator(hidden=16, head=16, epochs=40, batch=4, lr=1e-2, val_every=5, patience=4, window=200,
                        progress=False).fit(parts.train, parts.val)
    pred = est.predict_torque(parts.test)
    truth = parts.test.array(S.TAU)
    for j in range(6):
        rmse = np.sqrt(np.mean((pred[50:, j] - truth[50:, j]) ** 2))  # after the state warms up
        assert rmse < 0.25 * truth[:, j].std(), (j, rmse)  # R² > 0.94 on held-out data
    for lg in est.logs:
        assert lg.val_curve and lg.best_val_rmse == min(v for _, v, _ in lg.val_curve)  # best kept


def test_estimators_round_trip_through_disk(tmp_path):
    train = synthetic(2000, seed=7, episodes=2)
    test = synthetic(500, seed=8)
    for name, cls in ESTIMATORS.items():
        kw = {"hidden": 8, "head": 4, "epochs": 2, "window": 100, "progress": False} if name == "lstm" else {}
        est = cls(**kw).fit(train, train)
        est.save(tmp_path / name)
        again = cls.load(tmp_path / name)
        np.testing.assert_allclose(again.predict_torque(test), est.predict_torque(test), atol=1e-6)


def test_lstm_checkpoints_load_with_weights_only(tmp_path):
    import torch

    train = synthetic(1000, seed=9)
    LSTMEstimator(hidden=8, head=4, epochs=1, window=100, progress=False).fit(train).save(tmp_path)
    state = torch.load(tmp_path / "joint1.pt", weights_only=True)
    assert "lstm.weight_ih_l0" in state and "max_torque" in state


def test_training_is_deterministic_on_cpu():
    train = synthetic(2000, seed=10)
    a = LSTMEstimator(hidden=8, head=4, epochs=3, window=100, progress=False).fit(train).predict_torque(train)
    b = LSTMEstimator(hidden=8, head=4, epochs=3, window=100, progress=False).fit(train).predict_torque(train)
    np.testing.assert_array_equal(a, b)


def test_lstm_prediction_is_causal():
    train = synthetic(1000, seed=11)
    est = LSTMEstimator(hidden=8, head=4, epochs=1, window=100, progress=False).fit(train)
    rec = synthetic(600, seed=12)
    base = est.predict_torque(rec)
    f = rec.frame.copy()
    f.loc[400:, S.Q] += 1.0  # change the future only
    changed = est.predict_torque(S.Recording(f, rec.meta))
    np.testing.assert_array_equal(base[:400], changed[:400])
    assert not np.allclose(base[400:], changed[400:])


def test_predicting_with_an_unfitted_lstm_is_a_clear_error():
    with pytest.raises(RuntimeError, match="lstm"):
        LSTMEstimator().predict_torque(synthetic(100))
