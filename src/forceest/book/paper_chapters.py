"""The text of the chapters that follow the paper: its tables, the claims and the learning curve (the sensitivity
sweep's section: :mod:`forceest.studies.sensitivity.chapter`; the methods' parameters:
:mod:`forceest.book.methods_chapter`). Every ratio and verdict printed here is read from the results, none is decided
here."""

from __future__ import annotations

import pandas as pd

from forceest.base import paper
from forceest.book.boxes import Boxes
from forceest.book.lab_chapter import LabChapter
from forceest.book.results import Chapter, Results
from forceest.book.world_chapter import WorldChapter
from forceest.report.fmt import _md, _short, arm_label, label, num, words


class PaperChapters(Chapter):
    """The paper's tables, the claims and the sweep; it quotes the boxes, the lab's stand-ins and the world's
    split."""

    def __init__(self, r: Results, boxes: Boxes, lab: LabChapter, world: WorldChapter):
        super().__init__(r)
        self.boxes, self.lab, self.world = boxes, lab, world

    num = staticmethod(num)

    def paper_table2(self) -> str:
        df = pd.DataFrame([{"row": k, **dict(zip(paper.TABLE2_COLUMNS, v, strict=True))}
                           for k, v in paper.TABLE2.items()])
        return _md(df)

    def comparison_md(self) -> str:
        df = self.r.comparison[self.r.comparison["paper"].notna()].copy()
        df["ours"] = df["ours"].astype(float)
        missing = int(df["ours"].isna().sum())
        if not self.r.sensor and missing:  # the cells scored against the sensor: not measured in this build
            df = df[df["ours"].notna()]
        df["ratio"] = [("—" if pd.isna(v) else f"{v:.2f}") for v in df["ratio"]]  # no ratio to a paper value of 0
        df["item"] = df["item"].map(words)
        note = (f"\n\n{missing} numbers of the paper's Tables I–II and claim 4 are not listed: they are scored against "
                "the F/T sensor, which this build's contact recordings do not have." if not self.r.sensor and missing
                else "")
        return _md(df[["item", "paper", "ours", "ratio", "role"]], floatfmt=".4g") + note

    @staticmethod
    def seeds_words(h: dict) -> str:
        lo, hi = h.get("seeds_min", 1), h.get("seeds_max", 1)
        n = f"{lo}" if lo == hi else f"{lo}–{hi}"
        return "one run seed" if hi <= 1 else f"every one of {n} run seeds"

    def headline_text(self) -> str:
        h = self.r.headline
        return (f"{h['out_of_sample_hold']} of {h['out_of_sample_total']} out-of-sample claims hold "
                f"({self.seeds_words(h)}); "
                f"{h['calibration_reached']} of {h['calibration_total']} calibration claims (5–6) reached")

    def headline_md(self) -> str:
        """The intro's first screen: how close this build came, every number from ``metrics.json``'s headline
        (the report stage's counts), the recordings' metadata and the calibration stage's tables."""
        h, robots = self.r.headline, self.r.params.robots
        mins = {k: " / ".join(f"{self.r.minutes[(r, k)]:.1f}" for r in robots) for k in ("freespace", "contact")}
        which = " / ".join(arm_label(r) for r in robots)
        oos_fail = h["out_of_sample_total"] - h["out_of_sample_hold"] - h.get("out_of_sample_mixed", 0)
        fail_robust = h["out_of_sample_robust"] - h["out_of_sample_hold_robust"]
        lines = [
            f"- **Data: {self.r.source_label}**: free space {mins['freespace']} min ({which}; the paper: ~50 min per "
            f"robot), contact {mins['contact']} min (the paper: 2.5 min).",
            f"- **Claims of the paper, out of sample: {h['out_of_sample_hold']} of {h['out_of_sample_total']} "
            f"hold**{'' if self.r.sensor else ' (claim 7 only: the simulated Si ablation; claims 1–4 need the sensor)'}"
            " "
            f"on {self.seeds_words(h)} ({h['out_of_sample_hold_robust']} of them robustly: the seeds agree and the "
            f"verdict is the same at both ends of the 95 % interval); of the {oos_fail} that do not hold, "
            f"{fail_robust} fail robustly; {h.get('out_of_sample_mixed', 0)} "
            f"{'is' if h.get('out_of_sample_mixed', 0) == 1 else 'are'} mixed (holding in some seeds, not in others: "
            f"counted neither way). The calibration claims "
            f"(5–6) were calibration targets, so reaching them is not evidence and they are not counted: "
            f"{h['calibration_reached']} of {h['calibration_total']} reached.",
        ]
        if self.r.sensor:  # the numbers a reader looks for first, right under the data line (a phone's first screen)
            lines.insert(1, self._nn_line())
            lines.append(self._table2_line(h))
        else:
            lines.append(f"- **No F/T sensor** in the contact recording ({self.lab.contact_files()}): Tables I–II and "
                         "claims 1–4 were not made; in their place (chapter {doc}`results`): "
                         f"{self.lab.stand_in_text(True)}")
        if self.r.simulated:
            lines.append(
                f"- **Calibrated**: {len(self.r.tab('calibration'))} physical parameters of the simulated world, by "
                f"CMA-ES on the {self.world.split_count()} pre-registered calibration targets (some of the paper's "
                f"numbers, the authors' and the dVRK's published ones, chapter {{doc}}`world`) "
                f"({self.world.calibration_count()} reached on fresh seeds). **Not calibrated, never tuned against**: "
                "the vector-search and NN columns of Table II, Table I, the SMA gains, claims 1–4 and 7.")
        return "\n".join(lines)

    def _nn_line(self) -> str:
        """The numbers a reader looks for first: the NN's average error on each arm (the main run's Table II Ave
        rows) beside the paper's, and claim 2a (Si over Classic) with its verdict over the seeds."""
        t2 = self.r.t2.set_index("row")
        arms = [(paper.robot_tag(r), arm_label(r)) for r in self.r.params.robots
                if f"Ave {paper.robot_tag(r)}" in t2.index]
        nn = "; ".join(f"{name} **{t2.loc[f'Ave {tag}', 'lstm']:.2f} N** (the paper: "
                       f"{paper.TABLE2[f'Ave {tag}'][paper.TABLE2_COLUMNS.index('lstm')]:.2f} N)" for tag, name in arms)
        line = f"- **The NN's average RMSE** against the F/T sensor (main run, Table II's Ave rows): {nn}."
        two = self.r.claims[self.r.claims["id"] == "2a"]
        if len(two):
            c = two.iloc[0]
            line += (f" Si over Classic: {c['ours_text']}, against the paper's {c['paper']} (claim 2a "
                     f"**{c['verdict']}**, in {c['seeds_hold']} of {c['seeds']} seeds).")
        return line

    @staticmethod
    def _table2_line(h: dict) -> str:
        line = (f"- **Table II** ({h['table2_all_cells']} cells: six axis rows × four methods; the main run): "
                f"**{h['table2_all_within_1_5x']} within a factor of {h['table2_band']:g} of the paper's value**, "
                "above or below; "
                f"the median cell is off by a factor of **{h['table2_all_median_factor']:.2f}** — out of sample "
                f"(vector search, NN) {h['table2_out_of_sample_within_1_5x']} of {h['table2_out_of_sample_cells']} "
                f"within, median factor {h['table2_out_of_sample_median_factor']:.2f}; calibration columns "
                f"(measured only, bias) {h['table2_calibration_within_1_5x']} of {h['table2_calibration_cells']}, "
                f"{h['table2_calibration_median_factor']:.2f}.")
        if "table2_seed_mean_all_cells" in h:  # the same cells as the mean over the run seeds (more than one)
            line += (f" Averaged over the run seeds: {h['table2_seed_mean_all_within_1_5x']} of "
                     f"{h['table2_seed_mean_all_cells']} within, median factor "
                     f"{h['table2_seed_mean_all_median_factor']:.2f} (out of sample "
                     f"{h['table2_seed_mean_out_of_sample_within_1_5x']} of "
                     f"{h['table2_seed_mean_out_of_sample_cells']}, calibration "
                     f"{h['table2_seed_mean_calibration_within_1_5x']} of {h['table2_seed_mean_calibration_cells']}).")
        return line

    def claims_md(self, role: str) -> str:
        df = self.r.claims[self.r.claims["role"] == role].copy()
        df["95 % CI"] = [("—" if pd.isna(lo) else f"[{lo:.3g}, {hi:.3g}]")
                         for lo, hi in zip(df["ci_low"], df["ci_high"], strict=True)]
        df["robust"] = df["robust"].fillna("—")
        df["seeds"] = [f"{k} of {n}" for k, n in zip(df["seeds_hold"], df["seeds"], strict=True)]
        cols = ["id", "text", "paper", "ours_text", "tolerance", "verdict", "seeds", "95 % CI", "robust"]
        return _md(df[cols].rename(columns={"ours_text": "ours", "text": "claim", "seeds": "holds in seeds"}))

    @staticmethod
    def tolerance_md() -> str:
        """The tolerance table of ``forceest.base.paper``, one row per rule, with its reason."""
        return _md(pd.DataFrame([{"rule": k, "kind": kind, "value": _short(v) if not isinstance(v, float)
                                  else f"{v:.3g}", "reason": reason}
                                 for k, (kind, v, reason) in paper.TOLERANCE.items()]))

    def filter_effect_text(self) -> str:
        """What Table I's SMA does on each robot (the reading ``table1_filter_effect``), and, where it raises the
        error, why: the filter's latency against the NN error it has to remove."""
        out = []
        for r in self.r.params.robots:
            words = self.r.readings.result("table1_filter_effect", robot=r)
            if words is None:
                continue
            lag = self.r.tab("filters_reading")
            lag = lag[(lag["robot"] == r) & (lag["method"] == "lstm")]["sma30_latency_ms"]
            s = f"on the {r.capitalize()} the SMA {words}"
            if words.startswith("raises") and len(lag):
                s += (f" (the paper filtered the Si only: on this arm the NN's error is small and mostly slow, so the "
                      f"filter's {float(lag.iloc[0]):.0f} ms latency on the changing contact force costs more than the "
                      "noise it removes; chapter {doc}`beyond` shows which filters pay on each arm)")
            out.append(s)
        return "; ".join(out)

    def bias_summary(self) -> str:
        """'13,031 samples at 58 poses on the Classic and 13,272 at 56 on the Si' (from the models' configs)."""
        parts = []
        for i, r in enumerate(self.r.params.robots):
            cfg = self.r.model_config(r, "bias")
            warn = f" (warning: {'; '.join(cfg['warnings'])})" if cfg["warnings"] else ""
            what = "samples at " if i == 0 else "at "
            parts.append(f"{cfg['n_still']:,} {what}{cfg['n_poses']} poses on the {arm_label(r)}{warn}")
        return " and ".join(parts)

    def extended_md(self, filtered: bool) -> str:
        """One half of the extended Table II: every method unfiltered, or after the SMA (RMSE [N])."""
        from forceest.base.names import EXTENDED_METHODS

        df = self.r.t2x_long[self.r.t2x_long["filtered"] == filtered]
        wide = df.pivot(index="row", columns="method", values="rmse")
        order = [r for r in paper.ROWS if r in wide.index]
        cols = [m for m in EXTENDED_METHODS if m in wide.columns]
        return _md(wide.loc[order, cols].reset_index())

    def oracle_ratios(self) -> str:
        """The extended Table II's ratio to the oracle (its own column), on the Ave rows Table II shows."""
        df = self.r.t2x_long
        df = df[df["row"].str.startswith("Ave") & (df["protocol"] == "paper")]
        return "; ".join(f"{r['row']} {label(r['method'])} {r['ratio_to_oracle']:.0f}×" for _, r in df.iterrows()
                         if pd.notna(r["ratio_to_oracle"]))

    # --- the learning curve -------------------------------------------------------------------------
    def curve_md(self) -> str:
        """Per robot and method: the Ave RMSE at each size (mean ± SD over the replicates, n), the main run's cell,
        the NN at each budget of the epoch axis (``curve.csv``, as the report stage wrote it)."""
        df = self.r.tab("curve")
        main_epochs = self.r.params.lstm.epochs

        def cell(r) -> str:
            sd = "" if r.n < 2 or pd.isna(r.sd) else f" ± {r.sd:.2f}"
            return f"{r.mean:.2f}{sd} (n={r.n})" if r.source == "curve" else f"{r.mean:.2f}"

        data = df[(df["method"] != "lstm") | (df["epochs"] == main_epochs)].copy()
        data["cell"] = [cell(r) for r in data.itertuples()]
        data["size"] = [f"{m:g} min" + (" (main run)" if src == "main run" else "")
                        for m, src in zip(data["minutes"], data["source"], strict=True)]
        wide = data.pivot_table(index=["robot", "method"], columns="size", values="cell", aggfunc="first", sort=False)
        wide = wide[sorted(wide.columns, key=lambda c: (float(c.split()[0]), c))].reset_index()
        wide["robot"] = wide["robot"].map(arm_label)
        return self.boxes.beyond_table(
            wide.fillna("—"), "curve", f"Ave RMSE [N] on the main contact set against the "
            f"free space fitted on (NN: {main_epochs} epochs, the main run's budget): mean ± SD "
            "over the replicates", "report", "notebooks/07_report",
            ["tables/curve.csv", "tables/curve_points.csv"], simulated=True)

    def curve_epochs_md(self) -> str:
        df = self.r.tab("curve")
        cp = self.r.params.curve
        ep = df[(df["method"] == "lstm") & (df["minutes"] == cp.epoch_minutes) & (df["source"] == "curve")].copy()
        ep["NN Ave RMSE [N]"] = [f"{r.mean:.2f}" + ("" if r.n < 2 else f" ± {r.sd:.2f}") + f" (n={r.n})"
                                 for r in ep.itertuples()]
        ep["robot"] = ep["robot"].map(arm_label)
        wide = ep.pivot_table(index="epochs", columns="robot", values="NN Ave RMSE [N]", aggfunc="first").reset_index()
        return _md(wide.rename(columns={"epochs": "epochs (budget)"}))

    def curve_fit_md(self) -> str:
        df = self.r.tab("curve_fit")
        if df.empty:
            return "*No law fitted: fewer than three sizes (or budgets) were measured.*"
        out = pd.DataFrame({
            "robot": df["robot"].map(arm_label), "method": df["method"], "along": df["axis"], "held": df["fixed"],
            "measured": [f"{lo:g}–{hi:g} ({n} sizes, {k} points)" for lo, hi, n, k in
                         zip(df["x_min"], df["x_max"], df["sizes"], df["points"], strict=True)],
            "law a + b·x^(−c)": [f"{a:.2f} + {b:.2f}·x^(−{c:.2f})" for a, b, c in zip(df["a"], df["b"], df["c"],
                                                                                  strict=True)],
            "at the paper's budget": [f"{v:.2f} [{lo:.2f}, {hi:.2f}] at {at:g}" for v, lo, hi, at in
                                      zip(df["value"], df["ci_low"], df["ci_high"], df["x_at"], strict=True)],
            "asymptote a (95 %)": [f"[{lo:.2f}, {hi:.2f}]" for lo, hi in zip(df["asymptote_low"],
                                                                             df["asymptote_high"], strict=True)],
            "form set by the points": ["no: c at its bound" if b else "yes" for b in df["c_at_bound"]],
            "paper": ["—" if pd.isna(v) else f"{v:.2f}" for v in df["paper"]]})
        cp = self.r.params.curve
        return self.boxes.beyond_table(
            out, "curve_fit", "The saturating law fitted to each method's points, its value at "
            f"the paper's budget ({cp.paper_minutes:g} min of free space; {cp.paper_epochs} "
            "epochs) with the 95 % interval of the replicate bootstrap, and the paper's Ave cell",
            "report", "notebooks/07_report",
            ["tables/curve_fit.csv"], simulated=True)

    def curve_text(self) -> str:
        """The extrapolation's readings (``curve_extrapolation``), per robot and axis, and what was not run."""
        cp, lp, lines = self.r.params.curve, self.r.params.lstm, []
        fits = self.r.tab("curve_fit")
        for k in self.r.readings.keys("curve_extrapolation"):
            robot, axis = k["robot"], k["axis"]
            f = fits[(fits["robot"] == robot) & (fits["method"] == "lstm") & (fits["axis"] == axis)].iloc[0]
            verdict = self.r.readings.result("curve_extrapolation", robot=robot, axis=axis)
            value = self.r.readings.value("curve_extrapolation", robot=robot, axis=axis)
            law = f"**{f['value']:.2f} N** [{f['ci_low']:.2f}, {f['ci_high']:.2f}]"
            form = (" The exponent c sits at its bound: these points do not determine the law's form, and the "
                    "number is the form's, not the data's." if f["c_at_bound"] else "")
            if axis == "minutes":
                move = ("closes all of it and goes past the paper's value" if value > 1 else
                        f"closes {100 * value:.0f} % of it" if value >= 0 else "moves away from the paper's value")
                lines.append(f"{arm_label(robot)}, NN, {f['x_at']:g} min of free space at {lp.epochs} epochs: the law "
                             f"gives {law} against the paper's {f['paper']:.2f} N (its {cp.paper_minutes:g} min, "
                             f"{cp.paper_epochs} epochs) — the paper's value lies {verdict}. Between our largest "
                             f"measured point ({f['largest_measured']:.2f} N at {f['x_max']:g} min) and the paper's "
                             f"cell, more data {move}.{form}")
            else:
                lines.append(f"{arm_label(robot)}, NN at {cp.epoch_minutes:g} min of free space, {f['x_at']:g} epochs "
                             f"instead of {f['x_max']:g}: the law gives {law}, {100 * value:+.0f} % — {verdict}. "
                             f"Early stopping (after {lp.patience} validations without a gain, one every "
                             f"{lp.val_every} epochs) can end a fit before the largest budgets, which then read the "
                             f"state it kept.{form}")
        if not lines:
            lines.append("No law was fitted (fewer than three sizes or budgets were measured): the points stand alone.")
        lines.append(f"Measured in this build: {', '.join(f'{m:g}' for m in sorted(cp.minutes))} min of free space "
                     f"({cp.replicates} replicates each) and the main run's cell; NN budgets "
                     f"{', '.join(map(str, sorted(cp.epochs)))} epochs at {cp.epoch_minutes:g} min. The main run's "
                     "point (one recording) is in every bootstrap resample: the interval does not include its own "
                     "spread. ")
        lines[-1] += ("This is the learning-curve variant." if self.r.params.variant == "curve" else
                      f"Not run here: sizes above {max(cp.minutes):g} min (but the main run's) and budgets above "
                      f"{max(cp.epochs)} epochs — `params/curve.yaml` runs 0.75–20 min and budgets to 1000 epochs, and "
                      "the book then shows them.")
        return "\n\n".join(f"- {x}" for x in lines)
