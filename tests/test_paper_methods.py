"""The paper's methods as its authors ran them (the authors' baseline notebooks), the oracle, and the claim checks."""

from __future__ import annotations

import numpy as np
import pandas as pd
import pytest

from forceest.base.config import params_from_dict
from forceest.data import schema
from forceest.estimators import BiasCompensation, Oracle, ScaledVectorSearch, VectorSearch
from forceest.report import claims
from helpers import synthetic


def _with_still_segments(noise: float, segments=((1000, 1400), (3000, 3300))) -> tuple[schema.Recording, np.ndarray]:
    rec = synthetic(4000, seed=1)
    f = rec.frame
    rng = np.random.default_rng(7)
    offset = np.array([0.3, -1.2, 2.0, 0.01, -0.02, 0.0])
    still = np.zeros(len(f), bool)
    for a, b in segments:
        still[a:b] = True
        for j in range(6):
            f.loc[a:b - 1, schema.Q[j]] = f.loc[a, schema.Q[j]]  # the arm rests at one pose per segment
    for j in range(6):
        f.loc[still, schema.QD[j]] = 0.0
        f.loc[still, schema.TAU[j]] = offset[j]
        f[schema.QD[j]] += rng.normal(0.0, noise, len(f))  # encoder-derived velocity noise everywhere
    return rec, offset


def test_bias_threshold_follows_the_velocity_noise_and_counts_poses():
    rec, offset = _with_still_segments(noise=0.01)
    est = BiasCompensation(noise_multiple=3.0).fit(rec)
    # σ̂ from first differences: the white noise (σ = 0.01) plus the motion's own small differences
    assert np.all(est.thresholds_ >= 0.8 * 0.03) and np.all(est.thresholds_ <= 2.5 * 0.03)
    assert 0.9 * 700 <= est.n_still_ <= 700 + 20  # ≈ the 700 still samples (3σ keeps 98 % of them)
    assert est.n_poses_ >= 2
    np.testing.assert_allclose(est.bias_, offset, atol=0.15)
    assert est.warnings_ == []


def test_bias_warns_on_few_samples_and_one_pose():
    rec, _ = _with_still_segments(noise=0.0, segments=((1000, 1050),))
    est = BiasCompensation(velocity_threshold=1e-6).fit(rec)
    assert est.n_still_ == 50 and est.n_poses_ == 1
    assert any("only 50" in w for w in est.warnings_) and any("single pose" in w for w in est.warnings_)


def test_bias_without_any_still_sample_says_so():
    rec = synthetic(2000, seed=3)
    est = BiasCompensation(velocity_threshold=1e-9).fit(rec)
    assert est.n_still_ == 0 and "no near-static sample" in est.warnings_[0]
    assert np.isfinite(est.bias_).all()


def test_vector_search_is_raw_by_default_and_scaled_is_a_separate_method():
    train, test = synthetic(2000, seed=3), synthetic(300, seed=4)
    train.frame["q3"] *= 100.0  # one feature on a much larger scale: raw and scaled searches must differ
    test.frame["q3"] *= 100.0
    raw, scaled = VectorSearch().fit(train), ScaledVectorSearch().fit(train)
    assert np.all(raw.mean_ == 0) and np.all(raw.std_ == 1) and not raw.scaled
    x_tr, x_te = train.array(schema.Q + schema.QD), test.array(schema.Q + schema.QD)
    d = ((x_te[:, None, :] - x_tr[None]) ** 2).sum(-1)
    _, ids = raw.search(x_te.astype(np.float32))
    assert (ids[:, 0] == d.argmin(axis=1)).mean() > 0.98  # the nearest neighbour in raw units
    assert (raw.predict_torque(test) != scaled.predict_torque(test)).any(axis=1).mean() > 0.1


def test_oracle_recovers_the_true_tip_force_pinning_signs_and_frames():
    from forceest.core.estimation import estimate_forces
    from forceest.data.preprocess import resample
    from forceest.sim import simulate

    rec = resample(simulate("si", "contact", 4.0, seed=0), 200.0)
    params = params_from_dict({"forces": {"frame": "base"}})
    frame, meta = estimate_forces(params, rec, {"oracle": Oracle().fit(rec)})
    est = frame[["oracle_Fx", "oracle_Fy", "oracle_Fz"]].to_numpy()
    true = frame[["gt_Fx", "gt_Fy", "gt_Fz"]].to_numpy()
    assert np.abs(true).max() > 5.0  # there is a real contact force to get right
    assert np.sqrt(np.mean((est - true) ** 2)) < 0.1 * np.abs(true).std()


def test_contact_without_sensor_to_base_is_compared_in_base_axes():
    from forceest.core.estimation import estimate_forces
    from forceest.data.preprocess import resample
    from forceest.estimators import MeasuredOnly
    from forceest.sim import simulate

    rec = resample(simulate("classic", "contact", 2.0, seed=0), 200.0)
    rec.meta["sensor_to_base"] = None
    for frame_name in ("sensor", "base"):
        frame, meta = estimate_forces(params_from_dict({"forces": {"frame": frame_name}}), rec,
                                      {"measured_only": MeasuredOnly().fit(rec)})
        assert meta["frame"].startswith("base")
        np.testing.assert_array_equal(frame["truth_Fx"].to_numpy(), rec.frame["Fx"].to_numpy())


@pytest.mark.parametrize(("kind", "value", "ours", "target", "ok"), [
    ("order", 0.0, 0.1, None, True), ("order", 0.0, -0.1, None, False),
    ("interval", (2.0, 3.0), 2.5, None, True), ("interval", (2.0, 3.0), 3.5, None, False),
    ("relative", 0.5, 13.0, 24.0, True), ("relative", 0.5, 11.0, 24.0, False),
    ("absolute", 0.01, 0.021, 0.03, True), ("absolute", 0.01, 0.019, 0.03, False),
    ("below", 1 / 3, 0.2, None, True), ("below", 1 / 3, 0.4, None, False),
])
def test_tolerance_kinds(kind, value, ours, target, ok):
    assert claims._check(kind, value, ours, target) is ok


def test_claims_follow_the_table_and_flag_a_fragile_verdict():
    """A frame where the NN beats the baselines by a wide margin, and one where it ties them."""
    rng = np.random.default_rng(0)
    n = 4000
    truth = rng.normal(0, 5, (n, 3))

    def frame(nn_err: float) -> pd.DataFrame:
        cols = {f"truth_{a}": truth[:, i] for i, a in enumerate(("Fx", "Fy", "Fz"))}
        for m, e in (("measured_only", 3.0), ("bias", 2.0), ("vector_search", 1.0), ("lstm", nn_err),
                     ("lstm_sma", nn_err)):
            noise = rng.normal(0, e, (n, 3))
            cols.update({f"{m}_{a}": truth[:, i] + noise[:, i] for i, a in enumerate(("Fx", "Fy", "Fz"))})
        return pd.DataFrame(cols)

    wide = {c.id: c for c in claims.rmse_claims({"classic": frame(0.3)})}
    assert wide["1a_classic"].verdict == "holds" and wide["1a_classic"].robust == "yes"
    assert wide["1b_classic"].verdict == "holds"
    tie = {c.id: c for c in claims.rmse_claims({"classic": frame(1.0)})}
    assert tie["1a_classic"].robust == "no"  # a 0-difference cannot be a significant win
    assert tie["1a_classic"].ci_low < 0 < tie["1a_classic"].ci_high


def test_sensitivity_reading_finds_the_level_that_reproduces_the_ordering():
    from forceest.studies.sensitivity.tables import paper_ave, reading

    rows = []
    for level, nn_si in ((1.0, 9.0), (2.0, 2.5)):  # the NN is worst at level 1, 3.4× better at level 2
        for robot in ("classic", "si"):
            ave = dict(paper_ave(robot))
            if robot == "si":
                ave["lstm"] = nn_si
            for m, v in ave.items():
                rows.append({"factor": "sense_noise", "level": level, "robot": robot, "method": m, "axis": "Ave",
                             "rmse": v})
    out = reading(pd.DataFrame(rows)).set_index("level")
    assert not out.loc[1.0, "ordering"] and not out.loc[1.0, "nn_best_si"]
    assert out.loc[2.0, "ordering"] and out.loc[2.0, "nn_best_classic"]
    np.testing.assert_allclose(out.loc[2.0, "si_vs_over_nn"], 7.43 / 2.5)
    np.testing.assert_allclose(out.loc[2.0, "ratio_to_paper_classic"], 1.0)
    np.testing.assert_allclose(out.loc[2.0, "ratio_to_paper_si"], (2.5 / 2.16) ** 0.25)


def test_claim7_variants_change_one_factor_at_a_time():
    from forceest.analysis.ablation import EFFECTS, _variant

    si, si_opts = _variant("si")
    for effect, name in EFFECTS.items():
        robot, opts = _variant(name)
        changed = {"gains": robot.spec.kp != si.spec.kp or robot.spec.ki != si.spec.ki,
                   "gravity_ff": opts.gravity_feedforward != si_opts.gravity_feedforward,
                   "ripple": opts.pwm_ripple != si_opts.pwm_ripple}
        expected = {"no_ripple": {"ripple"}, "gravity_ff": {"gravity_ff"}, "classic_gains": {"gains"},
                    "all": {"gains", "gravity_ff", "ripple"}}[effect]
        assert {k for k, v in changed.items() if v} == expected


def test_a_ci_spanning_the_band_is_not_robust():
    c = claims._claim("2a", "2a", "t", claims.OUT_OF_SAMPLE, "2–3×", 1.9, "1.9×", reps=np.linspace(1.0, 4.0, 500))
    assert c.verdict == "does not hold" and c.robust == "no"
    c = claims._claim("2a", "2a", "t", claims.OUT_OF_SAMPLE, "2–3×", 2.5, "2.5×", reps=np.linspace(2.2, 2.8, 500))
    assert c.verdict == "holds" and c.robust == "yes"


def test_the_papers_own_numbers_pass_the_claim_checks():
    """A tolerance the paper itself fails would make its claim unreproducible by construction."""
    from forceest.base import paper
    from forceest.studies.sensitivity.tables import paper_ave, reading

    cls, si = paper_ave("classic"), paper_ave("si")
    assert claims._check(*paper.TOLERANCE["2a"][:2], si["lstm"] / cls["lstm"], None)
    assert claims._check(*paper.TOLERANCE["2b_cls"][:2], 3.07, None)
    assert claims._check(*paper.TOLERANCE["2b_si"][:2], 5.21, None)
    for m in ("bias", "vector_search"):
        assert claims._check(*paper.TOLERANCE["3a"][:2], si[m] / si["lstm"], None)
    pre, post = np.array(paper.TABLE1["pre-filtered"]), np.array(paper.TABLE1["post-filtered"])
    for red, target in zip(100 * (pre - post) / pre, paper.SMA_REDUCTION_PCT, strict=True):
        assert claims._check(*paper.TOLERANCE["4"][:2], red, target)
    rows = [{"factor": "f", "level": 1.0, "robot": r, "method": m, "axis": "Ave", "rmse": v}
            for r in ("classic", "si") for m, v in paper_ave(r).items()]
    assert reading(pd.DataFrame(rows))["ordering"].item()


def test_bias_on_exactly_still_encoders():
    """Real encoders at rest report q̇ = 0 exactly: σ̂ = 0 must still select those samples."""
    rec, offset = _with_still_segments(noise=0.0, segments=((0, 2500),))
    est = BiasCompensation().fit(rec)
    assert est.n_still_ >= 2500 and not any("no near-static" in w for w in est.warnings_)
    np.testing.assert_allclose(est.bias_, offset, atol=1e-9)


def test_the_sweep_runs_each_arm_level_alone_and_the_main_runs_levels_together_in_the_serial_order(monkeypatch):
    """The sensitivity sweep's levels split into units: every arm level off the base (a refit of the main run) alone,
    first; the base levels and the contact-set levels (the main run's estimators) in one last unit. Each level is
    run once and the rows are the serial loop's, in its order."""
    import dataclasses

    from forceest.base.config import Params
    from forceest.studies.sensitivity import analysis as sensitivity

    base = Params()
    p = dataclasses.replace(base, lstm=dataclasses.replace(base.lstm, threads=1),  # one core: in this process
                            sensitivity=dataclasses.replace(base.sensitivity, sense_noise=[0.5, 1.0, 2.0]))
    units = []

    def fake_unit(params, robot, levels, main):
        units.append((list(levels), main))
        return {fl: ([{"method": "lstm", "axis": "Ave", "rmse": fl[1], "contact_speed_rad_s": 0.1}], 0.0)
                for fl in levels}

    monkeypatch.setattr(sensitivity, "_unit", fake_unit)
    rows = sensitivity.run(p, "si", main="here")
    serial = [(f, float(lv)) for f, (_, robots, _) in sensitivity.FACTORS.items() if "si" in robots
              for lv in getattr(p.sensitivity, f)]
    assert list(zip(rows["factor"], rows["level"], strict=True)) == serial
    assert sorted(fl for u, _ in units for fl in u) == sorted(serial)  # each level once
    assert [u for u, _ in units[:-1]] == [[("si_friction", 2.0)], [("sense_noise", 0.5)], [("sense_noise", 2.0)]]
    assert units[-1][0] == [("si_friction", 1.0), ("sense_noise", 1.0), ("contact_speed", 0.25),
                            ("contact_speed", 1.0), ("ft_calibration_deg", 0.25), ("ft_calibration_deg", 2.0)]
    assert {m for _, m in units} == {"here"}


def test_a_sweep_without_the_main_runs_level_is_refused_naming_the_key():
    import re

    from forceest.base.config import ConfigError

    with pytest.raises(ConfigError, match=re.escape("sensitivity.contact_speed: expected a list of positive levels "
                                                    "holding the main run's level 1")):
        params_from_dict({"sensitivity": {"contact_speed": [0.25, 4.0]}}, "p.yaml")
    # a params file of an earlier version is told where a retired key's setting went, not offered a near name
    with pytest.raises(ConfigError, match=re.escape("sensitivity.contact_s: no longer a key: the sweep runs at the "
                                                    "main run's sizes")):
        params_from_dict({"sensitivity": {"contact_s": 30}}, "p.yaml")


def test_table2_protocol_filters_the_si_nn_and_vector_search_only_and_the_book_says_so(monkeypatch):
    """The authors' Si vector-search cells are post-SMA (FACTS §2c: their vector_search.mlx and its saved figure);
    the Si NN row is Table I's post-filtered row; nothing else is filtered. The book's sentence reads the table."""
    from forceest.base import paper
    from forceest.base.names import BASELINES
    from forceest.book.seeds_chapter import SeedsChapter

    cols = {(r, m): paper.protocol_column(r, m) for r in ("classic", "si", "si_b") for m in (*BASELINES, "lstm")}
    assert {k for k, v in cols.items() if v.endswith("_sma")} == {("si", "vector_search"), ("si", "lstm"),
                                                                 ("si_b", "vector_search"), ("si_b", "lstm")}
    want = "on the Si, vector search and the NN after the SMA; every other cell unfiltered"
    assert SeedsChapter.sma_protocol() == want
    monkeypatch.setattr(paper, "SMA_IN_TABLE2", {"classic": ("bias",), "si": ()})
    assert SeedsChapter.sma_protocol() == "on the Classic, bias comp. after the SMA; every other cell unfiltered"
