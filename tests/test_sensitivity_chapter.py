"""The sensitivity sweep's book section (``studies/sensitivity/chapter.md`` with its values from
``studies/sensitivity/chapter.py``): every level and span it prints is one of the reading's rows, checked on numbers
and structure, not on its sentences word for word."""

from __future__ import annotations

import re
from pathlib import Path
from types import SimpleNamespace

import pandas as pd
import pytest

from forceest.base.config import Params
from forceest.book.builder import STUDIES, environment, unrendered
from forceest.studies.sensitivity.chapter import TEMPLATE, SensitivityChapter, span

REPO = Path(__file__).resolve().parents[1]
#: a reading as the report writes it: two factors, the Si's friction (varies the Si only) and the stroke rate
READING = pd.DataFrame({
    "factor": ["si_friction", "si_friction", "contact_speed", "contact_speed"],
    "level": [1.0, 2.0, 1.0, 0.25],
    "nn_best_classic": [True, True, True, False], "ratio_to_paper_classic": [0.59, 0.59, 0.59, 0.71],
    "nn_best_si": [False, True, False, False], "ratio_to_paper_si": [2.58, 1.40, 2.58, 3.10],
    "si_bias_over_nn": [0.26, 1.9, 0.26, 0.31], "si_vs_over_nn": [0.25, 2.2, 0.25, 0.30],
    "ordering": [False, True, False, False]})


class _Readings:
    """``readings.csv`` as the book looks it up: here within a factor 2 on both arms at contact_speed 1 only."""

    def result(self, reading: str, factor: str, level: float) -> str:
        assert reading == "within_factor2_of_paper"
        return "yes" if (factor, level) == ("contact_speed", 1.0) else "no"


def _section(reading: pd.DataFrame, simulated: bool = True) -> str:
    r = SimpleNamespace(sens=reading, readings=_Readings())
    box = SimpleNamespace(fig=lambda name, caption: f"[figure {name}]")
    c = SimpleNamespace(sensitivity=SensitivityChapter(r), boxes=box, results=SimpleNamespace(simulated=simulated))
    return environment(REPO / "book").get_template("sensitivity/chapter.md").render(c=c, p=Params())


def _points(text: str) -> list[str]:
    return re.findall(r"^- (.*)$", text, re.M)


def test_the_template_is_the_study_folders_and_the_comparison_page_includes_it():
    assert TEMPLATE.parent.parent == STUDIES and TEMPLATE.is_file()
    page = (REPO / "book" / "templates" / "comparison.md").read_text()
    assert page.count('{% include "sensitivity/chapter.md" %}') == 1 and "sensitivity_text" not in page
    assert unrendered(environment(REPO / "book"), TEMPLATE.read_text()) == []


def test_each_point_names_the_levels_the_reading_marks():
    points = _points(_section(READING))
    assert len(points) == 4 + 2  # ordering, NN not best per arm, within a factor 2; then one point per factor
    assert "ordering" in points[0] and points[0].endswith(": `si_friction` = 2.")
    assert "Classic" in points[1] and points[1].endswith(": `contact_speed` = 0.25.")
    assert "Si" in points[2] and points[2].endswith(": `si_friction` = 1, `contact_speed` = 1, `contact_speed` = 0.25.")
    assert "factor 2" in points[3] and points[3].endswith(": `contact_speed` = 1.")  # readings.csv's verdict


def test_each_factor_shows_the_span_of_its_ratios_over_its_levels_on_the_arms_it_varies():
    friction, speed = _points(_section(READING))[4:]
    # the Si's friction varies the Si only: no Classic span; the Si's ratios to the NN over both levels
    assert friction.startswith("`si_friction`") and "Classic" not in friction
    spans = re.findall(r"\d\.\d\d–\d\.\d\d×", friction)
    assert spans == ["1.40–2.58×", "0.25–2.20×", "0.26–1.90×"]  # ours / paper on the Si, then VS / NN, bias / NN
    assert speed.startswith("`contact_speed`") and speed.index("Classic") < speed.index("0.59–0.71×") \
        < speed.index("Si") < speed.index("2.58–3.10×")


def test_the_table_heads_its_columns_in_words_and_verdicts_as_yes_or_no():
    table = [ln for ln in _section(READING).splitlines() if ln.startswith("|")]
    assert len(table) == 2 + len(READING)  # header, rule, a row per factor and level
    assert all(h in table[0] for h in ("NN best, Classic", "Si vector search / NN", "paper's ordering holds"))
    assert "`si_friction`" in table[2] and table[3].rstrip(" |").endswith("yes")  # si_friction 2: the ordering holds


def test_a_reading_without_the_si_ratios_or_levels_prints_what_it_has():
    one = READING[["factor", "level", "nn_best_classic", "ratio_to_paper_classic", "ordering"]].iloc[:0]
    points = _points(_section(one))
    assert len(points) == 2 and all(p.endswith(": none of the levels.") for p in points)  # no Si, no factor 2
    assert "Classic" in points[1] and "Si" not in points[1]


@pytest.mark.parametrize("values, shown", [([0.471, 0.529], "0.47–0.53×"), ([0.5, 0.5], "0.50× at every level"),
                                           ([float("nan")], "— (not measured)")])
def test_a_span_is_the_range_of_its_values(values, shown):
    assert span(pd.Series(values)) == shown


def test_a_lab_build_says_its_base_level_is_a_simulated_main_run():
    assert "in this build of a lab's recordings its base level is a" in _section(READING, simulated=False)
    assert "A factor's base level is the main run itself" in _section(READING, simulated=True)
