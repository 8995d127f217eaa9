"""The readings the book prints: every ratio, verdict and threshold rule, computed here from the tables.

The book formats; it does not decide. Each reading is one row of ``results/tables/readings.csv``,
written by the ``report`` stage beside the tables it reads:

- ``reading``: the rule's id (e.g. ``finetuned_within_5pct``);
- ``reads``: the table(s) of ``results/tables`` it is computed from;
- ``key``: which row or group of them, ``name=value; …`` (built by :func:`key`, which the book calls too);
- ``inputs``: the numbers it uses, ``name=value; …``;
- ``rule``: what is computed, in words and symbols;
- ``value``: the number it gives (a ratio, a percentage, a count; empty for a pure verdict);
- ``result``: the verdict where there is one (``yes`` / ``no``, or the words the book prints).

The filter study's own per-(robot, method) reading, :func:`filters_reading`, keeps its table
(``filters_reading.csv``).
"""

from __future__ import annotations

from collections.abc import Mapping

import numpy as np
import pandas as pd

from forceest.base.names import AXES, BASELINES

COLUMNS = ("reading", "reads", "key", "inputs", "rule", "value", "result")
#: the tables of ``results/tables`` (without ``.csv``) that :func:`readings` reads
INPUTS = ("model_based_at_rest", "table2_extended", "filters", "filters_reading", "unit_transfer",
          "sensitivity_reading", "table1_filter", "curve_fit", "reference_run", "known_load", "stand_ins",
          "anatomy", "joints")
#: "at most 5 % above matched": a fine-tuned estimator's RMSE at most this times the matched one's
WITHIN_MATCHED = 1.05
#: "within a factor 2 of the paper's": ratio_to_paper inside [1 / FACTOR, FACTOR] on both robots
FACTOR = 2.0
#: "equals the matched fit to all digits": np.isclose with this rtol (atol 0)
SAME_RTOL = 1e-12


def _text(v) -> str:
    """A key's value as text: an integral number without decimals, any other float exactly (repr)."""
    if isinstance(v, (bool, np.bool_)):
        return str(bool(v))
    if isinstance(v, (int, np.integer)):
        return str(int(v))
    if isinstance(v, (float, np.floating)):
        v = float(v)
        return str(int(v)) if v.is_integer() else repr(v)
    return str(v)


def key(**parts) -> str:
    """The ``key`` of a reading: ``name=value; …`` in the order given."""
    return "; ".join(f"{k}={_text(v)}" for k, v in parts.items())


def _inputs(**values) -> str:
    return "; ".join(f"{k}={v:.6g}" if isinstance(v, (int, float, np.number)) and not isinstance(v, bool)
                     else f"{k}={v}" for k, v in values.items())


def _row(reading: str, reads: str, k: str, inputs: str, rule: str, value=None, result=None) -> dict:
    return {"reading": reading, "reads": reads, "key": k, "inputs": inputs, "rule": rule,
            "value": np.nan if value is None else float(value), "result": result}


def _frame(rows: list[dict]) -> pd.DataFrame:
    return pd.DataFrame(rows, columns=list(COLUMNS)).astype({"value": float})


def _yes(ok: bool) -> str:
    return "yes" if ok else "no"


# --- the model-based baseline ---------------------------------------------------------------------

def at_rest(df: pd.DataFrame) -> pd.DataFrame:
    """Per robot, set and joint of ``model_based_at_rest``: the torque RMSE at rest over the moving one."""
    rows = []
    for r in df.itertuples():
        ok = not (pd.isna(r.rmse_moving) or not r.rmse_moving)
        rows.append(_row("at_rest_over_moving", "model_based_at_rest", key(robot=r.robot, set=r.set, joint=r.joint),
                         _inputs(rmse_at_rest=r.rmse_at_rest, rmse_moving=r.rmse_moving),
                         "rmse_at_rest / rmse_moving (none where rmse_moving is missing or 0)",
                         r.rmse_at_rest / r.rmse_moving if ok else None))
    return _frame(rows)


def model_based(ext: pd.DataFrame) -> pd.DataFrame:
    """Per robot of the extended Table II (Ave row, unfiltered): model-based / NN and hybrid / model-based,
    for the robots that have all three."""
    df = ext[ext["row"].str.startswith("Ave") & ~ext["filtered"].astype(bool)]
    rows = []
    for robot in dict.fromkeys(df["robot"]):
        g = df[df["robot"] == robot].set_index("method")["rmse"]
        if not {"lstm", "model_based", "hybrid"} <= set(g.index):
            continue
        for name, num, den in (("model_based_over_nn", "model_based", "lstm"),
                               ("hybrid_over_model_based", "hybrid", "model_based")):
            rows.append(_row(name, "table2_extended", key(robot=robot), _inputs(**{num: g[num], den: g[den]}),
                             f"{num} / {den}: Ave-row RMSE, unfiltered", g[num] / g[den]))
    return _frame(rows)


# --- the filter study -----------------------------------------------------------------------------

def filters_reading(df: pd.DataFrame, reference_k: int = 30) -> pd.DataFrame:
    """Per robot and method: SMA k = 30, and the filter that dominates it with the lowest RMSE (none: no filter
    of the study is at once as fast, by both latencies, and more accurate)."""
    rows = []
    for (robot, method), g in df.groupby(["robot", "method"], sort=False):
        ref = g[(g["family"] == "sma") & (g["setting"] == f"k={reference_k}")].iloc[0]
        unfiltered = float(g[(g["family"] == "sma") & (g["setting"] == "k=1")]["rmse_ave"].iloc[0])
        row = {"robot": robot, "method": method, "role": ref["role"], "sma30_rmse": ref["rmse_ave"],
               "sma30_latency_ms": ref["latency_ms"], "sma30_group_delay_ms": ref["group_delay_ms"],
               "unfiltered_rmse": unfiltered}
        dom = g[g["dominates_sma30"]]
        best = dom.sort_values(["rmse_ave", "latency_ms"]).iloc[0] if len(dom) else None
        row.update({"dominant": None if best is None else f"{best['family']} {best['setting']}",
                    "dominant_rmse": None if best is None else best["rmse_ave"],
                    "dominant_latency_ms": None if best is None else best["latency_ms"],
                    "dominant_group_delay_ms": None if best is None else best["group_delay_ms"],
                    "families_dominating": ", ".join(sorted(dom["family"].unique())) or "none"})
        low = g.sort_values(["rmse_ave", "latency_ms"]).iloc[0]  # the most accurate at any latency
        row.update({"lowest_rmse": f"{low['family']} {low['setting']}", "lowest_rmse_value": low["rmse_ave"],
                    "lowest_rmse_latency_ms": low["latency_ms"]})
        rows.append(row)
    return pd.DataFrame(rows, columns=FILTERS_READING_COLUMNS)


FILTERS_READING_COLUMNS = ["robot", "method", "role", "sma30_rmse", "sma30_latency_ms", "sma30_group_delay_ms",
                           "unfiltered_rmse", "dominant", "dominant_rmse", "dominant_latency_ms",
                           "dominant_group_delay_ms", "families_dominating", "lowest_rmse", "lowest_rmse_value",
                           "lowest_rmse_latency_ms"]


def filter_gains(reading: pd.DataFrame) -> pd.DataFrame:
    """Per robot and method of ``filters_reading``: how much lower the dominant's and the most accurate
    filter's RMSE is than the k = 30 SMA's [%], and the latency the most accurate one adds over it [ms]."""
    rows = []
    for r in reading.itertuples():
        k = key(robot=r.robot, method=r.method)
        if isinstance(r.dominant, str):
            rows.append(_row("dominant_below_sma30_pct", "filters_reading", k,
                             _inputs(dominant_rmse=r.dominant_rmse, sma30_rmse=r.sma30_rmse),
                             "100 · (1 − dominant_rmse / sma30_rmse)", 100 * (1 - r.dominant_rmse / r.sma30_rmse)))
        rows.append(_row("lowest_below_sma30_pct", "filters_reading", k,
                         _inputs(lowest_rmse_value=r.lowest_rmse_value, sma30_rmse=r.sma30_rmse),
                         "100 · (1 − lowest_rmse_value / sma30_rmse)", 100 * (1 - r.lowest_rmse_value / r.sma30_rmse)))
        rows.append(_row("lowest_latency_over_sma30_ms", "filters_reading", k,
                         _inputs(lowest_rmse_latency_ms=r.lowest_rmse_latency_ms,
                                 sma30_latency_ms=r.sma30_latency_ms),
                         "lowest_rmse_latency_ms − sma30_latency_ms", r.lowest_rmse_latency_ms - r.sma30_latency_ms))
    return _frame(rows)


def filter_families(full: pd.DataFrame) -> pd.DataFrame:
    """Per filter family of ``filters`` (alphabetical): does a member dominate the k = 30 SMA in every robot
    and method studied?"""
    groups = full.groupby(["robot", "method"]).ngroups
    rows = []
    for family, g in full.groupby("family"):
        hit = int(g.groupby(["robot", "method"])["dominates_sma30"].any().sum())
        rows.append(_row("family_dominates_sma30_everywhere", "filters", key(family=family),
                         _inputs(groups_with_a_dominating_member=hit, groups=groups),
                         "a member of the family dominates SMA k = 30 in every (robot, method)", hit,
                         _yes(hit == groups)))
    return _frame(rows)


# --- unit-to-unit transfer ------------------------------------------------------------------------

def _within_words(sizes: pd.Series, ok: pd.Series) -> str:
    if ok.all():
        return "at most 5 % above matched at every size"
    if ok.any():
        return f"at most 5 % above matched at {', '.join(f'{x:g} s' for x in sizes[ok])} only"
    return "more than 5 % above matched at every size"


def finetuned_within(df: pd.DataFrame, methods: tuple[str, ...] = ("lstm", "hybrid")) -> pd.DataFrame:
    """Per direction and fine-tuned method of ``unit_transfer``: at which sizes its RMSE is at most 5 % above the
    matched one (ratio_to_matched ≤ 1.05); ``result`` is the verdict in words, ``value`` how many sizes."""
    rows = []
    for (a, b), g in df[df["scenario"] != "matched"].groupby(["train_unit", "test_unit"], sort=False):
        for m in methods:
            ft = g[(g["scenario"] == "fine-tuned") & (g["method"] == m)].sort_values("finetune_s")
            ok = ft["ratio_to_matched"] <= WITHIN_MATCHED
            rows.append(_row("finetuned_within_5pct", "unit_transfer", key(train_unit=a, test_unit=b, method=m),
                             "; ".join(f"{s:g} s={x:.6g}" for s, x in zip(ft["finetune_s"], ft["ratio_to_matched"],
                                                                         strict=True)),
                             f"ratio_to_matched ≤ {WITHIN_MATCHED:g} at each fine-tuning size", int(ok.sum()),
                             _within_words(ft["finetune_s"], ok)))
    return _frame(rows)


def bias_refit(df: pd.DataFrame, units: tuple[str, ...] = ("A", "B")) -> pd.DataFrame:
    """Per unit of ``unit_transfer``: is the bias re-fitted on the shortest size the matched fit, to all digits?"""
    rows = []
    tuned = df[(df["scenario"] == "fine-tuned") & (df["method"] == "bias")]
    matched = df[(df["scenario"] == "matched") & (df["method"] == "bias")]
    for u in units:
        ft = tuned[tuned["test_unit"] == u].sort_values("finetune_s")
        mt = matched[matched["test_unit"] == u]
        if ft.empty or mt.empty:
            continue
        refit, ref = float(ft["rmse_ave"].iloc[0]), float(mt["rmse_ave"].iloc[0])
        rows.append(_row("bias_refit_equals_matched", "unit_transfer", key(unit=u),
                         _inputs(refit_rmse_ave=refit, finetune_s=float(ft["finetune_s"].iloc[0]),
                                 matched_rmse_ave=ref),
                         f"isclose(refit_rmse_ave, matched_rmse_ave, rtol={SAME_RTOL:g}, atol=0)", None,
                         _yes(bool(np.isclose(refit, ref, rtol=SAME_RTOL, atol=0)))))
    return _frame(rows)


# --- Table I: what the paper's filter does on each robot ----------------------------------------------

def filter_effect(t1: pd.DataFrame) -> pd.DataFrame:
    """Per robot of Table I: does the causal SMA lower the NN's error on every axis, on none, or on some?"""
    rows = []
    for robot in dict.fromkeys(t1["robot"]):
        red = t1[(t1["robot"] == robot) & (t1["row"] == "reduction %")]
        if red.empty:
            continue
        vals = {a: float(red[a].iloc[0]) for a in ("Fx", "Fy", "Fz")}
        lower = sum(v > 0 for v in vals.values())
        words = ("lowers the error on every axis" if lower == 3 else "raises the error on every axis" if lower == 0
                 else f"lowers the error on {lower} of 3 axes")
        rows.append(_row("table1_filter_effect", "table1_filter", key(robot=robot), _inputs(**vals),
                         "sign of Table I's reduction % per axis (> 0: the filter lowers the RMSE)", min(vals.values()),
                         words))
    return _frame(rows)


# --- a lab's run without an F/T sensor ----------------------------------------------------------------

def stand_in_best(df: pd.DataFrame, table: str) -> pd.DataFrame:
    """Per robot of ``reference_run`` / ``known_load``: the method (unfiltered or after the SMA) with the lowest
    Ave RMSE against the stand-in, and that RMSE as a fraction of measured only's (unfiltered)."""
    rows = []
    for robot in dict.fromkeys(df["robot"]):
        g = df[df["robot"] == robot]
        mo = g[(g["method"] == "measured_only") & ~g["filtered"].astype(bool)]
        best = g.loc[g["ave"].idxmin()]
        name = f"{best['method']}{' + SMA' if bool(best['filtered']) else ''}"
        ratio = float(best["ave"]) / float(mo["ave"].iloc[0]) if len(mo) and float(mo["ave"].iloc[0]) > 0 else None
        rows.append(_row(f"{table}_best", table, key(robot=robot), _inputs(best=name, ave=float(best["ave"])),
                         "lowest Ave RMSE over the methods, unfiltered and filtered; value: over measured only's",
                         ratio, name))
    return _frame(rows)


def stand_ins_agree(df: pd.DataFrame) -> pd.DataFrame:
    """Per robot with both stand-ins: how far the reference run's mean force lies from the known load (the
    largest axis difference [N]): near 0, the two tables score against the same force."""
    rows = []
    for r in df.itertuples():
        ref = [getattr(r, f"reference_mean_{a}") for a in AXES]
        known = [getattr(r, f"known_{a}") for a in AXES]
        if pd.isna(ref).any() or pd.isna(known).any():
            continue
        gap = float(np.max(np.abs(np.subtract(ref, known))))
        rows.append(_row("stand_ins_agree", "stand_ins", key(robot=r.robot), _inputs(
            **{f"reference_{a}": v for a, v in zip(AXES, ref, strict=True)},
            **{f"known_{a}": v for a, v in zip(AXES, known, strict=True)}),
            "largest |reference run's mean − known load| over the axes [N]", gap, None))
    return _frame(rows)


# --- the sensitivity sweep ------------------------------------------------------------------------

def within_factor(sens: pd.DataFrame) -> pd.DataFrame:
    """Per factor and level of ``sensitivity_reading``: are the errors within a factor 2 of the paper's on both
    robots (0.5 ≤ ratio_to_paper ≤ 2, the geometric mean over each robot's four Ave-row cells)?"""
    cols = ("ratio_to_paper_classic", "ratio_to_paper_si")
    if not set(cols) <= set(sens.columns):
        return _frame([])
    rows = []
    for r in sens.itertuples():
        cls, si = r.ratio_to_paper_classic, r.ratio_to_paper_si
        ok = all(1 / FACTOR <= x <= FACTOR for x in (cls, si))  # NaN: not within
        rows.append(_row("within_factor2_of_paper", "sensitivity_reading", key(factor=r.factor, level=r.level),
                         _inputs(ratio_to_paper_classic=cls, ratio_to_paper_si=si),
                         f"{1 / FACTOR:g} ≤ ratio_to_paper ≤ {FACTOR:g} on both robots", None, _yes(ok)))
    return _frame(rows)


# --- the learning curve ---------------------------------------------------------------------------

def curve_extrapolation(fits: pd.DataFrame) -> pd.DataFrame:
    """Per robot and axis of the NN's fitted learning law (``curve_fit``). Along minutes: where the paper's cell
    lies against the law's 95 % interval at the paper's free space, and ``value`` = the share of the gap between
    the largest measured point and the paper's cell that the extrapolation closes (> 1: past the paper's value;
    < 0: away from it). Along epochs (at one small size, so not comparable with the paper's cell): ``value`` =
    the relative change from the largest measured budget to the paper's, with the interval's sign as the verdict."""
    rows = []
    for r in fits[fits["method"] == "lstm"].itertuples() if "method" in fits else ():
        inputs = _inputs(largest_measured=r.largest_measured, extrapolated=r.value, ci_low=r.ci_low,
                         ci_high=r.ci_high, paper=r.paper, at=r.x_at)
        if r.axis == "minutes":
            where = ("inside the interval" if r.ci_low <= r.paper <= r.ci_high
                     else "below the interval" if r.paper < r.ci_low else "above the interval")
            gap = r.largest_measured - r.paper
            closed = (r.largest_measured - r.value) / gap if abs(gap) > 1e-12 else float("nan")
            rows.append(_row("curve_extrapolation", "curve_fit", key(robot=r.robot, axis=r.axis), inputs,
                             "paper's cell against [ci_low, ci_high] of the law at the paper's free space; value: "
                             "(largest_measured − extrapolated) / (largest_measured − paper)", closed, where))
        else:
            change = r.value / r.largest_measured - 1.0
            lo, hi = r.ci_low / r.largest_measured - 1.0, r.ci_high / r.largest_measured - 1.0
            words = "lower" if hi < 0 else "higher" if lo > 0 else "not different (the interval spans zero)"
            rows.append(_row("curve_extrapolation", "curve_fit", key(robot=r.robot, axis=r.axis), inputs,
                             "value: extrapolated / largest_measured − 1; verdict: the sign of [ci_low, ci_high] / "
                             "largest_measured − 1", change, words))
    return _frame(rows)


def anatomy(df: pd.DataFrame) -> pd.DataFrame:
    """Per robot and method of ``anatomy`` (x, y, z together): the part holding most of the error's mean square
    (``anatomy_dominant``); per robot, the baseline with the smallest error (``anatomy_best_baseline``)."""
    from forceest.analysis.anatomy_design import PARTS as parts  # the bands the diagnostics stage split into

    rows = []
    df = df[df["axis"] == "xyz"]
    for r in df.itertuples():
        shares = {p: float(getattr(r, f"share_{p}")) for p in parts}
        top = max(shares, key=shares.get)
        rows.append(_row("anatomy_dominant", "anatomy", key(robot=r.robot, method=r.method), _inputs(**shares),
                         "the part of the largest share of the mean square; value: that share", shares[top], top))
    for robot in dict.fromkeys(df["robot"]):
        g = df[(df["robot"] == robot) & df["method"].isin(BASELINES)]
        if len(g):
            best = g.loc[g["rmse"].idxmin()]
            rows.append(_row("anatomy_best_baseline", "anatomy", key(robot=robot),
                             _inputs(**dict(zip(g["method"], g["rmse"], strict=True))),
                             "the baseline of the smallest error RMS (x, y, z); value: that RMS [N]",
                             float(best["rmse"]), str(best["method"])))
    return _frame(rows)


def anatomy_joint(df: pd.DataFrame) -> pd.DataFrame:
    """Per robot and method of ``joints``: the joint whose torque error gives the largest share of the force error."""
    rows = []
    for (robot, method), g in df.groupby(["robot", "method"], sort=False):
        top = g.loc[g["share"].idxmax()]
        rows.append(_row("anatomy_joint", "joints", key(robot=robot, method=method),
                         _inputs(**{f"j{int(j)}": v for j, v in zip(g["joint"], g["share"], strict=True)}),
                         "the joint of the largest share of the force error's mean square through J⁻ᵀ; value: "
                         "that share", float(top["share"]), f"joint {int(top['joint'])}"))
    return _frame(rows)


def readings(tables: Mapping[str, pd.DataFrame]) -> pd.DataFrame:
    """Every reading of the book, from the tables named in :data:`INPUTS` (``results/tables/{name}.csv``)."""
    parts = [at_rest(tables["model_based_at_rest"]), model_based(tables["table2_extended"]),
             filter_gains(tables["filters_reading"]), filter_families(tables["filters"]),
             finetuned_within(tables["unit_transfer"]), bias_refit(tables["unit_transfer"]),
             within_factor(tables["sensitivity_reading"]), filter_effect(tables["table1_filter"]),
             curve_extrapolation(tables["curve_fit"]),
             *(stand_in_best(tables[t], t) for t in ("reference_run", "known_load")),
             stand_ins_agree(tables["stand_ins"]), anatomy(tables["anatomy"]), anatomy_joint(tables["joints"])]
    return pd.concat([p for p in parts if len(p)], ignore_index=True) if any(len(p) for p in parts) else _frame([])
