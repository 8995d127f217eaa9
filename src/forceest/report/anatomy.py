"""The error's anatomy drawn (Fig. 12): the tables are the diagnostics stage's (:mod:`forceest.analysis.anatomy`)."""

from __future__ import annotations

import numpy as np
import pandas as pd

from forceest.analysis.anatomy_design import EDGES_HZ, PARTS


def fig_anatomy(anatomy: pd.DataFrame, split: pd.DataFrame, stem) -> list:
    """Each method's error split into its parts (shares of the mean square, per robot) and the SMA's two effects."""
    import matplotlib.pyplot as plt

    from forceest.report.figures import METHOD_LABELS, not_made, save
    from forceest.report.figures import source_words as words

    a = anatomy[anatomy["axis"] == "xyz"]
    if a.empty:
        return not_made(stem, "The error's anatomy")
    source = a["source"].iloc[0] if a["source"].nunique() == 1 else "mixed"
    robots = list(dict.fromkeys(a["robot"]))
    labels = dict(METHOD_LABELS, model_based="model-based")
    fig, axes = plt.subplots(2, len(robots), figsize=(4.6 * len(robots), 6.4), squeeze=False)
    for j, robot in enumerate(robots):
        g = a[a["robot"] == robot]
        ax, left = axes[0, j], np.zeros(len(g))
        for i, p in enumerate(PARTS):  # shares of the mean square: linear, so the stacks add up
            ax.barh(range(len(g)), g[f"share_{p}"], left=left, color=f"C{i}", label=p if j == 0 else None)
            left += g[f"share_{p}"].to_numpy()
        for y, v in enumerate(g["rmse"]):
            ax.text(1.02, y, f"{v:.3g} N", va="center", fontsize=7)
        ax.set_yticks(range(len(g)), [labels.get(m, m) for m in g["method"]], fontsize=7)
        ax.set_xlim(0, 1.18)
        ax.set_xticks([0, 0.25, 0.5, 0.75, 1.0])
        ax.set_xlabel("share of the error's mean square (x, y, z); right: its RMS", fontsize=7)
        ax.set_title(f"{robot}: the error by band", fontsize=9)
        s = split[(split["robot"] == robot) & (split["axis"] == "Ave")]
        ax2, width = axes[1, j], 0.2
        for i, name in enumerate(("raw", "smoothing_only", "lag_only", "filtered")):
            ax2.bar(np.arange(len(s)) + (i - 1.5) * width, s[name], width, color=f"C{i + 4}",
                    label=name.replace("_", " ") if j == 0 else None)
        ax2.set_xticks(range(len(s)), [labels.get(m, m) for m in s["method"]], fontsize=6, rotation=20)
        ax2.set_ylabel("Ave RMSE [N]", fontsize=7)
        ax2.set_title(f"{robot}: the SMA k={int(s['k'].iloc[0]) if len(s) else 0}, smoothing and lag", fontsize=9)
        for x in (ax, ax2):
            x.tick_params(labelsize=7)
    fig.tight_layout(rect=(0, 0, 1, 0.9))
    fig.legend(loc="upper center", ncol=8, fontsize=7, bbox_to_anchor=(0.5, 0.955), frameon=False)
    fig.suptitle(f"The error's anatomy: offset, slow (< {EDGES_HZ[0]:g} Hz), stroke band, fast (> {EDGES_HZ[1]:g} Hz)"
                 f"; the SMA's effect split — {words(source)}", fontsize=9, y=0.995)
    return save(fig, stem, pd.concat([a.assign(part="bands"), split.assign(part="sma")], ignore_index=True))
