"""Build the Jupyter Book from the pipeline's results: ``python -m forceest.book build``.

1. ``book/generated/`` is made anew: figures, tables and executed notebooks are copied in,
   and every chapter template in ``book/templates/`` is rendered with the computed numbers.
2. ``jupyter-book build book`` renders it (no notebook is executed again; no network).
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import shutil
import subprocess
import sys
from pathlib import Path

import numpy as np
import pandas as pd

from forceest.config import (
    BaselineParams,
    DataParams,
    FilterParams,
    ForceParams,
    LSTMParams,
    ModelBasedParams,
    SensitivityParams,
    SimParams,
    TradeoffParams,
    TransferParams,
    field_docs,
    load_params,
)
from forceest.data import schema as S

#: figure → its number in the paper (None: ours, no counterpart); the page order follows the paper's.
FIGURES = {"fig1_setup": "1", "fig2_lstm": "2", "fig3_filter": "3", "fig4_methods": "4", "fig5_transient": "5",
           "fig6_pid_position": "6", "fig7_pid_structure": "7", "fig8_sensitivity": None, "fig9_filters": None,
           "fig10_transfer": None}
#: figures made from the simulated experiments whatever ``data.source`` is (transient, homing, ablation, sweep)
ALWAYS_SIMULATED = {"fig5_transient", "fig6_pid_position", "fig7_pid_structure", "fig8_sensitivity",
                    "fig10_transfer"}
SIM_LABEL = "SIMULATED (forceest PSM simulator, Pinocchio)"
#: table → its number in the paper; every table is made by the ``report`` stage
TABLES = {"table1_filter": "I", "table2_benchmark": "II", "table3_pid_gains": "III"}


def _md(df: pd.DataFrame, floatfmt: str = ".2f") -> str:
    """A Markdown table; a '|' inside a cell is escaped so it cannot split the row."""
    df = df.apply(lambda col: col.map(lambda v: v.replace("|", "\\|") if isinstance(v, str) else v))
    return df.to_markdown(index=False, floatfmt=floatfmt)


class Context:
    """Everything the chapter templates can use."""

    def __init__(self, root: Path, params, params_file: Path = Path("params.yaml")):
        self.root, self.params = root, params
        params_file = Path(params_file)
        res = root / "results"
        self.metrics = json.loads((res / "metrics.json").read_text())
        self.analysis = json.loads((res / "analysis.json").read_text())
        self.comparison = pd.read_csv(res / "paper_comparison.csv")
        self.t1 = pd.read_csv(res / "tables" / "table1_filter.csv")
        self.t2 = pd.read_csv(res / "tables" / "table2_benchmark.csv")
        self.t3 = pd.read_csv(res / "tables" / "table3_pid_gains.csv")
        self.t2x = pd.read_csv(res / "tables" / "table2_extended_wide.csv")
        self.t2x_long = pd.read_csv(res / "tables" / "table2_extended.csv")
        self.torque = pd.read_csv(res / "tables" / "torque_space.csv")
        self.claims = pd.read_csv(res / "claims.csv")
        self.headline = self.metrics["headline"]
        self.sens = pd.read_csv(res / "tables" / "sensitivity_reading.csv")
        import yaml

        self.graph = StageGraph(res / "pipeline.yaml", yaml.safe_load(params_file.read_text()))
        sources = set()
        for r in params.robots:
            meta = S.read_meta(root / "data" / "raw" / f"{r}_contact.parquet")
            sources.add(meta.get("source"))
        self.simulated = sources == {"sim"}
        self.source_label = (SIM_LABEL if self.simulated
                             else "REAL recordings" if sources == {"real"} else "MIXED simulated and real")

    def fig(self, name: str, caption: str) -> str:
        """A numbered figure (the SVG), its paper number once, and its reproduce-this box."""
        num = FIGURES[name]
        paper = f"(paper Fig. {num})" if num else "(ours; the paper has no counterpart)"
        label = SIM_LABEL if name in ALWAYS_SIMULATED else self.source_label
        return (f"```{{figure}} figures/{name}.svg\n:name: {name}\n:width: 100%\n:alt: {name}\n\n"
                f"{paper} **{label} data.** {caption}\n```\n\n"
                + self.reproduce(name, [f"figures/{name}.{ext}" for ext in ("png", "svg", "csv")],
                                 f"notebooks/09_figure_{name}"))

    def table(self, name: str, caption: str, floatfmt: str = ".2f") -> str:
        df = {"table1_filter": self.t1, "table2_benchmark": self.t2, "table3_pid_gains": self.t3}[name]
        data = "inputs of the simulator" if name == "table3_pid_gains" else f"{self.source_label} data"
        return (f":::{{table}} (paper Table {TABLES[name]}) {caption} — {data}\n:name: {name}\n\n"
                f"{_md(df, floatfmt)}\n:::\n\n"
                + self.reproduce("report", [f"tables/{name}.{ext}" for ext in ("csv", "md", "tex")],
                                 "notebooks/07_report", what=name))

    def ours_table(self, name: str, caption: str, floatfmt: str = ".4f") -> str:
        """A numbered table of ours (no counterpart in the paper) made by the report stage."""
        df = {"torque_space": self.torque}[name]
        return (f":::{{table}} (ours; the paper has no counterpart) {caption} — {self.source_label} data\n"
                f":name: {name}\n\n{_md(df, floatfmt)}\n:::\n\n"
                + self.reproduce("report", [f"tables/{name}.{ext}" for ext in ("csv", "md", "tex")],
                                 "notebooks/07_report", what=name))

    # --- beyond the paper ---------------------------------------------------------------------
    def beyond_table(self, df: pd.DataFrame, name: str, caption: str, stage: str, notebook: str,
                     files: list[str], floatfmt: str = ".3g", simulated: bool = False) -> str:
        """A numbered table of a study beyond the paper, with the reproduce box of the stage that made it."""
        label = SIM_LABEL if simulated else self.source_label
        return (f":::{{table}} (ours; beyond the paper) {caption} — {label} data\n:name: {name}\n\n"
                f"{_md(df, floatfmt)}\n:::\n\n" + self.reproduce(stage, files, notebook))

    def _tab(self, name: str) -> pd.DataFrame:
        return pd.read_csv(self.root / "results" / "tables" / f"{name}.csv")

    def identified_md(self) -> str:
        """The per-joint parameters (rotor inertia, friction, offset) identified against the simulator's."""
        df = self._tab("identified_parameters")
        df = df[df["parameter"].str.startswith("joint")].copy()
        wide = df.pivot_table(index="parameter", columns="robot", values=["true", "identified"], sort=False)
        wide.columns = [f"{robot} {what}" for what, robot in wide.columns]
        robots = [r for r in self.params.robots if f"{r} identified" in wide.columns]
        cols = [c for r in robots for c in (f"{r} true", f"{r} identified") if c in wide.columns]
        return self.beyond_table(wide[cols].reset_index(), "identified_parameters",
                                 "Per-joint parameters of the model-based baseline: the simulator's true value and "
                                 "the one identified from free space (rotor inertia [kg·m²; kg], Coulomb [N·m; N], "
                                 "viscous [N·m·s/rad; N·s/m], constant offset [N·m; N]; joint 3 is the insertion)",
                                 "report", "notebooks/07_report",
                                 ["tables/identified_parameters.csv", "tables/identified_summary.csv"], ".4g")

    def at_rest_md(self) -> str:
        return self.beyond_table(self._tab("model_based_at_rest"), "model_based_at_rest",
                                 "Torque RMSE of the model-based baseline on joints 1–3 [N·m; joint 3 N], the samples "
                                 "where that joint is at rest (|q̇| < 0.01) against those where it moves, and the "
                                 "share at rest", "report", "notebooks/07_report", ["tables/model_based_at_rest.csv"],
                                 ".3g")

    def at_rest_text(self) -> str:
        """The computed reading of the at-rest split, joint by joint: how often at rest, how much larger the
        error is there, and what share of the squared error it carries."""
        df = self._tab("model_based_at_rest")
        parts = []
        for (robot, name), g in df.groupby(["robot", "set"], sort=False):
            g = g.sort_values("joint")
            ratio = " / ".join("—" if pd.isna(r.rmse_moving) or not r.rmse_moving
                               else f"{r.rmse_at_rest / r.rmse_moving:.1f}×" for r in g.itertuples())
            parts.append(f"{robot} {name}, joints {' / '.join(str(j) for j in g['joint'])}: at rest "
                         + " / ".join(f"{100 * x:.0f} %" for x in g["share_at_rest"]) + " of the samples, the error "
                         f"there {ratio} the moving one, carrying "
                         + " / ".join(f"{100 * x:.0f} %" for x in g["share_of_sq_error_at_rest"])
                         + " of the squared error")
        return "; ".join(parts) + "."

    @staticmethod
    def friction_scales() -> str:
        """The simulator's Stribeck velocities and encoder counts of joints 1–3, from the robot specs."""
        from forceest.robots import calibrated_spec

        s = calibrated_spec("si")
        v = ", ".join(f"{x * 1000:g}" for x in s.stribeck_velocity[:3])
        dt = 1.0 / 1000.0  # the servo period
        c = ", ".join(f"{x / dt:g}" for x in s.encoder_resolution[:3])
        return (f"its tanh switches sign over a Stribeck velocity of {v} mrad/s (joints 1, 2; mm/s for the "
                f"insertion), while one encoder count per 1 ms servo period already reads as {c} rad/s (m/s)")

    def identified_summary_md(self) -> str:
        return _md(self._tab("identified_summary").rename(columns={
            "identifiable_alone": "identifiable alone", "median_abs_rel_error_alone": "median |rel. error|",
            "median_abs_rel_error_friction": "… friction only"}), ".3g")

    def model_based_text(self) -> str:
        """The extended Table II's Ave rows for the LSTM, the model-based baseline and the hybrid."""
        df = self.t2x_long
        df = df[df["row"].str.startswith("Ave") & ~df["filtered"]]
        parts = []
        for robot in self.params.robots:
            g = df[df["robot"] == robot].set_index("method")["rmse"]
            if {"lstm", "model_based", "hybrid"} <= set(g.index):
                parts.append(f"{robot}: NN {g['lstm']:.2f} N, model-based {g['model_based']:.2f} N, hybrid "
                             f"{g['hybrid']:.2f} N (model-based / NN = {g['model_based'] / g['lstm']:.2f}; hybrid / "
                             f"model-based = {g['hybrid'] / g['model_based']:.2f})")
        return "; ".join(parts) + "."

    def filters_md(self) -> str:
        df = self._tab("filters_reading")
        df = df[["robot", "method", "unfiltered_rmse", "sma30_rmse", "sma30_latency_ms", "dominant",
                 "dominant_rmse", "dominant_latency_ms"]].rename(columns={
                     "unfiltered_rmse": "unfiltered", "sma30_rmse": "SMA30", "sma30_latency_ms": "SMA30 ms",
                     "dominant_rmse": "dominant RMSE", "dominant_latency_ms": "dominant ms"})
        return self.beyond_table(df, "filters_reading", "Per robot and method: Ave RMSE [N] unfiltered and after the "
                                 "paper's SMA k = 30 with its measured latency [ms], and the most accurate filter "
                                 "that dominates it", "report", "notebooks/07_report",
                                 ["tables/filters.csv", "tables/filters_reading.csv"], ".3g")

    def filters_text(self) -> str:
        """The computed verdict: which filter family dominates SMA k = 30, robot by robot."""
        df = self._tab("filters_reading")
        lines = []
        for r in df.itertuples():
            if isinstance(r.dominant, str):
                lines.append(f"{r.robot}, {r.method} ({r.role}): **{r.dominant}** dominates the k = 30 SMA — "
                             f"{r.dominant_rmse:.4g} N at {r.dominant_latency_ms:.0f} ms measured / "
                             f"{r.dominant_group_delay_ms:.0f} ms DC delay, against {r.sma30_rmse:.4g} N at "
                             f"{r.sma30_latency_ms:.0f} / {r.sma30_group_delay_ms:.0f} ms "
                             f"({100 * (1 - r.dominant_rmse / r.sma30_rmse):.1f} % lower RMSE; families that "
                             f"dominate it: {r.families_dominating})")
            else:
                lines.append(f"{r.robot}, {r.method} ({r.role}): no filter of the study dominates the k = 30 SMA")
            lines.append(f"{r.robot}, {r.method}: the most accurate filter at any latency is {r.lowest_rmse}, "
                         f"{r.lowest_rmse_value:.4g} N at {r.lowest_rmse_latency_ms:.0f} ms "
                         f"({100 * (1 - r.lowest_rmse_value / r.sma30_rmse):.0f} % below the k = 30 SMA, "
                         f"{r.lowest_rmse_latency_ms - r.sma30_latency_ms:+.0f} ms of latency)")
        full = self._tab("filters")
        counts = full[full["dominates_sma30"]].groupby("family").size()
        groups = full.groupby(["robot", "method"]).ngroups
        every = [f for f in counts.index if
                 full[full["family"] == f].groupby(["robot", "method"])["dominates_sma30"].any().sum() == groups]
        lines.append("A family with a member that dominates the k = 30 SMA in every robot and method: "
                     + (", ".join(f"**{f}**" for f in every) if every else "none") + ".")
        return "\n".join(f"- {x}" for x in lines)

    def transfer_md(self) -> str:
        df = self._tab("unit_transfer")
        df = df.assign(case=[f"{s} {a}→{b}" + (f" +{f:g} s" if f else "") for s, a, b, f in
                             zip(df["scenario"], df["train_unit"], df["test_unit"], df["finetune_s"], strict=True)])
        wide = df.pivot_table(index="case", columns="method", values="rmse_ave", sort=False)
        from forceest.report.beyond import TRANSFER_METHODS

        wide = wide[[m for m in TRANSFER_METHODS if m in wide.columns]]
        return self.beyond_table(wide.reset_index(), "unit_transfer", "Ave RMSE [N] against the F/T sensor, "
                                 "unfiltered: each unit's own estimators (matched), the other unit's (transfer), "
                                 "and the other unit's fine-tuned or re-fitted on N s of this unit's free space",
                                 "transfer", "notebooks/11_transfer",
                                 ["tables/unit_transfer.csv", "tables/transfer_units.csv"], ".3g", simulated=True)

    def transfer_units_md(self) -> str:
        return _md(self._tab("transfer_units"), ".4g")

    def transfer_text(self) -> str:
        """Degradation (transfer / matched) per method and direction, and the data that recovers it."""
        df = self._tab("unit_transfer")
        lines = []
        for (a, b), g in df[df["scenario"] != "matched"].groupby(["train_unit", "test_unit"], sort=False):
            tr = g[g["scenario"] == "transfer"].set_index("method")["ratio_to_matched"]
            parts = ", ".join(f"{m} {tr[m]:.2f}×" for m in tr.index if m != "measured_only")
            lines.append(f"{a}→{b}, transferred as is (RMSE / the matched RMSE on unit {b}): {parts}.")
            rec = []
            for m in ("lstm", "hybrid"):
                ft = g[(g["scenario"] == "fine-tuned") & (g["method"] == m)].sort_values("finetune_s")
                ratios = " / ".join(f"{x:.2f}×" for x in ft["ratio_to_matched"])
                ok = ft["ratio_to_matched"] <= 1.05
                verdict = ("within 5 % of matched at every size" if ok.all() else
                           f"within 5 % at {', '.join(f'{x:g} s' for x in ft.loc[ok, 'finetune_s'])} only"
                           if ok.any() else "not within 5 % at any size")
                rec.append(f"{m} {ratios} ({verdict})")
            sizes = " / ".join(f"{x:g} s" for x in sorted(set(g.loc[g['scenario'] == 'fine-tuned', 'finetune_s'])))
            lines.append(f"{a}→{b}, fine-tuned from unit {a}'s weights on {sizes} of unit {b} (RMSE / matched): "
                         + "; ".join(rec) + ".")
            refit = []
            for m in ("model_based", "bias", "vector_search"):
                ft = g[(g["scenario"] == "fine-tuned") & (g["method"] == m)].sort_values("finetune_s")
                refit.append(f"{m} " + " / ".join(f"{x:.2f}×" for x in ft["ratio_to_matched"]))
            lines.append(f"{a}→{b}, re-fitted on unit {b}'s data alone ({sizes}; RMSE / matched, where the matched fit "
                         f"saw {self.params.transfer.freespace_s:g} s): " + "; ".join(refit) + ".")
        m = df[df["scenario"] == "matched"].set_index(["test_unit", "method"])["rmse_ave"]
        same = [f"{u}" for u in ("A", "B") if ("fine-tuned" in set(df["scenario"])) and np.isclose(
            df[(df["scenario"] == "fine-tuned") & (df["test_unit"] == u) & (df["method"] == "bias")]
            .sort_values("finetune_s")["rmse_ave"].iloc[0], m[(u, "bias")], rtol=1e-12, atol=0)]
        if same:
            lines.append(f"The bias re-fitted on the shortest size equals the matched fit on unit(s) {', '.join(same)} "
                         "to all digits: the near-static samples it averages all lie in that first stretch of the "
                         "recording.")
        return "\n".join(f"- {x}" for x in lines)

    @staticmethod
    def canonical_md() -> str:
        """The canonical column names a lab's files are mapped onto, with their units (from the reader)."""
        from forceest.data.readers import CANONICAL

        rows = [(f"`{n}`", u.replace("--rate HZ", "`--rate HZ`"), "required" if req else "optional")
                for n, u, req in CANONICAL if not n.startswith("J")]
        rows.append(("`J11` … `J66`", "spatial Jacobian entry, row-major (else computed from q)", "optional"))
        return _md(pd.DataFrame(rows, columns=["name", "unit", "needed"]))

    def reproduce(self, stage: str, files: list[str], notebook: str, what: str | None = None) -> str:
        """The box under a figure or table: the command that remakes it alone, its parameters with their
        values (its stage's and every upstream stage's, from dvc.yaml), its inputs, and links."""
        info = self.graph.upstream(stage)
        values = "; ".join(f"`{k}` = {_short(v)}" for k, v in info["params"]) or "none"
        links = " · ".join(f"{{download}}`{Path(f).name} <{f}>`" for f in files)
        made = f"the `{stage}` stage" + (" (with the other tables and the claims)" if what else "")
        return (f":::{{admonition}} Reproduce this\n:class: dropdown tip\n\n"
                f"Remade by {made}, alone, with\n\n```bash\ndvc repro --force --single-item {stage}\n```\n\n"
                f"(`dvc repro {stage}` re-runs it only if something it depends on changed.) "
                f"Executed notebook: {{doc}}`{notebook}`. Files: {links}.\n\n"
                f"Reads: {', '.join(f'`{d}`' for d in info['inputs'])}. "
                f"Parameters (this stage and every stage upstream): {values}.\n:::\n")

    @staticmethod
    def num(x: float, digits: int = 3) -> str:
        """A number rounded to ``digits`` decimals, never "-0.000"."""
        v = round(float(x), digits)
        return f"{(0.0 if v == 0 else v):.{digits}f}"

    def notebook_list(self) -> str:
        """One line per executed notebook: the stage, linked to its page."""
        return "\n".join(f"- {{doc}}`{Path(nb).stem}`" for nb in self.graph.notebooks())

    def paper_table2(self) -> str:
        from forceest.report import paper

        df = pd.DataFrame([{"row": k, **dict(zip(paper.TABLE2_COLUMNS, v, strict=True))}
                           for k, v in paper.TABLE2.items()])
        return _md(df)

    def comparison_md(self) -> str:
        df = self.comparison[self.comparison["paper"].notna()].copy()
        df["ours"] = df["ours"].astype(float)
        return _md(df[["item", "paper", "ours", "ratio", "role"]])

    def headline_text(self) -> str:
        h = self.headline
        return (f"{h['out_of_sample_hold']} of {h['out_of_sample_total']} out-of-sample claims hold; "
                f"{h['calibration_reached']} of {h['calibration_total']} calibration targets reached")

    def claims_md(self, role: str) -> str:
        df = self.claims[self.claims["role"] == role].copy()
        df["95 % CI"] = [("—" if pd.isna(lo) else f"[{lo:.3g}, {hi:.3g}]")
                         for lo, hi in zip(df["ci_low"], df["ci_high"], strict=True)]
        df["robust"] = df["robust"].fillna("—")
        cols = ["id", "text", "paper", "ours_text", "tolerance", "verdict", "95 % CI", "robust"]
        return _md(df[cols].rename(columns={"ours_text": "ours", "text": "claim"}))

    def tolerance_md(self) -> str:
        """The tolerance table of ``report.paper``, one row per rule, with its reason."""
        from forceest.report import paper

        return _md(pd.DataFrame([{"rule": k, "kind": kind, "value": _short(v) if not isinstance(v, float)
                                  else f"{v:.3g}", "reason": reason}
                                 for k, (kind, v, reason) in paper.TOLERANCE.items()]))

    def bias_summary(self) -> str:
        parts = []
        for r in self.params.robots:
            cfg = json.loads((self.root / "models" / r / "bias" / "config.json").read_text())
            warn = f" — warning: {'; '.join(cfg['warnings'])}" if cfg["warnings"] else ""
            parts.append(f"{r}: {cfg['n_still']} samples at {cfg['n_poses']} poses{warn}")
        return "; ".join(parts)

    def extended_md(self, filtered: bool) -> str:
        """One half of the extended Table II: every method unfiltered, or after the SMA (RMSE [N])."""
        from forceest.report import paper

        df = self.t2x_long[self.t2x_long["filtered"] == filtered]
        wide = df.pivot(index="row", columns="method", values="rmse")
        order = [r for r in paper.ROWS if r in wide.index]
        from forceest.report.tables import EXTENDED_METHODS

        cols = [m for m in EXTENDED_METHODS if m in wide.columns]
        return _md(wide.loc[order, cols].reset_index())

    def oracle_ratios(self) -> str:
        df = self.t2x_long
        df = df[df["row"].str.startswith("Ave") & (df["protocol"] == "paper")]
        return "; ".join(f"{r['row']} {r['method']} {r['ratio_to_oracle']:.0f}×" for _, r in df.iterrows()
                         if pd.notna(r["ratio_to_oracle"]))

    def sensitivity_md(self) -> str:
        return _md(self.sens)

    def sensitivity_text(self) -> str:
        """The computed reading of the sweep: which factors reproduce the paper's ordering and magnitude."""
        s = self.sens

        def levels(mask) -> str:
            return ", ".join(f"`{r.factor}` = {r.level:g}" for r in s[mask].itertuples()) or "no level"

        lines = [f"The paper's whole ordering (NN best on both robots, the Si baselines 2–4× worse than the NN) "
                 f"holds at: {levels(s['ordering'])}."]
        for robot in ("classic", "si"):
            if f"nn_best_{robot}" in s:
                lines.append(f"The NN is *not* the best method on the {robot} at: {levels(~s[f'nn_best_{robot}'])}.")
        if {"ratio_to_paper_classic", "ratio_to_paper_si"} <= set(s.columns):
            both = s["ratio_to_paper_classic"].between(0.5, 2.0) & s["ratio_to_paper_si"].between(0.5, 2.0)
            lines.append(f"Errors within a factor 2 of the paper's on both robots (geometric mean over each robot's "
                         f"four Ave-row cells) at: {levels(both)}.")
        for factor, grp in s.groupby("factor", sort=False):
            parts = [f"{r} errors {grp[f'ratio_to_paper_{r}'].min():.2f}–{grp[f'ratio_to_paper_{r}'].max():.2f}× "
                     "the paper's" for r in ("classic", "si") if f"ratio_to_paper_{r}" in grp]
            if "si_vs_over_nn" in grp:
                parts.append(f"Si vector search / NN {grp.si_vs_over_nn.min():.2f}–{grp.si_vs_over_nn.max():.2f}×, "
                             f"bias / NN {grp.si_bias_over_nn.min():.2f}–{grp.si_bias_over_nn.max():.2f}×")
            lines.append(f"`{factor}` over its levels: " + "; ".join(parts) + ".")
        return "\n\n".join(f"- {x}" for x in lines)

    def robot_params(self) -> str:
        from forceest.robots import calibrated_spec
        from forceest.robots.params import SOURCES

        cl, si = calibrated_spec("classic"), calibrated_spec("si")
        rows = []
        for f in dataclasses.fields(cl):
            if f.name in ("params", "name"):
                continue
            rows.append({"parameter": f.name, "Classic": _short(getattr(cl, f.name)),
                         "Si": _short(getattr(si, f.name)), "source": SOURCES.get(f.name, "")})
        return _md(pd.DataFrame(rows))

    def config_docs(self) -> str:
        rows = []
        for prefix, cls in (("sim", SimParams), ("data", DataParams), ("lstm", LSTMParams),
                            ("baselines", BaselineParams), ("forces", ForceParams), ("filter", FilterParams),
                            ("sensitivity", SensitivityParams), ("model_based", ModelBasedParams),
                            ("tradeoff", TradeoffParams), ("transfer", TransferParams)):
            for key, _default, doc in field_docs(cls):
                value = getattr(getattr(self.params, prefix), key)
                rows.append({"key": f"{prefix}.{key}", "value": _short(value), "meaning": doc})
        return _md(pd.DataFrame(rows))


def _short(v) -> str:
    if isinstance(v, float):
        return "0" if abs(v) < 1e-12 else f"{v:.4g}"
    if isinstance(v, (tuple, list)):
        if v and dataclasses.is_dataclass(v[0]):
            return "; ".join(_short(x) for x in v)
        return "[" + ", ".join(_short(x) for x in v) + "]"
    if dataclasses.is_dataclass(v):
        return ", ".join(f"{f.name}={_short(getattr(v, f.name))}" for f in dataclasses.fields(v))
    if isinstance(v, dict):
        return "{" + ", ".join(f"{k}: {_short(x)}" for k, x in v.items()) + "}" if v else "—"
    return str(v)


class StageGraph:
    """The stages of ``dvc.yaml`` (``foreach`` expanded over the robots), to say what made a figure.

    Read from ``results/pipeline.yaml``, the copy the ``params`` stage makes of ``dvc.yaml`` on every run:
    DVC refuses ``dvc.yaml`` itself as a dependency, and the copy is one, so the boxes cannot go stale."""

    def __init__(self, pipeline: Path, raw_params: dict):
        import yaml

        self.raw = raw_params
        spec = yaml.safe_load(Path(pipeline).read_text())["stages"]
        self.stages: dict[str, dict] = {}
        for name, st in spec.items():
            if "foreach" in st:
                for item in raw_params.get("robots", []):
                    body = json.loads(json.dumps(st["do"]).replace("${item}", item))
                    self.stages[f"{name}@{item}"] = body
            else:
                self.stages[name] = st

    @staticmethod
    def _paths(entries) -> list[str]:
        return [next(iter(e)) if isinstance(e, dict) else e for e in entries or []]

    def _outs(self, st: dict) -> list[str]:
        return self._paths(st.get("outs")) + self._paths(st.get("metrics")) + self._paths(st.get("plots"))

    def _value(self, key: str):
        node = self.raw
        for part in key.split("."):
            node = node[part]
        return node

    def notebooks(self) -> list[str]:
        """Every executed notebook a stage declares as an output."""
        return sorted(o for st in self.stages.values() for o in self._outs(st) if o.endswith(".ipynb"))

    def upstream(self, stage: str) -> dict:
        """Parameters (key, value) of ``stage`` and of every stage it depends on, and its data inputs."""
        def under(a: str, b: str) -> bool:
            return a == b or a.startswith(b.rstrip("/") + "/")

        seen, todo, keys = set(), [stage], []
        while todo:
            name = todo.pop()
            if name in seen:
                continue
            seen.add(name)
            st = self.stages[name]
            for k in st.get("params", []) or []:
                keys.append(k)
            for dep in self._paths(st.get("deps")):
                for other, ost in self.stages.items():
                    if other not in seen and any(under(o, dep) or under(dep, o) for o in self._outs(ost)):
                        todo.append(other)
        flat: dict[str, object] = {}
        for k in keys:
            v = self._value(k)
            if isinstance(v, dict) and v:
                flat.update({f"{k}.{sub}": x for sub, x in v.items()})
            else:
                flat[k] = v
        inputs = [d for d in self._paths(self.stages[stage].get("deps")) if not d.startswith(("src/", "notebooks/"))]
        return {"params": sorted(flat.items()), "inputs": inputs}


def _without_book(lock_text: str) -> str:
    """dvc.lock without the book stage's entry (the only entry not yet written when the book is built)."""
    import yaml

    lock = yaml.safe_load(lock_text) or {}
    lock.get("stages", {}).pop("book", None)
    return json.dumps(lock, sort_keys=True)


def provenance(root: Path) -> str:
    """The provenance page: commit, dvc.lock, versions, hardware, each stage's wall time."""
    import hashlib
    import platform
    from importlib import metadata

    root = Path(root)

    def git(*args) -> str:
        r = subprocess.run(["git", *args], cwd=root, capture_output=True, text=True)
        return r.stdout.strip() if r.returncode == 0 else ""

    commit = git("rev-parse", "HEAD") or "(not a git checkout)"
    dirty = git("status", "--porcelain", "--untracked-files=no", "--", ".", ":(exclude)dvc.lock")
    lock = root / "dvc.lock"
    lock_sha = hashlib.sha256(lock.read_bytes()).hexdigest() if lock.is_file() else "(no dvc.lock yet)"
    committed = git("show", "HEAD:dvc.lock")
    if not committed:
        lock_state = "no dvc.lock committed"
    else:
        upstream_same = _without_book(committed) == _without_book(lock.read_text()) if lock.is_file() else False
        lock_state = ("every stage before the book matches the committed dvc.lock" if upstream_same
                      else "differs from the committed dvc.lock (this run changed something)")
    versions = []
    for dist in ("forceest", "torch", "faiss-cpu", "pin", "numpy", "pandas", "dvc", "papermill", "jupyter-book",
                 "sphinx", "sphinxcontrib-bibtex", "matplotlib"):
        try:
            versions.append((dist, metadata.version(dist)))
        except metadata.PackageNotFoundError:
            versions.append((dist, "not installed"))
    cpu = platform.processor() or platform.machine()
    cpuinfo = Path("/proc/cpuinfo")
    if cpuinfo.is_file():
        names = [ln.split(":", 1)[1].strip() for ln in cpuinfo.read_text().splitlines() if ln.startswith("model name")]
        cpu = names[0] if names else cpu
    import os

    try:
        import torch

        gpu = torch.cuda.get_device_name(0) if torch.cuda.is_available() else "none (CPU only)"
    except Exception:  # noqa: BLE001 — provenance must not fail on a broken CUDA
        gpu = "unknown"
    timings = []
    for f in sorted((root / "results" / "timings").glob("*.json")):
        t = json.loads(f.read_text())
        if "stage" in t:
            timings.append({"stage": t["stage"], "wall time [s]": t["seconds"], "finished (UTC)": t["finished_utc"]})
    total = sum(t["wall time [s]"] for t in timings)
    from datetime import UTC, datetime

    lines = [
        "# Provenance of this build", "",
        "Generated when the book was built; this page is the only one that changes from build to build, and it is",
        "left out of the book's manifest (`book/_build/manifest.json`, the output DVC tracks).", "",
        "| what | this build |", "|---|---|",
        f"| git commit | `{commit}`{' (with uncommitted changes)' if dirty else ''} |",
        f"| `dvc.lock` sha256, as the book stage started (DVC adds the book's own entry after) | `{lock_sha}` |",
        f"| `dvc.lock` against the commit | {lock_state} |",
        f"| built (UTC) | {datetime.now(UTC).strftime('%Y-%m-%d %H:%M')} |",
        f"| Python | {platform.python_version()} ({platform.python_implementation()}) |",
        f"| OS | {platform.system()} {platform.release()} {platform.machine()} |",
        f"| CPU | {cpu}, {os.cpu_count()} logical cores |",
        f"| GPU | {gpu} |", "",
        "## Package versions", "",
        _md(pd.DataFrame(versions, columns=["package", "version"])), "",
        "## Wall time of each stage, as last run", "",
        "Measured by `python -m forceest.runner` around each notebook (kept out of every cached output).", "",
        _md(pd.DataFrame(timings)) if timings else "No stage timings were found (`results/timings/`).", "",
        f"Sum: {total:.0f} s ({total / 60:.1f} min)." if timings else "",
    ]
    return "\n".join(lines) + "\n"


def render(root: Path, params_file: Path) -> Path:
    """Copy results into book/generated and render the chapter templates and the provenance page."""
    from jinja2 import Environment, FileSystemLoader, StrictUndefined

    root = Path(root)
    book = root / "book"
    gen = book / "generated"
    if gen.exists():
        shutil.rmtree(gen)
    (gen / "notebooks").mkdir(parents=True)
    # only what the pipeline declares: no leftover of a removed stage, no partial or temp file
    (gen / "figures").mkdir()
    for name in FIGURES:
        for ext in ("png", "svg", "csv"):
            shutil.copy(root / "results" / "figures" / f"{name}.{ext}", gen / "figures" / f"{name}.{ext}")
    shutil.copytree(root / "results" / "tables", gen / "tables", ignore=shutil.ignore_patterns(".*"))
    shutil.copy(root / "results" / "paper_comparison.csv", gen / "tables" / "paper_comparison.csv")
    shutil.copy(root / "results" / "claims.csv", gen / "tables" / "claims.csv")
    ctx = Context(root, load_params(params_file), Path(params_file))
    for nb in ctx.graph.notebooks():
        shutil.copy(root / nb, gen / "notebooks" / Path(nb).name)
    env = Environment(loader=FileSystemLoader(book / "templates"), undefined=StrictUndefined,
                      keep_trailing_newline=True)
    for tpl in sorted((book / "templates").glob("*.md")):
        text = env.get_template(tpl.name).render(c=ctx, p=ctx.params)
        dest = gen / "notebooks" / "index.md" if tpl.name == "notebooks_index.md" else gen / tpl.name
        dest.write_text(text)
    (gen / PROVENANCE).write_text(provenance(root))
    return gen


PROVENANCE = "provenance.md"  #: the one generated page that differs between two builds of the same results
PDF_NAME = "forceest-book.pdf"


def _chromium() -> str | None:
    return shutil.which("chromium") or shutil.which("chromium-browser") or shutil.which("google-chrome")


def _jupyter_book(book: Path, builder: str) -> None:
    cmd = [str(Path(sys.executable).with_name("jupyter-book")), "build", str(book), "--quiet", "--builder", builder]
    result = subprocess.run(cmd, capture_output=True, text=True)
    if result.returncode != 0:
        sys.stderr.write(result.stdout[-4000:] + result.stderr[-4000:])
        raise SystemExit(f"book: jupyter-book build --builder {builder} failed ({result.returncode})")


def build_pdf(book: Path, out: Path) -> Path | None:
    """The whole book as one PDF: a single-page HTML build printed by headless Chromium (offline)."""
    chromium = _chromium()
    if chromium is None:
        print("book: no Chromium found, so no PDF (apt-get install chromium)", file=sys.stderr)
        return None
    import tempfile

    _jupyter_book(book, "singlehtml")
    page = book / "_build" / "singlehtml" / "index.html"
    # print every "Reproduce this" box open: a closed <details> prints as its summary line only
    page.write_text(page.read_text().replace("<details ", "<details open "))
    pdf = out / PDF_NAME
    with tempfile.TemporaryDirectory() as profile:
        from forceest import io

        with io.atomic(pdf) as tmp:
            r = subprocess.run([chromium, "--headless", "--no-sandbox", "--disable-gpu", "--no-first-run",
                                "--disable-background-networking", "--disable-component-update", "--disable-sync",
                                f"--user-data-dir={profile}", "--no-pdf-header-footer",
                                "--virtual-time-budget=30000", f"--print-to-pdf={tmp}", page.resolve().as_uri()],
                               capture_output=True, text=True, timeout=600)
            if r.returncode != 0 or not Path(tmp).is_file() or Path(tmp).stat().st_size < 10_000:
                raise SystemExit(f"book: Chromium could not print the PDF ({r.stderr[-500:]})")
    return pdf


def manifest(book: Path) -> dict:
    """sha256 of every rendered source of the book but the provenance page: what DVC tracks."""
    import hashlib

    files = {}
    for f in sorted(p for p in (book / "generated").rglob("*") if p.is_file()):
        rel = f.relative_to(book).as_posix()
        if f.name != PROVENANCE:
            files[rel] = hashlib.sha256(f.read_bytes()).hexdigest()
    for f in ("_config.yml", "_toc.yml", "intro.md", "bibliography.md", "references.bib", "_static/forceest.css"):
        if (book / f).is_file():
            files[f] = hashlib.sha256((book / f).read_bytes()).hexdigest()
    return {"not_tracked": [f"generated/{PROVENANCE}", "_build/html", PDF_NAME], "files": files}


def build(root: Path = Path("."), params_file: Path = Path("params.yaml"), pdf: bool = True) -> Path:
    from forceest import io

    book = Path(root) / "book"
    built = book / "_build" / "manifest.json"
    built.unlink(missing_ok=True)
    render(root, params_file)
    _jupyter_book(book, "html")
    out = book / "_build" / "html"
    if not (out / "index.html").is_file():
        raise SystemExit(f"book: {out}/index.html was not produced")
    if pdf:
        build_pdf(book, out)
    io.write_json(built, manifest(book))
    return out


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(prog="python -m forceest.book")
    ap.add_argument("action", choices=["build", "render"])
    ap.add_argument("--root", default=".")
    ap.add_argument("--params", default="params.yaml")
    ap.add_argument("--no-pdf", action="store_true", help="skip the PDF (it needs Chromium)")
    args = ap.parse_args(argv)
    if args.action == "render":
        print(render(Path(args.root), Path(args.params)))
    else:
        print(build(Path(args.root), Path(args.params), pdf=not args.no_pdf))
    return 0


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
