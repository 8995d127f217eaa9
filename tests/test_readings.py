"""The readings the book prints (forceest.report.readings), on small hand-made tables with known answers,
and the book's text made from them (it formats; it does not decide)."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

from forceest.report import readings

# --- small hand-made tables, as the report stage writes them to results/tables ----------------------


def at_rest_table() -> pd.DataFrame:
    """Joint 1: 3× larger at rest; joint 2: no error while moving (0); joint 3: never moves (NaN)."""
    return pd.DataFrame({"robot": "si", "set": "contact", "joint": [1, 2, 3], "rest_below": [0.01, 0.01, 0.001],
                         "share_at_rest": [0.8, 0.5, 0.25], "rmse_at_rest": [0.3, 0.2, 0.1],
                         "rmse_moving": [0.1, 0.0, np.nan], "share_of_sq_error_at_rest": [0.9, 0.6, 0.1]})


def extended_table() -> pd.DataFrame:
    """The Si has all three methods (model-based / NN 1.5, hybrid / model-based 1.1); the Classic no hybrid."""
    rows = []
    for robot, tag, values in (("si", "Si", {"lstm": 2.0, "model_based": 3.0, "hybrid": 3.3}),
                               ("classic", "Cls", {"lstm": 1.0, "model_based": 4.0})):
        for method, v in values.items():
            for row, filtered, rmse in ((f"Ave {tag}", False, v), (f"Ave {tag}", True, v - 0.5),
                                        (f"Fx {tag}", False, v + 1)):
                rows.append({"row": row, "robot": robot, "method": method, "filtered": filtered,
                             "protocol": "paper" if method == "lstm" else "ours", "rmse": rmse, "ci_low": rmse,
                             "ci_high": rmse, "ratio_to_oracle": 2.0})
    return pd.DataFrame(rows)


def filters_table() -> pd.DataFrame:
    """Two groups: in (si, lstm) the EMA and the (faster, less accurate) one-euro dominate SMA k = 30 and the
    Kalman is the most accurate (but slower); in (si, bias) only the EMA dominates. The EMA is the one family
    that does in both."""
    spec = {  # method: [(family, setting, rmse, latency_ms, group_delay_ms, dominates)]
        "lstm": [("sma", "k=1", 5.0, 0.0, 0.0, False), ("sma", "k=30", 2.0, 72.5, 72.5, False),
                 ("ema", "d=10", 1.5, 50.0, 50.0, True), ("kalman", "q/r=1e-05", 1.0, 100.0, 0.0, False),
                 ("one_euro", "fc=1,beta=0", 1.8, 40.0, 40.0, True)],
        "bias": [("sma", "k=1", 8.0, 0.0, 0.0, False), ("sma", "k=30", 4.0, 72.5, 72.5, False),
                 ("ema", "d=14", 3.0, 70.0, 70.0, True), ("kalman", "q/r=1e-03", 5.0, 10.0, 0.0, False),
                 ("one_euro", "fc=2,beta=0", 4.5, 60.0, 60.0, False)],
    }
    return pd.DataFrame([{"robot": "si", "method": m, "role": "NN" if m == "lstm" else "best baseline",
                          "family": f, "setting": s, "latency_ms": lat, "group_delay_ms": gd, "rmse_ave": e,
                          "pareto": False, "dominates_sma30": dom}
                         for m, rows in spec.items() for f, s, e, lat, gd, dom in rows])


def transfer_table() -> pd.DataFrame:
    """A→B: the LSTM within 5 % at 30 s only, the hybrid at no size; B→A: the LSTM at every size (1.05
    included), the hybrid at 120 s only. The bias
    re-fitted on unit B's first 30 s equals its matched fit exactly, on unit A it does not."""
    matched = {"lstm": 2.0, "hybrid": 3.0, "bias": 4.0, "model_based": 3.5, "vector_search": 5.0,
               "measured_only": 9.0}
    tuned = {("A", "B"): {"lstm": (1.02, 1.10), "hybrid": (1.2, 1.3), "bias": (1.0, 0.9)},
             ("B", "A"): {"lstm": (1.0, 1.05), "hybrid": (1.06, 1.01), "bias": (1.1, 1.0)}}
    rows = []

    def add(scenario, a, b, s, m, ratio):
        rows.append({"robot": "si", "scenario": scenario, "train_unit": a, "test_unit": b, "finetune_s": float(s),
                     "method": m, "rmse_ave": matched[m] * ratio, "ratio_to_matched": ratio})

    for a, b in (("A", "A"), ("B", "B")):
        for m in matched:
            add("matched", a, b, 0.0, m, 1.0)
    for a, b in (("A", "B"), ("B", "A")):
        for m in matched:
            add("transfer", a, b, 0.0, m, 1.5)
        for m in ("lstm", "hybrid", "bias", "model_based", "vector_search"):
            for s, ratio in zip((30.0, 120.0), tuned[(a, b)].get(m, (0.95, 0.97)), strict=True):
                add("fine-tuned", a, b, s, m, ratio)
    return pd.DataFrame(rows)


def sensitivity_table() -> pd.DataFrame:
    """Within a factor 2 on both robots at noise = 1 (and at the boundary 2.0 of the Classic), not elsewhere."""
    return pd.DataFrame({"factor": ["noise", "noise", "noise", "speed"], "level": [0.5, 1.0, 2.0, 1.0],
                         "nn_best_classic": [True, True, False, True], "nn_best_si": [True, False, True, True],
                         "ratio_to_paper_classic": [0.4, 2.0, 1.0, 1.0], "ratio_to_paper_si": [1.0, 1.9, 2.1, np.nan],
                         "si_bias_over_nn": [3.0, 3.0, 3.0, 3.0], "si_vs_over_nn": [3.0, 3.0, 3.0, 3.0],
                         "ordering": [True, False, False, True]})


def table1() -> pd.DataFrame:
    """Table I: the filter raises the Classic's error on every axis, lowers the Si's on two of three."""
    rows = [("classic", "reduction %", -230.0, -10.0, -0.5), ("si", "reduction %", 3.5, 2.5, -1.0),
            ("si", "pre-filtered", 5.9, 5.8, 8.2)]
    return pd.DataFrame(rows, columns=["robot", "row", "Fx", "Fy", "Fz"])


def tables() -> dict[str, pd.DataFrame]:
    filters = filters_table()
    return {"model_based_at_rest": at_rest_table(), "table2_extended": extended_table(), "filters": filters,
            "filters_reading": readings.filters_reading(filters), "unit_transfer": transfer_table(),
            "sensitivity_reading": sensitivity_table(), "table1_filter": table1(), "curve_fit": curve_fit_table(),
            "reference_run": stand_in_table(), "known_load": stand_in_table(0.5), "stand_ins": stand_ins_table(),
            "anatomy": anatomy_table(), "joints": joints_table()}


def anatomy_table() -> pd.DataFrame:
    """The Classic's bias error mostly slow, its NN's mostly offset (x, y, z rows only: the readings use those)."""
    rows = [("classic", "bias", "xyz", 0.5, (0.2, 0.6, 0.15, 0.05)),
            ("classic", "lstm", "xyz", 0.4, (0.7, 0.2, 0.05, 0.05))]
    return pd.DataFrame([{"robot": r, "method": m, "column": m, "axis": a, "rmse": v,
                          **{f"share_{p}": x for p, x in zip(("offset", "slow", "stroke", "fast"), sh, strict=True)}}
                         for r, m, a, v, sh in rows])


def joints_table() -> pd.DataFrame:
    """Joint 2 gives 60 % of the Classic NN's force error."""
    shares = (0.1, 0.6, 0.28, 0.01, 0.005, 0.005)
    return pd.DataFrame([{"robot": "classic", "method": "lstm", "joint": j + 1, "rms": 0.1, "torque_rms": 0.01,
                          "share": x, "total_rms": 0.3} for j, x in enumerate(shares)])


def stand_ins_table() -> pd.DataFrame:
    """The reference run's mean force 0.01 N off the known load on the z axis."""
    ref, known = (0.8, -0.5, 2.01), (0.8, -0.5, 2.0)
    return pd.DataFrame([{"robot": "classic", **{f"reference_mean_F{a}": v for a, v in zip("xyz", ref, strict=True)},
                          **{f"known_F{a}": v for a, v in zip("xyz", known, strict=True)}}])


def stand_in_table(scale: float = 1.0) -> pd.DataFrame:
    """A lab run's errors against a stand-in: measured only 2 N, the model-based baseline 0.4 N after the SMA."""
    rows = [("measured_only", False, 2.0), ("measured_only", True, 1.8), ("lstm", False, 1.0),
            ("model_based", False, 0.5), ("model_based", True, 0.4)]
    return pd.DataFrame([{"robot": "classic", "method": m, "filtered": f, "ave": scale * v} for m, f, v in rows])


def curve_fit_table() -> pd.DataFrame:
    """The NN's law on both robots along minutes, and a model-based row (no reading)."""
    base = {"axis": "minutes", "value": 1.0, "ci_low": 0.8, "ci_high": 1.2, "x_at": 50.0, "largest_measured": 2.0}
    return pd.DataFrame([{**base, "robot": "classic", "method": "lstm", "paper": 0.96},
                         {**base, "robot": "si", "method": "lstm", "paper": 2.16},
                         {**base, "robot": "si", "method": "model_based", "paper": float("nan")}])


def _by_key(df: pd.DataFrame, reading: str) -> pd.DataFrame:
    return df[df["reading"] == reading].set_index("key")


# --- the readings ---------------------------------------------------------------------------------

def test_key_writes_integral_numbers_without_decimals_and_other_floats_exactly():
    assert readings.key(robot="si", joint=np.int64(2)) == "robot=si; joint=2"
    assert readings.key(factor="noise", level=1.0) == readings.key(factor="noise", level=1) == "factor=noise; level=1"
    assert readings.key(level=np.float64(0.1) + 0.2) == "level=0.30000000000000004"  # no rounding: no collision


def test_at_rest_ratio_is_none_where_the_joint_never_moves_or_has_no_error_moving():
    out = _by_key(readings.at_rest(at_rest_table()), "at_rest_over_moving")
    assert out.loc["robot=si; set=contact; joint=1", "value"] == pytest.approx(3.0)
    assert np.isnan(out.loc["robot=si; set=contact; joint=2", "value"])  # 0.2 / 0: no ratio
    assert np.isnan(out.loc["robot=si; set=contact; joint=3", "value"])  # moving NaN
    assert "rmse_at_rest=0.3" in out.loc["robot=si; set=contact; joint=1", "inputs"]
    assert (out["reads"] == "model_based_at_rest").all()


def test_model_based_ratios_use_the_unfiltered_ave_row_of_robots_with_all_three_methods():
    out = readings.model_based(extended_table())
    assert set(out["key"]) == {"robot=si"}  # the Classic has no hybrid
    got = out.set_index("reading")["value"]
    assert got["model_based_over_nn"] == pytest.approx(1.5)  # 3.0 / 2.0, not the filtered or the Fx row
    assert got["hybrid_over_model_based"] == pytest.approx(1.1)


def test_filters_reading_picks_the_most_accurate_dominating_filter():
    read = readings.filters_reading(filters_table()).set_index("method")
    assert read.loc["lstm", "dominant"] == "ema d=10" and read.loc["lstm", "dominant_rmse"] == 1.5
    assert read.loc["lstm", "families_dominating"] == "ema, one_euro"
    assert read.loc["lstm", "lowest_rmse"] == "kalman q/r=1e-05"  # more accurate, but slower: not dominant
    assert read.loc["lstm", "unfiltered_rmse"] == 5.0 and read.loc["lstm", "sma30_rmse"] == 2.0
    assert read.loc["bias", "families_dominating"] == "ema"
    none = filters_table().assign(dominates_sma30=False)
    read = readings.filters_reading(none)
    assert read["dominant"].isna().all() and (read["families_dominating"] == "none").all()


def test_filters_reading_has_the_columns_and_order_of_its_table():
    cols = ["robot", "method", "role", "sma30_rmse", "sma30_latency_ms", "sma30_group_delay_ms", "unfiltered_rmse",
            "dominant", "dominant_rmse", "dominant_latency_ms", "dominant_group_delay_ms", "families_dominating",
            "lowest_rmse", "lowest_rmse_value", "lowest_rmse_latency_ms"]
    read = readings.filters_reading(filters_table())
    assert list(read.columns) == cols and list(read["method"]) == ["lstm", "bias"]


def test_filter_gains_against_the_k30_sma():
    reading = readings.filters_reading(filters_table())
    out = readings.filter_gains(reading)
    v = out.set_index(["reading", "key"])["value"]
    lstm, bias = "robot=si; method=lstm", "robot=si; method=bias"
    assert v["dominant_below_sma30_pct", lstm] == pytest.approx(25.0)  # 1.5 against 2.0
    assert v["lowest_below_sma30_pct", lstm] == pytest.approx(50.0)  # the Kalman's 1.0
    assert v["lowest_latency_over_sma30_ms", lstm] == pytest.approx(27.5)  # 100 − 72.5
    assert v["lowest_latency_over_sma30_ms", bias] == pytest.approx(-2.5)  # the EMA: 70 − 72.5
    no_dominant = readings.filter_gains(readings.filters_reading(filters_table().assign(dominates_sma30=False)))
    assert "dominant_below_sma30_pct" not in set(no_dominant["reading"])


def test_a_family_dominates_everywhere_only_if_it_does_in_every_robot_and_method():
    out = _by_key(readings.filter_families(filters_table()), "family_dominates_sma30_everywhere")
    assert list(out.index) == ["family=ema", "family=kalman", "family=one_euro", "family=sma"]  # alphabetical
    assert out["result"].to_dict() == {"family=ema": "yes", "family=kalman": "no", "family=one_euro": "no",
                                       "family=sma": "no"}
    assert out.loc["family=one_euro", "value"] == 1  # one of the two groups
    other = filters_table()
    other = pd.concat([other, other.assign(robot="classic")], ignore_index=True)
    other.loc[(other["robot"] == "classic") & (other["family"] == "ema"), "dominates_sma30"] = False
    assert (readings.filter_families(other)["result"] == "no").all()


def test_within_5pct_of_matched_names_the_sizes():
    out = _by_key(readings.finetuned_within(transfer_table()), "finetuned_within_5pct")
    res = out["result"]
    assert res["train_unit=A; test_unit=B; method=lstm"] == "at most 5 % above matched at 30 s only"  # 1.02, 1.10
    assert res["train_unit=A; test_unit=B; method=hybrid"] == "more than 5 % above matched at every size"  # 1.2, 1.3
    assert res["train_unit=B; test_unit=A; method=lstm"] == "at most 5 % above matched at every size"  # 1.0, 1.05
    assert res["train_unit=B; test_unit=A; method=hybrid"] == "at most 5 % above matched at 120 s only"  # 1.06, 1.01
    assert out.loc["train_unit=A; test_unit=B; method=lstm", "value"] == 1


def test_within_5pct_boundary_is_inclusive():
    df = transfer_table()
    tuned = (df["scenario"] == "fine-tuned") & (df["method"] == "lstm") & (df["test_unit"] == "B")
    df.loc[tuned, "ratio_to_matched"] = [1.0500001, 1.05]
    res = _by_key(readings.finetuned_within(df), "finetuned_within_5pct")["result"]
    assert res["train_unit=A; test_unit=B; method=lstm"] == "at most 5 % above matched at 120 s only"


def test_bias_refit_equals_matched_to_all_digits_only():
    out = _by_key(readings.bias_refit(transfer_table()), "bias_refit_equals_matched")
    assert out["result"].to_dict() == {"unit=A": "no", "unit=B": "yes"}  # B→A's 30 s is 1.1×, A→B's 1.0×
    df = transfer_table()
    df.loc[(df["scenario"] == "fine-tuned") & (df["method"] == "bias"), "rmse_ave"] *= 1 + 1e-9
    assert (readings.bias_refit(df)["result"] == "no").all()
    assert readings.bias_refit(df[df["scenario"] != "fine-tuned"]).empty  # nothing re-fitted: no reading


def test_within_a_factor_2_of_the_paper_on_both_robots():
    out = readings.within_factor(sensitivity_table())
    assert list(out["result"]) == ["no", "yes", "no", "no"]  # 0.4; 2.0 and 1.9 (inclusive); 2.1; NaN
    assert list(out["key"])[1] == "factor=noise; level=1"
    assert readings.within_factor(sensitivity_table().drop(columns="ratio_to_paper_si")).empty


def test_readings_has_one_row_per_reading_with_its_rule_and_survives_the_csv(tmp_path):
    out = readings.readings(tables())
    assert list(out.columns) == list(readings.COLUMNS)
    assert not out.duplicated(["reading", "key"]).any() and out["rule"].str.len().gt(0).all()
    assert set(out["reads"]) <= set(readings.INPUTS)
    assert len(out) == 3 + 2 + 6 + 4 + 4 + 2 + 4 + 2 + 2 + 2 + 1 + 3 + 1
    by = {(r, k): (v, res)
          for r, k, v, res in zip(out["reading"], out["key"], out["value"], out["result"], strict=True)}
    assert by[("anatomy_dominant", "robot=classic; method=bias")] == (0.6, "slow")
    assert by[("anatomy_best_baseline", "robot=classic")] == (0.5, "bias")
    assert by[("anatomy_joint", "robot=classic; method=lstm")] == (0.6, "joint 2")
    path = tmp_path / "readings.csv"
    out.to_csv(path, index=False)
    back = pd.read_csv(path)
    for col in ("reading", "reads", "key", "inputs", "rule", "result"):
        assert list(back[col].fillna("")) == list(out[col].fillna("")), col
    np.testing.assert_array_equal(back["value"], out["value"])  # exactly, NaN where there is none


def test_the_best_method_against_a_stand_in_and_its_share_of_measured_only():
    out = _by_key(readings.stand_in_best(stand_in_table(), "reference_run"), "reference_run_best")
    assert out.loc["robot=classic", "result"] == "model_based + SMA"
    assert out.loc["robot=classic", "value"] == pytest.approx(0.2)  # 0.4 N over measured only's unfiltered 2 N
    assert len(readings.stand_in_best(stand_in_table().iloc[:0], "known_load")) == 0  # no stand-in: no reading
    agree = _by_key(readings.stand_ins_agree(stand_ins_table()), "stand_ins_agree")
    assert agree.loc["robot=classic", "value"] == pytest.approx(0.01)


def test_table1_filter_effect_names_the_sign_of_the_reduction_on_each_robot():
    out = _by_key(readings.filter_effect(table1()), "table1_filter_effect")
    assert out.loc["robot=classic", "result"] == "raises the error on every axis"
    assert out.loc["robot=classic", "value"] == -230.0  # the worst axis
    assert out.loc["robot=si", "result"] == "lowers the error on 2 of 3 axes"


def test_table2_headline_counts_cells_within_a_symmetric_factor_band_and_the_median_factor_per_role():
    from forceest.base import paper
    from forceest.report.tables import FACTOR_BAND, table2_headline

    # every cell exactly the paper's, but Fx Cls: measured only 2× (out), NN 0.6× (out: below 1 / 1.5, where the
    # old ±50 % band let it in), Fy Cls bias 0.7× and vector search 1.45× (in, either way)
    rows = []
    for name, values in paper.TABLE2.items():
        row = {"row": name, **dict(zip(paper.TABLE2_COLUMNS, values, strict=True))}
        if name == "Fx Cls":
            row["measured_only"] *= 2.0
            row["lstm"] *= 0.6
        if name == "Fy Cls":
            row["bias"] *= 0.7
            row["vector_search"] *= 1.45
        rows.append(row)
    assert FACTOR_BAND == 1.5
    h = table2_headline(pd.DataFrame(rows))
    assert (h["table2_all_cells"], h["table2_all_within_1_5x"]) == (24, 22)
    assert (h["table2_calibration_within_1_5x"], h["table2_out_of_sample_within_1_5x"]) == (11, 11)
    assert "table2_seed_mean_all_cells" not in h  # no seeds table given
    assert h["table2_all_median_factor"] == 1.0  # 20 of 24 cells equal: the median |ln| is 0
    assert h["table2_calibration_cells"] == h["table2_out_of_sample_cells"] == 12


def test_the_band_is_symmetric_in_the_factor():
    from forceest.report.tables import within_band

    r = pd.Series([1 / 1.5, 1 / 1.51, 0.5, 1.0, 1.5, 1.51, 2.0, float("nan")])
    assert list(within_band(r)) == [True, False, False, True, True, False, False, False]
    # half the paper misses exactly as double the paper does
    assert within_band(pd.Series([0.5]))[0] == within_band(pd.Series([2.0]))[0]


def test_the_seed_mean_headline_reads_table2_seeds():
    from forceest.base import paper
    from forceest.report.tables import table2_headline

    t2 = pd.DataFrame([{"row": k, **dict(zip(paper.TABLE2_COLUMNS, v, strict=True))} for k, v in paper.TABLE2.items()])
    seeds = pd.DataFrame([{"row": k, "method": m, "seeds": 3, "ratio_to_paper": 2.0 if k.startswith("Fz") else 1.1}
                          for k in paper.TABLE2 for m in ("measured_only", "bias", "vector_search", "lstm")])
    h = table2_headline(t2, seeds)
    assert h["table2_all_within_1_5x"] == 24  # the main run: every cell the paper's
    assert (h["table2_seed_mean_all_cells"], h["table2_seed_mean_all_within_1_5x"]) == (24, 16)  # Fz rows out
    assert h["table2_seed_mean_out_of_sample_within_1_5x"] == 8


def test_one_number_formatter_never_prints_minus_zero_and_marks_a_missing_value():
    from forceest.base.numbers import fixed, ratio

    assert fixed(-0.0004, 3) == "0.000" and fixed(-0.0006, 3) == "-0.001" and fixed(float("nan")) == "—"
    assert ratio(None) == "—" and ratio(1.234) == "1.23×"


# --- the book formats the readings ------------------------------------------------------------------

@pytest.fixture()
def context(tmp_path):
    """The book's chapters on the studies beyond the paper and on the paper's sweep, composed from the hand-made
    tables written and read back as the report stage and the book do (the results these need, not a whole
    build's)."""
    from types import SimpleNamespace

    from forceest.base.config import Params
    from forceest.book.beyond_chapter import BeyondChapter
    from forceest.book.boxes import Boxes
    from forceest.book.lab_chapter import LabChapter
    from forceest.book.paper_chapters import PaperChapters
    from forceest.book.results import Readings, Results
    from forceest.book.world_chapter import WorldChapter
    from forceest.studies.sensitivity.chapter import SensitivityChapter

    tab = tmp_path / "results" / "tables"
    tab.mkdir(parents=True)
    for name, df in tables().items():
        df.to_csv(tab / f"{name}.csv", index=False)
    read = readings.readings({n: pd.read_csv(tab / f"{n}.csv") for n in readings.INPUTS})
    read.to_csv(tab / "readings.csv", index=False)
    r = Results.__new__(Results)  # the tables above only
    r.root, r.params, r._tables = tmp_path, Params(), {}
    r.t2x_long, r.sens, r.readings = r.tab("table2_extended"), r.tab("sensitivity_reading"), Readings(r.tab("readings"))
    boxes = Boxes(r)
    lab, world = LabChapter(r, boxes), WorldChapter(r)
    return SimpleNamespace(beyond=BeyondChapter(r, boxes), paper=PaperChapters(r, boxes, lab, world),
                           sensitivity=SensitivityChapter(r), params=r.params, results=SimpleNamespace(simulated=True),
                           boxes=SimpleNamespace(fig=lambda name, caption: f"[{name}]"))  # the sweep: no graph


def test_the_book_prints_the_at_rest_and_model_based_readings(context):
    assert context.beyond.at_rest_text() == (
        "si contact, joints 1 / 2 / 3: at rest 80 % / 50 % / 25 % of the samples, the error there 3.0× / — / — the "
        "moving one, carrying 90 % / 60 % / 10 % of the squared error.")
    assert context.beyond.model_based_text() == ("si: NN 2.00 N, model-based 3.00 N, hybrid 3.30 N (model-based / NN = "
                                          "1.50; hybrid / model-based = 1.10).")


def test_the_book_prints_the_filter_readings(context):
    text = context.beyond.filters_text()
    assert "**EMA, d = 10** dominates the k = 30 SMA — 1.5 N at 50 ms measured / 50 ms DC delay" in text
    assert "(25.0 % lower RMSE; families that dominate it: EMA, one-euro)" in text
    assert "Kalman, q/r = 1e-05, 1 N at 100 ms (50 % below the k = 30 SMA, 28 ms more latency than it)" in text
    assert "(25 % below the k = 30 SMA, 2 ms less latency than it)" in text  # 2.5 rounds half to even
    assert text.endswith("in every robot and method: **EMA**.")


def test_the_book_prints_the_transfer_verdicts(context):
    text = context.beyond.transfer_text()
    assert ("A→B, fine-tuned from unit A's weights on 30 s / 120 s of unit B (RMSE / matched): lstm 1.02× / 1.10× "
            "(at most 5 % above matched at 30 s only); hybrid 1.20× / 1.30× (more than 5 % above matched at every "
            "size).") in text
    assert ("lstm 1.00× / 1.05× (at most 5 % above matched at every size); hybrid 1.06× / 1.01× (at most 5 % above "
            "matched at 120 s only)") in text
    assert "equals the matched fit on unit B to all digits" in text


def test_the_book_prints_the_sensitivity_readings(context):
    from forceest.book.builder import environment

    book = Path(__file__).resolve().parents[1] / "book"
    text = environment(book).get_template("sensitivity/chapter.md").render(c=context, p=context.params)
    assert "Errors within a factor 2 of the paper's on both robots" in text
    assert "cells) at: `noise` = 1." in text
    assert "holds at: `noise` = 0.5, `speed` = 1." in text  # the ordering column of sensitivity_reading
    assert "The NN is *not* the best method on the Si at: `noise` = 1." in text


def test_the_book_reads_a_missing_reading_as_none():
    from forceest.book.results import Readings

    rd = Readings(readings.readings(tables()))
    assert math.isnan(rd.value("model_based_over_nn", robot="classic"))
    assert rd.result("finetuned_within_5pct", train_unit="A", test_unit="A", method="lstm") is None
    assert rd.keys("family_dominates_sma30_everywhere", "yes") == [{"family": "ema"}]
    assert rd.value("at_rest_over_moving", robot="si", set="contact", joint=1) == pytest.approx(3.0)
