"""One rule for outside text (forceest.base.text): rendered by the book's own Markdown parser (MyST, with the book's
extensions) it is the characters it holds, never a tag, a code span that closes early, a role or a link; on a
terminal no control character reaches the screen."""

from __future__ import annotations

import html
import os
import re
import subprocess
import sys
from pathlib import Path

import pandas as pd
import pytest
from markdown_it.renderer import RendererHTML
from myst_parser.config.main import MdParserConfig
from myst_parser.parsers.mdit import create_md_parser

from forceest.base.errors import visible
from forceest.base.text import md_code, md_text
from forceest.report.fmt import _md

REPO = Path(__file__).resolve().parents[1]
#: what a hostile file name, metadata field, params value or manifest field may hold
HAZARDS = ["`<img src=x onerror=alert(1)>`", "<script>alert(1)</script>", "a`b``c`", "``", " `lead",
           "\x1b]0;owned\x07\x1b[2J", "[x](javascript:alert(1))", "{raw}`<b>x</b>`", "$x^2$", "**bold** _em_",
           "&lt;script&gt;", "x | y", "\u202egnp.exe", "one\ntwo\r\n# heading", "back\\slash\\`", "tab\there",
           "run_{{50%}.csv", "bad\udcff-utf8"]


@pytest.fixture(scope="module")
def myst():
    extensions = {"dollarmath", "amsmath", "colon_fence", "deflist"}  # book/_config.yml's
    return create_md_parser(MdParserConfig(enable_extensions=extensions), RendererHTML)


def _text_of(page: str) -> str:
    return html.unescape(re.sub(r"<[^>]+>", "", page))


def _no_markup(md, source: str) -> str:
    tokens = [t for block in md.parse(source) for t in [block, *(block.children or [])]]
    made = {t.type for t in tokens}
    assert not made & {"html_inline", "html_block", "link_open", "image", "math_inline", "em_open", "strong_open",
                       "heading_open"}, (source, made)
    page = md.render(source)
    assert not re.search(r"<(?!/?(p|code)>)", page), page  # no element but the paragraph and the code span
    assert "\x1b" not in page and "\u202e" not in page
    return page


@pytest.mark.parametrize("hazard", HAZARDS)
def test_outside_text_renders_as_its_own_characters(myst, hazard):
    for fmt, code in ((md_text, False), (md_code, True)):
        page = _no_markup(myst, f"before {fmt(hazard)} after")
        assert _text_of(page).strip() == f"before {visible(hazard)} after", (fmt.__name__, page)
        assert page.count("<code>") == int(code), page


def test_a_file_name_in_a_table_cell_stays_in_its_cell(myst):
    df = pd.DataFrame({"robot": ["classic"], "files": [", ".join(md_code(h) for h in HAZARDS[:4] + ["x | y"])]})
    page = myst.render(_md(df))
    assert page.count("<td") == 2 and "<img" not in page and "<script" not in page, page


def test_visible_shows_control_characters_and_keeps_what_it_is_told_to():
    assert visible("ok: a/b.csv") == "ok: a/b.csv"
    assert visible("\x1b[2Jforged\rforceest estimate: ok") == "\\x1b[2Jforged\\rforceest estimate: ok"
    assert visible("a\u200bb\u202ec") == "a\\u200bb\\u202ec"
    assert visible("one\ntwo\x07", keep="\n") == "one\ntwo\\x07"
    assert "\n" not in visible("one\ntwo")
    # a file name's byte that is not UTF-8 (os.fsdecode's surrogate escape) is shown as the byte it was
    assert visible(os.fsdecode(b"out/o\xff.parquet")) == "out/o\\xff.parquet"


def test_a_cli_error_naming_a_hostile_path_reaches_the_terminal_inert(tmp_path):
    name = tmp_path / "run\x1b]0;owned\x07\x1b[2J.csv"
    r = subprocess.run([sys.executable, "-m", "forceest.app.cli", "ingest", "--format", "csv", "--robot", "classic",
                        "--kind", "freespace", "--in", str(name), "--out", str(tmp_path / "out.parquet")],
                       capture_output=True, text=True, timeout=120)
    assert r.returncode == 2, r.stderr
    assert "\x1b" not in r.stderr and "\x07" not in r.stderr
    assert "\\x1b]0;owned\\x07\\x1b[2J.csv" in r.stderr, r.stderr


def test_template_syntax_inside_a_string_of_a_template_is_found_and_outside_text_is_not():
    """A ``{{ … }}`` inside a string that an expression prints comes out of Jinja as text (it rendered Fig. 12's
    caption as "SMA k = {{ p.filter.k }}"): the book refuses such a template. A value that holds ``{{`` (a lab's file
    name) is text, and leaves the template alone."""
    from jinja2 import Environment

    from forceest.book.builder import unrendered

    env = Environment()
    bad = '{{ "the SMA k = {{ p.filter.k }} on each method" }}'
    good = '{{ "the SMA k = " ~ p.filter.k ~ " on each method" }} $\\mathbf{J}^{-\\mathsf{T}}$ {{ name }}'
    assert unrendered(env, bad) == ["the SMA k = {{ p.filter.k }} on each method"]
    assert unrendered(env, good) == []
    page = env.from_string(good).render(p={"filter": {"k": 30}}, name="run_{{50%}.csv")
    assert page.startswith("the SMA k = 30 on each method") and page.endswith("run_{{50%}.csv")
    for tpl in sorted((REPO / "book" / "templates").glob("*.md")):  # the book's own templates hold none
        assert unrendered(env, tpl.read_text()) == [], tpl.name


def test_outputs_apart_from_inputs_pass_and_overlapping_ones_are_refused(tmp_path):
    """cliargs.check_outputs (issue 40, family 5): what destroys an input is refused, what only sits near one is
    not — a recording written into the folder it was read from (authors-csv, ROS 2 bags), a sibling, a link as the
    output (a write replaces the link, not its target), a loop of links (named elsewhere, not a traceback)."""
    from forceest.app.cliargs import check_outputs

    (tmp_path / "run1").mkdir()
    (tmp_path / "run1" / "joints.csv").write_text("t\n")
    (tmp_path / "model").mkdir()
    (tmp_path / "in.parquet").write_text("x")
    (tmp_path / "link.parquet").symlink_to(tmp_path / "in.parquet")
    (tmp_path / "loop").symlink_to(tmp_path / "loop")
    ok = [[("--out", tmp_path / "run1" / "run1.parquet")], [("--out", tmp_path / "out.parquet")],
          [("--out", tmp_path / "link.parquet")], [("--out", tmp_path / "x.parquet"), ("--out", None)]]
    for outs in ok:
        ins = [("--in", tmp_path / "run1"), ("--in", tmp_path / "in.parquet"), ("--in", tmp_path / "loop"),
               ("--params", None)]
        check_outputs(outs, ins, folders=[("--model", tmp_path / "model")])
    bad = {"is": [("--out", tmp_path / "in.parquet")], "holds": [("--out", tmp_path)],
           "lies inside": [("--out", tmp_path / "model" / "manifest.json")]}
    for how, outs in bad.items():
        with pytest.raises(ValueError, match=f"--out: .* {how} the --"):
            check_outputs(outs, [("--in", tmp_path / "link.parquet")], folders=[("--model", tmp_path / "model")])


def test_a_book_build_with_an_unresolved_citation_fails_naming_it(monkeypatch, capsys, tmp_path):
    """Sphinx leaves an unresolved citation as an empty span and exits 0: the builder stops on it instead."""
    import subprocess

    import pytest

    from forceest.book import builder

    out = ("reading sources...\n/x/generated/intro.md:5: WARNING: could not find bibtex key \"yang2024\"\n"
           "build succeeded")
    monkeypatch.setattr(subprocess, "run", lambda *a, **k: subprocess.CompletedProcess(a, 0, out, ""))
    with pytest.raises(SystemExit, match="1 citation"):
        builder._jupyter_book(tmp_path, "html")
    assert 'could not find bibtex key "yang2024"' in capsys.readouterr().err
    monkeypatch.setattr(subprocess, "run", lambda *a, **k: subprocess.CompletedProcess(a, 0, "build succeeded", ""))
    builder._jupyter_book(tmp_path, "html")  # a clean build passes
