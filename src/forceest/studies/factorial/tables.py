"""The factorial study, step 3 (the report stage): main effects and two-factor interactions with intervals, and
what moves what.

Per response — the log of a Table II Ave cell (robot × method, scored as Table II scores it), or a claim's value
(claims 1–4, computed from the corner's cells exactly as :func:`forceest.report.claims.rmse_claims` computes them
from a contact set) — one least-squares fit over every corner and replicate of the model

    y = b0 + Σ_i b_i x_i + Σ_{i<j} b_ij x_i x_j + Σ_r c_r [replicate = r],   x = ±1 (−1: the main run's level),

22 terms and one shift per replicate after the first (a replicate's corners share its seed, so its own offset is
taken out of the error rather than left in it). An effect is 2·b: the change of y when the factor goes from the
main run's level to the other (for an interaction: how much one factor's effect changes between the other's two
levels, halved). On log RMSE, exp of an effect is the factor by which the RMSE is multiplied. The residual
(32·R − 21 − R degrees of freedom: the replicates' own scatter and the ten three-factor interactions each
aliased with another, taken as noise) gives each effect's standard error 2·σ/√n, its 95 % t interval and a p
value; over the 21 terms of one response the p values are Holm-adjusted, and a term "moves" a response when its
adjusted p is below 0.05 (so the chance that any of a response's 21 null terms is called moving is ≤ 5 %).
"""

from __future__ import annotations

import itertools
from pathlib import Path

import numpy as np
import pandas as pd
from scipy import stats

from forceest.base import paper
from forceest.base.names import AXES, BASELINES
from forceest.base.paper import protocol_column
from forceest.report.claims import holds
from forceest.studies.factorial.design import FACTORS, read

TERMS = [(f,) for f in FACTORS] + list(itertools.combinations(FACTORS, 2))
CELL_METHODS = (*BASELINES, "lstm")


def term_name(term: tuple) -> str:
    """A term as the model formula writes it: ``friction`` or ``rests:contact_speed``."""
    return ":".join(term)


def model_matrix(codes: np.ndarray, block=None) -> np.ndarray:
    """(n, 22 + R − 1): the intercept, six main-effect columns, fifteen two-factor products (codes in FACTORS
    order) and, with ``block`` (each run's replicate), one indicator per replicate after the first."""
    idx = {f: i for i, f in enumerate(FACTORS)}
    cols = [np.ones(len(codes))] + [np.prod(codes[:, [idx[f] for f in t]], axis=1) for t in TERMS]
    if block is not None:
        block = np.asarray(block)
        cols += [(block == b).astype(float) for b in np.unique(block)[1:]]
    return np.column_stack(cols).astype(float)
def holm(p: np.ndarray) -> np.ndarray:
    """Holm's step-down adjustment of the p values of one response's terms (family-wise error ≤ the level)."""
    p = np.asarray(p, dtype=float)
    order = np.argsort(p)
    adj = np.maximum.accumulate((len(p) - np.arange(len(p))) * p[order])
    out = np.empty_like(p)
    out[order] = np.minimum(adj, 1.0)
    return out


def effects(codes: np.ndarray, y: np.ndarray, block=None) -> pd.DataFrame:
    """Every term's effect (2·b) with its standard error, 95 % t interval and Holm-adjusted p value over the 21
    terms, from one OLS fit (see the module); ``moves``: the Holm-adjusted p is below 0.05. A response the factors
    determine exactly (no residual) gets a zero-width interval (low = high = effect): its terms move it when their
    effect is not zero."""
    x = model_matrix(np.asarray(codes, dtype=float), block)
    y = np.asarray(y, dtype=float)
    if not np.isfinite(y).all():
        raise ValueError(f"factorial: {int((~np.isfinite(y)).sum())} of {len(y)} responses are not finite")
    beta, *_ = np.linalg.lstsq(x, y, rcond=None)
    dof = len(y) - x.shape[1]
    if dof < 1:
        raise ValueError(f"factorial: {len(y)} runs cannot fit {x.shape[1]} terms with a residual")
    k = len(TERMS)
    b = beta[1:k + 1]
    sigma2 = float(np.sum((y - x @ beta) ** 2) / dof)
    scale = max(1.0, float(np.max(np.abs(y))))
    if sigma2 <= (1e-12 * scale) ** 2:  # exact: rounding would decide the intervals
        se, p = np.zeros(k), np.where(np.abs(2 * b) > 1e-9 * scale, 0.0, 1.0)
    else:
        se = 2 * np.sqrt(sigma2 * np.diag(np.linalg.inv(x.T @ x))[1:k + 1])
        p = 2 * stats.t.sf(np.abs(2 * b) / se, dof)
    t = float(stats.t.ppf(0.975, dof))
    out = pd.DataFrame({"term": [term_name(term) for term in TERMS], "order": [len(term) for term in TERMS],
                        "effect": 2 * b, "se": se, "low": 2 * b - t * se, "high": 2 * b + t * se, "dof": dof,
                        "p": p, "p_holm": holm(p)})
    out["moves"] = out["p_holm"] < 0.05
    return out




def _ave(c: pd.DataFrame, col: str) -> float:
    r = c[(c["quantity"] == "rmse") & (c["column"] == col)]
    return float(r["value"].mean()) if len(r) == len(AXES) else np.nan


def table2_cells(cells: dict[str, pd.DataFrame]) -> pd.DataFrame:
    """Table II's Ave cell of every method per robot, corner and replicate."""
    rows = []
    for robot, c in cells.items():
        for (corner, rep), g in c.groupby(["corner", "replicate"], sort=True):
            for m in CELL_METHODS:
                rows.append({"robot": robot, "corner": int(corner), "replicate": int(rep), "method": m,
                             "rmse": _ave(g, protocol_column(robot, m)),
                             **{f: int(g[f].iloc[0]) for f in FACTORS}})
    return pd.DataFrame(rows)


def claim_values(cells: dict[str, pd.DataFrame]) -> dict[str, float]:
    """Ours of claims 1–4 at one corner and replicate (``cells``: robot → that run's rows), as rmse_claims."""
    ave = {r: {m: _ave(c, protocol_column(r, m)) for m in CELL_METHODS} for r, c in cells.items()}
    out: dict[str, float] = {}
    for r, a in ave.items():
        out[f"1a_{r}"] = min(a[m] for m in BASELINES) - a["lstm"]
        out[f"1b_{r}"] = min(a["bias"], a["measured_only"]) - a["vector_search"]
    if "classic" in ave and "si" in ave:
        out["2a"] = ave["si"]["lstm"] / ave["classic"]["lstm"]
    for r in ("classic", "si"):
        if r in cells:
            rng = cells[r][cells[r]["quantity"] == "range"]["value"].mean()
            out[f"2b_{r}"] = 100 * ave[r]["lstm"] / rng
    if "si" in cells:
        c = cells["si"]
        for m in ("bias", "vector_search"):
            out[f"3a_{m}"] = ave["si"][m] / ave["si"]["lstm"]
        worst = c[(c["quantity"] == "max_abs") & c["column"].isin(BASELINES)]["value"]
        out["3b"] = float(worst.max())
        rm = c[c["quantity"] == "rmse"].set_index(["column", "axis"])["value"]
        for axis in AXES:
            pre, post = rm[("lstm", axis)], rm[("lstm_sma", axis)]
            out[f"4_{axis}"] = 100 * (pre - post) / pre
    return out


#: claim id → (the tolerance's key in paper.TOLERANCE, the paper's number it is relative to)
RULES = {"1a_classic": ("1a", None), "1a_si": ("1a", None), "1b_classic": ("1b", None), "1b_si": ("1b", None),
         "2a": ("2a", None), "2b_classic": ("2b_cls", None), "2b_si": ("2b_si", None),
         "3a_bias": ("3a", None), "3a_vector_search": ("3a", None), "3b": ("3b", None),
         **{f"4_{a}": ("4", t) for a, t in zip(AXES, paper.SMA_REDUCTION_PCT, strict=True)}}


def claims_table(cells: dict[str, pd.DataFrame]) -> pd.DataFrame:
    """Every claim's value and verdict at every corner and replicate present for all robots."""
    keys = sorted(set.intersection(*[set(map(tuple, c[["corner", "replicate"]].drop_duplicates().to_numpy()))
                                     for c in cells.values()]))
    rows = []
    for corner, rep in keys:
        part = {r: c[(c["corner"] == corner) & (c["replicate"] == rep)] for r, c in cells.items()}
        codes = {f: int(next(iter(part.values()))[f].iloc[0]) for f in FACTORS}
        for cid, v in claim_values(part).items():
            rule, target = RULES[cid]
            rows.append({"claim": cid, "corner": int(corner), "replicate": int(rep), "value": float(v),
                         "holds": bool(holds(rule, float(v), target)), **codes})
    return pd.DataFrame(rows)


def _finite(g: pd.DataFrame, col: str, what: str) -> None:
    bad = g[~np.isfinite(g[col].astype(float))]
    if len(bad):
        r = bad.iloc[0]
        raise ValueError(f"results/factorial: {what}: no finite value at corner {int(r['corner'])}, replicate "
                         f"{int(r['replicate'])} (a method column missing from the corner's cells?)")


def effects_table(t2: pd.DataFrame, claims: pd.DataFrame) -> pd.DataFrame:
    """Every term's effect on every response: the log of each Table II Ave cell (``ratio``: × the RMSE, with its
    interval) and each claim's value (in the claim's unit)."""
    parts = []
    for (robot, method), g in t2.groupby(["robot", "method"], sort=False):
        _finite(g, "rmse", f"{robot} {method}")
        e = effects(g[list(FACTORS)].to_numpy(), np.log(g["rmse"].to_numpy()), g["replicate"].to_numpy())
        e.insert(0, "response", f"{robot} {method}")
        e.insert(1, "kind", "table2")
        e["ratio"], e["ratio_low"], e["ratio_high"] = np.exp(e["effect"]), np.exp(e["low"]), np.exp(e["high"])
        parts.append(e)
    for cid, g in claims.groupby("claim", sort=False):
        _finite(g, "value", f"claim {cid}")
        e = effects(g[list(FACTORS)].to_numpy(), g["value"].to_numpy(), g["replicate"].to_numpy())
        e.insert(0, "response", cid)
        e.insert(1, "kind", "claim")
        parts.append(e)
    cols = ["response", "kind", "term", "order", "effect", "se", "low", "high", "dof", "p", "p_holm", "moves",
            "ratio", "ratio_low", "ratio_high"]
    return pd.concat(parts, ignore_index=True).reindex(columns=cols) if parts else pd.DataFrame(columns=cols)


def base_check(t2: pd.DataFrame, table2: pd.DataFrame) -> pd.DataFrame:
    """Corner 0 (every factor at the main run's level) of replicate 0 (the run seed) beside the main run's Table II
    Ave cells: the two must be equal (the design's base point is the main run)."""
    rows = []
    base = t2[(t2["corner"] == 0) & (t2["replicate"] == 0)]
    tab = table2.set_index("row")
    for _, r in base.iterrows():
        main = float(tab.loc[f"Ave {paper.robot_tag(r['robot'])}", r["method"]])
        rows.append({"robot": r["robot"], "method": r["method"], "corner0": float(r["rmse"]), "main_run": main,
                     "difference": float(r["rmse"]) - main})
    out = pd.DataFrame(rows, columns=["robot", "method", "corner0", "main_run", "difference"])
    off = out[~(out["difference"].abs() <= 1e-9)]
    if len(off):
        r = off.iloc[0]
        raise ValueError(f"results/factorial: corner 0 of replicate 0 is not the main run: {r['robot']} "
                         f"{r['method']} {float(r['corner0'])!r} N against Table II's {float(r['main_run'])!r} N "
                         "(the design's base point must be the main run: were the factorial cells made with other "
                         "params?)")
    return out


#: the unit of a claim's value, by its tolerance rule (an effect on it is an additive change in that unit)
UNIT = {"1a": "N", "1b": "N", "2a": "ratio", "2b_cls": "% of range", "2b_si": "% of range", "3a": "ratio", "3b": "N",
        "4": "% points"}


def _shown(row) -> str:
    """One moving term: on a Table II cell × the RMSE, on a claim the additive change (95 % intervals)."""
    if row["kind"] == "table2":
        return f"`{row['term']}` ×{row['ratio']:.2f} [{row['ratio_low']:.2f}, {row['ratio_high']:.2f}]"
    return (f"`{row['term']}` {row['effect']:+.3g} [{row['low']:+.3g}, {row['high']:+.3g}]").replace("-", "−")


def conclusion(eff: pd.DataFrame, claims: pd.DataFrame, top: int = 3) -> pd.DataFrame:
    """Per response, the terms that move it (Holm-adjusted p < 0.05), largest |effect| first (at most ``top``), and
    the share of the factor space it holds in: what the chapter's conclusion says."""
    rows = []
    for response, g in eff.groupby("response", sort=False):
        moving = g[g["moves"]].reindex(g[g["moves"]]["effect"].abs().sort_values(ascending=False).index)
        row = {"response": response, "kind": g["kind"].iloc[0], "moving_terms": int(len(moving)),
               "moving_interactions": int((moving["order"] == 2).sum()),
               "largest": "; ".join(_shown(r) for _, r in moving.head(top).iterrows()) or "none"}
        c = claims[claims["claim"] == response]
        if len(c):
            row.update(unit=UNIT[RULES[response][0]], runs=int(len(c)), holds_runs=int(c["holds"].sum()),
                       base_holds=int(c[c["corner"] == 0]["holds"].sum()), base_runs=int((c["corner"] == 0).sum()),
                       holds_corners=int(c.groupby("corner")["holds"].all().sum()))
        rows.append(row)
    cols = ["response", "kind", "moving_terms", "moving_interactions", "largest", "unit", "runs", "holds_runs",
            "holds_corners", "base_holds", "base_runs"]
    return pd.DataFrame(rows, columns=cols)
def term_summary(eff: pd.DataFrame, claims: pd.DataFrame) -> pd.DataFrame:
    """Per term, what it moves: how many Table II cells (and by what factor, the range over those cells), which
    claims' values, and — for a main effect — the claims whose verdict it changes (held in at least half the runs at
    one of its levels and in at most a quarter at the other)."""
    cols = ["term", "order", "cells_moved", "cells", "ratio_min", "ratio_max", "moved_cells", "claims_moved",
            "verdicts_changed"]
    if eff.empty:
        return pd.DataFrame(columns=cols)
    cells_ = eff[eff["kind"] == "table2"]
    claims_ = eff[eff["kind"] == "claim"]
    rows = []
    for term, order in ((term_name(t), len(t)) for t in TERMS):
        moved = cells_[(cells_["term"] == term) & cells_["moves"]]
        row = {"term": term, "order": order, "cells_moved": int(len(moved)),
               "cells": int((cells_["term"] == term).sum()),
               "ratio_min": float(moved["ratio"].min()) if len(moved) else np.nan,
               "ratio_max": float(moved["ratio"].max()) if len(moved) else np.nan,
               "moved_cells": ", ".join(moved["response"]),
               "claims_moved": ", ".join(claims_[(claims_["term"] == term) & claims_["moves"]]["response"])}
        flips = []
        if order == 1 and len(claims):
            for cid, g in claims.groupby("claim", sort=False):
                share = g.groupby(term)["holds"].mean()
                lo, hi = float(share.get(-1, np.nan)), float(share.get(1, np.nan))
                if max(lo, hi) >= 0.5 and min(lo, hi) <= 0.25:
                    flips.append(f"{cid} ({lo:.0%} → {hi:.0%})")
        row["verdicts_changed"] = "; ".join(flips)
        rows.append(row)
    return pd.DataFrame(rows, columns=cols)



def tables(robots: list[str], root) -> dict[str, pd.DataFrame]:
    """The report's factorial tables (empty, with their columns, when the design was not run)."""
    root = Path(root)
    cells = {r: read(root, r)[0] for r in robots}
    cells = {r: c for r, c in cells.items() if len(c)}
    t2 = table2_cells(cells) if cells else pd.DataFrame(columns=["robot", "corner", "replicate", "method", "rmse",
                                                                  *FACTORS])
    claims = claims_table(cells) if cells else pd.DataFrame(columns=["claim", "corner", "replicate", "value",
                                                                      "holds", *FACTORS])
    eff = effects_table(t2, claims)
    table2 = pd.read_csv(root / "results" / "tables" / "table2_benchmark.csv")
    return {"factorial_cells": t2, "factorial_claims": claims, "factorial_effects": eff,
            "factorial_conclusion": conclusion(eff, claims), "factorial_terms": term_summary(eff, claims),
            "factorial_base": base_check(t2, table2)}
