"""Numbered figures and tables, each with its "Reproduce this" box (the stage, its parameters, its inputs)."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pandas as pd

from forceest.base.names import AXES
from forceest.base.text import md_code, md_text
from forceest.book.results import Chapter
from forceest.report.fmt import SIM_LABEL, _md, _short
from forceest.report.registry import figure

#: table → its number in the paper; every table is made by the ``report`` stage
TABLES = {"table1_filter": "I", "table2_benchmark": "II", "table3_pid_gains": "III"}


def fig_number(name: str) -> str:
    """A figure's number in the book: the paper's where the paper has the figure, else its stage's (``fig9_…``: 9),
    so a caption, its stage and its notebook say the same number (Sphinx's own count is off: ``numfig: false``)."""
    return figure(name).paper or name[3:].split("_")[0]


def beside_paper(name: str, df: pd.DataFrame) -> pd.DataFrame:
    """Tables I and III with the paper's numbers in columns beside ours (Table II has its own table below it).
    Table I: the paper's Si rows (it shows the Si only); Table III: the paper's P and D gains of joints 1–3 (it has
    no I gain: ours are calibrated, and the table's ``source`` column says so)."""
    from forceest.base import paper

    df = df.copy()
    if name == "table1_filter":
        pre, post = (np.array(paper.TABLE1[k]) for k in ("pre-filtered", "post-filtered"))
        theirs = {"pre-filtered": pre, "post-filtered": post, "reduction %": 100 * (pre - post) / pre}
        for i, axis in enumerate(AXES):
            df[f"paper {axis}"] = [theirs[row][i] if robot.startswith("si") else np.nan
                                   for robot, row in zip(df["robot"], df["row"], strict=True)]
    elif name == "table3_pid_gains":
        for gain in ("kp", "kd"):
            for arm, label in (("classic", "Classic"), ("si", "Si")):
                values = paper.TABLE3[arm][gain]
                df[f"paper {gain[1].upper()} {label}"] = [values[j - 1] if j <= len(values) else np.nan
                                                         for j in df["joint"]]
        df = df.rename(columns={"I Classic": "I Classic (none in Table III)", "I Si": "I Si (calibrated)"})
    return df


class Boxes(Chapter):
    """Figures, tables and reproduce boxes, and the data line every chapter opens with."""

    def fig(self, name: str, caption: str) -> str:
        """A numbered figure (the SVG), its paper number once, and its reproduce-this box."""
        f = figure(name)
        paper = "numbered as in the paper" if f.paper else "ours; the paper has no counterpart"
        label = SIM_LABEL if f.always_simulated else self.r.source_label
        return (f"```{{figure}} figures/{name}.svg\n:name: {name}\n:width: 100%\n:alt: {name}\n\n"
                f"**Fig. {fig_number(name)}** ({paper}). **{label} data.** {caption}\n```\n\n"
                + self.reproduce(name, [f"figures/{name}.{ext}" for ext in ("png", "svg", "csv")],
                                 f"notebooks/09_figure_{name}"))

    def table(self, name: str, caption: str, floatfmt: str = ".2f") -> str:
        df = {"table1_filter": self.r.t1, "table2_benchmark": self.r.t2, "table3_pid_gains": self.r.t3}[name]
        df = beside_paper(name, df)
        data = "inputs of the simulator" if name == "table3_pid_gains" else f"{self.r.source_label} data"
        return (f":::{{table}} Table {TABLES[name]} (numbered as in the paper). {caption} — {data}\n:name: {name}\n\n"
                f"{_md(df, floatfmt)}\n:::\n\n"
                + self.reproduce("report", [f"tables/{name}.{ext}" for ext in ("csv", "md", "tex")],
                                 "notebooks/07_report", what=name))

    def ours_table(self, name: str, caption: str, floatfmt: str = ".4f") -> str:
        """A numbered table of ours (no counterpart in the paper) made by the report stage."""
        df = {"torque_space": self.r.torque}[name]
        return (f":::{{table}} (ours; the paper has no counterpart) {caption} — {self.r.source_label} data\n"
                f":name: {name}\n\n{_md(df, floatfmt)}\n:::\n\n"
                + self.reproduce("report", [f"tables/{name}.{ext}" for ext in ("csv", "md", "tex")],
                                 "notebooks/07_report", what=name))

    def beyond_table(self, df: pd.DataFrame, name: str, caption: str, stage: str, notebook: str,
                     files: list[str], floatfmt: str = ".3g", simulated: bool = False) -> str:
        """A numbered table of a study beyond the paper, with the reproduce box of the stage that made it."""
        label = SIM_LABEL if simulated else self.r.source_label
        return (f":::{{table}} (ours; beyond the paper) {caption} — {label} data\n:name: {name}\n\n"
                f"{_md(df, floatfmt)}\n:::\n\n" + self.reproduce(stage, files, notebook))

    def reproduce(self, stage: str, files: list[str], notebook: str, what: str | None = None) -> str:
        """The box under a figure or table: the command that remakes it alone, its parameters with their
        values (its stage's and every upstream stage's, from dvc.yaml), its inputs, and links."""
        info = self.r.graph.upstream(stage)
        values = "; ".join(f"{md_code(k)} = {_short(v, md_text)}" for k, v in info["params"]) or "none"
        links = " · ".join(f"{{download}}`{Path(f).name} <{f}>`" for f in files)
        made = f"the `{stage}` stage" + (" (with the other tables and the claims)" if what else "")
        return (f":::{{admonition}} Reproduce this\n:class: dropdown tip\n\n"
                f"Remade by {made}, alone, with\n\n```bash\ndvc repro --force --single-item {stage}\n```\n\n"
                f"(`dvc repro {stage}` re-runs it only if something it depends on changed.) "
                f"Executed notebook: {{doc}}`{notebook}`. Files: {links}.\n\n"
                f"Reads: {', '.join(md_code(d) for d in info['inputs'])}. "
                f"Parameters (this stage and every stage upstream): {values}.\n:::\n")

    def data_line(self) -> str:
        """The line under every chapter's title: the data's source and, for a lab's files, which files."""
        if self.r.simulated:
            return f"**Data of this build: {SIM_LABEL}.**"
        kinds = {"freespace": "free space", "contact": "contact", "reference": "unloaded reference"}
        names = "; ".join(f"{r} {kinds[k]}: " + ", ".join(md_code(f) for f in self.r.files[(r, k)])
                          for r in self.r.params.robots for k in kinds if self.r.files.get((r, k)))
        return (f"**Data of this build: {self.r.source_label}** ({names}). The transient, homing and ablation "
                "experiments, the sensitivity sweep, unit transfer and the learning curve stay simulated: each "
                "says so where it is shown.")

    def notebook_list(self) -> str:
        """One line per executed notebook: the stage, linked to its page."""
        return "\n".join(f"- {{doc}}`{Path(nb).stem}`" for nb in self.r.graph.notebooks())
