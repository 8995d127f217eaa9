"""The book's section on the factorial design, step 4 of the study: the values its template
(``chapter.md`` beside this file, included by the comparison page) prints — every effect, interval and count a
column of the tables :mod:`forceest.studies.factorial.tables` wrote. The sentences are the template's; this module
formats values (terms with their reach, Markdown tables) and decides nothing."""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import pandas as pd

from forceest.base.names import SIM
from forceest.report.fmt import _md, words

#: the section's sentences (a Jinja template the book's loader finds as ``factorial/chapter.md``)
TEMPLATE = Path(__file__).with_name("chapter.md")


def _cell(response: str) -> str:
    robot, _, method = response.partition(" ")
    return f"{'Classic' if robot == 'classic' else 'Si'} {words(method)}"


@dataclass(frozen=True)
class MostHeld:
    """The claim held in the largest share of the corner runs."""

    response: str
    holds: str
    runs: str


class FactorialChapter:
    """The factorial section's values, from the results it is given (``r.tab``, ``r.params``)."""

    template = TEMPLATE  #: its sentences: the book checks them; the book stage declares the file (MODULE_DATA)

    def __init__(self, r):
        self.r = r

    @property
    def ran(self) -> bool:
        return not self.r.tab("factorial_cells").empty

    @property
    def lab(self) -> bool:
        """A lab's own recordings: no simulated corners to run."""
        return self.r.params.data.source != SIM

    @property
    def replicates(self) -> int:
        return self.r.params.factorial.replicates

    @property
    def runs(self) -> int:
        """Corner runs (corner × replicate) in the cells."""
        return len(self.r.tab("factorial_cells")[["corner", "replicate"]].drop_duplicates())

    @property
    def base_gap(self) -> float:
        """The largest |difference| of the base corner's Table II Ave cells from the main run's [N]."""
        return float(self.r.tab("factorial_base")["difference"].abs().max())

    @property
    def base_cells(self) -> int:
        return len(self.r.tab("factorial_base"))

    def cells_md(self) -> str:
        """Per Table II Ave cell: how many terms move it and the largest, as × the RMSE with 95 % intervals."""
        con = self._conclusion("table2")
        if con.empty:
            return ""
        return _md(pd.DataFrame({"Table II Ave cell": [_cell(r) for r in con["response"]],
                                 "terms that move it": con["moving_terms"],
                                 "of them interactions": con["moving_interactions"],
                                 "largest (× RMSE from the main run's level, 95 % interval)": con["largest"]}))

    def claims_md(self) -> str:
        """Per claim: in how many corner runs it holds, at the main run's corner, and what moves its value most."""
        con = self._conclusion("claim")
        if con.empty:
            return ""
        share = lambda a, b: [f"{h:.0f} of {n:.0f}" for h, n in zip(con[a], con[b], strict=True)]  # noqa: E731
        return _md(pd.DataFrame({"claim": con["response"], "unit": con["unit"],
                                 "holds in (corner runs)": share("holds_runs", "runs"),
                                 "corners where every replicate holds": [f"{h:.0f} of 32"
                                                                         for h in con["holds_corners"]],
                                 "main run's corner: replicates holding": share("base_holds", "base_runs"),
                                 "terms that move it": con["moving_terms"],
                                 "largest (additive change in the claim's value, 95 % interval)": con["largest"]}))

    def _conclusion(self, kind: str) -> pd.DataFrame:
        con = self.r.tab("factorial_conclusion")
        return con[con["kind"] == kind]

    def _moving(self, order: int) -> list[str]:
        """The terms of ``order`` (1: main effects, 2: interactions) that move Table II cells, largest reach first,
        each as "`term` (k of n cells, ×lo–hi)" (``factorial_terms.csv``)."""
        t = self.r.tab("factorial_terms")
        moving = t[(t["cells_moved"] > 0) & (t["order"] == order)].sort_values(["cells_moved", "ratio_max"],
                                                                               ascending=False)
        if moving.empty:
            return []
        n = int(t["cells"].max())
        out = []
        for r in moving.itertuples():
            lo, hi = f"×{r.ratio_min:.2f}", f"×{r.ratio_max:.2f}"
            out.append(f"`{r.term}` ({r.cells_moved} of {n} cells, {lo if lo == hi else lo + '–' + hi[1:]})")
        return out

    @property
    def mains(self) -> list[str]:
        return self._moving(1)

    @property
    def interactions(self) -> list[str]:
        return self._moving(2)

    @property
    def still(self) -> list[str]:
        """The main effects that move no Table II cell."""
        t = self.r.tab("factorial_terms")
        return [f"`{r.term}`" for r in t[(t["order"] == 1) & (t["cells_moved"] == 0)].itertuples()]

    @property
    def flips(self) -> list[str]:
        """"`term`: verdicts" for each term whose level changes a claim's verdict (``verdicts_changed``)."""
        return [f"`{r.term}`: {r.verdicts_changed}" for r in self.r.tab("factorial_terms").itertuples()
                if isinstance(r.verdicts_changed, str) and r.verdicts_changed]

    @property
    def most_held(self) -> MostHeld | None:
        con = self.r.tab("factorial_conclusion").dropna(subset=["runs"])
        if not len(con):
            return None
        most = con.loc[(con["holds_runs"] / con["runs"]).idxmax()]
        return MostHeld(most["response"], f"{most['holds_runs']:.0f}", f"{most['runs']:.0f}")
