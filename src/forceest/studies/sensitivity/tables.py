"""The sensitivity sweep, step 3 (the report stage, and Fig. 8's): its table, figure and computed reading (which
factors reproduce the paper)."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pandas as pd

from forceest.base import paper
from forceest.base.names import PAPER_METHODS
from forceest.studies.sensitivity.design import FACTORS


def paper_ave(robot: str) -> dict[str, float]:
    """The paper's Ave-row RMSE per method for a robot [N]."""
    values = paper.TABLE2[f"Ave {paper.ROBOT_TAG[robot]}"]
    return dict(zip(paper.TABLE2_COLUMNS[:4], values[:4], strict=True))


def _ave(df: pd.DataFrame) -> pd.DataFrame:
    return df[df["axis"] == "Ave"].pivot_table(index=["factor", "level", "robot"], columns="method",
                                               values="rmse").reset_index()


def _base_rows(ave: pd.DataFrame, robot: str) -> pd.Series | None:
    """The robot's base-level row (the level shared by every factor: take the first factor's base)."""
    for factor, (_, robots, base) in FACTORS.items():
        if robot in robots and base is not None:
            hit = ave[(ave["factor"] == factor) & (ave["level"] == base) & (ave["robot"] == robot)]
            if not hit.empty:
                return hit.iloc[0]
    return None


def reading(df: pd.DataFrame) -> pd.DataFrame:
    """Per factor and level: does the paper's ordering hold, and how far are the magnitudes?

    Columns: factor, level, nn_best_classic, nn_best_si (NN below every baseline), si_bias_over_nn,
    si_vs_over_nn (the paper: 4.0× and 3.4×), ordering (both NN-best and both Si ratios in
    2–4×), ratio_to_paper_classic / _si (geometric mean of ours / paper over that robot's four
    Ave-row cells: 1 = the paper's magnitude, 0.5 = half its errors).
    A factor that applies to one robot only is read with the other robot at its base level.
    """
    ave = _ave(df)
    rows = []
    for (factor, level), grp in ave.groupby(["factor", "level"], sort=False):
        by_robot = {r["robot"]: r for _, r in grp.iterrows()}
        for robot in ("classic", "si"):
            if robot not in by_robot:
                base = _base_rows(ave, robot)
                if base is not None:
                    by_robot[robot] = base
        row = {"factor": factor, "level": level}
        for robot, r in sorted(by_robot.items()):
            row[f"nn_best_{robot}"] = bool(r["lstm"] < min(r[m] for m in PAPER_METHODS[:3]))
            row[f"ratio_to_paper_{robot}"] = float(np.exp(np.mean([np.log(r[m] / v)
                                                                    for m, v in paper_ave(robot).items()])))
        if "si" in by_robot:
            s = by_robot["si"]
            row["si_bias_over_nn"] = s["bias"] / s["lstm"]
            row["si_vs_over_nn"] = s["vector_search"] / s["lstm"]
        lo, hi = paper.TOLERANCE["3a"][1]  # claim 3's interval, which the paper's own ratios satisfy
        row["ordering"] = bool(all(row.get(f"nn_best_{r}", False) for r in ("classic", "si"))
                               and all(lo <= row.get(k, 0.0) <= hi for k in ("si_bias_over_nn", "si_vs_over_nn")))
        rows.append(row)
    return pd.DataFrame(rows)


#: each factor's axis: its label with the unit, and whether its levels are multipliers (drawn on a log axis)
AXIS = {"si_friction": ("Si Coulomb friction, joints 1–3 [× identified]", True),
        "sense_noise": ("current-sense noise [× inferred]", True),
        "contact_speed": ("contact stroke rate [× default]", True),
        "ft_calibration_deg": ("F/T sensor-to-base calibration error [deg]", False)}


def fig_sensitivity(df: pd.DataFrame, source: str, stem: Path) -> list[Path]:
    """Each paper method's Ave RMSE against each factor, per robot, the paper's value as a dotted line. The
    oracle (the noise floor, 10–100× lower) is in the CSV and the table, not on the plot's log axis."""
    import matplotlib.pyplot as plt
    from matplotlib.ticker import FixedLocator, NullLocator

    from forceest.report.figures import METHOD_LABELS, ROBOT_LABELS, save, source_words

    ave = _ave(df)
    factors = list(dict.fromkeys(ave["factor"]))
    robots = [r for r in ("classic", "si") if r in set(ave["robot"])]
    fig, axes = plt.subplots(len(factors), len(robots), figsize=(3.6 * len(robots), 2.0 * len(factors)),
                             squeeze=False)
    colors = {m: f"C{i}" for i, m in enumerate(PAPER_METHODS)}
    for j, robot in enumerate(robots):
        for i, factor in enumerate(factors):
            ax = axes[i, j]
            sub = ave[(ave["factor"] == factor) & (ave["robot"] == robot)].sort_values("level")
            if sub.empty:  # a factor of the other arm only (the Si's friction): no empty frame, one line saying so
                label = AXIS.get(factor, (factor.replace("_", " "), False))[0]
                ax.axis("off")
                ax.text(0.5, 0.5, f"{label}:\nvaried on the {ROBOT_LABELS[robots[1 - j]]} only",
                        ha="center", va="center", transform=ax.transAxes, color="0.4", fontsize=8)
                continue
            for m in PAPER_METHODS:
                if m in sub:
                    ax.plot(sub["level"], sub[m], "o-", color=colors[m], ms=3, lw=1,
                            label=METHOD_LABELS.get(m, m) if (i, j) == (0, 0) else None)
                if m in paper_ave(robot):
                    ax.axhline(paper_ave(robot)[m], color=colors[m], ls=":", lw=1)
            base = FACTORS[factor][2] if factor in FACTORS else None
            if base is not None:  # the main run's level: its points are Table II's cells
                ax.axvline(base, color="0.6", lw=3, alpha=0.35, zorder=0,
                           label="main run (Table II)" if (i, j) == (0, 0) else None)
            ax.set_yscale("log")
            ax.yaxis.set_major_formatter(lambda v, _pos: f"{v:g}")  # 0.6, 2, 10: not 6×10⁻¹
            # minor ticks labelled at leading digits 2 and 5 (0.2, 0.5, 2, 5, 20): a panel within one decade has labels
            ax.yaxis.set_minor_formatter(lambda v, _pos: f"{v:g}" if f"{v:.0e}"[0] in "25" else "")
            label, multiplier = AXIS.get(factor, (factor.replace("_", " "), False))
            if multiplier:
                ax.set_xscale("log", base=2)
                ax.xaxis.set_major_locator(FixedLocator(sorted(sub["level"])))
                ax.xaxis.set_minor_locator(NullLocator())
                ax.xaxis.set_major_formatter(lambda v, _pos: f"{v:g}")
            ax.margins(x=0.06)  # the main run's level sits at an end of most axes: keep its band inside the frame
            ax.set_xlabel(label, fontsize=8, labelpad=1)
            if j == 0:
                ax.set_ylabel("Ave RMSE [N]", fontsize=8)
            if i == 0:
                ax.set_title(ROBOT_LABELS[robot], fontsize=9)
            ax.tick_params(labelsize=7)
    fig.tight_layout(rect=(0, 0, 1, 0.95))
    fig.legend(loc="upper center", ncol=6, fontsize=8, bbox_to_anchor=(0.5, 0.975), frameon=False)
    fig.suptitle(f"Sensitivity of Table II (Ave rows) to one factor at a time — {source_words(source)}; "
                 "dotted: the paper", fontsize=9, y=0.995)
    return save(fig, stem, ave)
