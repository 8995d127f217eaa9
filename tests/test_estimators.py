"""Known-answer tests of the estimators, their contract (fitted attributes, get_params), persistence, determinism."""

from __future__ import annotations

import re
from pathlib import Path

import numpy as np
import pytest

from forceest.base.compute import has_avx512_core
from forceest.base.errors import NotFittedError
from forceest.data import schema
from forceest.estimators import (
    ESTIMATORS,
    EXTRA_ESTIMATORS,
    BiasCompensation,
    Hybrid,
    LSTMEstimator,
    MeasuredOnly,
    ModelBased,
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
        f.loc[still, schema.QD[j]] = 0.0
        noise = np.random.default_rng(j).normal(0, 0.01, still.sum())
        f.loc[still, schema.TAU[j]] = offset[j] + noise
    est = BiasCompensation(velocity_threshold=1e-6).fit(rec)
    np.testing.assert_allclose(est.bias_, offset, atol=3e-3)
    assert est.n_still_ == still.sum()
    np.testing.assert_allclose(est.predict_torque(rec)[123], est.bias_)


@pytest.mark.parametrize("index", ["flat", "ivf"])
def test_vector_search_returns_the_exact_torque_of_a_training_point(index):
    rec = synthetic(3000, seed=2)
    est = VectorSearch(index=index, nlist=16, nprobe=16).fit(rec)
    pred = est.predict_torque(rec)
    np.testing.assert_allclose(pred, rec.array(schema.TAU), atol=1e-5)  # float32 table


def test_vector_search_matches_numpy_brute_force_on_new_points():
    train, test = synthetic(2000, seed=3), synthetic(300, seed=4)
    est = VectorSearch().fit(train)
    feats_train = ((train.array(schema.Q + schema.QD) - est.mean_) / est.std_)
    feats_test = ((test.array(schema.Q + schema.QD) - est.mean_) / est.std_)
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
    truth = parts.test.array(schema.TAU)
    for j in range(6):
        rmse = np.sqrt(np.mean((pred[50:, j] - truth[50:, j]) ** 2))  # after the state warms up
        assert rmse < 0.25 * truth[:, j].std(), (j, rmse)  # R² > 0.94 on held-out data
    for lg in est.logs_:
        assert lg.val_curve and lg.best_val_rmse == min(v for _, v, _ in lg.val_curve)  # best kept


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
    assert all(next(n.parameters()).device.type == "cpu" for n in LSTMEstimator(**kw).fit(train).nets_)


def test_lstm_prediction_is_causal():
    train = synthetic(1000, seed=11)
    est = LSTMEstimator(hidden=8, head=4, epochs=1, window=100, progress=False).fit(train)
    rec = synthetic(600, seed=12)
    base = est.predict_torque(rec)
    f = rec.frame.copy()
    f.loc[400:, schema.Q] += 1.0  # change the future only
    changed = est.predict_torque(schema.Recording(f, rec.meta))
    np.testing.assert_array_equal(base[:400], changed[:400])
    assert not np.allclose(base[400:], changed[400:])


@pytest.mark.parametrize("cls", [*ESTIMATORS.values(), *EXTRA_ESTIMATORS.values()])
def test_predicting_before_fit_raises_not_fitted_error(cls):
    with pytest.raises(NotFittedError, match=f"{cls.name}: this estimator is not fitted"):
        cls().predict_torque(synthetic(100))


@pytest.mark.parametrize(("cls", "kwargs", "key"), [
    (VectorSearch, {"k": 0}, "baselines.vs_k"), (VectorSearch, {"nprobe": 0}, "baselines.vs_nprobe"),
    (VectorSearch, {"index": "hnsw"}, "baselines.vs_index"), (BiasCompensation, {"noise_multiple": 0}, "bias"),
    (LSTMEstimator, {"lr": -1e-3}, "lstm.lr"), (LSTMEstimator, {"threads": 0}, "lstm.threads"),
    (LSTMEstimator, {"window": 0}, "data.window"), (LSTMEstimator, {"hidden": 2.5}, "lstm.hidden"),
    (Hybrid, {"model": {"coulomb": 0.01}}, "hybrid.model: unknown key 'coulomb'"),
    (Hybrid, {"lstm": {"hiden": 8}}, "hybrid.lstm: unknown key 'hiden'"), (Hybrid, {"lstm": [8]}, "hybrid.lstm"),
    (Hybrid, {"lstm": {"lr": -1.0}}, "lstm.lr"), (Hybrid, {"model": {"rcond": 0}}, "model_based.rcond"),
])
def test_constructors_check_their_arguments_naming_the_params_key(cls, kwargs, key):
    with pytest.raises(ValueError, match=key):
        cls(**kwargs)


def test_constructors_take_keywords_only():
    with pytest.raises(TypeError):
        VectorSearch("flat", 1)  # noqa
    with pytest.raises(TypeError):
        LSTMEstimator(128)  # noqa
    with pytest.raises(TypeError):  # which search is scaled is the class, not an argument it would ignore
        ScaledVectorSearch(scaled=False)  # noqa
    assert ScaledVectorSearch.scaled and not VectorSearch.scaled


def test_vs_k_larger_than_the_table_is_refused_at_fit():
    with pytest.raises(ValueError, match=r"baselines.vs_k: expected at most the table size \(50 training"):
        VectorSearch(k=51).fit(synthetic(50))


def test_ivf_with_few_probes_never_returns_a_missing_neighbour():
    """nprobe < nlist and k larger than a cell: FAISS pads with id −1; the rows it pads are searched again
    over every cell, which for an IVF-flat index is exact — the same k neighbours as the flat index."""
    train, test = synthetic(3000, seed=20), synthetic(400, seed=21)
    ivf = VectorSearch(index="ivf", nlist=64, nprobe=1, k=60).fit(train)
    feats = test.array(schema.Q + schema.QD).astype(np.float32)  # raw features: the unscaled search's own
    raw = ivf.index_.search(feats, 60)[1]
    assert (raw < 0).any(), "the case under test: some queries find fewer than k in one cell"
    _, ids = ivf.search(feats)
    assert (ids >= 0).all()
    flat = VectorSearch(k=60).fit(train)
    _, exact = flat.search(feats)
    redone = (raw < 0).any(axis=1)
    same = [set(a) == set(b) for a, b in zip(ids[redone], exact[redone], strict=True)]
    assert np.mean(same) > 0.95  # float32 near-ties aside
    assert np.isfinite(ivf.predict_torque(test)).all()


def test_an_unknown_precision_is_refused():
    with pytest.raises(ValueError, match="lstm.precision"):
        LSTMEstimator(precision="fp16")


def test_a_bf16_fit_on_a_cpu_without_avx512_is_refused_before_a_worker_starts(monkeypatch):
    from forceest.base import compute
    from forceest.estimators import lstm

    monkeypatch.setattr(compute, "has_avx512_core", lambda: False)
    pools = dict(lstm._POOLS)
    est = LSTMEstimator(hidden=4, head=2, epochs=1, window=50, progress=False, device="cpu", precision="bf16",
                        threads=1)
    with pytest.raises(ValueError, match=r"lstm.precision: 'bf16' needs a GPU or a CPU with AVX-512"):
        est.fit(synthetic(200, seed=3))
    assert lstm._POOLS == pools  # no pool was made for it


def test_a_bf16_model_predicts_on_a_cpu_without_avx512(monkeypatch):
    """Prediction runs no autocast: a model trained under bf16 (on a GPU or an AVX-512 CPU) predicts here, in
    the same float32 workers as any other."""
    from forceest.base import compute

    rec = synthetic(200, seed=4)
    est = LSTMEstimator(hidden=4, head=2, epochs=1, window=50, progress=False, device="cpu", threads=1).fit(rec)
    fp32 = est.predict_torque(rec)
    monkeypatch.setattr(compute, "has_avx512_core", lambda: False)
    est.precision = "bf16"  # as loaded from a bf16 training's folder
    np.testing.assert_array_equal(est.predict_torque(rec), fp32)


@pytest.mark.skipif(not has_avx512_core(), reason="this CPU has no AVX-512: oneDNN has no bf16 LSTM on it (the fit "
                    "fails in its workers with oneDNN's 'could not create a primitive descriptor'; see README)")
def test_bf16_training_keeps_float32_weights_and_reloads_as_bf16(tmp_path):
    import torch

    train = synthetic(400, seed=13)  # bf16 autocast is slow for tiny networks on a CPU: keep it small
    est = LSTMEstimator(hidden=8, head=4, epochs=1, window=50, progress=False, device="cpu",
                        precision="bf16").fit(train)
    assert all(p.dtype == torch.float32 for n in est.nets_ for p in n.parameters())
    assert np.isfinite(est.predict_torque(train)).all()
    est.save(tmp_path)
    again = LSTMEstimator.load(tmp_path)
    assert again.precision == "bf16" and again.get_params() == est.get_params()
    np.testing.assert_array_equal(again.predict_torque(train), est.predict_torque(train))


# --- the contract: fitted attributes, get_params, save / load of every estimator ----------------------------

TINY_LSTM = dict(hidden=8, head=4, epochs=2, batch=4, window=100, progress=False, device="cpu")
#: one configuration of every estimator class, and the fitted attributes it must not have before fit
CONTRACT = {
    MeasuredOnly: ({}, ["fitted_"]),
    BiasCompensation: ({"noise_multiple": 2.5}, ["bias_", "thresholds_", "n_still_", "n_poses_", "warnings_"]),
    VectorSearch: ({"index": "ivf", "nlist": 8, "nprobe": 2, "seed": 3}, ["mean_", "std_", "table_", "index_"]),
    ScaledVectorSearch: ({"k": 3}, ["mean_", "std_", "table_", "index_"]),
    LSTMEstimator: (dict(TINY_LSTM, max_torque=[5.0, 5.0, 20.0, 1.0, 1.0, 1.0]), ["nets_", "logs_", "max_torque_"]),
    ModelBased: ({"coulomb_velocity": 0.02}, ["robot_", "theta_", "identifiable_", "rank_", "joint_weights_"]),
    Hybrid: ({"model": {"accel_cutoff_hz": 15.0}, "lstm": dict(TINY_LSTM, epochs=1)}, ["model_", "lstm_"]),
    Oracle: ({}, ["fitted_"]),
}


@pytest.fixture(scope="module")
def free_space(freespace_si):
    """A small simulated free-space recording (with the simulator's truth, for the oracle), split."""
    from forceest.data import preprocess

    return preprocess.split(preprocess.resample(freespace_si, 200.0), (0.8, 0.1, 0.1), 100)


@pytest.fixture(scope="module")
def fitted(free_space):
    return {cls: cls(**kw).fit(free_space.train, free_space.val) for cls, (kw, _) in CONTRACT.items()}


def test_the_contract_covers_every_estimator_class():
    assert set(CONTRACT) == {*ESTIMATORS.values(), *EXTRA_ESTIMATORS.values()}


@pytest.mark.parametrize("cls", list(CONTRACT), ids=lambda c: c.name)
def test_fitted_attributes_exist_only_after_fit(cls, fitted):
    kw, attrs = CONTRACT[cls]
    fresh = cls(**kw)
    assert not [k for k in vars(fresh) if k.endswith("_") and not k.startswith("_")]
    for attr in attrs:
        assert not hasattr(fresh, attr), attr
        assert hasattr(fitted[cls], attr), attr
    assert fresh.get_params() == fitted[cls].get_params()  # fit changes no hyper-parameter


@pytest.mark.parametrize("cls", list(CONTRACT), ids=lambda c: c.name)
def test_get_params_returns_the_constructor_arguments(cls):
    kw, _ = CONTRACT[cls]
    est = cls(**kw)
    params = est.get_params()
    for key, value in kw.items():
        if isinstance(value, dict):  # the hybrid's parts: their full hyper-parameters, the given ones included
            assert params[key].items() >= value.items()
        else:
            assert params[key] == value
    assert type(est)(**params).get_params() == params  # an unfitted copy, configured the same
    mine = est.get_params()  # a deep copy: changing it changes nothing
    for value in mine.values():
        if isinstance(value, (dict, list)):
            value.clear()
    mine.clear()
    assert est.get_params() == params


@pytest.mark.parametrize("cls", list(CONTRACT), ids=lambda c: c.name)
def test_every_estimator_round_trips_exactly(cls, fitted, free_space, tmp_path):
    est = fitted[cls]
    est.save(tmp_path / "m")
    again = cls.load(tmp_path / "m")
    assert type(again) is cls and again.get_params() == est.get_params()
    test = free_space.test
    np.testing.assert_array_equal(again.predict_torque(test), est.predict_torque(test))
    for attr in CONTRACT[cls][1]:
        assert hasattr(again, attr), attr


@pytest.mark.parametrize("cls", list(CONTRACT), ids=lambda c: c.name)
def test_saving_an_unfitted_estimator_is_refused(cls, tmp_path):
    with pytest.raises(NotFittedError, match=f"{cls.name}: this estimator is not fitted"):
        cls(**CONTRACT[cls][0]).save(tmp_path / "m")
    assert not (tmp_path / "m").exists()


def test_the_hybrid_fine_tunes_with_or_without_a_refit_model(fitted, free_space):
    hybrid, data = fitted[Hybrid], free_space.val
    with pytest.raises(NotFittedError):
        Hybrid().fine_tune(data, None, 1)
    own = hybrid.fine_tune(data, None, 1, 2)
    given = hybrid.fine_tune(data, None, 1, 2, model=ModelBased(**hybrid.model).fit(data))
    assert own.get_params() == given.get_params() == dict(hybrid.get_params(), lstm=dict(hybrid.lstm, epochs=1))
    np.testing.assert_array_equal(own.predict_torque(free_space.test), given.predict_torque(free_space.test))
    with pytest.raises(ValueError, match="model: expected a ModelBased with this hybrid's hyper-parameters"):
        hybrid.fine_tune(data, None, 1, model=ModelBased(rcond=1e-3).fit(data))
    with pytest.raises(NotFittedError):
        hybrid.fine_tune(data, None, 1, model=ModelBased(**hybrid.model))


def _model_folder(tmp_path, fitted) -> Path:
    from forceest.estimators.store import save_model

    ests = {"bias": fitted[BiasCompensation], "vector_search": fitted[VectorSearch], "mine": fitted[MeasuredOnly]}
    save_model(tmp_path / "model", ests, robot="si", rate_hz=200.0)
    return tmp_path / "model"


def _edit_name(folder: Path, method: str, name: str) -> None:
    import json

    from forceest.base import io

    path = folder / method / "config.json"
    path.write_text(json.dumps(dict(json.loads(path.read_text()), name=name)))
    man = json.loads((folder / "manifest.json").read_text())
    man["files"][f"{method}/config.json"] = io.sha256(path)  # a consistent manifest: only the name is wrong
    (folder / "manifest.json").write_text(json.dumps(man))


def test_the_store_loads_the_class_each_config_names(tmp_path, fitted):
    from forceest.estimators.store import load_model

    folder = _model_folder(tmp_path, fitted)
    ests, _ = load_model(folder, methods=["bias", "vector_search", "mine"])
    assert [type(e) for e in ests.values()] == [BiasCompensation, VectorSearch, MeasuredOnly]
    _edit_name(folder, "mine", "oracle")  # a folder named after no estimator: its config decides
    assert type(load_model(folder, methods=["mine"])[0]["mine"]) is Oracle


@pytest.mark.parametrize(("method", "name", "message"), [
    ("bias", "no_such_method", "bias/config.json: field 'name': the name of one of forceest's estimators"),
    ("mine", "vector_search_v2", "mine/config.json: field 'name': the name of one of forceest's estimators"),
    ("bias", "measured_only", "bias/config.json: field 'name': 'bias', the method the manifest lists"),
])
def test_the_store_refuses_an_unknown_or_mismatched_saved_name(tmp_path, fitted, method, name, message):
    from forceest.base.errors import ModelError
    from forceest.estimators.store import load_model

    folder = _model_folder(tmp_path, fitted)
    _edit_name(folder, method, name)
    with pytest.raises(ModelError, match=re.escape(message)):
        load_model(folder, methods=[method])


def test_a_class_refuses_a_folder_of_another_estimator(tmp_path, fitted):
    from forceest.base.errors import ModelError

    fitted[ScaledVectorSearch].save(tmp_path / "s")
    with pytest.raises(ModelError, match=r"config.json: field 'name': 'vector_search' \(a VectorSearch\), got "):
        VectorSearch.load(tmp_path / "s")
