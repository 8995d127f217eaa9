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

from forceest.base import paper
from forceest.base.names import AXES, BASELINES
from forceest.base.paper import protocol_column
from forceest.core.metrics import column_rmse, interval
from forceest.report.claims import (
    Claim,
    Replicates,
    claims_frame,
    experiment_claims,
    rmse_claims,
    robust,
    shown,
)
from forceest.report.tables import within_band


def seed_claims(frames: dict[int, dict], analyses: dict[int, dict], scored: bool) -> dict[int, list[Claim]]:
    """The claims of every replicate (claims 1–4 only when ``scored``: an F/T sensor)."""
    return {s: (rmse_claims(frames[s], s) if scored else []) + experiment_claims(analyses[s]) for s in sorted(frames)}


def _cell(a: np.ndarray, i: int) -> np.ndarray:
    """Axis ``i`` of per-axis RMSE (the last axis of ``a``), or their mean for i = 3 (Table II's Ave row)."""
    return a[..., i] if i < 3 else a.mean(axis=-1)


def table2_seeds(main: dict, replicates: dict[int, dict], main_seed: int) -> pd.DataFrame:
    """Table II's RMSE cells (the paper's protocol, six axis rows and the Ave rows × the four methods) on every run
    seed: per cell ours per seed, the main run's value, their mean with the 95 % t interval that the claims use
    (the SD the larger of the seeds' SD and their mean bootstrap SD; one seed: the main run's bootstrap interval),
    the paper's number, the mean's ratio to it and whether that lies within 1.5× either way, and the two spreads
    (between seeds, within the main run's recording) with their ratio (how much one recording hides)."""
    runs = {main_seed: main, **replicates}
    rows = []
    for robot in main:
        tag = paper.robot_tag(robot)
        boot = {s: Replicates(f[robot], s) for s, f in runs.items() if robot in f}
        cols = {m: protocol_column(robot, m) for m in (*BASELINES, "lstm")}
        per = {m: {s: column_rmse(f[robot], c) for s, f in runs.items() if robot in f} for m, c in cols.items()}
        reps = {m: {s: b.rmse(c) for s, b in boot.items()} for m, c in cols.items()}
        for i, axis in enumerate((*AXES, "Ave")):
            for m, col in cols.items():
                v = np.array([float(_cell(x, i)) for x in per[m].values()])
                within = [float(np.std(_cell(r, i), ddof=1)) for r in reps[m].values()]
                row = f"{axis} {tag}"
                target = paper.TABLE2[row][paper.TABLE2_COLUMNS.index(m)] if row in paper.TABLE2 else float("nan")
                mean = float(v.mean())
                if len(v) > 1:
                    between = float(v.std(ddof=1))
                    sd = max(between, float(np.mean(within)))  # the claims' guard (the module docstring)
                    half = float(stats.t.ppf(0.975, len(v) - 1)) * sd / np.sqrt(len(v))
                    lo, hi = mean - half, mean + half
                else:
                    between, (lo, hi) = float("nan"), interval(_cell(reps[m][main_seed], i))
                rows.append({"row": row, "robot": robot, "method": m, "column": col, "seeds": len(v),
                             **{f"seed{s}": x for s, x in zip(per[m], v, strict=True)}, "main": float(v[0]),
                             "mean": mean, "ci_low": lo, "ci_high": hi, "paper": target,
                             "ratio_to_paper": mean / target,
                             "between_sd": between, "within_sd": within[0],
                             "between_over_within": between / within[0] if within[0] > 0 else float("nan")})
    seed_cols = [f"seed{s}" for s in runs]
    df = pd.DataFrame(rows, columns=["row", "robot", "method", "column", "seeds", *seed_cols, "main", "mean",
                                     "ci_low", "ci_high", "paper", "ratio_to_paper", "within_1_5x", "between_sd",
                                     "within_sd", "between_over_within"])
    return df.assign(within_1_5x=within_band(df["ratio_to_paper"].astype(float)))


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
    from forceest.base import io

    root = Path(root)
    from forceest.analysis.replicates import read_filtered

    frames, analyses = read_filtered(root, params.robots, params.filter.k)
    main = rmse_claims(scored, params.seed) + experiment_claims(analysis)
    out = over_seeds(main, seed_claims(frames, analyses, bool(scored)), params.seed)
    io.write_csv(root / "results" / "claims.csv", claims_frame(out))
    io.write_csv(root / "results" / "tables" / "table2_seeds.csv", table2_seeds(scored, frames, params.seed))
    return out
