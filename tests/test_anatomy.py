"""The error's anatomy (forceest.analysis.anatomy): bands that add up, the SMA split, each joint's share through J⁻ᵀ."""

from __future__ import annotations

import numpy as np
import pandas as pd
import pytest

from forceest.analysis import anatomy
from forceest.core.filters import sma
from forceest.report import readings


def test_the_bands_add_up_to_the_mean_square_and_put_each_tone_in_its_band():
    rate, n = 200.0, 4000
    t = np.arange(n) / rate
    episodes = np.repeat([0, 1], n // 2)
    err = np.column_stack([0.5 + 0.0 * t, np.sin(2 * np.pi * 0.25 * t), np.sin(2 * np.pi * 2.0 * t),
                           np.sin(2 * np.pi * 10.0 * t)])
    parts = anatomy.band_power(err, episodes, rate)
    total = sum(parts.values())
    assert total == pytest.approx(np.mean(err ** 2, axis=0), rel=1e-12)  # Parseval, per column
    share = {p: v / total for p, v in parts.items()}
    assert share["offset"][0] == pytest.approx(1.0)  # a constant is all offset
    assert share["slow"][1] > 0.99 and share["stroke"][2] > 0.99 and share["fast"][3] > 0.99


def _frame(n=3000, rate=200.0, seed=0):
    from forceest.core.estimation import filter_frame

    rng = np.random.default_rng(seed)
    t = np.arange(n) / rate
    truth = np.column_stack([np.sin(2 * np.pi * 1.5 * t), np.cos(2 * np.pi * 0.7 * t), 0.2 * t])
    est = truth + 0.3 + rng.normal(0, 0.5, truth.shape)
    f = pd.DataFrame({"episode": np.repeat([0, 1, 2], n // 3)})
    k = 30
    for i, a in enumerate(("Fx", "Fy", "Fz")):
        f[f"truth_{a}"] = truth[:, i]
        f[f"bias_{a}"] = est[:, i]
    return filter_frame(f, {"methods": ["bias"], "rate_hz": rate}, k)[0], k  # the filter stage's own SMA


def test_the_sma_split_is_smoothing_plus_lag_plus_their_cross_term():
    f, k = _frame()
    df = anatomy.sma_split({"classic": f}, k)
    eps = f["episode"].to_numpy()
    truth = f[["truth_Fx", "truth_Fy", "truth_Fz"]].to_numpy()
    err = f[["bias_Fx", "bias_Fy", "bias_Fz"]].to_numpy() - truth
    cross = 2 * np.mean(sma(err, k, eps) * (sma(truth, k, eps) - truth), axis=0)  # computed apart
    for i, r in enumerate(df[df["axis"] != "Ave"].itertuples()):
        assert r.cross_ms == pytest.approx(cross[i], rel=1e-9, abs=1e-12)
        assert r.smoothing_only < r.raw  # white noise: the SMA removes most of it
        assert r.lag_only == pytest.approx(np.sqrt(np.mean((sma(truth, k, eps) - truth)[:, i] ** 2)))
    ave = df[df["axis"] == "Ave"].iloc[0]
    assert ave["raw"] == pytest.approx(np.mean(df[df["axis"] != "Ave"]["raw"]))


def test_the_band_table_and_its_readings():
    f, _ = _frame()
    df = anatomy.bands({"classic": f}, {"classic": 200.0})
    xyz = df[df["axis"] == "xyz"].iloc[0]
    per_axis = df[df["axis"].isin(["Fx", "Fy", "Fz"])]
    assert xyz["rmse"] ** 2 == pytest.approx(np.mean(per_axis["rmse"] ** 2))
    assert sum(xyz[f"share_{p}"] for p in anatomy.PARTS) == pytest.approx(1.0)
    got = readings.anatomy(df.assign(source="sim"))
    dominant = got[got["reading"] == "anatomy_dominant"].iloc[0]
    shares = {p: xyz[f"share_{p}"] for p in anatomy.PARTS}
    assert dominant["result"] == max(shares, key=shares.get)
    assert dominant["value"] == pytest.approx(max(shares.values()))


def test_each_joint_column_is_the_force_of_a_unit_torque_error_and_they_sum_to_the_whole():
    from forceest.core.forces import jacobians, wrench_from_residual
    from forceest.data import schema
    from forceest.robots import PSM

    rng = np.random.default_rng(3)
    psm = PSM.from_name("si")
    n = 50
    q = np.column_stack([rng.uniform(-0.5, 0.5, n), rng.uniform(-0.5, 0.5, n), rng.uniform(0.08, 0.2, n),
                         rng.uniform(-1, 1, (n, 3))])
    frame = pd.DataFrame({"t": np.arange(n) / 200.0, "episode": 0, **{c: q[:, i] for i, c in enumerate(schema.Q)},
                          **{c: 0.0 for c in schema.QD}, **{c: 0.0 for c in schema.TAU}})
    rec = schema.Recording(frame, {"robot": "si", "rate_hz": 200.0, "source": "sim"})
    maps = anatomy.joint_maps(rec, 1e-4, 1e3)
    err = rng.normal(0, 1, (n, 6))
    whole = wrench_from_residual(err, jacobians(rec, psm), 1e-4, 1e3)[:, :3]
    assert (maps * err[:, None, :]).sum(axis=2) == pytest.approx(whole, rel=1e-9, abs=1e-9)
