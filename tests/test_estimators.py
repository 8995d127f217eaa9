"""Known-answer tests of the four estimators, persistence, determinism."""

from __future__ import annotations

import numpy as np
import pytest

from forceest.data import schema as S
from forceest.errors import NotFittedError
from forceest.estimators import (
    ESTIMATORS,
    BiasCompensation,
    LSTMEstimator,
    MeasuredOnly,
    Oracle,
    ScaledVectorSearch,
    VectorSearch,
)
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
                        progress=False, device="cpu").fit(parts.train, parts.val)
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
    kw = dict(hidden=8, head=4, epochs=3, window=100, progress=False, device="cpu")  # CPU even where CUDA is
    a = LSTMEstimator(**kw).fit(train).predict_torque(train)
    b = LSTMEstimator(**kw).fit(train).predict_torque(train)
    np.testing.assert_array_equal(a, b)
    assert all(next(n.parameters()).device.type == "cpu" for n in LSTMEstimator(**kw).fit(train).nets)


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


@pytest.mark.parametrize("cls", [*ESTIMATORS.values(), Oracle, ScaledVectorSearch])
def test_predicting_before_fit_raises_not_fitted_error(cls):
    with pytest.raises(NotFittedError, match=f"{cls.name}: this estimator is not fitted"):
        cls().predict_torque(synthetic(100))


@pytest.mark.parametrize(("cls", "kwargs", "key"), [
    (VectorSearch, {"k": 0}, "baselines.vs_k"), (VectorSearch, {"nprobe": 0}, "baselines.vs_nprobe"),
    (VectorSearch, {"index": "hnsw"}, "baselines.vs_index"), (BiasCompensation, {"noise_multiple": 0}, "bias"),
    (LSTMEstimator, {"lr": -1e-3}, "lstm.lr"), (LSTMEstimator, {"threads": 0}, "lstm.threads"),
    (LSTMEstimator, {"window": 0}, "data.window"), (LSTMEstimator, {"hidden": 2.5}, "lstm.hidden"),
])
def test_constructors_check_their_arguments_naming_the_params_key(cls, kwargs, key):
    with pytest.raises(ValueError, match=key):
        cls(**kwargs)


def test_constructors_take_keywords_only():
    with pytest.raises(TypeError):
        VectorSearch("flat", 1)  # noqa
    with pytest.raises(TypeError):
        LSTMEstimator(128)  # noqa


def test_vs_k_larger_than_the_table_is_refused_at_fit():
    with pytest.raises(ValueError, match=r"baselines.vs_k: expected at most the table size \(50 training"):
        VectorSearch(k=51).fit(synthetic(50))


def test_ivf_with_few_probes_never_returns_a_missing_neighbour():
    """nprobe < nlist and k larger than a cell: FAISS pads with id −1; the rows it pads are searched again
    over every cell, which for an IVF-flat index is exact — the same k neighbours as the flat index."""
    train, test = synthetic(3000, seed=20), synthetic(400, seed=21)
    ivf = VectorSearch(index="ivf", nlist=64, nprobe=1, k=60).fit(train)
    raw = ivf.index.search(ivf._features(test), 60)[1]
    assert (raw < 0).any(), "the case under test: some queries find fewer than k in one cell"
    _, ids = ivf.search(ivf._features(test))
    assert (ids >= 0).all()
    flat = VectorSearch(k=60).fit(train)
    _, exact = flat.search(flat._features(test))
    redone = (raw < 0).any(axis=1)
    same = [set(a) == set(b) for a, b in zip(ids[redone], exact[redone], strict=True)]
    assert np.mean(same) > 0.95  # float32 near-ties aside
    assert np.isfinite(ivf.predict_torque(test)).all()


def test_bf16_training_runs_keeps_float32_weights_and_records_its_precision(tmp_path):
    import json

    import torch

    train = synthetic(400, seed=13)  # bf16 autocast is slow for tiny networks on a CPU: keep it small
    est = LSTMEstimator(hidden=8, head=4, epochs=1, window=50, progress=False, device="cpu",
                        precision="bf16").fit(train)
    assert all(p.dtype == torch.float32 for n in est.nets for p in n.parameters())
    assert np.isfinite(est.predict_torque(train)).all()
    est.save(tmp_path)
    assert json.loads((tmp_path / "config.json").read_text())["precision"] == "bf16"
    with pytest.raises(ValueError, match="lstm.precision"):
        LSTMEstimator(precision="fp16")
