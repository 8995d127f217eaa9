"""The book's page "Command line" is the parser's own account, and every help names the page that explains it."""

from __future__ import annotations

import shlex
from pathlib import Path

import pytest

from forceest.app import cli, manual
from forceest.base.config import load_params

REPO = Path(__file__).resolve().parents[1]
COMMANDS = ["simulate", "ingest", "train", "estimate", "evaluate"]


def test_the_committed_page_is_what_the_parser_says():
    committed = (REPO / "book" / "cli.md").read_text()
    assert committed == manual.page(), "book/cli.md is stale: python -m forceest.app.manual > book/cli.md"


@pytest.mark.parametrize("command", COMMANDS)
def test_every_subcommand_has_its_section_an_example_that_parses_and_its_options(command):
    page = manual.page()
    assert f"\n## forceest {command}\n" in page
    args = cli.build_parser().parse_args(shlex.split(manual.EXAMPLES[command].replace("\\\n", " "))[1:])
    assert args.command == command
    section = page.split(f"## forceest {command}\n")[1].split("\n## ")[0]
    for action in cli.build_parser()._subparsers._group_actions[0].choices[command]._actions:
        for flag in action.option_strings:
            if flag not in ("-h", "--help"):
                assert f"`{flag}" in section, f"{command}: {flag} is missing from its section"


@pytest.mark.parametrize("command", [None, *COMMANDS])
def test_every_help_ends_with_the_book_page_that_explains_it(command, capsys):
    assert cli.main([command, "--help"] if command else ["--help"]) == 0
    out = capsys.readouterr().out
    last = " ".join(out.strip().splitlines()[-2:])
    assert cli.MANUAL + (f"#forceest-{command}" if command else "") in last.replace("\n", " "), last


def test_a_variant_copied_over_params_yaml_is_not_shown_as_the_default(tmp_path):
    """The way to run a variant is to copy it over params.yaml: the sizes table's row for params.yaml then names
    the variant it holds (a smoke build's page said "default" beside the smoke sizes)."""
    import shutil

    from forceest.book.manual_chapters import VARIANTS, ManualChapters

    (tmp_path / "book").mkdir()
    (tmp_path / "params").mkdir()
    shutil.copy(REPO / VARIANTS, tmp_path / VARIANTS)
    for f in ("params/smoke.yaml", "params/seeds.yaml", "params/curve.yaml", "params/factorial.yaml",
              "params/paper.yaml", "params/lab.yaml"):
        shutil.copy(REPO / f, tmp_path / f)
    from forceest.book.results import Results

    results = Results.__new__(Results)  # the root only: the sizes table reads the params files, no result
    results.root = tmp_path
    chapters = ManualChapters(results)
    for source, label in (("params.yaml", "default"), ("params/smoke.yaml", "default's file, now smoke")):
        shutil.copy(REPO / source, tmp_path / "params.yaml")
        rows = chapters.variant_sizes().set_index("params")
        assert rows.loc["`params.yaml`", "variant"] == label
        assert rows.loc["`params.yaml`", "epochs"] == load_params(REPO / source).lstm.epochs
