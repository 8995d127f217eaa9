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

import pandas as pd

from forceest.config import (
    BaselineParams,
    DataParams,
    FilterParams,
    ForceParams,
    LSTMParams,
    SensitivityParams,
    SimParams,
    field_docs,
    load_params,
)
from forceest.data import schema as S

FIGURES = {
    "fig1_setup": ("report", "robots"),
    "fig2_lstm": ("report", "lstm.*, data.window"),
    "fig3_filter": ("report", "filter.k"),
    "fig4_methods_classic": ("report", "lstm.*, baselines.*, forces.*, filter.k"),
    "fig4_methods_si": ("report", "lstm.*, baselines.*, forces.*, filter.k"),
    "fig5_transient": ("analysis", "seed, sim.transient_s"),
    "fig6_pid_position": ("analysis", "seed, sim.pid_step_s"),
    "fig7_pid_structure": ("analysis", "seed, sim.ablation_s"),
    "fig8_sensitivity": ("report", "sensitivity.*, seed (stages sensitivity@classic, sensitivity@si)"),
}
TABLES = {"table1_filter": ("report", "filter.k, lstm.*"),
          "table2_benchmark": ("report", "lstm.*, baselines.*, forces.*, filter.k"),
          "table2_extended_wide": ("report", "lstm.*, baselines.*, forces.*, filter.k"),
          "table3_pid_gains": ("report", "(robot specification)")}


def _md(df: pd.DataFrame, floatfmt: str = ".2f") -> str:
    """A Markdown table; a '|' inside a cell is escaped so it cannot split the row."""
    df = df.apply(lambda col: col.map(lambda v: v.replace("|", "\\|") if isinstance(v, str) else v))
    return df.to_markdown(index=False, floatfmt=floatfmt)


class Context:
    """Everything the chapter templates can use."""

    def __init__(self, root: Path, params):
        self.root, self.params = root, params
        res = root / "results"
        self.metrics = json.loads((res / "metrics.json").read_text())
        self.analysis = json.loads((res / "analysis.json").read_text())
        self.comparison = pd.read_csv(res / "paper_comparison.csv")
        self.t1 = pd.read_csv(res / "tables" / "table1_filter.csv")
        self.t2 = pd.read_csv(res / "tables" / "table2_benchmark.csv")
        self.t3 = pd.read_csv(res / "tables" / "table3_pid_gains.csv")
        self.t2x = pd.read_csv(res / "tables" / "table2_extended_wide.csv")
        self.t2x_long = pd.read_csv(res / "tables" / "table2_extended.csv")
        self.claims = pd.read_csv(res / "claims.csv")
        self.headline = self.metrics["headline"]
        self.sens = pd.read_csv(res / "tables" / "sensitivity_reading.csv")
        sources = set()
        for r in params.robots:
            meta = S.read_meta(root / "data" / "raw" / f"{r}_contact.parquet")
            sources.add(meta.get("source"))
        self.simulated = sources == {"sim"}
        self.source_label = ("SIMULATED (forceest PSM simulator, Pinocchio)" if self.simulated
                             else "REAL recordings" if sources == {"real"} else "MIXED simulated and real")

    def fig(self, name: str, caption: str) -> str:
        stage, keys = FIGURES[name]
        return (f"```{{figure}} figures/{name}.png\n:name: {name}\n:width: 100%\n\n"
                f"**{self.source_label} data.** {caption} *Made by stage `{stage}` "
                f"(notebook `{_notebook(stage)}`) from `{keys}`; regenerate just it with "
                f"`dvc repro {stage}`; the plotted numbers are in "
                f"{{download}}`{name}.csv <figures/{name}.csv>`.*\n```\n")

    def table(self, name: str, caption: str, floatfmt: str = ".2f") -> str:
        stage, keys = TABLES[name]
        df = {"table1_filter": self.t1, "table2_benchmark": self.t2, "table3_pid_gains": self.t3,
              "table2_extended_wide": self.t2x}[name]
        return (f":::{{table}} {caption} ({self.source_label} data; stage `{stage}` from `{keys}`; "
                f"`dvc repro {stage}`; {{download}}`CSV <tables/{name}.csv>`)\n:name: {name}\n\n"
                f"{_md(df, floatfmt)}\n:::\n")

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
        cols = [m for m in ("measured_only", "bias", "vector_search", "lstm", "vector_search_scaled", "oracle")
                if m in wide.columns]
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
                            ("sensitivity", SensitivityParams)):
            for key, _default, doc in field_docs(cls):
                value = getattr(getattr(self.params, prefix), key)
                rows.append({"key": f"{prefix}.{key}", "value": _short(value), "meaning": doc})
        return _md(pd.DataFrame(rows))


def _short(v) -> str:
    if isinstance(v, float):
        return f"{v:.4g}"
    if isinstance(v, (tuple, list)):
        if v and dataclasses.is_dataclass(v[0]):
            return "; ".join(_short(x) for x in v)
        return "[" + ", ".join(_short(x) for x in v) + "]"
    if dataclasses.is_dataclass(v):
        return ", ".join(f"{f.name}={_short(getattr(v, f.name))}" for f in dataclasses.fields(v))
    if isinstance(v, dict):
        return "{" + ", ".join(f"{k}: {_short(x)}" for k, x in v.items()) + "}" if v else "—"
    return str(v)


def _notebook(stage: str) -> str:
    return {"report": "07_report.ipynb", "analysis": "06_analysis.ipynb"}.get(stage, "")


def render(root: Path, params_file: Path) -> Path:
    """Copy results into book/generated and render the chapter templates."""
    from jinja2 import Environment, FileSystemLoader, StrictUndefined

    root = Path(root)
    book = root / "book"
    gen = book / "generated"
    if gen.exists():
        shutil.rmtree(gen)
    (gen / "notebooks").mkdir(parents=True)
    shutil.copytree(root / "results" / "figures", gen / "figures")
    shutil.copytree(root / "results" / "tables", gen / "tables")
    shutil.copy(root / "results" / "paper_comparison.csv", gen / "tables" / "paper_comparison.csv")
    shutil.copy(root / "results" / "claims.csv", gen / "tables" / "claims.csv")
    for nb in sorted((root / "results" / "notebooks").glob("*.ipynb")):
        shutil.copy(nb, gen / "notebooks" / nb.name)
    ctx = Context(root, load_params(params_file))
    env = Environment(loader=FileSystemLoader(book / "templates"), undefined=StrictUndefined,
                      keep_trailing_newline=True)
    for tpl in sorted((book / "templates").glob("*.md")):
        text = env.get_template(tpl.name).render(c=ctx, p=ctx.params)
        dest = gen / "notebooks" / "index.md" if tpl.name == "notebooks_index.md" else gen / tpl.name
        dest.write_text(text)
    return gen


def build(root: Path = Path("."), params_file: Path = Path("params.yaml")) -> Path:
    render(root, params_file)
    book = Path(root) / "book"
    cmd = [str(Path(sys.executable).with_name("jupyter-book")), "build", str(book), "--quiet"]
    result = subprocess.run(cmd, capture_output=True, text=True)
    if result.returncode != 0:
        sys.stderr.write(result.stdout[-4000:] + result.stderr[-4000:])
        raise SystemExit(f"book: jupyter-book build failed ({result.returncode})")
    out = book / "_build" / "html"
    if not (out / "index.html").is_file():
        raise SystemExit(f"book: {out}/index.html was not produced")
    return out


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(prog="python -m forceest.book")
    ap.add_argument("action", choices=["build", "render"])
    ap.add_argument("--root", default=".")
    ap.add_argument("--params", default="params.yaml")
    args = ap.parse_args(argv)
    if args.action == "render":
        print(render(Path(args.root), Path(args.params)))
    else:
        print(build(Path(args.root), Path(args.params)))
    return 0


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
