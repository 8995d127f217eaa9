"""The learning curve (issue 22): budgets read from one fit, the fitted law, its reading, the CPU projection."""

from __future__ import annotations

import dataclasses

import numpy as np
import pandas as pd
import pytest
import torch

from forceest.base.config import ConfigError, Params, validate
from forceest.data import preprocess
from forceest.estimators import LSTMEstimator
from forceest.report import curve as report_curve
from forceest.report import readings
from helpers import synthetic

SMALL = dict(hidden=8, head=4, window=100, val_every=2, patience=50, plateau_patience=1, batch=2, threads=1,
             progress=False)


def _parts():
    return preprocess.split(synthetic(n=2400, seed=3, episodes=2), (0.8, 0.1, 0.1), 100)


def test_a_budget_read_from_one_fit_is_the_fit_with_that_budget():
    """fit_budgets(…, [2, 4, 6]) gives, at each budget E, the weights a separate fit with epochs=E gives, bit for
    bit (the prefix rule the learning curve's epoch axis rests on), and the main budget's is a plain fit's."""
    parts = _parts()
    budgets = LSTMEstimator(epochs=6, **SMALL).fit_budgets(parts.train, parts.val, [2, 4, 6])
    assert sorted(budgets) == [2, 4, 6]
    for e in (2, 6):
        alone = LSTMEstimator(epochs=e, **SMALL).fit(parts.train, parts.val)
        for a, b in zip(budgets[e].nets_, alone.nets_, strict=True):
            sa, sb = a.state_dict(), b.state_dict()
            assert all(torch.equal(sa[k], sb[k]) for k in sa), e
        np.testing.assert_array_equal(budgets[e].predict_torque(parts.test), alone.predict_torque(parts.test))
    # budgets 2 and 6 really differ (the curve is not flat by construction)
    assert any(not torch.equal(a.state_dict()["lstm.weight_hh_l0"], b.state_dict()["lstm.weight_hh_l0"])
               for a, b in zip(budgets[2].nets_, budgets[6].nets_, strict=True))


def test_budgets_that_break_the_prefix_rule_are_refused():
    parts = _parts()
    with pytest.raises(ValueError, match="multiples of lstm.val_every = 2"):
        LSTMEstimator(epochs=5, **SMALL).fit_budgets(parts.train, parts.val, [3, 5])


def test_the_cpu_projection_states_a_positive_time_from_a_measured_step():
    est = LSTMEstimator(epochs=10, **SMALL)
    proj = est.projected_seconds(n_windows=20, steps=1, windows=2)
    assert proj["device"] == "cpu" and proj["workers"] == 1
    assert proj["ms_per_window_epoch"] > 0
    # linear in windows and epochs: the projection of twice the data is twice the time (same measured step)
    assert proj["seconds"] == pytest.approx(proj["ms_per_window_epoch"] / 1e3 * 20 * 10 * 6)


def test_the_saturating_law_recovers_known_parameters():
    x = np.array([0.5, 1, 2, 5, 10, 20.0])
    a, b, c = report_curve.fit_law(x, 0.4 + 2.0 * x ** -0.7)
    assert (a, b, c) == pytest.approx((0.4, 2.0, 0.7), rel=1e-5)


def _points(noise: float = 0.02, sizes=(0.5, 1.0, 2.0, 5.0), epoch_minutes: float = 0.5, reps: int = 3
            ) -> pd.DataFrame:
    rng = np.random.default_rng(0)
    rows = []
    for robot, (a, b, c) in {"classic": (0.3, 0.5, 0.8), "si": (1.0, 4.0, 0.5)}.items():
        for m in sizes:
            for r in range(reps):
                y = (a + b * m ** -c) * (1 + noise * rng.standard_normal())
                rows.append({"robot": robot, "replicate": str(r), "minutes": m, "method": "lstm", "epochs": 60,
                             "rmse": y})
            for e in (10, 20, 40):
                if m == 0.5:
                    rows.append({"robot": robot, "replicate": "0", "minutes": m, "method": "lstm", "epochs": e,
                                 "rmse": a + b * m ** -c + 1.0 / e})
    raw = pd.DataFrame(rows).assign(axis="Ave")
    return report_curve.points(raw, None, main_epochs=60, epoch_minutes=epoch_minutes)


def test_the_law_is_extrapolated_exactly_from_exact_points_and_its_interval_grows_with_the_noise():
    truths = {"classic": 0.3 + 0.5 * 50.0 ** -0.8, "si": 1.0 + 4.0 * 50.0 ** -0.5}
    exact = report_curve.laws(_points(noise=0.0), 50.0, 1000, seed=0)
    data = exact[exact["axis"] == "minutes"].set_index("robot")
    for robot, truth in truths.items():
        assert data.loc[robot, "value"] == pytest.approx(truth, rel=1e-4), robot
        assert data.loc[robot, "ci_low"] == pytest.approx(truth, rel=1e-3) == data.loc[robot, "ci_high"]
        assert data.loc[robot, "sizes"] == 4 and data.loc[robot, "points"] == 12 and not data.loc[robot, "c_at_bound"]
    assert set(exact["axis"]) == {"minutes", "epochs"} and list(exact.columns) == list(report_curve.LAW_COLUMNS)

    def width(noise):
        f = report_curve.laws(_points(noise=noise, reps=3), 50.0, 1000, seed=0)
        f = f[f["axis"] == "minutes"].set_index("robot")
        return f["ci_high"] - f["ci_low"]

    assert (width(0.05) > width(0.01)).all()
    pts = _points(reps=3)  # same points, same seed: the same bytes
    pd.testing.assert_frame_equal(report_curve.laws(pts, 50.0, 1000, seed=0),
                                  report_curve.laws(pts, 50.0, 1000, seed=0))


def test_no_law_from_fewer_than_three_sizes_and_no_reading_then():
    fits = report_curve.laws(_points(sizes=(0.5, 1.0), epoch_minutes=9.0), 50.0, 1000, seed=0)
    assert fits.empty and list(fits.columns) == list(report_curve.LAW_COLUMNS)
    assert readings.curve_extrapolation(fits).empty


def test_the_extrapolation_reading_places_the_paper_against_the_interval():
    base = {"method": "lstm", "axis": "minutes", "value": 1.0, "ci_low": 0.8, "ci_high": 1.2, "x_at": 50.0,
            "largest_measured": 2.0}
    fits = pd.DataFrame([{**base, "robot": "si", "paper": 0.5}, {**base, "robot": "classic", "paper": 1.1}])
    out = readings.curve_extrapolation(fits).set_index("key")
    assert out.loc[readings.key(robot="si", axis="minutes"), "result"] == "below the interval"
    assert out.loc[readings.key(robot="si", axis="minutes"), "value"] == pytest.approx((2.0 - 1.0) / (2.0 - 0.5))
    assert out.loc[readings.key(robot="classic", axis="minutes"), "result"] == "inside the interval"


def test_main_points_take_the_table2_protocol_cells():
    ext = pd.DataFrame([
        {"row": "Ave Si", "robot": "si", "method": "lstm", "filtered": True, "rmse": 2.0},
        {"row": "Ave Si", "robot": "si", "method": "lstm", "filtered": False, "rmse": 3.0},
        {"row": "Ave Si", "robot": "si", "method": "hybrid", "filtered": False, "rmse": 1.5},
        {"row": "Fx Si", "robot": "si", "method": "hybrid", "filtered": False, "rmse": 9.0},
        {"row": "Ave Si", "robot": "si", "method": "oracle", "filtered": False, "rmse": 0.1}])
    main = report_curve.main_points(ext, 5.0, 60, 5).set_index("method")
    assert main.loc["lstm", "rmse"] == 2.0  # the Si NN after the SMA, as Table II
    assert main.loc["hybrid", "rmse"] == 1.5 and main.loc["hybrid", "epochs"] == 5
    assert "oracle" not in main.index and set(main["replicate"]) == {"main"}


@pytest.mark.parametrize("change, field", [({"minutes": [0.001]}, "curve.minutes"),
                                           ({"epochs": [7]}, "curve.epochs"),
                                           ({"epoch_minutes": 3.0}, "curve.epoch_minutes"),
                                           ({"replicates": 0}, "curve.replicates")])
def test_bad_curve_params_name_the_key(change, field):
    p = Params()
    with pytest.raises(ConfigError, match=field.replace(".", r"\.")):
        validate(dataclasses.replace(p, curve=dataclasses.replace(p.curve, **change)))


def test_the_runner_keeps_volatile_lines_out_of_the_notebook():
    from forceest.app.runner import _drop_volatile
    from forceest.base.names import VOLATILE

    outs = [{"output_type": "stream", "name": "stderr", "text": f"{VOLATILE}about 3.2 min\nkept\n"},
            {"output_type": "stream", "name": "stderr", "text": f"{VOLATILE}only this\n"},
            {"output_type": "execute_result", "data": {"text/plain": "1"}}]
    out = _drop_volatile(outs)
    assert [o.get("text") for o in out] == ["kept\n", None]


def test_a_size_whose_validation_split_is_empty_is_refused_before_any_fit():
    """30 s at 200 Hz with 1000-sample windows: the 80/10/10 cuts snap to 5000 and 5000, so no validation data
    (an NN would never leave its initial weights); the curve names the key instead of scoring it."""
    from forceest.analysis import curve

    rec = synthetic(n=12000, seed=1)
    with pytest.raises(ValueError, match=r"curve\.minutes: 0\.5 min leaves an empty validation"):
        curve.one_size(Params(), "si", rec, 0.5, rec, 0)
