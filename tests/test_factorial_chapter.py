"""The factorial study's book section (``studies/factorial/chapter.md`` with its values from
``studies/factorial/chapter.py``): each number it prints is one of the study's tables, and it says whether the design
ran and why not. Checked on numbers and structure, not on its sentences word for word."""

from __future__ import annotations

import dataclasses
import re
from pathlib import Path
from types import SimpleNamespace

import pandas as pd
import pytest

from forceest.base.config import Params
from forceest.book.builder import STUDIES, environment, unrendered
from forceest.studies.factorial.chapter import TEMPLATE, FactorialChapter
from test_factorial import written_tables

REPO = Path(__file__).resolve().parents[1]


class _Results:
    """What a chapter is given: the tables (``tab``) and the params."""

    def __init__(self, tables: dict[str, pd.DataFrame], params: Params):
        self.tables, self.params = tables, params

    def tab(self, name: str) -> pd.DataFrame:
        return self.tables[name].copy()


def _section(tables: dict[str, pd.DataFrame], params: Params) -> str:
    c = SimpleNamespace(factorial=FactorialChapter(_Results(tables, params)))
    return environment(REPO / "book").get_template("factorial/chapter.md").render(c=c, p=params)


@pytest.fixture(scope="module")
def ran(tmp_path_factory):
    mp = pytest.MonkeyPatch()
    try:
        params, tables = written_tables(tmp_path_factory.mktemp("factorial"), mp)
    finally:
        mp.undo()
    return params, tables, _section(tables, params)


def test_the_template_is_the_study_folders_and_the_comparison_page_includes_it():
    assert TEMPLATE.parent.parent == STUDIES and TEMPLATE.is_file()
    page = (REPO / "book" / "templates" / "comparison.md").read_text()
    assert page.count('{% include "factorial/chapter.md" %}') == 1 and "factorial_conclusion" not in page
    assert unrendered(environment(REPO / "book"), TEMPLATE.read_text()) == []


def test_a_run_design_prints_its_size_base_check_and_tables(ran):
    params, tables, text = ran
    runs = len(tables["factorial_cells"][["corner", "replicate"]].drop_duplicates())
    assert runs == 64 and f"**{params.factorial.replicates} replicates of the 32 corners**: {runs} corner runs" in text
    assert "**equal to** the main run's" in text
    assert f"`factorial_base.csv`, {len(tables['factorial_base'])} cells" in text
    assert "**Not run in this build**" not in text and "{download}`factorial_effects.csv" in text
    con = tables["factorial_conclusion"]
    for largest in con["largest"]:  # every row of the conclusion table, as the table computed it
        assert f"| {largest} " in text or f"| {largest}|" in text, largest
    assert text.count("\n- ") == 6 + 3  # the six factors, then the conclusion's three points


def test_the_conclusion_lists_the_moving_terms_with_the_reach_the_terms_table_gives(ran):
    _, tables, text = ran
    t = tables["factorial_terms"].set_index("term")
    mains = re.search(r"^- Main effects that move Table II[^:]*: (.*); moving no cell: (.*)\.$", text, re.M)
    assert mains, text[-2000:]
    fr = t.loc["friction"]
    n = int(t["cells"].max())
    assert mains.group(1).startswith(f"`friction` ({fr.cells_moved} of {n} cells, ×{fr.ratio_min:.2f}")
    still = {s.strip("`") for s in mains.group(2).split(", ")} - {"none"}
    assert still == set(t[(t["order"] == 1) & (t["cells_moved"] == 0)].index)
    inter = re.search(r"^- Two-factor interactions that move it: (.*) — these factors do not act alone\.$", text, re.M)
    assert inter and "`rests:epochs_x` (" in inter.group(1)
    con = tables["factorial_conclusion"].dropna(subset=["runs"])
    most = con.loc[(con["holds_runs"] / con["runs"]).idxmax()]
    assert f"(the claim held most often, {most['response']}, holds in {most['holds_runs']:.0f} of " \
           f"{most['runs']:.0f} corner runs)." in text


def test_a_base_corner_off_the_main_run_prints_how_far():
    params = dataclasses.replace(Params(), factorial=dataclasses.replace(Params().factorial, replicates=1))
    cells = pd.DataFrame({"robot": ["si"], "corner": [0], "replicate": [0], "method": ["lstm"], "rmse": [6.5]})
    base = pd.DataFrame({"robot": ["si"], "method": ["lstm"], "difference": [-0.0123]})
    empty = pd.DataFrame(columns=["response", "kind", "moving_terms", "moving_interactions", "largest", "unit", "runs",
                                  "holds_runs", "holds_corners", "base_holds", "base_runs"])
    tables = {"factorial_cells": cells, "factorial_base": base, "factorial_conclusion": empty,
              "factorial_terms": pd.DataFrame(columns=["term", "order", "cells", "cells_moved", "ratio_min",
                                                       "ratio_max", "verdicts_changed"])}
    text = _section(tables, params)
    assert "**1 replicates of the 32 corners**: 1 corner runs" in text
    assert "**within 0.012 N of** the main run's" in text
    assert re.search(r"^- Main effects .*: none; moving no cell: none\.$", text, re.M)  # no term moves a cell


@pytest.mark.parametrize("source, why", [("sim", "`factorial.replicates: 0` in this build's `params.yaml`"),
                                         ("files", "a lab's own recordings have no simulated corners")])
def test_a_design_not_run_says_why_and_shows_no_effect(source, why):
    params = dataclasses.replace(Params(), data=dataclasses.replace(Params().data, source=source))
    empty = {name: pd.DataFrame(columns=["corner", "replicate", "kind"]) for name in
             ("factorial_cells", "factorial_conclusion", "factorial_terms", "factorial_base")}
    text = _section(empty, params)
    assert f"**Not run in this build** ({why}): no effect is shown." in text
    assert "{download}" not in text and "corner runs" not in text
    assert text.count("\n- ") == 6  # the six factors, and no conclusion
    assert text.startswith("## Why the numbers differ: six factors together\n")
