"""The learning curve's tables, fitted law, extrapolation and figure (the study: :mod:`forceest.analysis.curve`).

Per robot and method, the Ave-row RMSE of every point (size × budget × replicate) is summarised (mean, SD,
range over replicates) beside the main run's Table II cell (one recording of ``sim.freespace_s``). Along
each axis a saturating power law ``rmse = a + b · x^(−c)`` (a, b ≥ 0; 0 < c ≤ 3) is fitted by least
squares to every replicate's point, and evaluated at the paper's budget (``curve.paper_minutes`` of free
space; ``curve.paper_epochs``); its interval is the 2.5–97.5 % range of the same fit on
:data:`BOOT` resamples of the replicates within each size (seeded): the spread a new set of recordings would
give, not the law's own error — an extrapolation far past the data is only as good as the law's form, which
the book says.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pandas as pd
from scipy.optimize import least_squares

from forceest.base import paper
from forceest.base.names import ROBOTS, TRANSFER_METHODS

#: bootstrap resamples of the fitted law's interval
BOOT = 400
#: the law's exponent c is fitted within these bounds
C_BOUNDS = (0.01, 3.0)
#: the columns of ``curve_fit.csv``
LAW_COLUMNS = ("robot", "method", "axis", "fixed", "x_min", "x_max", "sizes", "points", "a", "b", "c", "x_at", "value",
               "ci_low", "ci_high", "asymptote_low", "asymptote_high", "largest_measured", "c_at_bound", "paper")
#: the methods whose law is fitted along the data axis (the NN along the epoch axis too)
FITTED = ("lstm", "model_based", "hybrid", "vector_search")


def main_points(ext: pd.DataFrame, minutes: float, epochs: int, hybrid_epochs: int) -> pd.DataFrame:
    """The main run's Ave cells of the methods the curve fits (``table2_extended``, as Table II scores them)
    as curve rows: replicate "main", ``minutes`` of free space."""
    rows = []
    for robot in ROBOTS:
        sub = ext[(ext["robot"] == robot) & ext["row"].str.startswith("Ave")]
        for method, g in sub.groupby("method", sort=False):
            filtered = method in paper.SMA_IN_TABLE2.get(robot, ())
            cell = g[g["filtered"] == filtered]
            if cell.empty or method not in TRANSFER_METHODS:  # the curve's methods only
                continue
            rows.append({"robot": robot, "replicate": "main", "minutes": float(minutes), "method": method,
                         "epochs": hybrid_epochs if method == "hybrid" else epochs,
                         "rmse": float(cell["rmse"].iloc[0])})
    return pd.DataFrame(rows)


def points(curve: pd.DataFrame, main: pd.DataFrame | None, main_epochs: int, epoch_minutes: float) -> pd.DataFrame:
    """Every Ave-row point of the curve (replicates 0…), then the main run's (``None``: none), each marked with
    the axis it lies on: ``data_axis`` (the NN at the main run's ``main_epochs``, every other method at its own
    budget) and ``epoch_axis`` (the NN at ``epoch_minutes``, every budget; not the main run)."""
    ave = curve[curve["axis"] == "Ave"][["robot", "replicate", "minutes", "method", "epochs", "rmse"]].copy()
    ave["replicate"] = ave["replicate"].astype(int).astype(str)
    pts = ave.reset_index(drop=True) if main is None or main.empty else pd.concat([ave, main], ignore_index=True)
    lstm = pts["method"] == "lstm"
    pts["data_axis"] = ~lstm | (pts["epochs"] == main_epochs)
    pts["epoch_axis"] = lstm & (pts["minutes"] == epoch_minutes) & (pts["replicate"] != "main")
    return pts


def summary(pts: pd.DataFrame) -> pd.DataFrame:
    """Per robot, method, size and budget: replicates, mean, SD (ddof 1), min and max of the Ave RMSE [N]; the
    main run's cell as its own row (``source`` "main run")."""
    pts = pts.assign(source=np.where(pts["replicate"] == "main", "main run", "curve"))
    g = pts.groupby(["robot", "method", "source", "minutes", "epochs"], sort=True)["rmse"]
    out = g.agg(n="count", mean="mean", sd="std", min="min", max="max").reset_index()
    return out.sort_values(["robot", "method", "epochs", "minutes", "source"], kind="stable", ignore_index=True)


def _law(x: np.ndarray, a: float, b: float, c: float) -> np.ndarray:
    return a + b * np.power(x, -c)


def fit_law(x, y) -> tuple[float, float, float]:
    """Least-squares (a, b, c) of ``y = a + b · x^(−c)`` with a, b ≥ 0 and c in :data:`C_BOUNDS`, from a fixed
    start (0.9 × the smallest y as a, c = 0.5, b through the smallest x's point): the same numbers for the same
    points. A c at (within 5 % of) a bound says these points do not determine the law's form (``c_at_bound``)."""
    x, y = np.asarray(x, dtype=float), np.asarray(y, dtype=float)
    a0 = max(0.0, 0.9 * float(y.min()))
    b0 = max(1e-6, (float(y[np.argmin(x)]) - a0) * float(x.min()) ** 0.5)
    res = least_squares(lambda th: _law(x, *th) - y, np.array([a0, b0, 0.5]),
                        bounds=([0.0, 0.0, C_BOUNDS[0]], [np.inf, np.inf, C_BOUNDS[1]]), method="trf", x_scale="jac")
    return tuple(float(v) for v in res.x)


def _boot(x: np.ndarray, y: np.ndarray, replicate: np.ndarray, at: float, seed: int
          ) -> tuple[np.ndarray, np.ndarray]:
    """The law's value at ``at`` and its asymptote over :data:`BOOT` resamples of the replicates, each replicate's
    points kept together (one recording cut at every size: the unit that a new recording redraws); the main run's
    point, a single recording, is in every resample."""
    rng = np.random.default_rng([seed, 22])
    ids = [r for r in dict.fromkeys(replicate) if r != "main"]
    rows = {r: np.flatnonzero(replicate == r) for r in ids}
    main = np.flatnonzero(replicate == "main")
    vals, asym = np.empty(BOOT), np.empty(BOOT)
    fits: dict[tuple, tuple[float, float]] = {}  # a draw of k replicates is one of k^k orders: each is fitted once
    for b in range(BOOT):
        drawn = tuple(rng.choice(ids, size=len(ids), replace=True))
        if drawn not in fits:
            pick = np.concatenate([main, *(rows[r] for r in drawn)])
            a_, b_, c_ = fit_law(x[pick], y[pick])
            fits[drawn] = (float(_law(np.array([at]), a_, b_, c_)[0]), a_)
        vals[b], asym[b] = fits[drawn]
    return vals, asym


def paper_cell(robot: str, method: str) -> float:
    """The paper's Ave-row RMSE of a method on a robot [N] (NaN for a method the paper did not run)."""
    cols = paper.TABLE2_COLUMNS[:4]
    return float(paper.TABLE2[f"Ave {paper.ROBOT_TAG[robot]}"][cols.index(method)]) if method in cols else float("nan")


def laws(pts: pd.DataFrame, paper_minutes: float, paper_epochs: int, seed: int) -> pd.DataFrame:
    """The fitted law along each axis of :func:`points`, its value at the paper's budget with the bootstrap
    interval, and the paper's cell beside it. A law needs at least three sizes or budgets (else no row)."""
    rows = []
    for robot in sorted(set(pts["robot"])):
        for method in FITTED:
            sub = pts[(pts["robot"] == robot) & (pts["method"] == method)]
            if sub.empty:
                continue
            along_data = sub[sub["data_axis"]]
            axes = [("minutes", along_data["minutes"], along_data, paper_minutes)]
            if method == "lstm":
                ep = sub[sub["epoch_axis"]]
                axes.append(("epochs", ep["epochs"], ep, paper_epochs))
            for axis, x, frame, at in axes:
                x = x.to_numpy(dtype=float)
                if len(np.unique(x)) < 3:
                    continue
                y = frame["rmse"].to_numpy(dtype=float)
                a, b, c = fit_law(x, y)
                vals, asym = _boot(x, y, frame["replicate"].astype(str).to_numpy(), at, seed)
                held = (f"epochs={int(frame['epochs'].iloc[0])}" if method == "lstm" else "its own budget"
                        ) if axis == "minutes" else f"minutes={float(frame['minutes'].iloc[0]):g}"
                rows.append({"robot": robot, "method": method, "axis": axis, "fixed": held,
                             "x_min": float(x.min()), "x_max": float(x.max()), "sizes": int(len(np.unique(x))),
                             "points": int(len(x)), "a": a, "b": b, "c": c, "x_at": float(at),
                             "value": float(_law(np.array([at]), a, b, c)[0]),
                             "ci_low": float(np.percentile(vals, 2.5)), "ci_high": float(np.percentile(vals, 97.5)),
                             "asymptote_low": float(np.percentile(asym, 2.5)),
                             "asymptote_high": float(np.percentile(asym, 97.5)),
                             "largest_measured": float(frame.loc[frame[axis] == x.max(), "rmse"].mean()),
                             "c_at_bound": bool(c <= 1.05 * C_BOUNDS[0] or c >= 0.99 * C_BOUNDS[1]),
                             "paper": paper_cell(robot, method)})
    return pd.DataFrame(rows, columns=list(LAW_COLUMNS))


def tables(params, curve: pd.DataFrame, ext: pd.DataFrame, main_is_simulated: bool) -> dict[str, pd.DataFrame]:
    """The report's three tables of the curve: ``curve_points`` (every point, the main run's cells among them
    when its contact set is simulated like the curve's), ``curve`` (:func:`summary`) and ``curve_fit``
    (:func:`laws`)."""
    cp, lp = params.curve, params.lstm
    main = (main_points(ext, params.sim.freespace_s / 60.0, lp.epochs, min(lp.epochs, params.model_based.hybrid_epochs))
            if main_is_simulated else None)
    pts = points(curve, main, lp.epochs, cp.epoch_minutes)
    return {"curve_points": pts, "curve": summary(pts), "curve_fit": laws(pts, cp.paper_minutes, cp.paper_epochs,
                                                                          params.seed)}


def fig_curve(pts: pd.DataFrame, fits: pd.DataFrame, source: str, stem: Path) -> list[Path]:
    """Per robot: the Ave RMSE against free-space minutes (NN, model-based, hybrid, vector search; each replicate a
    dot, the main run a ring) with the fitted law to the paper's budget and its band, the paper's cells as stars;
    below, the NN against its epoch budget (:func:`points`' axes)."""
    import matplotlib.pyplot as plt
    from matplotlib.ticker import FuncFormatter

    from forceest.report.figures import METHOD_LABELS, ROBOT_LABELS, save, source_words

    labels = {**METHOD_LABELS, "model_based": "model-based", "hybrid": "hybrid (model + NN)"}
    plain = FuncFormatter(lambda v, _pos: f"{v:g}")

    robots = [r for r in ROBOTS if r in set(pts["robot"])]
    fig, axes = plt.subplots(2, len(robots), figsize=(4.2 * len(robots), 6.4), squeeze=False)
    colors = {m: f"C{i}" for i, m in enumerate(("measured_only", "bias", "vector_search", "lstm", "model_based",
                                                "hybrid"))}
    for j, robot in enumerate(robots):
        for row, axis in enumerate(("minutes", "epochs")):
            ax = axes[row, j]
            for method in FITTED if axis == "minutes" else ("lstm",):
                sub = pts[(pts["robot"] == robot) & (pts["method"] == method)]
                sub = sub[sub["data_axis" if axis == "minutes" else "epoch_axis"]]
                if sub.empty:
                    continue
                col = colors[method]
                cur, main = sub[sub["replicate"] != "main"], sub[sub["replicate"] == "main"]
                ax.plot(cur[axis], cur["rmse"], "o", color=col, ms=3, alpha=0.7,
                        label=labels.get(method, method) if (row, j) == (0, 0) else None)
                if not main.empty:
                    ax.plot(main[axis], main["rmse"], "o", mfc="none", mec=col, ms=7)
                f = fits[(fits["robot"] == robot) & (fits["method"] == method) & (fits["axis"] == axis)]
                if not f.empty:
                    r = f.iloc[0]
                    xs = np.geomspace(r["x_min"], r["x_at"], 60)
                    ax.plot(xs, _law(xs, r["a"], r["b"], r["c"]), "-", color=col, lw=1)
                    ax.plot([r["x_at"], r["x_at"]], [r["ci_low"], r["ci_high"]], "-", color=col, lw=3, alpha=0.4)
                if axis == "minutes" and np.isfinite(paper_cell(robot, method)):
                    at = f.iloc[0]["x_at"] if not f.empty else float(sub[axis].max())
                    ax.plot([at], [paper_cell(robot, method)], "*", color=col, ms=11, mec="k", mew=0.5)
            ax.set_xscale("log")
            ax.set_yscale("log")
            for axis_ in (ax.xaxis, ax.yaxis):  # 0.5, 1, 10 — not 5×10⁻¹
                axis_.set_major_formatter(plain)
                axis_.set_minor_formatter(plain if axis_ is ax.yaxis else FuncFormatter(lambda v, _pos: ""))
            held = pts.loc[pts["epoch_axis"], "minutes"]
            ax.set_xlabel("free-space training data [min]" if axis == "minutes" else "NN training budget [epochs]"
                          + (f" at {held.iloc[0]:g} min of free space" if len(held) else ""), fontsize=8)
            ax.set_ylabel("Ave RMSE [N]", fontsize=8)
            ax.tick_params(labelsize=7)
            if row == 0:
                ax.set_title(ROBOT_LABELS[robot], fontsize=9)
    fig.tight_layout(rect=(0, 0, 1, 0.91))
    fig.legend(loc="upper center", ncol=4, fontsize=8, bbox_to_anchor=(0.5, 0.945), frameon=False)
    fig.suptitle(f"Learning curve — {source_words(source)}\ndots: replicates, ring: the main run, line: the fitted "
                 "law to the paper's budget, bar: its 95 % interval, star: the paper's cell (50 min, 1000 epochs)",
                 fontsize=8, y=0.995)
    return save(fig, stem, pts)
