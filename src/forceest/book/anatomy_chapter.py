"""The book's reading of the error's anatomy (``anatomy.csv``, ``sma_split.csv``, ``quasi_static.csv`` of
:mod:`forceest.analysis.anatomy`, and its readings): every number from those tables, which it is given
(:class:`forceest.book.results.Results`)."""

from __future__ import annotations

import pandas as pd

from forceest.book.results import Chapter
from forceest.report.fmt import _md, words

PART_WORDS = {"offset": "constant offset", "slow": "slow (< 1 Hz)", "stroke": "stroke band (1–3 Hz)",
              "fast": "fast (> 3 Hz)"}


def _split(g: pd.DataFrame, m: str, top: str) -> str:
    """'(`lstm_sma`, RMS 6.5 N) is 87 % constant offset (then 10 % slow …, 0 % fast …)' for method ``m``."""
    shares = {p: g.loc[m, f"share_{p}"] for p in PART_WORDS}
    rest = ", ".join(f"{100 * shares[p]:.0f} % {PART_WORDS[p]}" for p in PART_WORDS if p != top)
    head = (f"(`{g.loc[m, 'column']}`, pooled RMS {g.loc[m, 'rmse']:.3g} N) is {100 * shares[top]:.0f} % "
            f"{PART_WORDS[top]}")
    return f"{head} (then {rest})"


class AnatomyChapter(Chapter):
    def anatomy_md(self) -> str:
        """Per robot and method: the error's RMS and the share of each part of its mean square (x, y, z)."""
        df = self.r.tab("anatomy")
        df = df[df["axis"] == "xyz"]
        if df.empty:
            return "*(no F/T sensor: the error cannot be split)*"
        out = pd.DataFrame({"robot": df["robot"], "method": df["method"].map(words), "Table II column": df["column"],
                            "pooled RMS [N]": df["rmse"],
                            **{PART_WORDS[p]: [f"{100 * v:.0f} %" for v in df[f"share_{p}"]]
                               for p in PART_WORDS}})
        return _md(out, floatfmt="#.3g")

    def joints_md(self) -> str:
        """Per robot and method: the force error each joint's torque error gives through J⁻ᵀ (RMS [N], share)."""
        df = self.r.tab("joints")
        if df.empty:
            return "*(a recorded contact set: the true external torque that this split needs is not known)*"
        cell = {(r.robot, r.method, int(r.joint)): f"{r.rms:#.3g} ({100 * r.share:.0f} %)" for r in df.itertuples()}
        keys = list(dict.fromkeys(zip(df["robot"], df["method"], df["total_rms"], strict=True)))
        return _md(pd.DataFrame([{"robot": r, "method": words(m),
                                  **{f"joint {j}": cell[(r, m, j)] for j in range(1, 7)}, "all joints [N]": f"{t:#.3g}"}
                                 for r, m, t in keys]))

    def anatomy_text(self) -> str:
        """What dominates the NN's and the best baseline's error on each robot, and what the SMA does there."""
        a, sp, qs = self.r.tab("anatomy"), self.r.tab("sma_split"), self.r.tab("quasi_static")
        a = a[a["axis"] == "xyz"]
        if a.empty:
            return ""
        lines = []
        for robot in dict.fromkeys(a["robot"]):
            g = a[a["robot"] == robot].set_index("method")
            base = self.r.readings.result("anatomy_best_baseline", robot=robot)
            parts = {m: _split(g, m, self.r.readings.result("anatomy_dominant", robot=robot, method=m))
                     for m in ("lstm", base)}
            s = sp[(sp["robot"] == robot) & (sp["axis"] == "Ave") & (sp["method"] == "lstm")]
            sma = ""
            if len(s):
                r = s.iloc[0]
                sma = (f" The SMA (k = {int(r['k'])}) on the NN (Ave RMSE): unfiltered {r['raw']:.3g} N, after the "
                       f"SMA {r['filtered']:.3g} N; of that, the error smoothed alone would be "
                       f"{r['smoothing_only']:.3g} N and the filter's lag on the true force alone "
                       f"{r['lag_only']:.3g} N — RMSEs of two terms that partly cancel (their cross term "
                       f"{r['cross_ms']:.3g} N², `sma_split.csv`), so they do not add.")
            q = qs[qs["robot"] == robot]
            still = (f" Quasi-static samples (every joint below the bias baseline's threshold): "
                     f"{100 * q['contact_share'].iloc[0]:.0f} % of the contact set against "
                     f"{100 * q['train_share'].iloc[0]:.0f} % of the training free space." if len(q) else "")
            joint = ""
            rd = self.r.readings
            if rd.has("anatomy_joint", robot=robot, method="lstm"):
                joint = (f" Through J⁻ᵀ the NN's force error comes most from "
                         f"{rd.result('anatomy_joint', robot=robot, method='lstm')} "
                         f"({100 * rd.value('anatomy_joint', robot=robot, method='lstm'):.0f} %), the best "
                         f"baseline's from {rd.result('anatomy_joint', robot=robot, method=base)} "
                         f"({100 * rd.value('anatomy_joint', robot=robot, method=base):.0f} %).")
            lines.append(f"- **{robot}**: the NN's error {parts['lstm']}; the best baseline's, {words(base)} "
                         f"{parts[base]}.{joint}{sma}{still}")
        return "\n".join(lines)
