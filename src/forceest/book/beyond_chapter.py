"""The text of the chapter beyond the paper: the model-based baseline, the filter study, unit-to-unit transfer.
Every ratio and verdict printed here is a row of ``readings.csv`` (:mod:`forceest.report.readings`)."""

from __future__ import annotations

from forceest.book.boxes import Boxes
from forceest.book.results import Chapter, Results
from forceest.report.fmt import _md, arm_label, filter_words, label, ratio

_REPORT = ("report", "notebooks/07_report")
#: the tables the diagnostics stage computes (the report stage copies them into tables/, which the book carries)
_DIAGNOSTICS = ("diagnostics", "notebooks/16_diagnostics")


def _ratios(tuned, method: str) -> str:
    """The fine-tuned rows' ratios to matched of one method, by size: ``1.02× / 0.98×``."""
    return " / ".join(f"{x:.2f}×" for x in tuned.loc[tuned["method"] == method, "ratio_to_matched"])


def _latency_words(delta_ms: float) -> str:
    """A latency difference against the k = 30 SMA in words: "64 ms less latency" / "196 ms more latency"."""
    return f"{abs(delta_ms):.0f} ms {'less' if delta_ms < 0 else 'more'} latency than it"


class BeyondChapter(Chapter):
    """The studies beyond the paper, in the boxes of :class:`Boxes`."""

    def __init__(self, r: Results, boxes: Boxes):
        super().__init__(r)
        self.boxes = boxes

    # --- the model-based baseline and the hybrid --------------------------------------------------
    def identified_md(self) -> str:
        """The per-joint parameters (rotor inertia, friction, offset) identified against the simulator's."""
        df = self.r.tab("identified_parameters")
        df = df[df["parameter"].str.startswith("joint")].copy()
        wide = df.pivot_table(index="parameter", columns="robot", values=["true", "identified"], sort=False)
        wide.columns = [f"{robot} {what}" for what, robot in wide.columns]
        robots = [r for r in self.r.params.robots if f"{r} identified" in wide.columns]
        cols = [c for r in robots for c in (f"{r} true", f"{r} identified") if c in wide.columns]
        return self.boxes.beyond_table(
            wide[cols].reset_index(), "identified_parameters",
            "Per-joint parameters of the model-based baseline: the simulator's true value and "
            "the one identified from free space (rotor inertia [kg·m²; kg], Coulomb [N·m; N], "
            "viscous [N·m·s/rad; N·s/m], constant offset [N·m; N]; joint 3 is the insertion)",
            *_DIAGNOSTICS, ["tables/identified_parameters.csv", "tables/identified_summary.csv"],
            ".4g")

    def learnable_md(self) -> str:
        df = self.r.tab("learnable")
        return self.boxes.beyond_table(
            df.drop(columns=["source"]), "learnable",
            "What an estimator of (q, q̇) can learn of the held-out free-space torque, per joint [N·m; joint 3 N]: "
            "its RMS (`total`, what measured-only leaves), the floor the hidden processes set (`floor`: RMS of the "
            "recording against its twin with drift, sensing noise and ripple off), the LSTM's test RMSE, the share "
            "of the learnable power it learnt (below 0: its error exceeds the torque itself), and the floor's share "
            "of the power",
            *_DIAGNOSTICS, ["tables/learnable.csv"], ".3g", simulated=True)

    def learnable_text(self) -> str:
        """Joints 1–3 of each arm: the floor's share of the torque power and the share of the rest the LSTM learnt."""
        df = self.r.tab("learnable")
        parts = []
        for robot, g in df[df["joint"] <= 3].groupby("robot", sort=False):
            if g["floor"].isna().all():
                continue
            parts.append(f"{arm_label(robot)} joints 1–3: the hidden processes carry "
                         + " / ".join(f"{100 * x:.0f} %" for x in g["floor_share"]) + " of the torque's power; of "
                         "the rest the LSTM learnt " + " / ".join(f"{100 * x:.0f} %" for x in g["learnt"]))
        return "; ".join(parts) + "." if parts else "no simulated arm in this build (a lab's recordings have no twin)."

    def identified_summary_md(self) -> str:
        return _md(self.r.tab("identified_summary").rename(columns={
            "identifiable_alone": "identifiable alone", "median_abs_rel_error_alone": "median abs. rel. error",
            "median_abs_rel_error_friction": "… friction only"}), ".3g")

    def at_rest_md(self) -> str:
        return self.boxes.beyond_table(
            self.r.tab("model_based_at_rest"), "model_based_at_rest",
            "Torque RMSE of the model-based baseline on joints 1–3 [N·m; joint 3 N], the samples "
            "where that joint is at rest (|q̇| below one encoder count per servo period: the "
            "`rest_below` column, rad/s; m/s for the insertion) against those where it moves, and the "
            "share at rest", *_DIAGNOSTICS, ["tables/model_based_at_rest.csv"], ".3g")

    def at_rest_text(self) -> str:
        """The at-rest split, joint by joint: how often at rest, how much larger the error is there (the
        ``at_rest_over_moving`` reading), and what share of the squared error it carries."""
        df = self.r.tab("model_based_at_rest")
        parts = []
        for (robot, name), g in df.groupby(["robot", "set"], sort=False):
            g = g.sort_values("joint")
            ratios = " / ".join(ratio(self.r.readings.value("at_rest_over_moving", robot=robot, set=name, joint=j), 1)
                                for j in g["joint"])
            parts.append(f"{robot} {name}, joints {' / '.join(str(j) for j in g['joint'])}: at rest "
                         + " / ".join(f"{100 * x:.0f} %" for x in g["share_at_rest"]) + " of the samples, the error "
                         f"there {ratios} the moving one, carrying "
                         + " / ".join(f"{100 * x:.0f} %" for x in g["share_of_sq_error_at_rest"])
                         + " of the squared error")
        return "; ".join(parts) + "."

    @staticmethod
    def friction_scales() -> str:
        """The simulator's Stribeck velocities and the velocity one encoder count per servo period reads as, joints
        1–3 of each arm, from the robot specs, and which of the two is the finer."""
        from forceest.robots import calibrated_spec

        dt = 1.0 / 1000.0  # the servo period
        parts = []
        for robot in ("si", "classic"):
            s = calibrated_spec(robot)
            stribeck, count = s.stribeck_velocity[:3], [x / dt for x in s.encoder_resolution[:3]]
            fine = [c < v for c, v in zip(count, stribeck, strict=True)]
            where = "" if all(fine) or not any(fine) else \
                " on joint" + ("s " if sum(fine) > 1 else " ") + ", ".join(str(j + 1) for j, f in enumerate(fine) if f)
            finer = ("finer" if any(fine) else "not finer") + " than the Stribeck velocity" + where
            parts.append(f"on the {'Si' if robot == 'si' else 'Classic'} a Stribeck velocity of "
                         + " / ".join(f"{1000 * x:.2g}" for x in stribeck) + " mrad/s against one encoder count per "
                         "1 ms servo period, " + " / ".join(f"{1000 * x:.2g}" for x in count)
                         + f" mrad/s ({finer})")
        return "its Stribeck peak decays over a few mrad/s (joints 1, 2; mm/s for the insertion): " + "; ".join(parts)

    def model_based_text(self) -> str:
        """The extended Table II's Ave rows for the LSTM, the model-based baseline and the hybrid, with the
        ``model_based_over_nn`` and ``hybrid_over_model_based`` readings."""
        df = self.r.t2x_long
        df = df[df["row"].str.startswith("Ave") & ~df["filtered"]]
        parts = []
        for robot in self.r.params.robots:
            if not self.r.readings.has("model_based_over_nn", robot=robot):
                continue
            g = df[df["robot"] == robot].set_index("method")["rmse"]
            parts.append(f"{robot}: NN {g['lstm']:.2f} N, model-based {g['model_based']:.2f} N, hybrid "
                         f"{g['hybrid']:.2f} N (model-based / NN = "
                         f"{self.r.readings.value('model_based_over_nn', robot=robot):.2f}; hybrid / model-based = "
                         f"{self.r.readings.value('hybrid_over_model_based', robot=robot):.2f})")
        return "; ".join(parts) + "."

    def hybrid_ratios(self) -> dict[str, float]:
        """Per arm label, the ``hybrid_over_model_based`` reading (hybrid RMSE / the model's it corrects)."""
        return {arm_label(r): self.r.readings.value("hybrid_over_model_based", robot=r) for r in self.r.params.robots
                if self.r.readings.has("hybrid_over_model_based", robot=r)}

    # --- the post-filter's trade-off ----------------------------------------------------------------
    def filters_md(self) -> str:
        df = self.r.tab("filters_reading").assign(dominant=lambda d: d["dominant"].map(filter_words))
        df = df[["robot", "method", "unfiltered_rmse", "sma30_rmse", "sma30_latency_ms", "dominant",
                 "dominant_rmse", "dominant_latency_ms"]].rename(columns={
                     "unfiltered_rmse": "unfiltered", "sma30_rmse": "SMA30", "sma30_latency_ms": "SMA30 ms",
                     "dominant_rmse": "dominant RMSE", "dominant_latency_ms": "dominant ms"})
        return self.boxes.beyond_table(
            df, "filters_reading", "Per robot and method: Ave RMSE [N] unfiltered and after the "
            "paper's SMA k = 30 with its measured latency [ms], and the most accurate filter "
            "that dominates it", *_REPORT, ["tables/filters.csv", "tables/filters_reading.csv"],
            ".3g")

    def filters_text(self) -> str:
        """Which filter dominates SMA k = 30, robot by robot (``filters_reading.csv``), by how much, and the
        families that do everywhere (``readings.csv``)."""
        rd = self.r.readings
        lines = []
        for r in self.r.tab("filters_reading").itertuples():
            k = {"robot": r.robot, "method": r.method}
            r = r._replace(robot=arm_label(r.robot), method=label(r.method), dominant=filter_words(r.dominant),
                           lowest_rmse=filter_words(r.lowest_rmse),
                           families_dominating=filter_words(r.families_dominating))
            if isinstance(r.dominant, str):
                lines.append(f"{r.robot}, {r.method} ({r.role}): **{r.dominant}** dominates the k = 30 SMA — "
                             f"{r.dominant_rmse:.4g} N at {r.dominant_latency_ms:.0f} ms measured / "
                             f"{r.dominant_group_delay_ms:.0f} ms DC delay, against {r.sma30_rmse:.4g} N at "
                             f"{r.sma30_latency_ms:.0f} / {r.sma30_group_delay_ms:.0f} ms "
                             f"({rd.value('dominant_below_sma30_pct', **k):.1f} % lower RMSE; families that "
                             f"dominate it: {r.families_dominating})")
            else:
                lines.append(f"{r.robot}, {r.method} ({r.role}): no filter of the study dominates the k = 30 SMA")
            lines.append(f"{r.robot}, {r.method}: the most accurate filter at any latency is {r.lowest_rmse}, "
                         f"{r.lowest_rmse_value:.4g} N at {r.lowest_rmse_latency_ms:.0f} ms "
                         f"({rd.value('lowest_below_sma30_pct', **k):.0f} % below the k = 30 SMA, "
                         f"{_latency_words(rd.value('lowest_latency_over_sma30_ms', **k))})")
        every = [k["family"] for k in rd.keys("family_dominates_sma30_everywhere", "yes")]
        lines.append("A family with a member that dominates the k = 30 SMA in every robot and method: "
                     + (", ".join(f"**{filter_words(f)}**" for f in every) if every else "none") + ".")
        return "\n".join(f"- {x}" for x in lines)

    # --- unit-to-unit transfer ----------------------------------------------------------------------
    def transfer_md(self) -> str:
        from forceest.base.names import TRANSFER_METHODS

        df = self.r.tab("unit_transfer")
        df = df.assign(case=[f"{s} {a}→{b}" + (f" +{f:g} s" if f else "") for s, a, b, f in
                             zip(df["scenario"], df["train_unit"], df["test_unit"], df["finetune_s"], strict=True)])
        wide = df.pivot_table(index="case", columns="method", values="rmse_ave", sort=False)
        wide = wide[[m for m in TRANSFER_METHODS if m in wide.columns]]
        return self.boxes.beyond_table(
            wide.reset_index(), "unit_transfer", "Ave RMSE [N] against the F/T sensor, "
            "unfiltered: each unit's own estimators (matched), the other unit's (transfer), "
            "and the other unit's fine-tuned or re-fitted on N s of this unit's free space",
            "transfer", "notebooks/11_transfer",
            ["tables/unit_transfer.csv", "tables/transfer_units.csv"], ".3g", simulated=True)

    def transfer_units_md(self) -> str:
        return _md(self.r.tab("transfer_units"), ".4g")

    def transfer_text(self) -> str:
        """Degradation (transfer / matched) per method and direction, and the data that recovers it (the
        ``finetuned_within_5pct`` and ``bias_refit_equals_matched`` readings)."""
        df = self.r.tab("unit_transfer")
        lines = []
        for (a, b), g in df[df["scenario"] != "matched"].groupby(["train_unit", "test_unit"], sort=False):
            tr = g[g["scenario"] == "transfer"].set_index("method")["ratio_to_matched"]
            parts = ", ".join(f"{m} {tr[m]:.2f}×" for m in tr.index if m != "measured_only")
            lines.append(f"{a}→{b}, transferred as is (RMSE / the matched RMSE on unit {b}): {parts}.")
            tuned = g[g["scenario"] == "fine-tuned"].sort_values("finetune_s", kind="stable")
            rec = [f"{m} {_ratios(tuned, m)} "
                   f"({self.r.readings.result('finetuned_within_5pct', train_unit=a, test_unit=b, method=m)})"
                   for m in ("lstm", "hybrid")]
            sizes = " / ".join(f"{x:g} s" for x in sorted(set(tuned["finetune_s"])))
            lines.append(f"{a}→{b}, fine-tuned from unit {a}'s weights on {sizes} of unit {b} (RMSE / matched): "
                         + "; ".join(rec) + ".")
            refit = [f"{m} {_ratios(tuned, m)}" for m in ("model_based", "bias", "vector_search")]
            lines.append(f"{a}→{b}, re-fitted on unit {b}'s data alone ({sizes}; RMSE / matched, where the matched fit "
                         f"saw {self.r.params.transfer.freespace_s:g} s): " + "; ".join(refit) + ".")
        same = [k["unit"] for k in self.r.readings.keys("bias_refit_equals_matched", "yes")]
        if same:
            units = "unit" if len(same) == 1 else "units"
            lines.append(f"The bias re-fitted on the shortest size equals the matched fit on {units} {', '.join(same)} "
                         "to all digits: the near-static samples it averages all lie in that first stretch of the "
                         "recording.")
        return "\n".join(f"- {x}" for x in lines)
