"""Every claim over the run seeds: the main run and its replicates (:mod:`forceest.analysis.replicates`).

Each replicate is scored exactly as the main run (:func:`~forceest.report.claims.rmse_claims`,
:func:`~forceest.report.claims.experiment_claims`). Per claim, with n seeds:

- ``verdict`` is "holds" when the claim holds in every seed, "does not hold" in none, and "mixed" otherwise
  (counted neither way); ``seeds_hold`` counts the seeds whose own verdict holds; ``seed_values`` lists ours per
  seed; ``ours`` is the mean over the seeds;
- ``ci_low``/``ci_high`` is the 95 % t interval of that mean (SD / √n, Student's t with n − 1 degrees of freedom).
  Every seed is a new recording, so in expectation the spread between seeds holds the within-recording noise that
  the moving-block bootstrap measures, and the two are not added; with few seeds the between-seed SD can still
  come out below it, so the SD used is the larger of the between-seed SD and the seeds' mean bootstrap SD (a
  guard). The main run's bootstrap interval and SD stay beside it (``boot_low``, ``boot_high``, ``within_sd``),
  and ``between_sd`` is the seeds' own SD, so a reader sees how much of the spread one recording cannot show;
- ``robust`` is "yes" only when the seeds agree **and** the verdict is the same at both ends of the interval (a
  verdict that flips between seeds is never robust), "n/a" when the seeds give one value exactly and no bootstrap
  exists (no spread to read).

With one seed (no replicates, or a claim a replicate cannot make) the row is the main run's, bootstrap interval
and all, and says it rests on one seed.
"""

from __future__ import annotations

import dataclasses
from pathlib import Path

import numpy as np
import pandas as pd
from scipy import stats

from forceest.metrics import column_rmse
from forceest.names import BASELINES
from forceest.paper import protocol_column
from forceest.report.claims import (
    Claim,
    Replicates,
    claims_frame,
    experiment_claims,
    rmse_claims,
    robust,
    shown,
)


def read_replicates(root: Path, robots: list[str], k: int) -> tuple[dict[int, dict], dict[int, dict]]:
    """Every replicate in ``results/replicates``: seed → {robot: its contact forces after the SMA of ``k`` samples,
    as the filter stage's}, seed → the analysis numbers of claims 5–7 (transient and homing per kind, the Si
    ablation), merged over the robots."""
    from forceest.analysis.replicates import read
    from forceest.estimation import filter_frame

    frames: dict[int, dict] = {}
    analyses: dict[int, dict] = {}
    for robot in robots:
        fr, summaries = read(root, robot)
        for seed, (frame, meta) in fr.items():
            frames.setdefault(seed, {})[robot] = filter_frame(frame, meta, k)[0]
            merged = analyses.setdefault(seed, {"transient": {}, "homing": {}})
            part = summaries[seed]["analysis"]
            for key in ("transient", "homing"):
                merged[key].update(part[key])
            merged.update({k: part[k] for k in ("ablation", "ablation_effects") if k in part})
    return frames, analyses


def seed_claims(frames: dict[int, dict], analyses: dict[int, dict], scored: bool) -> dict[int, list[Claim]]:
    """The claims of every replicate (claims 1–4 only when ``scored``: an F/T sensor)."""
    return {s: (rmse_claims(frames[s], s) if scored else []) + experiment_claims(analyses[s]) for s in sorted(frames)}


def table2_seeds(main: dict, replicates: dict[int, dict], main_seed: int) -> pd.DataFrame:
    """Table II's Ave cells (the paper's protocol) on every seed: one row per robot and method with ours per seed,
    their mean and SD, the main run's bootstrap SD and the ratio of the two (how much one recording hides)."""
    runs = {main_seed: main, **replicates}
    rows = []
    for robot, frame in main.items():
        reps = Replicates(frame, main_seed)
        for m in (*BASELINES, "lstm"):
            col = protocol_column(robot, m)
            per = {s: float(np.mean(column_rmse(f[robot], col))) for s, f in runs.items() if robot in f}
            v = np.array(list(per.values()))
            between = float(v.std(ddof=1)) if len(v) > 1 else float("nan")
            within = float(np.std(reps.ave(col), ddof=1))
            rows.append({"robot": robot, "method": m, "column": col, "seeds": len(v),
                         **{f"seed{s}": x for s, x in per.items()}, "mean": float(v.mean()), "between_sd": between,
                         "within_sd": within, "between_over_within": between / within if within > 0 else float("nan")})
    seed_cols = [f"seed{s}" for s in runs]
    return pd.DataFrame(rows, columns=["robot", "method", "column", "seeds", *seed_cols, "mean", "between_sd",
                                       "within_sd", "between_over_within"])


#: the verdict of a claim that holds in some seeds and not in others
MIXED = "mixed"


def _values_text(values: dict[int, float]) -> str:
    return "; ".join(f"{s}: {v:.4g}" for s, v in values.items())


def over_seeds(main: list[Claim], replicates: dict[int, list[Claim]], main_seed: int) -> list[Claim]:
    """Each claim of the main run read over every seed that makes it (see the module docstring)."""
    by_seed = {s: {c.id: c for c in cl} for s, cl in replicates.items()}
    out = []
    for c in main:
        runs = {main_seed: c, **{s: d[c.id] for s, d in by_seed.items() if c.id in d}}
        values = {s: r.ours for s, r in runs.items()}
        n, holds = len(runs), sum(r.verdict == "holds" for r in runs.values())
        new = dataclasses.replace(c, seeds=n, seeds_hold=holds, seed_values=_values_text(values))
        if n >= 2:
            v = np.array(list(values.values()), dtype=float)
            mean, between = float(v.mean()), float(v.std(ddof=1))
            within = [r.within_sd for r in runs.values() if r.within_sd is not None]
            sd = max(between, float(np.mean(within)) if within else 0.0)  # the guard: see the module docstring
            half = float(stats.t.ppf(0.975, n - 1)) * sd / np.sqrt(n)
            verdict = "holds" if holds == n else "does not hold" if holds == 0 else MIXED
            rob = ("n/a" if sd == 0 else "yes" if verdict != MIXED and robust(c.rule, c.target, mean - half,
                                                                              mean + half) else "no")
            new = dataclasses.replace(
                new, ours=mean, ours_text=f"{shown(c.rule, mean)} (mean of {n} seeds); seed {main_seed}: {c.ours_text}",
                verdict=verdict, ci_low=mean - half, ci_high=mean + half, between_sd=between, robust=rob)
        out.append(new)
    return out


def write_claims(params, root: Path, scored: dict, analysis: dict) -> list[Claim]:
    """``results/claims.csv`` over the main run and every replicate, and ``results/tables/table2_seeds.csv``."""
    from forceest import io

    root = Path(root)
    frames, analyses = read_replicates(root, params.robots, params.filter.k)
    main = rmse_claims(scored, params.seed) + experiment_claims(analysis)
    out = over_seeds(main, seed_claims(frames, analyses, bool(scored)), params.seed)
    io.write_csv(root / "results" / "claims.csv", claims_frame(out))
    io.write_csv(root / "results" / "tables" / "table2_seeds.csv", table2_seeds(scored, frames, params.seed))
    return out
