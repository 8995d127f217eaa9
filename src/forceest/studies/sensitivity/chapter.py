"""The sensitivity sweep, step 4: the values its book section (``chapter.md`` beside this file, included by the
comparison page) prints — per factor and level, the reading the report computed (``sensitivity_reading.csv``, and
``readings.csv`` for the factor-2 verdict). The sentences are the template's; this module formats values (levels,
spans of ratios, the reading as a Markdown table) and decides nothing."""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import pandas as pd

from forceest.report.fmt import _md, arm_label
from forceest.studies.sensitivity.design import FACTORS

#: the section's sentences (a Jinja template the book's loader finds as ``sensitivity/chapter.md``)
TEMPLATE = Path(__file__).with_name("chapter.md")
#: the reading's columns as the book heads them
HEADERS = {"nn_best_classic": "NN best, Classic", "nn_best_si": "NN best, Si",
           "ratio_to_paper_classic": "ours / paper, Classic", "ratio_to_paper_si": "ours / paper, Si",
           "si_bias_over_nn": "Si bias / NN", "si_vs_over_nn": "Si vector search / NN",
           "ordering": "paper's ordering holds"}


def span(values: pd.Series) -> str:
    """'0.47–0.53×', or '0.47× at every level' where the levels give one value."""
    values = values.dropna()
    if values.empty:
        return "— (not measured)"
    lo, hi = f"{values.min():.2f}", f"{values.max():.2f}"
    return f"{lo}× at every level" if lo == hi else f"{lo}–{hi}×"


@dataclass(frozen=True)
class FactorSpan:
    """One factor over its levels: ours / paper per arm it varies, and the Si baselines' ratios to the NN."""

    name: str
    arms: list[tuple[str, str]]  #: (arm, span of ours / paper)
    vs_nn: str | None  #: span of the Si vector search / NN (None: not in the reading)
    bias_nn: str | None


class SensitivityChapter:
    """The sweep's section's values, from the results it is given (``r.sens``: the reading, ``r.readings``)."""

    template = TEMPLATE  #: its sentences: the book checks them; the book stage declares the file (MODULE_DATA)

    def __init__(self, r):
        self.r = r

    def table_md(self) -> str:
        """The reading, headers in words, factors in code font, verdicts as yes / no."""
        df = self.r.sens.copy()
        df["factor"] = [f"`{f}`" for f in df["factor"]]
        for col in df.columns:
            if df[col].dtype == bool:
                df[col] = df[col].map({True: "yes", False: "no"})
        return _md(df.rename(columns=HEADERS))

    def levels(self, mask) -> str:
        """"`factor` = level, …" of the reading's rows in ``mask``."""
        rows = self.r.sens[mask].itertuples()
        return ", ".join(f"`{r.factor}` = {r.level:g}" for r in rows) or "none of the levels"

    @property
    def ordering(self) -> str:
        """Where the paper's whole ordering holds."""
        return self.levels(self.r.sens["ordering"])

    @property
    def nn_not_best(self) -> list[tuple[str, str]]:
        """(arm, levels) where the NN is not the best method, per arm the reading has."""
        s = self.r.sens
        return [(arm_label(robot), self.levels(~s[f"nn_best_{robot}"])) for robot in ("classic", "si")
                if f"nn_best_{robot}" in s]

    @property
    def within_factor2(self) -> str | None:
        """The levels whose errors are within a factor 2 of the paper's on both arms (``readings.csv``); None where the
        reading has not both arms' ratios."""
        s = self.r.sens
        if not {"ratio_to_paper_classic", "ratio_to_paper_si"} <= set(s.columns):
            return None
        both = pd.Series([self.r.readings.result("within_factor2_of_paper", factor=r.factor, level=r.level) == "yes"
                          for r in s.itertuples()], index=s.index, dtype=bool)
        return self.levels(both)

    @property
    def factors(self) -> list[FactorSpan]:
        out = []
        for factor, grp in self.r.sens.groupby("factor", sort=False):
            varied = FACTORS[factor][1] if factor in FACTORS else ("classic", "si")  # an arm not varied: its base
            arms = [(arm_label(r), span(grp[f"ratio_to_paper_{r}"])) for r in varied if f"ratio_to_paper_{r}" in grp]
            ratios = "si_vs_over_nn" in grp
            out.append(FactorSpan(factor, arms, span(grp.si_vs_over_nn) if ratios else None,
                                  span(grp.si_bias_over_nn) if ratios else None))
        return out
