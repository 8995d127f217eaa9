"""Beyond the paper: the model-based baseline and hybrid, the filter trade-off, unit-to-unit transfer."""

from __future__ import annotations

import json

import numpy as np
import pandas as pd
import pinocchio as pin
import pytest

from forceest.analysis import tradeoff, transfer
from forceest.base.config import ConfigError, params_from_dict
from forceest.base.errors import ModelError
from forceest.data import preprocess, schema
from forceest.estimators.model_based import Hybrid, ModelBased, causal_acceleration, parameter_names, true_parameters
from forceest.robots import PSM
from forceest.sim import SimConfig, simulate


@pytest.fixture(scope="module")
def si_freespace():
    rec = simulate("si", "freespace", 24.0, seed=3, config=SimConfig(episode_s=12.0))
    return preprocess.resample(rec, 200.0)


def _bare_world():
    """The plant of the identification's own model class and an operator who never rests: every effect of
    forceest.base.world off."""
    import dataclasses

    from forceest.base.world import WorldParams
    from forceest.sim import SimOptions

    w = WorldParams()
    return SimOptions(world=dataclasses.replace(
        w, friction=dataclasses.replace(w.friction, lugre=False, position=False, drift=False), backlash=False,
        teleop=dataclasses.replace(w.teleop, rest=False), drive=dataclasses.replace(w.drive, noise_in_loop=False)))


@pytest.fixture(scope="module")
def si_freespace_bare():
    rec = simulate("si", "freespace", 24.0, seed=3, options=_bare_world(), config=SimConfig(episode_s=12.0))
    return preprocess.resample(rec, 200.0)


def test_the_regressor_with_the_true_parameters_is_rnea_plus_friction(si_freespace):
    est = ModelBased(coulomb_velocity=0.02)
    est.robot_ = "si"
    robot = PSM.from_name("si")
    rec = preprocess.split(si_freespace, (0.8, 0.1, 0.1), 200).test
    W = est.regressor(rec)
    theta = true_parameters(robot)
    q, qd = rec.array(schema.Q), rec.array(schema.QD)
    qdd = causal_acceleration(rec, est.accel_cutoff_hz)
    s = robot.spec
    for i in range(0, len(q), 97):
        want = (pin.rnea(robot.model, robot.data, q[i], qd[i], qdd[i]) + np.asarray(s.coulomb) * np.tanh(qd[i] / 0.02)
                + np.asarray(s.viscous) * qd[i])
        np.testing.assert_allclose(W[i] @ theta, want, rtol=1e-9, atol=1e-9)
    assert len(parameter_names()) == 84 == len(theta)


def test_the_causal_acceleration_ignores_the_future(si_freespace):
    rec = si_freespace
    a = causal_acceleration(rec, 20.0)
    changed = rec.frame.copy()
    changed.loc[500:, schema.QD] += 1.0
    b = causal_acceleration(schema.Recording(changed, dict(rec.meta)), 20.0)
    np.testing.assert_array_equal(a[:500], b[:500])
    assert not np.allclose(a[500:510], b[500:510])
    first = np.flatnonzero(np.r_[True, np.diff(rec.frame["episode"].to_numpy()) != 0])
    assert (a[first] == 0).all()  # each episode starts from rest, never from the previous episode


def test_identification_beats_the_bias_and_recovers_the_wrist_friction(si_freespace, si_freespace_bare):
    """In the plant of its own model class the identification recovers the wrist's viscous friction; in the
    world (bristles, position ripple, drift) it still beats the bias, but the friction it finds is not the
    simulator's level any more: the effects it cannot model are why learning is used."""
    from forceest.core.estimation import held_out_torque_rmse as torque_rmse
    from forceest.estimators.baselines import BiasCompensation

    world = ModelBased().fit(preprocess.split(si_freespace, (0.8, 0.1, 0.1), 200).train)
    parts = preprocess.split(si_freespace_bare, (0.8, 0.1, 0.1), 200)
    est = ModelBased().fit(parts.train)
    assert 0 < est.rank_ < 84 and ((est.identifiable_ >= 0) & (est.identifiable_ <= 1 + 1e-9)).all()
    model_err = np.array(torque_rmse(est, parts.test))
    bias_err = np.array(torque_rmse(BiasCompensation().fit(parts.train), parts.test))
    assert (model_err[:3] < 0.5 * bias_err[:3]).all(), (model_err, bias_err)
    names, truth = parameter_names(), true_parameters(PSM.from_name("si"))
    for j in (5, 6):  # wrist pitch and yaw (24 s of data; the roll's 1e-3 viscous term needs more)
        i = names.index(f"joint{j}.viscous")
        assert est.identifiable_[i] > 0.99 and abs(est.theta_[i] - truth[i]) < 0.15 * truth[i]
    wrist = [names.index(f"joint{j}.viscous") for j in (5, 6)]
    assert np.abs(world.theta_[wrist] - truth[wrist]).max() > 0.15 * truth[wrist].min()


def test_model_based_and_hybrid_round_trip_and_refuse_a_damaged_config(tmp_path, si_freespace):
    parts = preprocess.split(si_freespace, (0.8, 0.1, 0.1), 200)
    lstm = dict(hidden=8, head=4, epochs=1, batch=4, window=200, progress=False)
    for est in (ModelBased(), Hybrid(lstm=lstm)):
        est.fit(parts.train, parts.val)
        est.save(tmp_path / est.name)
        back = type(est).load(tmp_path / est.name)
        np.testing.assert_allclose(back.predict_torque(parts.test), est.predict_torque(parts.test), atol=1e-6)
    cfg_path = tmp_path / "model_based" / "config.json"
    cfg = json.loads(cfg_path.read_text())
    cfg["theta"] = cfg["theta"][:10]
    cfg_path.write_text(json.dumps(cfg))
    with pytest.raises(ModelError, match="theta"):
        ModelBased.load(tmp_path / "model_based")
    with pytest.raises(ValueError, match="model_based.coulomb_velocity"):
        ModelBased(coulomb_velocity=0.0)


def test_fine_tuning_starts_from_the_old_weights_and_leaves_them(si_freespace):
    from forceest.estimators import LSTMEstimator

    parts = preprocess.split(si_freespace, (0.8, 0.1, 0.1), 200)
    est = LSTMEstimator(hidden=8, head=4, epochs=2, batch=4, window=200, progress=False, lr=1e-3).fit(parts.train)
    before = est.predict_torque(parts.test)
    tuned = est.fine_tune(parts.val, None, 1)
    np.testing.assert_array_equal(est.predict_torque(parts.test), before)  # the original is untouched
    after = tuned.predict_torque(parts.test)
    assert not np.array_equal(after, before)
    fresh = LSTMEstimator(hidden=8, head=4, epochs=1, batch=4, window=200, progress=False, seed=5).fit(parts.val)
    # one small step from the old weights stays much nearer to them than a network trained from scratch
    assert np.abs(after - before).mean() < np.abs(fresh.predict_torque(parts.test) - before).mean()


# --- the filter trade-off ----------------------------------------------------------------------------

def _smooth_signal(n=6000, seed=0):
    rng = np.random.default_rng(seed)  # stationary, band-limited: white noise through a 50-sample moving window
    x = rng.standard_normal((n + 100, 3))
    return np.apply_along_axis(lambda c: np.convolve(c, np.ones(50) / 50, mode="same"), 0, x)[50:-50]


@pytest.mark.parametrize("k", [11, 31, 61])
def test_the_measured_latency_of_an_sma_is_its_group_delay(k):
    x = _smooth_signal()
    y, gd = tradeoff.apply("sma", {"k": k}, x, np.zeros(len(x), int), 200.0)
    assert gd == (k - 1) / 2
    assert abs(tradeoff.latency(y, x) - gd) < 0.5


def test_linear_filters_have_unit_dc_gain_and_the_expected_delay():
    b, a = tradeoff.ema_coeffs(14.5)
    assert abs(tradeoff.group_delay(b, a) - 14.5) < 1e-6 and abs(b.sum() / a.sum() - 1) < 1e-12
    for ratio in (1e-8, 1e-4, 1e-2):
        b, a = tradeoff.kalman_coeffs(ratio)
        assert abs(b.sum() / a.sum() - 1) < 1e-9
        assert abs(tradeoff.group_delay(b, a)) < 1e-6  # the trend model follows a ramp without lag


def test_one_euro_without_speed_term_is_an_ema_and_respects_episodes():
    x = _smooth_signal(2000)
    ep = np.repeat([0, 1], 1000)
    y = tradeoff.one_euro(x, ep, 200.0, [2.0], [0.0])[0]
    alpha = 1.0 / (1.0 + 1.0 / (2 * np.pi * 2.0 / 200.0))
    ref = np.empty_like(x)
    for seg in (slice(0, 1000), slice(1000, 2000)):
        xs = x[seg]
        out = [xs[0]]
        for v in xs[1:]:
            out.append(out[-1] + alpha * (v - out[-1]))
        ref[seg] = out
    np.testing.assert_allclose(y, ref, rtol=1e-12, atol=1e-12)


def test_pareto_and_dominance_over_sma30_are_computed_not_assumed():
    rng = np.random.default_rng(1)
    n = 4000
    truth = _smooth_signal(n, 2)
    frame = pd.DataFrame({"episode": np.zeros(n, int),
                          **{f"truth_{a}": truth[:, i] for i, a in enumerate(("Fx", "Fy", "Fz"))}})
    for m, noise in (("lstm", 2.0), ("bias", 3.0), ("measured_only", 30.0), ("vector_search", 5.0)):
        est = truth + noise * rng.standard_normal(truth.shape)
        frame = frame.assign(**{f"{m}_{a}": est[:, i] for i, a in enumerate(("Fx", "Fy", "Fz"))})
    df = tradeoff.study({"si": (frame, {"rate_hz": 200.0})}, 40, ("measured_only", "bias", "vector_search"))
    assert set(df["method"]) == {"lstm", "bias"}  # the NN and the best baseline
    for _, g in df.groupby("method"):
        ref = g[g["setting"] == "k=30"].iloc[0]
        # the latency is measured on the sensor force, so it does not depend on the estimate's noise
        assert abs(ref["latency_ms"] - 72.5) < 2.5 and ref["group_delay_ms"] == 72.5
        assert not ref["dominates_sma30"] and g["pareto"].any()
        should = ((g["rmse_ave"] < ref["rmse_ave"]) & (g["latency_ms"] <= ref["latency_ms"])
                  & (g["group_delay_ms"] <= ref["group_delay_ms"] + 1e-9))
        assert (g["dominates_sma30"] == should).all()  # exactly the filters that beat it on all three
        front = g[g["pareto"]]
        for _, r in front.iterrows():  # nothing in the group is both faster and more accurate
            assert not ((g["latency_ms"] < r["latency_ms"]) & (g["rmse_ave"] < r["rmse_ave"])).any()
        dom = g[g["dominates_sma30"]]
        assert ((dom["latency_ms"] <= ref["latency_ms"]) & (dom["rmse_ave"] < ref["rmse_ave"])
                & (dom["group_delay_ms"] <= ref["group_delay_ms"] + 1e-9)).all()
    from forceest.report.readings import filters_reading

    read = filters_reading(df)
    assert len(read) == 2 and read["sma30_rmse"].notna().all()


# --- unit-to-unit transfer ---------------------------------------------------------------------------

def test_unit_b_differs_by_exactly_the_spread_and_is_seeded():
    psm, factors = transfer.unit("si", 0.1, 0)
    again = transfer.unit("si", 0.1, 0)[1]
    pd.testing.assert_frame_equal(factors, again)
    np.testing.assert_allclose(np.abs(factors["factor"] - 1.0), 0.1)
    assert (factors["factor"] > 1).any() and (factors["factor"] < 1).any()
    np.testing.assert_allclose(factors["unit_b"], factors["unit_a"] * factors["factor"])
    a = PSM.from_name("si")
    assert not np.allclose(psm.gravity(a.home), a.gravity(a.home))  # the masses reach the dynamics
    assert not transfer.unit("si", 0.1, 1)[1]["factor"].equals(factors["factor"])


def test_fine_tuning_on_a_long_recording_uses_the_budget_of_windows(monkeypatch, si_freespace):
    from forceest.estimators import LSTMEstimator

    parts = preprocess.split(si_freespace, (0.8, 0.1, 0.1), 200)
    est = LSTMEstimator(hidden=8, head=4, epochs=1, batch=1, window=200, progress=False).fit(parts.val)
    seen = []
    real = LSTMEstimator._fit_joints  # what the six joints' workers are given

    def spy(self, X, Y, *args, **kw):
        seen.append((len(X), Y.shape))
        return real(self, X, Y, *args, **kw)

    monkeypatch.setattr(LSTMEstimator, "_fit_joints", spy)
    tuned = est.fine_tune(parts.train, None, 1, max_windows=5)
    assert len(parts.train.frame) // 200 > 5 and seen == [(5, (5, 200, 6))]
    assert [lg.epochs_run for lg in tuned.logs_] == [1] * 6


def test_transfer_study_runs_matched_transfer_and_fine_tuning_on_the_same_trajectories():
    from forceest.base.config import load_params

    params = load_params("params/smoke.yaml")
    study = transfer.Study(params, "si")
    fs_a, ct_a = study.record(PSM.from_name("si"))
    fs_b, ct_b = study.record(transfer.unit("si", 0.1, 0)[0])
    np.testing.assert_array_equal(fs_a.array(schema.QSP), fs_b.array(schema.QSP))  # one operator, two arms
    np.testing.assert_array_equal(ct_a.array(schema.QSP), ct_b.array(schema.QSP))
    assert not np.allclose(fs_a.array(schema.TAU), fs_b.array(schema.TAU))
    df, factors = transfer.run(params, "si")
    assert set(df["scenario"]) == {"matched", "transfer", "fine-tuned"} and len(factors) == 18
    np.testing.assert_allclose(df.loc[df["scenario"] == "matched", "ratio_to_matched"], 1.0)
    tuned = df[df["scenario"] == "fine-tuned"]
    assert len(tuned) == 2 * len(params.transfer.finetune_s) * len(transfer.METHODS)
    assert df[["rmse_ave", "rmse_sma_ave", "ratio_to_matched"]].notna().all().all()


def test_transfer_and_tradeoff_params_are_checked():
    with pytest.raises(ConfigError, match="transfer.spread"):
        params_from_dict({"transfer": {"spread": 1.5}})
    with pytest.raises(ConfigError, match="transfer.finetune_s"):
        params_from_dict({"transfer": {"finetune_s": []}})
    with pytest.raises(ConfigError, match="tradeoff.k_max"):
        params_from_dict({"tradeoff": {"k_max": 10}})
    with pytest.raises(ConfigError, match="transfer.finetune_s / data.window: expected fine-tuning durations of at "
                                          "least one LSTM window"):
        params_from_dict({"transfer": {"finetune_s": [2.0, 30.0]}})  # 1000 samples at 200 Hz: 5 s
    with pytest.raises(ConfigError, match="transfer.freespace_s"):
        params_from_dict({"transfer": {"freespace_s": 10.0}})
    with pytest.raises(ConfigError, match="model_based"):
        params_from_dict({"model_based": {"hybrid_epochs": 0}})
