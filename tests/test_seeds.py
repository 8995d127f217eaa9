"""Claims over run seeds (forceest.report.seeds), the replicate parameters, and the authors' unrotated forces."""

from __future__ import annotations

import dataclasses

import numpy as np
import pandas as pd
import pytest
from scipy import stats

from forceest.base.config import ConfigError, from_flat, load_params, params_from_dict, replicate_seeds
from forceest.report import claims, seeds, tables


def _order_claim(cid: str, ours: float, reps=None) -> claims.Claim:
    return claims._claim(cid, "1a", "the NN beats every baseline", claims.OUT_OF_SAMPLE, "NN below the best baseline",
                         ours, f"diff {ours}", reps=reps)


def test_a_verdict_that_flips_between_seeds_is_mixed_and_never_robust():
    main = [_order_claim("1a_x", 0.3, reps=np.full(50, 0.3) + np.linspace(-0.01, 0.01, 50))]
    assert main[0].robust == "yes"  # within one recording, a tight bootstrap
    out = seeds.over_seeds(main, {1000: [_order_claim("1a_x", -0.1)], 2000: [_order_claim("1a_x", 0.2)]}, 0)[0]
    v = np.array([0.3, -0.1, 0.2])
    half = stats.t.ppf(0.975, 2) * v.std(ddof=1) / np.sqrt(3)
    assert (out.seeds, out.seeds_hold) == (3, 2)
    assert out.ours == pytest.approx(v.mean()) and out.verdict == "mixed"  # the mean is above 0: not enough
    assert (out.ci_low, out.ci_high) == pytest.approx((v.mean() - half, v.mean() + half))
    assert out.robust == "no" and out.between_sd == pytest.approx(v.std(ddof=1))
    assert claims.headline([out])["out_of_sample_hold"] == 0 and claims.headline([out])["out_of_sample_mixed"] == 1
    assert (out.boot_low, out.boot_high) == (main[0].boot_low, main[0].boot_high)  # the main run's, kept
    assert out.seed_values == "0: 0.3; 1000: -0.1; 2000: 0.2"


def test_no_seed_holding_is_does_not_hold_even_when_the_mean_would():
    cl = [claims._claim("3b", "3b", "largest", claims.OUT_OF_SAMPLE, "30–40 N", v, f"{v} N") for v in (25.0, 45.0)]
    out = seeds.over_seeds([cl[0]], {1000: [cl[1]]}, 0)[0]
    assert out.ours == pytest.approx(35.0) and out.verdict == "does not hold" and out.seeds_hold == 0


def test_the_interval_is_never_narrower_than_one_recordings_bootstrap():
    rng = np.random.default_rng(2)
    wide = [_order_claim("1a_x", v, reps=v + rng.normal(0, 0.2, 400)) for v in (0.50, 0.51, 0.49)]
    out = seeds.over_seeds([wide[0]], {1000: [wide[1]], 2000: [wide[2]]}, 0)[0]
    within = np.mean([c.within_sd for c in wide])
    assert out.between_sd < within  # three close seeds: their SD alone would claim more than one recording shows
    assert out.ci_high - out.ci_low == pytest.approx(2 * stats.t.ppf(0.975, 2) * within / np.sqrt(3))
    same = seeds.over_seeds([_order_claim("1a_x", 0.2)], {1000: [_order_claim("1a_x", 0.2)]}, 0)[0]
    assert same.robust == "n/a" and same.ci_low == same.ci_high == 0.2  # no spread at all: nothing to read


def test_seeds_that_agree_with_a_tight_spread_are_robust_and_one_seed_keeps_the_bootstrap():
    main = [_order_claim("1a_x", 0.30)]
    out = seeds.over_seeds(main, {1000: [_order_claim("1a_x", 0.31)], 2000: [_order_claim("1a_x", 0.29)]}, 0)[0]
    assert (out.seeds, out.seeds_hold, out.verdict, out.robust) == (3, 3, "holds", "yes")
    alone = seeds.over_seeds([_order_claim("1a_x", 0.3, reps=np.linspace(0.1, 0.5, 41))], {}, 0)[0]
    assert (alone.seeds, alone.seeds_hold, alone.between_sd) == (1, 1, None)
    assert (alone.ci_low, alone.ci_high) == (alone.boot_low, alone.boot_high)


def test_a_claim_a_replicate_cannot_make_rests_on_fewer_seeds():
    main = [_order_claim("1a_x", 0.3), _order_claim("1a_y", -0.2)]
    out = seeds.over_seeds(main, {1000: [_order_claim("1a_x", 0.1)]}, 0)
    assert [c.seeds for c in out] == [2, 1]
    h = claims.headline(out)
    assert (h["seeds_min"], h["seeds_max"], h["out_of_sample_all_seeds_hold"], h["out_of_sample_no_seed_holds"]) \
        == (1, 2, 1, 1)


def test_calibration_claims_are_marked_as_not_evidence():
    cal = claims._claim("5b_si", "5b", "hold", claims.CALIBRATION, "-1.47 N·m", -1.47, "-1.47", target=-1.47)
    oos = _order_claim("1a_x", 0.1)
    assert cal.counted.startswith("no") and "calibration target" in cal.counted and oos.counted == "yes"


def test_the_largest_error_has_no_bootstrap_interval_only_the_seeds_one():
    cl = [claims._claim("3b", "3b", "largest", claims.OUT_OF_SAMPLE, "30–40 N", v, f"{v} N")
          for v in (25.4, 29.4, 39.8)]
    assert cl[0].ci_low is None and cl[0].robust == "n/a"  # a resampled maximum cannot exceed the recorded one
    out = seeds.over_seeds([cl[0]], {1000: [cl[1]], 2000: [cl[2]]}, 0)[0]
    assert out.ci_low < 25.4 and out.ci_high > 39.8 and out.verdict == "mixed"


def test_the_unrotated_measured_only_force_is_the_rotated_one_put_back_into_the_base_axes():
    rng = np.random.default_rng(1)
    n = 500
    c, s = np.cos(np.pi / 2), np.sin(np.pi / 2)
    rot = np.array([[c, -s, 0, 0], [s, c, 0, 0], [0, 0, 1, 0], [0, 0, 0, 1]])
    truth = rng.normal(0, 2, (n, 3))
    frame = pd.DataFrame({**{f"truth_F{a}": truth[:, i] for i, a in enumerate("xyz")},
                          **{f"measured_only_F{a}": truth[:, i] for i, a in enumerate("xyz")}})
    df = tables.unrotated({"si": frame, "classic": frame}, {"si": {"sensor_to_base": rot.tolist(), "frame": "sensor"},
                                                           "classic": {"sensor_to_base": rot.tolist(),
                                                                       "frame": "sensor"}})
    assert list(df["robot"]) == ["si", "si"]  # the Si only: the authors rotated every Classic force
    ours, theirs = df.iloc[0], df.iloc[1]
    assert ours["Ave"] == pytest.approx(0.0)
    # Rz(90°) maps sensor axes to base axes: a force along sensor x points along base y, so the unrotated x
    # component is minus the sensor's y: its RMSE against the sensor's x is that of (−y − x)
    assert theirs["Fx"] == pytest.approx(np.sqrt(np.mean((-truth[:, 1] - truth[:, 0]) ** 2)))
    assert theirs["Fy"] == pytest.approx(np.sqrt(np.mean((truth[:, 0] - truth[:, 1]) ** 2)))
    assert theirs["Fz"] == pytest.approx(0.0)
    from forceest.core.forces import to_sensor_frame

    back = to_sensor_frame(np.column_stack([-truth[:, 1], truth[:, 0], truth[:, 2]]), rot)  # base → sensor
    assert back == pytest.approx(truth)


def test_replicate_seeds_follow_the_count_and_the_run_seed():
    p = load_params("params.yaml")
    assert p.replicates.count == 2 and replicate_seeds(p) == [1000, 2000]
    assert replicate_seeds(dataclasses.replace(p, seed=7)) == [1007, 2007]
    assert replicate_seeds(load_params("params/seeds.yaml")) == [1000, 2000, 3000, 4000]
    assert replicate_seeds(load_params("params/lab.yaml")) == []  # a lab's own recordings: one replicate
    lab_default = from_flat({"data.source": "files"})  # the default count, on files: still none
    assert lab_default.replicates.count == 2 and replicate_seeds(lab_default) == []


@pytest.mark.parametrize("count", [-1, 51, "two", 1.5, True])
def test_a_bad_replicate_count_names_the_key(count):
    with pytest.raises(ConfigError, match=r"replicates\.count"):
        params_from_dict({"replicates": {"count": count}})


def test_the_mean_over_seeds_reads_in_the_unit_of_its_claim():
    cal = claims._claim("5a_si", "5a", "transient", claims.CALIBRATION, "~10 ms", 0.0009, "0.9 ms", target=0.010)
    out = seeds.over_seeds([cal], {1000: [dataclasses.replace(cal, ours=0.0003)]}, 0)[0]
    assert out.ours_text.startswith("0.6 ms (mean of 2 seeds); seed 0: 0.9 ms")
    assert claims.shown("5b", -1.4725) == "−1.472 N·m" and claims.shown("2a", 19.2) == "19.20×"


def _frames(errs: dict[str, float], seed: int, n: int = 2000) -> pd.DataFrame:
    """A contact set with the sensor's force and every Table II column (and its _sma) off by a normal error."""
    rng = np.random.default_rng(seed)
    truth = rng.normal(0, 5, (n, 3))
    cols = {f"truth_F{a}": truth[:, i] for i, a in enumerate("xyz")}
    for m, e in errs.items():
        for col in (m, f"{m}_sma"):
            noise = rng.normal(0, e, (n, 3))
            cols.update({f"{col}_F{a}": truth[:, i] + noise[:, i] for i, a in enumerate("xyz")})
    return pd.DataFrame(cols)


ERRS = {"measured_only": 3.0, "bias": 2.0, "vector_search": 1.5, "lstm": 1.0}


def test_table2_over_seeds_is_every_cell_with_the_claims_interval_rule():
    main = {"classic": _frames(ERRS, 0), "si": _frames(ERRS, 1)}
    reps = {1000: {"classic": _frames({m: 1.3 * e for m, e in ERRS.items()}, 2), "si": _frames(ERRS, 3)},
            2000: {"classic": _frames({m: 0.8 * e for m, e in ERRS.items()}, 4), "si": _frames(ERRS, 5)}}
    df = seeds.table2_seeds(main, reps, 0)
    assert len(df) == 2 * 4 * 4 and list(df["row"][:4]) == ["Fx Cls"] * 4  # row by row, the four methods in each
    assert set(df.loc[df["robot"] == "si", "column"]) == {"measured_only", "bias", "vector_search_sma", "lstm_sma"}
    r = df[(df["row"] == "Fy Cls") & (df["method"] == "lstm")].iloc[0]
    per = [float(np.sqrt(np.mean((f["classic"]["lstm_Fy"] - f["classic"]["truth_Fy"]) ** 2)))
           for f in (main, reps[1000], reps[2000])]
    assert (r["seed0"], r["seed1000"], r["seed2000"]) == pytest.approx(per) and r["main"] == r["seed0"]
    within = [float(np.std(claims.Replicates(f["classic"], s).rmse("lstm")[:, 1], ddof=1))
              for s, f in ((0, main), (1000, reps[1000]), (2000, reps[2000]))]
    sd = max(float(np.std(per, ddof=1)), float(np.mean(within)))  # the claims' guard
    half = stats.t.ppf(0.975, 2) * sd / np.sqrt(3)
    assert (r["ci_low"], r["ci_high"]) == pytest.approx((np.mean(per) - half, np.mean(per) + half))
    assert r["paper"] == 0.90 and r["ratio_to_paper"] == pytest.approx(np.mean(per) / 0.90)
    assert r["within_1_5x"] == (1 / 1.5 <= r["ratio_to_paper"] <= 1.5)
    ave = df[(df["row"] == "Ave Si") & (df["method"] == "bias")].iloc[0]
    axes = df[df["row"].isin(["Fx Si", "Fy Si", "Fz Si"]) & (df["method"] == "bias")]
    assert ave["mean"] == pytest.approx(axes["mean"].mean())  # the Ave row: the mean of the axes, per seed


def test_table2_over_one_seed_keeps_the_main_runs_bootstrap_and_a_unit_has_no_paper_number():
    df = seeds.table2_seeds({"si_b": _frames(ERRS, 6)}, {}, 0)
    r = df[(df["row"] == "Fz Si-b") & (df["method"] == "vector_search")].iloc[0]
    assert r["seeds"] == 1 and r["column"] == "vector_search_sma" and np.isnan(r["between_sd"])
    boot = claims.Replicates(_frames(ERRS, 6), 0).rmse("vector_search_sma")[:, 2]
    assert (r["ci_low"], r["ci_high"]) == pytest.approx(np.quantile(boot, [0.025, 0.975]))
    assert np.isnan(r["paper"]) and not r["within_1_5x"]
    h = tables.table2_headline(pd.DataFrame(columns=["row"]), df)
    assert "table2_seed_mean_all_cells" not in h and h["table2_band"] == 1.5  # one seed: no "mean over seeds"
    assert seeds.table2_seeds({}, {}, 0).empty  # no F/T sensor: no cell
