"""The factorial sensitivity design: its resolution, its corners' levels, its analysis recovering known effects,
and the claims computed from a corner's cells exactly as from a contact set."""

from __future__ import annotations

import dataclasses
import itertools

import numpy as np
import pandas as pd
import pytest

from forceest.analysis import factorial as F
from forceest.config import ConfigError, Params, load_params
from forceest.report import factorial as R


def test_the_design_is_a_resolution_vi_half_fraction_whose_first_corner_is_the_main_run():
    d = F.design()
    assert d.shape == (32, 6) and len({tuple(r) for r in d}) == 32
    assert (d[0] == -1).all()  # every factor at the main run's level
    assert (d.prod(axis=1) == 1).all()  # I = ABCDEF: every word of the defining relation has length 6
    x = R.model_matrix(d)[:, 1:]  # six mains and fifteen two-factor columns: mutually orthogonal, none aliased
    assert np.allclose(x.T @ x, 32 * np.eye(21))
    for i, j, k in itertools.combinations(range(6), 3):  # a three-factor column is aliased with its complement
        rest = [m for m in range(6) if m not in (i, j, k)]
        assert (d[:, [i, j, k]].prod(axis=1) == d[:, rest].prod(axis=1)).all()


def test_a_corner_sets_its_levels_and_the_base_corner_changes_nothing():
    p = Params()
    base = F.levels(p, F.design()[0])
    assert F.corner_params(p, base) is p and F.corner_arm(p, "si", base) is None
    lv = F.levels(p, np.ones(6, dtype=int))
    assert lv == {"friction": 2.0, "effort_noise": 2.0, "rests": False, "contact_speed": 0.25, "mass_scale": 1.2,
                  "epochs_x": 0.5}
    q = F.corner_params(p, lv)
    assert q.lstm.epochs == p.lstm.epochs // 2 and not q.world.teleop.rest and not q.world.teleop.contact_hold
    from forceest.robots import PSM

    ref, arm = PSM.from_name("classic", p.world).spec, F.corner_arm(p, "classic", lv).spec
    assert np.allclose(arm.coulomb[:3], 2 * np.asarray(ref.coulomb[:3])) and arm.coulomb[3:] == ref.coulomb[3:]
    assert np.allclose(arm.sense_noise, 2 * np.asarray(ref.sense_noise))
    assert [b.mass for b in arm.bodies] == pytest.approx([1.2 * b.mass for b in ref.bodies])
    assert arm.counter_bodies[1].mass == pytest.approx(1.2 * ref.counter_bodies[1].mass)


def _synthetic(replicates: int, seed: int = 3):
    """log RMSE = 0.5 + 0.4·friction − 0.2·rests·epochs_x + noise (SD 0.02), effects 2·b."""
    rng = np.random.default_rng(seed)
    d = np.vstack([F.design()] * replicates)
    i = {f: k for k, f in enumerate(F.FACTORS)}
    y = 0.5 + 0.4 * d[:, i["friction"]] - 0.2 * d[:, i["rests"]] * d[:, i["epochs_x"]] + rng.normal(0, 0.02, len(d))
    return d, y


@pytest.mark.parametrize("replicates", [1, 2])
def test_the_effects_recover_a_known_model_and_its_interaction_with_intervals(replicates):
    d, y = _synthetic(replicates)
    e = R.effects(d, y).set_index("term")
    assert e["dof"].iloc[0] == 32 * replicates - 22
    assert e.loc["friction", "low"] <= 0.8 <= e.loc["friction", "high"]
    assert e.loc["rests × epochs_x", "low"] <= -0.4 <= e.loc["rests × epochs_x", "high"]
    assert (e["high"] - e["low"]).max() < 0.1


@pytest.mark.parametrize("replicates", [1, 2])
def test_the_intervals_cover_the_true_effects_95_times_in_100(replicates):
    """Over 300 synthetic designs, each of the 21 intervals covers its true effect (0.8, −0.4 or 0) at close to
    the nominal 95 %: the residual's degrees of freedom are counted right."""
    truth = {"friction": 0.8, "rests × epochs_x": -0.4}
    covered = []
    for seed in range(300):
        e = R.effects(*_synthetic(replicates, seed))
        true = e["term"].map(truth).fillna(0.0)
        covered.append(((e["low"] <= true) & (true <= e["high"])).to_numpy())
    rate = np.mean(covered)
    assert 0.93 <= rate <= 0.97, rate


def test_too_few_runs_for_the_model_are_refused():
    with pytest.raises(ValueError, match="cannot fit 22 terms"):
        R.effects(F.design()[:20], np.zeros(20))


def test_the_written_design_is_read_back_and_analysed(tmp_path, monkeypatch):
    """write → read → the report's tables, with each corner's cells from a known model (no simulation)."""
    p = dataclasses.replace(Params(), factorial=dataclasses.replace(Params().factorial, replicates=2))
    d, y = _synthetic(2)

    def fake(params, robot, corner, replicate, timings=None):
        rm = float(np.exp(y[replicate * 32 + corner])) * (2.0 if robot == "si" else 1.0)
        head = {"corner": corner, "replicate": replicate, "seed": 1000 * replicate,
                **dict(zip(F.FACTORS, F.design()[corner].tolist(), strict=True))}
        rows = [{"quantity": "range", "column": "truth", "axis": a, "value": 50.0} for a in ("Fx", "Fy", "Fz")]
        for m, scale in (("measured_only", 3.0), ("bias", 2.0), ("vector_search", 1.5), ("lstm", 1.0)):
            for col in (m, f"{m}_sma"):
                rows += [{"quantity": "rmse", "column": col, "axis": a, "value": scale * rm * (0.9 if "sma" in col
                                                                                            else 1.0)}
                         for a in ("Fx", "Fy", "Fz")]
                rows.append({"quantity": "max_abs", "column": col, "axis": "Fx", "value": 4 * scale * rm})
        return [{**head, **r} for r in rows]

    monkeypatch.setattr(F, "run_corner", fake)
    for robot in ("classic", "si"):
        assert len(F.write(p, robot, tmp_path)) == 64 * 35  # 35 rows per corner (4 methods), 64 corners
    (tmp_path / "results" / "tables").mkdir(parents=True, exist_ok=True)
    pd.DataFrame({"row": ["Ave Cls", "Ave Si"], "measured_only": [0, 0], "bias": [0, 0], "vector_search": [0, 0],
                  "lstm": [0, 0]}).to_csv(tmp_path / "results" / "tables" / "table2_benchmark.csv", index=False)
    t = R.tables(["classic", "si"], tmp_path)
    eff = t["factorial_effects"].set_index(["response", "term"])
    for resp in ("classic lstm", "si bias"):  # log RMSE: the same effects whatever the cell's scale
        assert eff.loc[(resp, "friction"), "ratio_low"] <= np.exp(0.8) <= eff.loc[(resp, "friction"), "ratio_high"]
    assert eff.loc[("2a", "friction"), "moves"] == False  # noqa: E712 (a ratio of two cells moving together)
    claims = t["factorial_claims"]
    assert len(claims) == 64 * len(R.RULES) and claims.query("claim == '1a_classic'")["holds"].all()
    con = t["factorial_conclusion"].set_index("response")
    assert con.loc["classic lstm", "largest"].startswith("friction ×2.2")
    assert con.loc["1a_si", "holds_runs"] == 64 and con.loc["1a_si", "base_runs"] == 2
    assert len(t["factorial_base"]) == 8 and (t["factorial_base"]["main_run"] == 0).all()
    terms = t["factorial_terms"].set_index("term")
    assert terms.loc["friction", "cells_moved"] == 8 and terms.loc["rests × epochs_x", "cells_moved"] == 8
    assert terms.loc["friction", "ratio_min"] == pytest.approx(np.exp(0.8), rel=0.05)
    false_alarms = terms.drop(["friction", "rests × epochs_x"])
    assert (false_alarms["cells_moved"] > 0).sum() <= 3  # of 19 null terms at 5 % each (one draw moves all 8 cells)


def test_no_replicate_writes_the_design_with_no_row_and_the_report_has_empty_tables(tmp_path):
    for robot in ("classic", "si"):
        assert len(F.write(Params(), robot, tmp_path)) == 0
    (tmp_path / "results" / "tables").mkdir(parents=True)
    pd.DataFrame({"row": ["Ave Cls"], "lstm": [0.0]}).to_csv(tmp_path / "results" / "tables" / "table2_benchmark.csv")
    t = R.tables(["classic", "si"], tmp_path)
    assert all(len(df) == 0 for df in t.values()) and "ratio" in t["factorial_effects"].columns


@pytest.mark.parametrize("text, key", [
    ("factorial: {replicates: -1}", "factorial.replicates"),
    ("factorial: {friction: [2.0, 1.0]}", "factorial.friction"),
    ("factorial: {mass_scale: [1.0]}", "factorial.mass_scale"),
    ("factorial: {rests: [false, true]}", "factorial.rests"),
    ("factorial: {contact_speed: [1.0, 0.0]}", "factorial.contact_speed"),
    ("factorial: {levels: 2}", "factorial.levels"),
])
def test_bad_factorial_params_name_the_key(tmp_path, text, key):
    f = tmp_path / "params.yaml"
    f.write_text(text + "\n")
    with pytest.raises(ConfigError, match=key.replace(".", r"\.")):
        load_params(f)


def test_the_variant_runs_two_replicates_of_the_default_run():
    default, variant = load_params("params.yaml"), load_params("params/factorial.yaml")
    assert default.factorial.replicates == 0 and variant.factorial.replicates == 2
    assert dataclasses.replace(variant, factorial=default.factorial, variant=default.variant) == default
