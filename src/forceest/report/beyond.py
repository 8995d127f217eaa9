"""Figures of the studies beyond the paper: the filter trade-off and unit-to-unit transfer (the model-based
baseline's identified parameters are the diagnostics stage's tables, :mod:`forceest.analysis.identified`)."""

from __future__ import annotations

from pathlib import Path

import pandas as pd

from forceest.base.names import SIM, TRANSFER_METHODS

FAMILY_STYLE = {"sma": ("C0", "o", "SMA (paper's filter)"), "ema": ("C1", "s", "exponential (EMA)"),
                "one_euro": ("C2", "^", "one-euro"), "kalman": ("C3", "D", "Kalman (force + rate)")}


def fig_filters(df: pd.DataFrame, source: str, stem: Path) -> list[Path]:
    """RMSE against added latency of every filter, per robot (columns) and method (rows), the Pareto front
    drawn, the paper's SMA k = 30 ringed."""
    import matplotlib.pyplot as plt

    from forceest.report.figures import METHOD_LABELS, ROBOT_LABELS, save, source_words

    robots = list(dict.fromkeys(df["robot"]))
    roles = ("NN", "best baseline")
    fig, axes = plt.subplots(2, len(robots), figsize=(4.2 * len(robots), 6.4), squeeze=False)
    for j, robot in enumerate(robots):
        for i, role in enumerate(roles):
            ax = axes[i, j]
            g = df[(df["robot"] == robot) & (df["role"] == role)]
            for fam, (color, marker, label) in FAMILY_STYLE.items():
                f = g[g["family"] == fam]
                ax.scatter(f["latency_ms"], f["rmse_ave"], s=9, color=color, marker=marker, alpha=0.7,
                           label=label if (i, j) == (0, 0) else None)
            front = g[g["pareto"]].sort_values("latency_ms")
            ax.step(front["latency_ms"], front["rmse_ave"], where="post", color="k", lw=0.9,
                    label="Pareto front" if (i, j) == (0, 0) else None)
            ref = g[(g["family"] == "sma") & (g["setting"] == "k=30")]
            ax.scatter(ref["latency_ms"], ref["rmse_ave"], s=90, facecolors="none", edgecolors="k", lw=1.2,
                       label="SMA k = 30 (paper)" if (i, j) == (0, 0) else None)
            method = g["method"].iloc[0] if len(g) else ""
            which = "the NN" if role == "NN" else f"best baseline: {METHOD_LABELS.get(method, method)}"
            ax.set_title(f"{ROBOT_LABELS.get(robot, robot)} — {which}", fontsize=9)
            ax.set_xlabel("added latency [ms] (cross-correlation lag)", fontsize=8)
            ax.set_ylabel("Ave RMSE vs F/T sensor [N]", fontsize=8)
            # wide enough for every point of the Pareto front and for the longest SMA
            right = 1.05 * max(160.0, float(front["latency_ms"].max()) if len(front) else 0.0,
                               float(g.loc[g["family"] == "sma", "latency_ms"].max()))
            lo, hi = g["rmse_ave"].min(), g.loc[g["latency_ms"] <= right, "rmse_ave"].max()
            ax.set_xlim(-5, right)
            ax.set_ylim(lo - 0.05 * (hi - lo), hi + 0.05 * (hi - lo))
            ax.tick_params(labelsize=7)
    fig.tight_layout(rect=(0, 0, 1, 0.93))
    fig.legend(loc="upper center", ncol=6, fontsize=8, bbox_to_anchor=(0.5, 0.965), frameon=False)
    fig.suptitle(f"Causal post-filters: accuracy against added latency — {source_words(source)}", fontsize=9,
                 y=0.995)
    return save(fig, stem, df)


def fig_transfer(df: pd.DataFrame, stem: Path) -> list[Path]:
    """Fine-tuning curve: Ave RMSE on the new unit against the seconds of its free space used, per direction;
    the matched estimators (fitted on that unit alone) dashed."""
    import matplotlib.pyplot as plt

    from forceest.report.figures import METHOD_LABELS, save, source_words

    labels = dict(METHOD_LABELS, model_based="model-based", hybrid="hybrid (model + NN)")
    dirs = [("A", "B"), ("B", "A")]
    fig, axes = plt.subplots(1, 2, figsize=(9, 3.8), squeeze=False, sharey=True)
    rows = []
    for k, (train, test) in enumerate(dirs):
        ax = axes[0, k]
        for i, m in enumerate(TRANSFER_METHODS):
            g = df[(df["method"] == m) & (df["test_unit"] == test)]
            tr = g[(g["train_unit"] == train) & (g["scenario"].isin(["transfer", "fine-tuned"]))]
            tr = tr.sort_values("finetune_s")
            style = {"hybrid": ("s", ":", 5), "model_based": ("o", "-", 3)}.get(m, ("o", "-", 3))
            ax.plot(tr["finetune_s"], tr["rmse_ave"], marker=style[0], ls=style[1], color=f"C{i}", ms=style[2], lw=1,
                    mfc="none" if m == "hybrid" else None, label=labels.get(m, m) if k == 0 else None)
            matched = g[g["scenario"] == "matched"]["rmse_ave"]
            if len(matched):
                ax.axhline(float(matched.iloc[0]), color=f"C{i}", ls="--", lw=0.8)
            rows += [{"direction": f"{train}->{test}", "method": m, "finetune_s": s, "rmse_ave": v,
                      "matched_rmse_ave": float(matched.iloc[0]) if len(matched) else None}
                     for s, v in zip(tr["finetune_s"], tr["rmse_ave"], strict=True)]
        ax.set_yscale("log")
        from matplotlib.ticker import FixedLocator, NullFormatter, ScalarFormatter

        ax.yaxis.set_major_locator(FixedLocator([1, 2, 3, 4, 5, 6, 8, 10, 12, 15, 20, 30, 40, 50]))
        ax.yaxis.set_major_formatter(ScalarFormatter())
        ax.yaxis.set_minor_formatter(NullFormatter())
        ax.set_xlabel(f"free space of unit {test} used [s] (0: none, transferred as is)", fontsize=8)
        ax.set_title(f"fitted on unit {train}, used on unit {test}", fontsize=9)
        if k == 0:
            ax.set_ylabel("Ave RMSE vs F/T sensor [N]", fontsize=8)
        ax.tick_params(labelsize=7)
    fig.tight_layout(rect=(0, 0, 1, 0.86))
    fig.legend(loc="upper center", ncol=6, fontsize=8, bbox_to_anchor=(0.5, 0.93), frameon=False)
    fig.suptitle(f"Unit-to-unit transfer and fine-tuning (dashed: fitted on the unit itself) — "
                 f"{source_words(SIM)}", fontsize=9, y=0.995)
    return save(fig, stem, pd.DataFrame(rows))
