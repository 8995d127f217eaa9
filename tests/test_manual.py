"""The book's page "Command line" is the parser's own account, and every help names the page that explains it."""

from __future__ import annotations

import shlex
from pathlib import Path

import pytest

from forceest import cli, manual

REPO = Path(__file__).resolve().parents[1]
COMMANDS = ["simulate", "ingest", "train", "estimate", "evaluate"]


def test_the_committed_page_is_what_the_parser_says():
    committed = (REPO / "book" / "cli.md").read_text()
    assert committed == manual.page(), "book/cli.md is stale: python -m forceest.manual > book/cli.md"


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
