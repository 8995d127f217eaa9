"""The book's text on the factorial design (``factorial_*.csv`` of :mod:`forceest.report.factorial`): what it is,
that its base corner is the main run, what moves Table II and the claims. A chapter of :class:`forceest.book.Context`;
it formats only: every effect, interval and count is a column of the tables it prints."""

from __future__ import annotations

import pandas as pd

from forceest.base.names import SIM
from forceest.book.fmt import _md, words
from forceest.book.results import Chapter


def _cell(response: str) -> str:
    robot, _, method = response.partition(" ")
    return f"{'Classic' if robot == 'classic' else 'Si'} {words(method)}"


class FactorialChapter(Chapter):
    def factorial_run(self) -> bool:
        return not self.r.tab("factorial_cells").empty

    def factorial_text(self) -> str:
        """Whether the design ran, its size and that its base corner is the main run (``factorial_base.csv``)."""
        fp = self.r.params.factorial
        if not self.factorial_run():
            why = ("a lab's own recordings have no simulated corners" if self.r.params.data.source != SIM
                   else "`factorial.replicates: 0` in this build's `params.yaml`")
            return (f"**Not run in this build** ({why}): no effect is shown. Each of the 32 corners is a main run "
                    f"of both arms (new recordings at the corner's levels, every estimator refitted), so one "
                    f"replicate costs about 32 main runs' data and training; `params/factorial.yaml` runs two "
                    f"replicates of the default run, about 4.5–5 h more than the default "
                    f"on 2 CPU cores (page {{doc}}`variants`): `cp params/factorial.yaml params.yaml && make repro` "
                    f"(the copy replaces the committed `params.yaml`: `git checkout params.yaml` restores it); a run "
                    f"stopped part-way resumes at its first missing corner. This section then shows the effects, "
                    f"their intervals and the conclusion computed from them.")
        base = self.r.tab("factorial_base")  # the report refuses a base corner that is not the main run
        cells = self.r.tab("factorial_cells")
        gap = float(base["difference"].abs().max())
        same = "equal to" if gap == 0 else f"within {gap:.2g} N of"
        runs = len(cells[["corner", "replicate"]].drop_duplicates())
        return (f"**{fp.replicates} replicates of the 32 corners**: {runs} corner runs, each of both arms, "
                f"replicate r under seed + 1000·r. Corner 0 of replicate 0 has every factor at the main run's level: "
                f"its Table II Ave cells are **{same}** the main run's (`factorial_base.csv`, {len(base)} cells), so "
                f"the effects below are measured from the main run.")

    def factorial_cells_md(self) -> str:
        """Per Table II Ave cell: how many terms move it and the largest, as × the RMSE with 95 % intervals."""
        con = self.r.tab("factorial_conclusion")
        con = con[con["kind"] == "table2"]
        if con.empty:
            return ""
        df = pd.DataFrame({"Table II Ave cell": [_cell(r) for r in con["response"]],
                           "terms that move it": con["moving_terms"],
                           "of them interactions": con["moving_interactions"],
                           "largest (× RMSE from the main run's level, 95 % interval)": con["largest"]})
        return _md(df)

    def factorial_claims_md(self) -> str:
        """Per claim: in how many corner runs it holds, at the main run's corner, and what moves its value most."""
        con = self.r.tab("factorial_conclusion")
        con = con[con["kind"] == "claim"]
        if con.empty:
            return ""
        df = pd.DataFrame({"claim": con["response"], "unit": con["unit"],
                           "holds in (corner runs)": [f"{h:.0f} of {n:.0f}" for h, n in zip(con["holds_runs"],
                                                                                          con["runs"], strict=True)],
                           "corners where every replicate holds": [f"{c:.0f} of 32" for c in con["holds_corners"]],
                           "main run's corner: replicates holding": [
                               f"{h:.0f} of {n:.0f}" for h, n in zip(con["base_holds"], con["base_runs"], strict=True)],
                           "terms that move it": con["moving_terms"],
                           "largest (additive change in the claim's value, 95 % interval)": con["largest"]})
        return _md(df)

    def factorial_conclusion(self) -> str:
        """The chapter's conclusion, from ``factorial_terms.csv``: the terms that move Table II, largest reach first,
        and the claims whose verdict a factor's level decides."""
        if not self.factorial_run():
            return ""
        t = self.r.tab("factorial_terms")
        moving = t[t["cells_moved"] > 0].sort_values(["cells_moved", "ratio_max"], ascending=False)
        n = int(t["cells"].max())

        def reach(r) -> str:
            lo, hi = f"×{r.ratio_min:.2f}", f"×{r.ratio_max:.2f}"
            return f"`{r.term}` ({r.cells_moved} of {n} cells, {lo if lo == hi else lo + '–' + hi[1:]})"

        mains = [reach(r) for r in moving[moving["order"] == 1].itertuples()]
        inter = [reach(r) for r in moving[moving["order"] == 2].itertuples()]
        still = [f"`{r.term}`" for r in t[(t["order"] == 1) & (t["cells_moved"] == 0)].itertuples()]
        flips = [f"`{r.term}`: {r.verdicts_changed}" for r in t.itertuples()
                 if isinstance(r.verdicts_changed, str) and r.verdicts_changed]
        con = self.r.tab("factorial_conclusion").dropna(subset=["runs"])
        most = con.loc[(con["holds_runs"] / con["runs"]).idxmax()] if len(con) else None
        lines = [f"Main effects that move Table II (Holm-adjusted p < 0.05; × the RMSE over the cells they move): "
                 f"{', '.join(mains) or 'none'}; moving no cell: {', '.join(still) or 'none'}.",
                 f"Two-factor interactions that move it: {', '.join(inter) or 'none'}"
                 + (" — these factors do not act alone." if inter else " — no interaction is detected at this "
                    "design's power (which is not evidence that there is none)."),
                 "Claims whose verdict a factor's level changes (held in at least half of the runs at one level and "
                 "in at most a quarter at the other; share of runs holding at the main run's level → at the other): "
                 + ("; ".join(flips) if flips else "none") + ("." if most is None else
                                                             f" (the claim held most often, {most['response']}, holds "
                                                             f"in {most['holds_runs']:.0f} of {most['runs']:.0f} "
                                                             "corner runs).")]
        return "\n\n".join(f"- {x}" for x in lines)
